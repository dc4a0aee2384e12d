// The record's header keeps what the options table says it keeps: every row
// of the table that records a field, and every key of a [[servo]] entry and of
// a horn load, round-trips a changed value through a record's header line (so
// an option added to the tables is replayed with nothing added to
// record_options.*), the options a replay does without are
// not written, and a header written before the table drove the record (the
// same members, plus two the table no longer records) still loads as it was.
#include "emulator/observe/record_options.hpp"

#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <type_traits>
#include <variant>

#include "emulator/observe/record_format.hpp"

namespace lss::observe {
namespace {

// A value other than `v` of each type an option's field may have (a new type
// in daemon::OptionField needs one here: the test does not compile without it).
std::string changed(const std::string& v) { return v + "-changed"; }
bool changed(bool v) { return !v; }
double changed(double v) { return v + 0.5; }
template <class Int>
  requires std::is_integral_v<Int>
Int changed(Int v) {
  return static_cast<Int>(v + 1);
}
bus::Timing changed(bus::Timing v) { return v == bus::Timing::Real ? bus::Timing::Fast : bus::Timing::Real; }
daemon::PhysicsKind changed(daemon::PhysicsKind v) {
  return v == daemon::PhysicsKind::Mujoco ? daemon::PhysicsKind::Kinematic : daemon::PhysicsKind::Mujoco;
}
std::vector<std::uint8_t> changed(const std::vector<std::uint8_t>& v) {
  auto out = v;
  out.push_back(200);
  return out;
}
daemon::LoadOptions changed(daemon::LoadOptions v) {
  v.mass_kg += 0.25;
  v.gravity = !v.gravity;
  return v;
}
std::vector<daemon::ServoOptions> changed(std::vector<daemon::ServoOptions> v) {
  daemon::ServoOptions s;
  s.id = 3;
  s.model = "LSS-HS1";
  s.serial = 4242;
  s.eeprom["origin"] = 120;
  s.load = daemon::LoadOptions{.mass_kg = 0.1};
  s.joint = "knee";
  v.push_back(s);
  return v;
}

// The options as a record's header line carries them, read back from its text.
daemon::Options through_a_record(const daemon::Options& o) {
  RecordHeader h;
  h.seed = o.seed;
  h.options = options_to_json(o);
  const nlohmann::json line = nlohmann::json::parse(header_json(h).dump());
  return options_from_json(line.at("options"));
}

TEST(RecordOptions, EveryRecordedOptionOfTheTableRoundTripsThroughARecord) {
  const daemon::Options defaults;
  const nlohmann::json default_header = options_to_json(defaults);
  int recorded = 0;
  for (const daemon::OptionKey& k : daemon::option_keys()) {
    if (k.record.name.empty()) continue;
    ++recorded;
    const std::string name(k.record.name);
    std::visit(
        [&](auto member) {
          daemon::Options o;
          auto& owner = [&]() -> auto& {
            if constexpr (std::is_same_v<daemon::field_owner_t<decltype(member)>, daemon::BusOptions>)
              return o.buses.front();
            else
              return o;
          }();
          owner.*member = changed(owner.*member);
          const nlohmann::json header = options_to_json(o);
          const nlohmann::json& where = k.bus ? header.at("buses").at(0) : header;
          const nlohmann::json& where_default = k.bus ? default_header.at("buses").at(0) : default_header;
          ASSERT_TRUE(where.contains(name)) << k.key << ": the header has no \"" << name << "\"";
          EXPECT_NE(where.at(name), where_default.at(name)) << k.key << ": a changed value is not written";

          // Written from what was read: the reader filled the field the writer wrote.
          const daemon::Options back = through_a_record(o);
          EXPECT_EQ(options_to_json(back), header) << k.key;
        },
        k.record.field);
  }
  EXPECT_GE(recorded, 20);  // the table's rows are seen (the seed, the IDs, the MJCF, ...)
}

servo::EepromImage changed(servo::EepromImage v) {
  v["led"] = 5;
  return v;
}
template <class T>
std::optional<T> changed(const std::optional<T>& v) {
  return changed(v.value_or(T{}));
}

// Every key of a [[servo]] entry and of a horn load (their own tables in the
// options) is recorded too: one servo with that field changed, through a record.
TEST(RecordOptions, EveryServoAndLoadKeyRoundTripsThroughARecord) {
  for (const daemon::ServoKey& k : daemon::servo_keys()) {
    std::visit(
        [&](auto member) {
          daemon::Options o;
          daemon::ServoOptions s;
          s.*member = changed(s.*member);
          o.buses.front().servos = {s};
          const nlohmann::json header = options_to_json(o);
          const nlohmann::json& written = header.at("buses").at(0).at("servos").at(0);
          ASSERT_TRUE(written.contains(std::string(k.key))) << k.key;
          daemon::Options unchanged;
          unchanged.buses.front().servos = {daemon::ServoOptions{}};
          EXPECT_NE(written.at(std::string(k.key)),
                    options_to_json(unchanged).at("buses").at(0).at("servos").at(0).at(std::string(k.key)))
              << k.key << ": a changed value is not written";
          EXPECT_EQ(options_to_json(through_a_record(o)), header) << k.key;
        },
        k.field);
  }
  const daemon::Options defaults;
  const nlohmann::json default_load = options_to_json(defaults).at("buses").at(0).at("load");
  for (const daemon::LoadKey& k : daemon::load_keys()) {
    std::visit(
        [&](auto member) {
          daemon::Options o;
          o.buses.front().load.*member = changed(o.buses.front().load.*member);
          const nlohmann::json header = options_to_json(o);
          EXPECT_NE(header.at("buses").at(0).at("load").at(std::string(k.key)), default_load.at(std::string(k.key)))
              << k.key << ": a changed value is not written";
          EXPECT_EQ(options_to_json(through_a_record(o)), header) << k.key;
        },
        k.field);
  }
  EXPECT_GE(daemon::servo_keys().size(), 6u);  // id, model, serial, eeprom, load, joint, ...
  EXPECT_GE(daemon::load_keys().size(), 5u);   // inertia_kg_m2, mass_kg, arm_m, friction_nm, gravity, ...
}

TEST(RecordOptions, WhatAReplayDoesWithoutIsNotWrittenAndSaysWhy) {
  daemon::Options o;
  o.buses.front().sniff = "live.sniff";
  o.buses.front().trace = "live.csv";
  o.write_mjcf = "model.xml";
  const nlohmann::json j = options_to_json(o);
  EXPECT_EQ(j, options_to_json(daemon::Options{}));
  int without = 0;
  for (const daemon::OptionKey& k : daemon::option_keys())
    if (k.record.name.empty()) {
      ++without;
      EXPECT_FALSE(k.record.not_recorded_because.empty()) << k.key;
      EXPECT_FALSE(j.contains(std::string(k.key)) || j.at("buses").at(0).contains(std::string(k.key))) << k.key;
    }
  EXPECT_GE(without, 5);  // --version, --list-options, --sniff, --trace, --write-mjcf, ...
}

TEST(RecordOptions, TheHeaderRoundTrips) {
  daemon::Options o;
  o.seed = 77;
  o.boot_delay_s = 0.4;
  o.timing = bus::Timing::Fast;
  o.physics = daemon::PhysicsKind::Kinematic;
  o.buses.front().ids = {3, 9};
  o.buses.front().supply_mv = 7400;
  o.buses.front().load.mass_kg = 0.25;
  o.buses.emplace_back();
  o.buses[1].name = "bus1";
  o.buses[1].pty.clear();
  o.buses[1].tcp = "127.0.0.1:0";
  const nlohmann::json j = options_to_json(o);
  const daemon::Options back = through_a_record(o);
  EXPECT_EQ(options_to_json(back), j);
  EXPECT_EQ(back.seed, 77u);
  ASSERT_EQ(back.buses.size(), 2u);
  EXPECT_EQ(back.buses.front().ids, (std::vector<std::uint8_t>{3, 9}));
  EXPECT_EQ(back.buses[1].name, "bus1");
  EXPECT_EQ(back.buses[1].tcp, "127.0.0.1:0");
}

// The options of a header written by lss-emu before the record walked the
// options table (`lss-emu --pty none --tcp 127.0.0.1:0 --timing fast --physics
// kinematic --servos 1-2 --record old.rec --seed 5 --boot-delay 0.1`).
constexpr std::string_view kOlderHeaderOptions = R"({"allow_remote":false,"boot_delay_s":0.1,"buses":[{"ambient_dc":250,
"baud":115200,"ids":[1,2],"load":{"arm_m":0.0,"friction_nm":0.0,"gravity":true,"inertia_kg_m2":0.0,"mass_kg":0.0},
"mjcf":"","model":"LSS-ST1","name":"bus0","pty":"","rfc2217":"","servos":[{"eeprom":{},"id":1,"joint":"","load":
{"arm_m":0.0,"friction_nm":0.0,"gravity":true,"inertia_kg_m2":0.0,"mass_kg":0.0},"model":"LSS-ST1","serial":null},
{"eeprom":{},"id":2,"joint":"","load":{"arm_m":0.0,"friction_nm":0.0,"gravity":true,"inertia_kg_m2":0.0,"mass_kg":0.0},
"model":"LSS-ST1","serial":null}],"supply_mv":11100,"tcp":"127.0.0.1:0"}],"config_file":"","control":"",
"control_token_file":"","list_commands":false,"list_faults":false,"log_level":"info","no_auth":false,"physics":
"kinematic","record":"old.rec","scenario":"","seed":5,"state_dir":"/tmp/recopts_old/st","timing":"fast"})";

TEST(RecordOptions, AnOlderRecordsHeaderLoadsAndIsWrittenTheSame) {
  nlohmann::json older = nlohmann::json::parse(kOlderHeaderOptions);
  const daemon::Options o = options_from_json(older);
  EXPECT_EQ(o.seed, 5u);
  EXPECT_EQ(o.timing, bus::Timing::Fast);
  EXPECT_EQ(o.physics, daemon::PhysicsKind::Kinematic);
  EXPECT_DOUBLE_EQ(o.boot_delay_s, 0.1);
  ASSERT_EQ(o.buses.size(), 1u);
  EXPECT_EQ(o.buses[0].ids, (std::vector<std::uint8_t>{1, 2}));
  ASSERT_EQ(o.buses[0].servos.size(), 2u);
  EXPECT_EQ(o.buses[0].tcp, "127.0.0.1:0");
  // The same members are written, less the two commands that exit before a run (never true in a record).
  older.erase("list_commands");
  older.erase("list_faults");
  EXPECT_EQ(options_to_json(o), older);
}

TEST(RecordOptions, AHeaderWhoseOptionsAreNoObjectIsRefused) {
  EXPECT_THROW(options_from_json(nlohmann::json::array()), nlohmann::json::exception);
  EXPECT_THROW(options_from_json(nlohmann::json::parse(R"({"buses":[3]})")), nlohmann::json::exception);
  EXPECT_THROW(options_from_json(nlohmann::json::parse(R"({"seed":"five"})")), nlohmann::json::exception);
}

}  // namespace
}  // namespace lss::observe
