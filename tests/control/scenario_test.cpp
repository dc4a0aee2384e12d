// Scenario files: parsing with one-line errors naming entry and field, and the
// timeline applied in virtual time.
#include <gtest/gtest.h>

#include "emulator/control/scenario.hpp"
#include "tests/control/fake_target.hpp"

namespace lss::control {
namespace {

using testing::FakeTarget;

const std::vector<ScenarioBusInfo> kBuses = {{"bus0", {0, 1, 2, 3}, 115200}, {"bus1", {7}, 115200}};

std::string error_of(std::string_view text) {
  try {
    Scenario::parse(text, "s.toml", kBuses);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(accepted)";
}

constexpr const char* kTimeline = R"(
[[event]]
at_s = 10.0
action = "environment"
supply_mv = 5200

[[event]]
at_s = 2.0
action = "fault"
kind = "block"
servo = 3
duration_ms = 5000
name = "stall"

[[event]]
at_ms = 4000
action = "remove_fault"
fault = "stall"

[[event]]
at_s = 4
action = "power"
servo = 2
power = "cycle"

[[event]]
at_s = 12
action = "fault"
bus = "bus1"
kind = "delay_reply"
delay_ms = 30

[[event]]
at_s = 20
action = "clear_faults"
bus = "bus1"
)";

TEST(ScenarioParse, SortsByTimeKeepingFileOrderAmongEquals) {
  Scenario s = Scenario::parse(kTimeline, "s.toml", kBuses);
  ASSERT_EQ(s.events().size(), 6u);
  std::vector<std::size_t> order;
  for (const auto& e : s.events()) order.push_back(e.index);
  EXPECT_EQ(order, (std::vector<std::size_t>{2, 3, 4, 1, 5, 6}));
  EXPECT_EQ(s.events()[0].at_us, 2'000'000);
  EXPECT_EQ(s.events()[0].fault.kind, bus::FaultKind::Block);
  EXPECT_EQ(*s.events()[0].fault.duration_us, 5'000'000);
  EXPECT_EQ(s.events()[4].bus, 1u);
  EXPECT_EQ(s.events()[4].fault.delay_ms, 30);
}

TEST(ScenarioRun, AppliesInVirtualTime) {
  Scenario s = Scenario::parse(kTimeline, "s.toml", kBuses);
  FakeTarget b0{"bus0", {0, 1, 2, 3}}, b1{"bus1", {7}};
  ControlTarget* buses[] = {&b0, &b1};
  EXPECT_EQ(s.next_due_us(), 2'000'000);
  EXPECT_EQ(s.apply_due(1'999'999, buses), 0u);
  EXPECT_TRUE(b0.log.empty());
  EXPECT_EQ(s.apply_due(2'000'000, buses), 1u);
  EXPECT_EQ(b0.log, (std::vector<std::string>{"add f1 @2000000"}));
  EXPECT_EQ(s.next_due_us(), 4'000'000);
  EXPECT_EQ(s.apply_due(4'000'100, buses), 2u);  // removal then power, in file order
  EXPECT_EQ(b0.log, (std::vector<std::string>{"add f1 @2000000", "remove f1 @4000100", "power 2 cycle @4000100"}));
  EXPECT_EQ(s.apply_due(30'000'000, buses), 3u);
  EXPECT_EQ(b0.log.back(), "env supply=5200 ambient=250 @30000000");
  EXPECT_EQ(b1.log, (std::vector<std::string>{"add f1 @30000000", "clear 1 @30000000"}));
  EXPECT_EQ(s.next_due_us(), kNever);
  EXPECT_EQ(s.pending(), 0u);
}

TEST(ScenarioRun, StartOffsetAndSingleBus) {
  Scenario s = Scenario::parse("[[event]]\nat_s = 1\naction = \"fault\"\nkind = \"drop_reply\"\n", "s.toml", kBuses);
  s.start_at(500'000);
  EXPECT_EQ(s.next_due_us(), 1'500'000);
  FakeTarget b0;
  EXPECT_EQ(s.apply_due(1'499'999, b0), 0u);
  EXPECT_EQ(s.apply_due(1'500'000, b0), 1u);
  EXPECT_EQ(b0.faults().size(), 1u);
}

TEST(ScenarioRun, RunTimeFailuresAreSkippedNotFatal) {
  Scenario s = Scenario::parse(
      "[[event]]\nat_s = 1\naction = \"fault\"\nkind = \"drop_reply\"\nname = \"a\"\n"
      "[[event]]\nat_s = 2\naction = \"remove_fault\"\nfault = \"a\"\n"
      "[[event]]\nat_s = 3\naction = \"power\"\nservo = 1\npower = \"off\"\n",
      "s.toml", kBuses);
  FakeTarget b0{"bus0", {0, 2}};  // servo 1 changed its ID meanwhile
  b0.refuse_next_fault = true;
  EXPECT_EQ(s.apply_due(10'000'000, b0), 3u);
  EXPECT_TRUE(b0.log.empty());
}

TEST(ScenarioParse, ErrorsNameFileEventAndField) {
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\naction = \"fault\"\nkind = \"blok\"\n"),
            "s.toml: event 1 (line 1): field 'kind': unknown fault kind 'blok'");
  EXPECT_EQ(error_of("[[event]]\naction = \"fault\"\nkind = \"block\"\n"),
            "s.toml: event 1 (line 1): field 'at_s': is required (seconds from the start; or at_ms)");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\nat_ms = 5\naction = \"clear_faults\"\n"),
            "s.toml: event 1 (line 1): field 'at_s': give at_s or at_ms, not both");
  EXPECT_EQ(error_of("[[event]]\nat_s = -1\naction = \"clear_faults\"\n"),
            "s.toml: event 1 (line 1): field 'at_s': must be between 0 and one week");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\naction = \"fault\"\nkind = \"block\"\nservo = 9\n"),
            "s.toml: event 1 (line 1): field 'servo': no servo with ID 9 on bus 'bus0'");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\naction = \"explode\"\n"),
            "s.toml: event 1 (line 1): field 'action': unknown action 'explode' (expected \"fault\", \"remove_fault\", \"clear_faults\", \"environment\" or \"power\")");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\naction = \"remove_fault\"\nfault = \"x\"\n"),
            "s.toml: event 1 (line 1): field 'fault': no earlier fault event is named 'x'");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\naction = \"power\"\nservo = 1\npower = \"reboot\"\n"),
            "s.toml: event 1 (line 1): field 'power': must be \"off\", \"on\" or \"cycle\", not 'reboot'");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\naction = \"environment\"\nsuply_mv = 5\n"),
            "s.toml: event 1 (line 1): field 'suply_mv': unknown field (known: supply_mv, ambient_dc)");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\naction = \"clear_faults\"\nbus = \"bus9\"\n"),
            "s.toml: event 1 (line 1): field 'bus': no bus named 'bus9'");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\naction = \"clear_faults\"\nservo = 2\n"),
            "s.toml: event 1 (line 1): field 'servo': unknown field for action 'clear_faults'");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\naction = \"fault\"\nkind = \"block\"\nservo = [1]\n"),
            "s.toml: event 1 (line 1): field 'servo': must be a number or a string, not a table, array or date");
}

TEST(ScenarioParse, StructureErrors) {
  EXPECT_EQ(error_of(""), "s.toml: no [[event]] entries");
  EXPECT_EQ(error_of("[event]\nat_s = 1\n"), "s.toml: 'event' must be an array of tables ([[event]])");
  EXPECT_EQ(error_of("[[events]]\nat_s = 1\n"), "s.toml: unknown top-level key 'events' (a scenario is a list of [[event]] tables)");
  EXPECT_NE(error_of("[[event]\n").find("s.toml:1: invalid TOML"), std::string::npos);
  EXPECT_NE(error_of(std::string("\xff\xfe\x00", 3)).find("invalid TOML"), std::string::npos);
  // Found by fuzz_front_ends: valid TOML that toml++ 3.3.0 cannot read (emulator/toml_text.hpp).
  EXPECT_NE(error_of("[[event]]\nat_s = 1\nname = \"\"\"a \\\n  \xC2\xA7\"\"\"\n").find("s.toml:4: invalid TOML: "
                                                                                     "a non-ASCII character first after"),
            std::string::npos);
}

TEST(ScenarioParse, NamesAreUniqueAndRemovalComesLater) {
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\naction = \"fault\"\nkind = \"drop_reply\"\nname = \"a\"\n"
                     "[[event]]\nat_s = 2\naction = \"fault\"\nkind = \"drop_reply\"\nname = \"a\"\n"),
            "s.toml: event 2 (line 6): field 'name': 'a' already names event 1");
  EXPECT_EQ(error_of("[[event]]\nat_s = 5\naction = \"fault\"\nkind = \"drop_reply\"\nname = \"a\"\n"
                     "[[event]]\nat_s = 2\naction = \"remove_fault\"\nfault = \"a\"\n"),
            "s.toml: event 2 (line 6): field 'fault': 'a' is added later than it is removed");
}

TEST(ScenarioParse, RepeatedEventsExpandIntoATimeline) {
  Scenario s = Scenario::parse(
      "[[event]]\nat_s = 1\nevery_s = 2.5\ntimes = 3\naction = \"power\"\nservo = 2\npower = \"cycle\"\n"
      "[[event]]\nat_ms = 3500\nevery_ms = 1000\ntimes = 2\naction = \"fault\"\nkind = \"drop_reply\"\n"
      "duration_ms = 200\n",
      "s.toml", kBuses);
  std::vector<std::pair<TimeUs, std::size_t>> at;  // (time, file index)
  for (const auto& e : s.events()) at.emplace_back(e.at_us, e.index);
  EXPECT_EQ(at, (std::vector<std::pair<TimeUs, std::size_t>>{
                    {1'000'000, 1}, {3'500'000, 1}, {3'500'000, 2}, {4'500'000, 2}, {6'000'000, 1}}));
  FakeTarget b0{"bus0", {0, 1, 2, 3}};
  EXPECT_EQ(s.apply_due(10'000'000, b0), 5u);
  EXPECT_EQ(b0.log, (std::vector<std::string>{"power 2 cycle @10000000", "power 2 cycle @10000000", "add f1 @10000000",
                                              "add f2 @10000000", "power 2 cycle @10000000"}));
}

TEST(ScenarioParse, RepeatErrorsNameTheField) {
  const std::string power = "action = \"power\"\nservo = 2\npower = \"cycle\"\n";
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\nevery_s = 2\n" + power),
            "s.toml: event 1 (line 1): field 'times': is required with every_s (how many times in all)");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\ntimes = 2\n" + power),
            "s.toml: event 1 (line 1): field 'every_s': is required with times (seconds between; or every_ms)");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\nevery_s = 0\ntimes = 2\n" + power),
            "s.toml: event 1 (line 1): field 'every_s': must be at least 1 ms");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\nevery_s = 1\nevery_ms = 5\ntimes = 2\n" + power),
            "s.toml: event 1 (line 1): field 'every_s': give every_s or every_ms, not both");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\nevery_s = 1\ntimes = 0\n" + power),
            "s.toml: event 1 (line 1): field 'times': must be an integer from 1 to 10000");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\nevery_s = 1\ntimes = 2.5\n" + power),
            "s.toml: event 1 (line 1): field 'times': must be an integer from 1 to 10000");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\nevery_s = 100000\ntimes = 10\n" + power),
            "s.toml: event 1 (line 1): field 'times': the last time (900001 s) is beyond one week");
  EXPECT_EQ(error_of("[[event]]\nat_s = 1\nevery_s = 1\ntimes = 2\naction = \"fault\"\nkind = \"drop_reply\"\n"
                     "name = \"a\"\n"),
            "s.toml: event 1 (line 1): field 'name': a repeated fault cannot be named (remove_fault removes one fault; "
            "give the fault a duration_ms instead)");
}

TEST(ScenarioLoad, MissingFile) {
  try {
    Scenario::load_file("/nonexistent/scenario.toml", kBuses);
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/scenario.toml: cannot read the scenario file");
  }
}

}  // namespace
}  // namespace lss::control
