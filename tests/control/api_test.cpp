// Routes of the control API against a fake bus, in virtual time: status codes,
// bodies, errors naming fields, 404/405, several buses.
#include <gtest/gtest.h>

#include "emulator/control/api.hpp"
#include "tests/control/fake_target.hpp"

namespace lss::control {
namespace {

using testing::FakeTarget;

struct ApiTest : ::testing::Test {
  FakeTarget bus0{"bus0", {0, 1, 2, 3}};
  FakeTarget bus1{"bus1", {7}};
  Api api{{&bus0, &bus1}};
  ApiResponse call(std::string_view method, std::string_view target, std::string_view body = "") {
    return api.handle(method, target, body);
  }
};

TEST_F(ApiTest, Health) {
  bus0.now_us = 42;
  auto r = call("GET", "/v1/health");
  EXPECT_EQ(r.status, 200u);
  EXPECT_EQ(r.body["status"], "ok");
  EXPECT_EQ(r.body["buses"], Json::array({"bus0", "bus1"}));
  EXPECT_EQ(r.body["now_us"], 42);
}

TEST_F(ApiTest, ServosListAndOne) {
  auto r = call("GET", "/v1/servos");
  ASSERT_EQ(r.status, 200u);
  ASSERT_EQ(r.body.size(), 4u);
  EXPECT_EQ(r.body[2]["id"], 2);
  auto one = call("GET", "/v1/servos/3");
  EXPECT_EQ(one.status, 200u);
  EXPECT_EQ(one.body["id"], 3);
  EXPECT_EQ(call("GET", "/v1/servos/3/").status, 200u);
  EXPECT_EQ(call("GET", "/v1/servos/3?verbose=1").status, 200u);
}

TEST_F(ApiTest, UnknownServoIs404) {
  EXPECT_EQ(call("GET", "/v1/servos/9").status, 404u);
  EXPECT_EQ(call("GET", "/v1/servos/abc").status, 404u);
  EXPECT_EQ(call("GET", "/v1/servos/99999999999999999999").status, 404u);
  EXPECT_EQ(call("POST", "/v1/servos/9/power", R"({"action":"off"})").status, 404u);
  auto r = call("POST", "/v1/faults", R"({"kind":"block","servo":9})");
  EXPECT_EQ(r.status, 404u);
  EXPECT_NE(r.body["error"].get<std::string>().find("servo"), std::string::npos);
}

TEST_F(ApiTest, Power) {
  bus0.now_us = 5000;
  auto r = call("POST", "/v1/servos/2/power", R"({"action":"off"})");
  EXPECT_EQ(r.status, 200u);
  EXPECT_EQ(r.body["powered"], false);
  EXPECT_EQ(call("POST", "/v1/servos/2/power", R"({"action":"cycle"})").status, 200u);
  EXPECT_EQ(bus0.log, (std::vector<std::string>{"power 2 off @5000", "power 2 cycle @5000"}));
  auto bad = call("POST", "/v1/servos/2/power", R"({"action":"reboot"})");
  EXPECT_EQ(bad.status, 400u);
  EXPECT_NE(bad.body["error"].get<std::string>().find("'action'"), std::string::npos);
  EXPECT_EQ(call("GET", "/v1/servos/2/power").status, 405u);
}

TEST_F(ApiTest, StoredModeStandsInForTheButtonMenu) {
  bus0.now_us = 7000;
  EXPECT_EQ(call("POST", "/v1/servos/2/mode", R"({"mode":"serial"})").status, 200u);
  EXPECT_EQ(call("POST", "/v1/servos/2/mode", R"({"mode":"rc_wheel"})").status, 200u);
  EXPECT_EQ(bus0.log, (std::vector<std::string>{"mode 2 0 @7000", "mode 2 2 @7000"}));
  auto bad = call("POST", "/v1/servos/2/mode", R"({"mode":"smart"})");
  EXPECT_EQ(bad.status, 400u);
  EXPECT_NE(bad.body["error"].get<std::string>().find("'mode'"), std::string::npos);
  EXPECT_EQ(call("POST", "/v1/servos/2/mode", R"({"mode":"serial","x":1})").status, 400u);
  EXPECT_EQ(call("POST", "/v1/servos/99/mode", R"({"mode":"serial"})").status, 404u);
  EXPECT_EQ(call("GET", "/v1/servos/2/mode").status, 405u);
}

TEST_F(ApiTest, Environment) {
  auto r = call("PUT", "/v1/environment", R"({"supply_mv":5200})");
  EXPECT_EQ(r.status, 200u);
  EXPECT_EQ(r.body["supply_mv"], 5200);
  EXPECT_EQ(r.body["ambient_dc"], 250);
  EXPECT_EQ(call("GET", "/v1/environment").body["supply_mv"], 5200);
  EXPECT_EQ(call("PUT", "/v1/environment", R"({"ambient_dc":400})").body["ambient_dc"], 400);
  EXPECT_EQ(call("PUT", "/v1/environment", R"({})").status, 400u);
  EXPECT_EQ(call("PUT", "/v1/environment", "not json").status, 400u);
  auto m = call("POST", "/v1/environment", R"({"supply_mv":5200})");
  EXPECT_EQ(m.status, 405u);
  EXPECT_EQ(m.allow, "GET, PUT");
}

TEST_F(ApiTest, FaultLifecycle) {
  bus0.now_us = 1'000'000;
  auto add = call("POST", "/v1/faults", R"({"kind":"delay_reply","servo":3,"delay_ms":20,"duration_ms":500})");
  ASSERT_EQ(add.status, 201u);
  EXPECT_EQ(add.body["id"], "f1");
  EXPECT_EQ(add.body["kind"], "delay_reply");
  EXPECT_EQ(add.body["delay_ms"], 20);
  EXPECT_EQ(add.body["servo"], 3);
  EXPECT_EQ(add.body["remaining_ms"], 500);
  EXPECT_EQ(call("POST", "/v1/faults", R"({"kind":"drop_reply"})").body["id"], "f2");
  auto list = call("GET", "/v1/faults");
  ASSERT_EQ(list.body.size(), 2u);
  EXPECT_EQ(call("GET", "/v1/faults/f1").body["kind"], "delay_reply");
  bus0.now_us = 1'600'000;  // f1 expired
  EXPECT_EQ(call("GET", "/v1/faults").body.size(), 1u);
  EXPECT_EQ(call("DELETE", "/v1/faults/f2").status, 200u);
  EXPECT_EQ(call("DELETE", "/v1/faults/f2").status, 404u);
  EXPECT_EQ(call("GET", "/v1/faults/f2").status, 404u);
  call("POST", "/v1/faults", R"({"kind":"silent","servo":1})");
  auto clear = call("DELETE", "/v1/faults");
  EXPECT_EQ(clear.status, 200u);
  EXPECT_EQ(clear.body["removed"], 1);
  EXPECT_TRUE(call("GET", "/v1/faults").body.empty());
  EXPECT_EQ(call("PUT", "/v1/faults").status, 405u);
  EXPECT_EQ(call("POST", "/v1/faults/f1").status, 405u);
}

TEST_F(ApiTest, FaultBodyErrorsAre400NamingTheField) {
  auto r = call("POST", "/v1/faults", R"({"kind":"warp"})");
  EXPECT_EQ(r.status, 400u);
  EXPECT_EQ(r.body["error"], "field 'kind': unknown fault kind 'warp'");
  EXPECT_EQ(call("POST", "/v1/faults", "").status, 400u);
  EXPECT_EQ(call("POST", "/v1/faults", "{").status, 400u);
  EXPECT_TRUE(bus0.log.empty());
}

// One rule for every endpoint that takes a body: a field it does not know is a 400 naming that
// field, even beside valid ones, and nothing is done; a typo of a required field is named too.
TEST_F(ApiTest, EveryEndpointRefusesUnknownFieldsByName) {
  struct Case {
    const char* method;
    const char* path;
    const char* valid;  // a body the endpoint accepts, to which "foo" is added
  };
  const Case cases[] = {
      {"POST", "/v1/servos/2/power", R"("action":"off")"},
      {"POST", "/v1/servos/2/mode", R"("mode":"serial")"},
      {"PUT", "/v1/environment", R"("supply_mv":7400)"},
      {"PATCH", "/v1/environment", R"("ambient_dc":300)"},
      {"POST", "/v1/faults", R"("kind":"drop_reply","servo":2)"},
      {"POST", "/v1/buses/bus0/servos/2/power", R"("action":"on")"},
      {"POST", "/v1/buses/bus0/faults", R"("kind":"delay_reply","delay_ms":5)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(std::string(c.method) + " " + c.path);
    EXPECT_LT(call(c.method, c.path, std::string("{") + c.valid + "}").status, 300u);  // the valid body is taken
    bus0.log.clear();
    auto r = call(c.method, c.path, std::string("{") + c.valid + R"(,"foo":1})");
    EXPECT_EQ(r.status, 400u);
    const std::string error = r.body["error"].get<std::string>();
    EXPECT_EQ(error.rfind("field 'foo': unknown field (known: ", 0), 0u) << error;
    EXPECT_TRUE(bus0.log.empty()) << "nothing done for a refused body";
  }
  auto typo = call("POST", "/v1/servos/2/power", R"({"acton":"off"})");
  EXPECT_EQ(typo.status, 400u);
  EXPECT_EQ(typo.body["error"], "field 'acton': unknown field (known: action)");
}

TEST_F(ApiTest, EngineRefusalIs400) {
  bus0.refuse_next_fault = true;
  auto r = call("POST", "/v1/faults", R"({"kind":"drop_reply"})");
  EXPECT_EQ(r.status, 400u);
  EXPECT_EQ(r.body["error"], "engine refused");
}

TEST_F(ApiTest, Bus) {
  auto r = call("GET", "/v1/bus");
  EXPECT_EQ(r.status, 200u);
  EXPECT_EQ(r.body["baud"], 115200);
  EXPECT_EQ(r.body["counters"]["frames_in"], 7);
  for (const char* k : {"bytes_in", "bytes_out", "replies_out", "replies_dropped", "replies_corrupted", "collisions", "garbage_bytes"})
    EXPECT_TRUE(r.body["counters"].contains(k)) << k;
}

TEST_F(ApiTest, BusRealTimeFiguresWhenTheDaemonHasThem) {
  EXPECT_FALSE(call("GET", "/v1/bus").body.contains("real_time"));  // virtual time: none
  RealTimeReport rt;
  rt.wakeups = 900;
  rt.resyncs = 1;
  rt.lost_us = 300'000;
  rt.max_lag_us = 310'000;
  rt.late_ticks = 12;
  rt.reply_bytes = 64;
  rt.reply_byte_late_p50_us = 21;
  rt.reply_byte_late_p90_us = 40;
  rt.reply_byte_late_p99_us = 180;
  rt.reply_byte_late_max_us = 950;
  bus0.real_time_report = rt;
  auto j = call("GET", "/v1/bus").body["real_time"];
  EXPECT_EQ(j["wakeups"], 900);
  EXPECT_EQ(j["resyncs"], 1);
  EXPECT_EQ(j["lost_us"], 300000);
  EXPECT_EQ(j["max_lag_us"], 310000);
  EXPECT_EQ(j["late_ticks"], 12);
  EXPECT_EQ(j["reply_bytes"], 64);
  EXPECT_EQ(j["reply_byte_late_us"], (Json{{"p50", 21}, {"p90", 40}, {"p99", 180}, {"max", 950}}));
  EXPECT_EQ(call("GET", "/v1/buses/bus0").body["real_time"]["reply_bytes"], 64);
}

TEST_F(ApiTest, SecondBusByName) {
  EXPECT_EQ(call("GET", "/v1/buses").body.size(), 2u);
  EXPECT_EQ(call("GET", "/v1/buses/bus1").body["name"], "bus1");
  EXPECT_EQ(call("GET", "/v1/buses/bus1/servos").body.size(), 1u);
  EXPECT_EQ(call("GET", "/v1/buses/bus1/servos/7").status, 200u);
  EXPECT_EQ(call("GET", "/v1/servos/7").status, 404u);  // default bus is bus0
  EXPECT_EQ(call("POST", "/v1/buses/bus1/faults", R"({"kind":"silent","servo":7})").status, 201u);
  EXPECT_EQ(bus1.faults().size(), 1u);
  EXPECT_TRUE(bus0.faults().empty());
  EXPECT_EQ(call("GET", "/v1/buses/nope/servos").status, 404u);
}

TEST_F(ApiTest, UnknownPaths) {
  EXPECT_EQ(call("GET", "/").status, 404u);
  EXPECT_EQ(call("GET", "/v2/servos").status, 404u);
  EXPECT_EQ(call("GET", "/v1").status, 404u);
  EXPECT_EQ(call("GET", "/v1/warp").status, 404u);
  EXPECT_EQ(call("GET", "/v1/servos/1/warp").status, 404u);
  EXPECT_EQ(call("GET", std::string("/v1/\xff\x00x", 7)).status, 404u);
  EXPECT_EQ(call("BREW", "/v1/health").status, 405u);
}

}  // namespace
}  // namespace lss::control
