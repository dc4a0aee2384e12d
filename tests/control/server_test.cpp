// The HTTP server on loopback (port 0) with a fake bus, and the ctl client
// against it: status codes over the wire, bounded requests, garbage never
// stopping the server, loopback-only by default.
#include <gtest/gtest.h>

#include "emulator/io/asio.hpp"

#include <thread>

#include "emulator/control/ctl.hpp"
#include "emulator/control/server.hpp"
#include "tests/control/fake_target.hpp"
#include "tests/control/http_client.hpp"
#include "tests/control/server_fixture.hpp"

namespace lss::control {
namespace {

using testing::FakeTarget;
using boost::asio::ip::tcp;

struct ServerTest : testing::ServerFixture {
  FakeTarget bus{"bus0", {1, 2, 3}};
  Api api{{&bus}};

  void SetUp() override {
    ServerOptions opts;
    opts.max_body_bytes = 1024;
    start_server(api, opts);
  }
  HttpReply request(const std::string& method, const std::string& path, const std::string& body = "") {
    return http_request(server->url(), method, path, body, 5000);
  }
  /// Sends raw bytes and returns whatever comes back until the server closes.
  std::string raw(const std::string& bytes) { return testing::raw_exchange(server->endpoint(), bytes); }
  int ctl(std::vector<std::string> args, std::string* out = nullptr) {
    std::vector<std::string> all{"lss-emu", "ctl", "--control", server->url()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    ::testing::internal::CaptureStdout();
    int rc = run_ctl(static_cast<int>(argv.size()), argv.data());
    std::string o = ::testing::internal::GetCapturedStdout();
    if (out) *out = o;
    return rc;
  }
};

TEST_F(ServerTest, UrlIsLoopbackWithTheRealPort) {
  EXPECT_NE(server->endpoint().port(), 0);
  EXPECT_EQ(server->url(), "http://127.0.0.1:" + std::to_string(server->endpoint().port()));
}

TEST_F(ServerTest, RequestsOverTheWire) {
  auto h = request("GET", "/v1/health");
  EXPECT_EQ(h.status, 200u);
  EXPECT_EQ(Json::parse(h.body)["status"], "ok");
  auto add = request("POST", "/v1/faults", R"({"kind":"drop_reply","servo":2})");
  EXPECT_EQ(add.status, 201u);
  EXPECT_EQ(Json::parse(add.body)["id"], "f1");
  EXPECT_EQ(request("GET", "/v1/servos/9").status, 404u);
  EXPECT_EQ(request("POST", "/v1/faults", R"({"kind":"x"})").status, 400u);
  EXPECT_EQ(request("PATCH", "/v1/faults").status, 405u);
}

TEST_F(ServerTest, OversizedBodyIs413AndServerLives) {
  auto r = request("POST", "/v1/faults", std::string(5000, ' '));
  EXPECT_EQ(r.status, 413u);
  EXPECT_EQ(request("GET", "/v1/health").status, 200u);
}

TEST_F(ServerTest, GarbageGets400AndServerLives) {
  std::string reply = raw("\x01\x02 garbage \r\n\r\n");
  EXPECT_NE(reply.find("400"), std::string::npos) << reply;
  reply = raw("GET /v1/health HTTP/1.1\r\nHost: x\r\nContent-Length: zz\r\n\r\n");
  EXPECT_NE(reply.find("400"), std::string::npos) << reply;
  EXPECT_EQ(request("GET", "/v1/health").status, 200u);
}

TEST_F(ServerTest, KeepAliveServesSeveralRequestsOnOneConnection) {
  std::string two = "GET /v1/health HTTP/1.1\r\nHost: x\r\n\r\nGET /v1/bus HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
  std::string reply = raw(two);
  std::size_t first = reply.find("HTTP/1.1 200");
  ASSERT_NE(first, std::string::npos);
  EXPECT_NE(reply.find("HTTP/1.1 200", first + 1), std::string::npos) << reply;
}

TEST_F(ServerTest, CtlTableAndJson) {
  std::string out;
  EXPECT_EQ(ctl({"servos"}, &out), 0);
  EXPECT_NE(out.find("CURRENT_MA"), std::string::npos) << out;
  EXPECT_EQ(ctl({"fault", "add", "delay_reply", "--servo", "3", "--param", "delay_ms=25"}, &out), 0);
  EXPECT_NE(out.find("delay_ms=25"), std::string::npos) << out;
  EXPECT_EQ(ctl({"--json", "fault", "list"}, &out), 0);
  auto list = Json::parse(out);
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0]["delay_ms"], 25);
  EXPECT_EQ(ctl({"fault", "rm", "f1"}, &out), 0);
  EXPECT_EQ(ctl({"fault", "rm", "f1"}, &out), 1);
  EXPECT_EQ(ctl({"power", "cycle", "2"}, &out), 0);
  EXPECT_EQ(bus.log.back(), "power 1 cycle @0");
  EXPECT_EQ(ctl({"env", "--supply-mv", "6000"}, &out), 0);
  EXPECT_EQ(bus.environment().supply_mv, 6000);
  EXPECT_EQ(ctl({"fault", "add", "warp"}, &out), 1);
  EXPECT_EQ(ctl({"power", "explode", "2"}, &out), 2);
  EXPECT_EQ(ctl({"fault", "clear"}, &out), 0);
  EXPECT_EQ(ctl({"bus"}, &out), 0);
  EXPECT_NE(out.find("frames_in"), std::string::npos) << out;
}

TEST(ServerOptionsTest, NonLoopbackRefusedWithoutAllowRemote) {
  boost::asio::io_context io;
  FakeTarget bus;
  Api api{{&bus}};
  ServerOptions opts;
  opts.host = "0.0.0.0";
  EXPECT_THROW(ControlServer(io, api, opts), std::invalid_argument);
  opts.host = "not an address";
  EXPECT_THROW(ControlServer(io, api, opts), std::invalid_argument);
  opts.host = "0.0.0.0";
  opts.allow_remote = true;
  EXPECT_NO_THROW(ControlServer(io, api, opts));
}

TEST(CtlOffline, UnreachableDaemonIsExit3) {
  std::vector<std::string> all{"ctl", "--control", "http://127.0.0.1:1", "servos"};
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  EXPECT_EQ(run_ctl(static_cast<int>(argv.size()), argv.data()), 3);
}

}  // namespace
}  // namespace lss::control
