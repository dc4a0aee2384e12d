// JSON mapping and validation of the control API: fault bodies, power and
// environment bodies, servo/fault serialisation.
#include <gtest/gtest.h>

#include "emulator/control/json.hpp"

namespace lss::control {
namespace {

constexpr std::uint32_t kBaud = 115200;  // the bus the bodies are checked for (noise: at most 11520 B/s)

bus::FaultSpec spec_of(const char* text) { return parse_fault_spec(parse_body(text), kBaud); }

std::string error_of(const char* text) {
  try {
    spec_of(text);
  } catch (const RequestError& e) {
    return e.what();
  }
  return "(accepted)";
}

std::string field_of(const char* text) {
  try {
    spec_of(text);
  } catch (const RequestError& e) {
    return e.field();
  }
  return "(accepted)";
}

TEST(FaultKinds, EveryKindHasOneRowInEnumOrder) {
  auto kinds = bus::fault_kinds();
  ASSERT_EQ(kinds.size(), 11u);
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    EXPECT_EQ(static_cast<std::size_t>(kinds[i].kind), i) << kinds[i].name;
    EXPECT_EQ(bus::find_fault_kind(kinds[i].name), &kinds[i]);
    EXPECT_EQ(&bus::fault_kind_info(kinds[i].kind), &kinds[i]);
  }
  EXPECT_EQ(bus::find_fault_kind("nope"), nullptr);
}

TEST(FaultSpecJson, DefaultsAreTheWholeBusAlwaysForever) {
  auto s = spec_of(R"({"kind":"drop_reply"})");
  EXPECT_EQ(s.kind, bus::FaultKind::DropReply);
  EXPECT_FALSE(s.servo);
  EXPECT_DOUBLE_EQ(s.probability, 1.0);
  EXPECT_FALSE(s.duration_us);
}

TEST(FaultSpecJson, EveryKindWithItsParameters) {
  EXPECT_EQ(spec_of(R"({"kind":"corrupt_reply"})").bit_flips, 1);
  EXPECT_EQ(spec_of(R"({"kind":"corrupt_reply","bit_flips":3})").bit_flips, 3);
  EXPECT_EQ(spec_of(R"({"kind":"delay_reply","delay_ms":20,"servo":3})").delay_ms, 20);
  EXPECT_EQ(spec_of(R"({"kind":"truncate_reply"})").kind, bus::FaultKind::TruncateReply);
  EXPECT_EQ(spec_of(R"({"kind":"noise","bytes_per_s":100})").bytes_per_s, 100);
  EXPECT_EQ(spec_of(R"({"kind":"silent","servo":1})").kind, bus::FaultKind::Silent);
  EXPECT_EQ(spec_of(R"({"kind":"block","servo":1})").kind, bus::FaultKind::Block);
  EXPECT_EQ(spec_of(R"({"kind":"external_torque","servo":1,"torque_mnm":-250})").torque_mnm, -250);
  EXPECT_DOUBLE_EQ(spec_of(R"({"kind":"heat","servo":1,"watts":2.5})").watts, 2.5);
  EXPECT_EQ(spec_of(R"({"kind":"encoder_offset","servo":1,"offset_ddeg":-50})").offset_ddeg, -50);
  auto d = spec_of(R"({"kind":"duplicate_id","servo":1,"as":2})");
  EXPECT_EQ(d.as_id, 2);
  EXPECT_EQ(*d.servo, 1);
}

TEST(FaultSpecJson, CommonFields) {
  auto s = spec_of(R"({"kind":"drop_reply","servo":5,"probability":0.25,"duration_ms":1500})");
  EXPECT_EQ(*s.servo, 5);
  EXPECT_DOUBLE_EQ(s.probability, 0.25);
  EXPECT_EQ(*s.duration_us, 1'500'000);
  auto n = spec_of(R"({"kind":"drop_reply","servo":null,"duration_ms":null})");
  EXPECT_FALSE(n.servo);
  EXPECT_FALSE(n.duration_us);
}

TEST(FaultSpecJson, ErrorsNameTheField) {
  EXPECT_EQ(field_of(R"({})"), "kind");
  EXPECT_EQ(field_of(R"({"kind":7})"), "kind");
  EXPECT_EQ(error_of(R"({"kind":"blok"})"), "field 'kind': unknown fault kind 'blok'");
  EXPECT_EQ(error_of(R"({"kind":"delay_reply"})"), "field 'delay_ms': is required for kind 'delay_reply'");
  EXPECT_EQ(error_of(R"({"kind":"drop_reply","delay_ms":5})"), "field 'delay_ms': does not apply to kind 'drop_reply'");
  EXPECT_EQ(error_of(R"({"kind":"drop_reply","dleay":5})"), "field 'dleay': unknown field (known: kind, servo, probability, duration_ms)");
  EXPECT_EQ(error_of(R"({"kind":"drop_reply","probability":1.5})"), "field 'probability': must be between 0 and 1");
  EXPECT_EQ(error_of(R"({"kind":"drop_reply","probability":"half"})"), "field 'probability': must be a number");
  EXPECT_EQ(error_of(R"({"kind":"drop_reply","servo":254})"), "field 'servo': must be between 0 and 250");  // IDs on a bus: 0..250
  EXPECT_EQ(error_of(R"({"kind":"drop_reply","servo":1.5})"), "field 'servo': must be an integer");
  EXPECT_EQ(error_of(R"({"kind":"drop_reply","duration_ms":0})"), "field 'duration_ms': must be between 1 and 604800000");
  EXPECT_EQ(error_of(R"({"kind":"delay_reply","delay_ms":-1})"), "field 'delay_ms': must be between 1 and 60000");
  EXPECT_EQ(error_of(R"({"kind":"duplicate_id","as":2})"), "field 'servo': is required for kind 'duplicate_id'");
  EXPECT_EQ(error_of(R"({"kind":"duplicate_id","servo":2,"as":2})"), "field 'as': must differ from the servo's own ID");
  EXPECT_EQ(error_of(R"({"kind":"heat","watts":-1})"), "field 'watts': must be between 0 and 100");
  EXPECT_EQ(error_of(R"([1,2])"), "the body must be a JSON object");
  EXPECT_EQ(error_of(R"({"kind":"block","probability":0.5})"),
            "field 'probability': kind 'block' is a steady condition: probability must be 1");
}

TEST(FaultSpecJson, ExtraFieldsAreLeftToTheCaller) {
  constexpr std::string_view extra[] = {"at_s"};
  auto s = parse_fault_spec(parse_body(R"({"kind":"block","servo":3,"at_s":2.0})"), kBaud, extra);
  EXPECT_EQ(s.kind, bus::FaultKind::Block);
}

TEST(ParseBody, RejectsGarbageDeepNestingAndEmptiness) {
  EXPECT_THROW(parse_body(""), RequestError);
  EXPECT_THROW(parse_body("   "), RequestError);
  EXPECT_THROW(parse_body("{\"kind\":"), RequestError);
  EXPECT_THROW(parse_body("\xff\xfe"), RequestError);
  EXPECT_THROW(parse_body(std::string(100000, '[')), RequestError);
  EXPECT_NO_THROW(parse_body(R"({"a":"[[[[[[[[[[[[[[[[[[[[[[[[[[["})"));  // brackets inside a string do not nest
}

TEST(PowerJson, Actions) {
  EXPECT_EQ(parse_power_action(parse_body(R"({"action":"off"})")), PowerAction::Off);
  EXPECT_EQ(parse_power_action(parse_body(R"({"action":"on"})")), PowerAction::On);
  EXPECT_EQ(parse_power_action(parse_body(R"({"action":"cycle"})")), PowerAction::Cycle);
  try {
    parse_power_action(parse_body(R"({"action":"reboot"})"));
    FAIL();
  } catch (const RequestError& e) {
    EXPECT_EQ(e.field(), "action");
  }
  EXPECT_THROW(parse_power_action(parse_body(R"({})")), RequestError);
}

TEST(EnvironmentJson, EitherFieldAndBounds) {
  auto a = parse_environment(parse_body(R"({"supply_mv":7400})"));
  EXPECT_EQ(*a.supply_mv, 7400);
  EXPECT_FALSE(a.ambient_dc);
  auto b = parse_environment(parse_body(R"({"ambient_dc":-100})"));
  EXPECT_EQ(*b.ambient_dc, -100);
  EXPECT_THROW(parse_environment(parse_body(R"({})")), RequestError);
  EXPECT_THROW(parse_environment(parse_body(R"({"supply_mv":99999})")), RequestError);
  EXPECT_THROW(parse_environment(parse_body(R"({"supply":7400})")), RequestError);
}

TEST(ServoJson, HasTheFieldsTestsRelyOn) {
  ServoView v;
  v.id = 5;
  v.powered = true;
  v.status = 6;
  v.session["origin_ddeg"] = 10;
  Json j = to_json(v);
  for (const char* k : {"id", "model", "powered", "mode", "status", "safe_mode_reason", "position_ddeg", "target_ddeg",
                        "velocity_ddeg_s", "current_ma", "voltage_mv", "temperature_dc", "led", "session", "eeprom"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j["target_ddeg"].is_null());
  EXPECT_EQ(j["session"]["origin_ddeg"], 10);
  v.target_ddeg = 900;
  EXPECT_EQ(to_json(v)["target_ddeg"], 900);
}

TEST(FaultJson, RoundTripsThroughTheParser) {
  for (const char* body : {R"({"kind":"delay_reply","servo":3,"delay_ms":20,"probability":0.5,"duration_ms":2000})",
                           R"({"kind":"duplicate_id","servo":1,"as":4})", R"({"kind":"heat","watts":1.5})"}) {
    auto spec = spec_of(body);
    bus::ActiveFault f{"f9", spec, 1000, spec.duration_us ? std::optional<TimeUs>(1000 + *spec.duration_us) : std::nullopt};
    Json j = to_json(f, 1000);
    EXPECT_EQ(j["id"], "f9");
    Json again = j;
    for (const char* k : {"id", "added_us", "expires_us", "remaining_ms"}) again.erase(k);
    auto spec2 = parse_fault_spec(again, kBaud);
    EXPECT_EQ(to_json(bus::ActiveFault{"f9", spec2, 1000, f.expires_us}, 1000), j) << body;
  }
}

TEST(FaultJson, RemainingTime) {
  bus::ActiveFault f{"f1", spec_of(R"({"kind":"silent","duration_ms":5000})"), 0, 5'000'000};
  EXPECT_EQ(to_json(f, 2'000'000)["remaining_ms"], 3000);
  EXPECT_EQ(to_json(f, 9'000'000)["remaining_ms"], 0);
}

TEST(Dump, InvalidUtf8NeverThrows) {
  Json j = {{"error", std::string("bad \xff byte")}};
  EXPECT_NO_THROW(dump(j));
}

TEST(EscapeForLog, ControlBytesAndLength) {
  EXPECT_EQ(escape_for_log("a\nb\x01"), "a\\nb\\x01");
  EXPECT_EQ(escape_for_log(std::string(100, 'x'), 4), "xxxx...");
}

}  // namespace
}  // namespace lss::control
