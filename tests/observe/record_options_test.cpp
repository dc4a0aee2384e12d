// The record keeps every option of the options table a replay needs: each row
// of the table (daemon::option_keys()) has a row in recorded_options() naming
// the header member that holds it or why a replay does without it, each such
// member is written, and every member written is an option's. An option added
// to the table and forgotten by the record fails here.
#include "emulator/observe/record_options.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

namespace lss::observe {
namespace {

const RecordedOption* row_of(std::string_view key) {
  for (const RecordedOption& r : recorded_options())
    if (r.key == key) return &r;
  return nullptr;
}

TEST(RecordOptions, EveryOptionOfTheTableSaysHowTheRecordKeepsIt) {
  for (const daemon::OptionKey& k : daemon::option_keys()) {
    const RecordedOption* r = row_of(k.key);
    ASSERT_NE(r, nullptr) << "option \"" << k.key << "\" of the options table: add its row to recorded_options() "
                          << "(emulator/observe/record_options.cpp): the header member that records it, or why a "
                          << "replay does not need it";
    EXPECT_NE(r->member.empty(), r->not_recorded_because.empty()) << k.key;
  }
  for (const RecordedOption& r : recorded_options()) {
    const auto keys = daemon::option_keys();
    EXPECT_TRUE(std::any_of(keys.begin(), keys.end(), [&](const daemon::OptionKey& k) { return k.key == r.key; }))
        << "recorded_options() names \"" << r.key << "\", which the options table does not have";
  }
}

TEST(RecordOptions, EveryRecordedOptionIsWrittenAndNothingElse) {
  const nlohmann::json j = options_to_json(daemon::Options{});
  ASSERT_TRUE(j.contains("buses") && j["buses"].size() == 1) << j.dump();
  const nlohmann::json& bus = j["buses"][0];
  std::set<std::string> top_members, bus_members;
  for (const daemon::OptionKey& k : daemon::option_keys()) {
    const RecordedOption* r = row_of(k.key);
    ASSERT_NE(r, nullptr) << k.key;
    if (r->member.empty()) continue;
    const nlohmann::json& where = k.bus ? bus : j;
    EXPECT_TRUE(where.contains(std::string(r->member)))
        << "option \"" << k.key << "\" is recorded as \"" << r->member << "\", which the header does not hold";
    (k.bus ? bus_members : top_members).insert(std::string(r->member));
  }
  for (const auto& [member, value] : j.items()) {
    if (member == "buses") continue;
    EXPECT_EQ(top_members.count(member), 1u) << "header member \"" << member << "\" is no option's";
  }
  for (const auto& [member, value] : bus.items())
    EXPECT_EQ(bus_members.count(member), 1u) << "bus member \"" << member << "\" is no option's";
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
  o.buses.front().sniff = "live.sniff";  // not recorded
  const nlohmann::json j = options_to_json(o);
  const daemon::Options back = options_from_json(j);
  EXPECT_EQ(options_to_json(back), j);
  EXPECT_EQ(back.seed, 77u);
  EXPECT_EQ(back.buses.front().ids, (std::vector<std::uint8_t>{3, 9}));
  EXPECT_EQ(back.buses.front().sniff, "");
}

}  // namespace
}  // namespace lss::observe
