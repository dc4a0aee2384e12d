// GET /v1/events over loopback with a fake bus: the SSE response and its
// first state event (sent at once, so no timer is waited for), the first
// world event, queries refused with 400 before the stream starts, a bus by
// name, the token, and a client whose backlog passes the limit being dropped.
#include <gtest/gtest.h>

#include "emulator/io/asio.hpp"

#include <future>
#include <thread>

#include "emulator/control/event_stream.hpp"
#include "emulator/control/server.hpp"
#include "tests/control/fake_target.hpp"
#include "tests/control/server_fixture.hpp"
#include "tests/control/http_client.hpp"

namespace lss::control {
namespace {

using testing::FakeTarget;
using testing::raw_exchange;

struct EventStreamTest : testing::ServerFixture {
  FakeTarget bus{"bus0", {1, 2}};
  FakeTarget other{"arm", {7}};
  Api api{{&bus, &other}};
  std::unique_ptr<EventStreams> streams;

  void start(EventStreamLimits limits = {}, std::string token = {}) {
    ServerOptions opts;
    opts.token = std::move(token);
    streams = std::make_unique<EventStreams>(io, std::vector<StreamBus>{{&bus, nullptr}, {&other, nullptr}}, limits);
    before_stop = [this] { streams->stop(); };
    start_server(api, opts, [this](ControlServer& s) { streams->add_routes(s); });
  }
  std::string get(const std::string& path, const std::string& until, const std::string& token = {}) {
    std::string req = "GET " + path + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n";
    if (!token.empty()) req += "Authorization: Bearer " + token + "\r\n";
    return raw_exchange(server->endpoint(), req + "\r\n", until);
  }
  std::size_t clients() {
    std::promise<std::size_t> p;
    boost::asio::post(io, [&] { p.set_value(streams->client_count()); });
    return p.get_future().get();
  }
};

/// The JSON of the first `event: <kind>` in an SSE text.
Json first_data(const std::string& text, const std::string& kind) {
  const auto at = text.find("event: " + kind + "\ndata: ");
  if (at == std::string::npos) return nullptr;
  const auto from = at + kind.size() + 14;
  return Json::parse(text.substr(from, text.find("\n\n", from) - from));
}

TEST_F(EventStreamTest, TheFirstStateEventComesAtOnce) {
  start();
  bus.now_us = 4242;
  const std::string out = get("/v1/events?state_hz=1", "\n\n");
  EXPECT_EQ(out.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << out;
  EXPECT_NE(out.find("Content-Type: text/event-stream\r\n"), std::string::npos);
  EXPECT_NE(out.find("Cache-Control: no-cache\r\n"), std::string::npos);
  EXPECT_NE(out.find("\r\n\r\nid: 1\nevent: state\n"), std::string::npos) << out;
  const Json state = first_data(out, "state");
  ASSERT_TRUE(state.is_object()) << out;
  EXPECT_EQ(state["t_us"], 4242);
  ASSERT_EQ(state["servos"].size(), 2u);
  EXPECT_EQ(state["servos"][1]["id"], 2);
  EXPECT_FALSE(state["servos"][0].contains("session"));
  EXPECT_TRUE(state["faults"].is_array());
  EXPECT_EQ(state["bus"]["name"], "bus0");
  EXPECT_TRUE(state["environment"].contains("supply_mv"));
}

TEST_F(EventStreamTest, WorldEventsOfABusWithoutAWorldAreEmpty) {
  start();
  const std::string out = get("/v1/buses/arm/events?state_hz=0&world_hz=5", "\n\n");
  EXPECT_NE(out.find("id: 1\nevent: world\n"), std::string::npos) << out;
  EXPECT_EQ(first_data(out, "world")["poses"], Json::array());
}

TEST_F(EventStreamTest, ABusByName) {
  start();
  const Json state = first_data(get("/v1/buses/arm/events", "\n\n"), "state");
  ASSERT_TRUE(state.is_object());
  EXPECT_EQ(state["servos"][0]["id"], 7);
  EXPECT_EQ(state["bus"]["name"], "arm");
}

TEST_F(EventStreamTest, BadQueriesAre400BeforeTheStream) {
  start();
  const std::pair<const char*, const char*> bad[] = {
      {"state_hz=51", "'state_hz': must be an integer 0..50"},
      {"world_hz=-1", "'world_hz'"},
      {"state_hz=", "'state_hz'"},
      {"state_hz=1.5", "'state_hz'"},
      {"sniff=2", "'sniff': must be 0 or 1"},
      {"sniff=1", "no sniffer"},
      {"rate=3", "unknown query parameter 'rate'"},
  };
  for (const auto& [query, message] : bad) {
    const std::string out = get(std::string("/v1/events?") + query, "");
    EXPECT_EQ(out.rfind("HTTP/1.1 400", 0), 0u) << query << ": " << out;
    EXPECT_NE(out.find(message), std::string::npos) << query << ": " << out;
  }
  EXPECT_EQ(clients(), 0u);
}

TEST_F(EventStreamTest, TheStreamNeedsTheToken) {
  start({}, "sekrit");
  EXPECT_EQ(get("/v1/events", "").rfind("HTTP/1.1 401", 0), 0u);
  EXPECT_NE(get("/v1/events", "\n\n", "sekrit").find("event: state"), std::string::npos);
}

TEST_F(EventStreamTest, AClientPastTheBacklogLimitIsDropped) {
  EventStreamLimits limits;
  limits.max_pending_bytes = 256;  // less than the header and one state event
  start(limits);
  const std::string out = get("/v1/events?state_hz=50", "");  // returns when the server closes
  EXPECT_EQ(out.find("event: state"), std::string::npos) << out;
  EXPECT_EQ(clients(), 0u);
  std::promise<std::size_t> p;
  boost::asio::post(io, [&] { p.set_value(streams->dropped_slow()); });
  EXPECT_EQ(p.get_future().get(), 1u);
}

TEST_F(EventStreamTest, NoMoreThanMaxClients) {
  EventStreamLimits limits;
  limits.max_clients = 0;
  start(limits);
  EXPECT_EQ(get("/v1/events", "").rfind("HTTP/1.1 503", 0), 0u);
}

}  // namespace
}  // namespace lss::control
