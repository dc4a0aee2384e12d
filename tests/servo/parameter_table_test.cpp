// Walks the parameter table (protocol/parameter_table.hpp) with no per-parameter
// code: for every row and every model, the factory value, action → query,
// config → query (session and EEPROM variants) → restart (a new Servo on the
// same store) → query, out-of-range values (clamped or ignored by the row's
// rule), a config without a value, and the control API's maps. Virtual time.
#include <gtest/gtest.h>

#include <limits>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "emulator/servo/model_table.hpp"
#include "emulator/servo/parameter_binding.hpp"
#include "emulator/servo/servo.hpp"
#include "protocol/command.hpp"
#include "protocol/parser.hpp"

namespace lss::servo::test {
namespace {

using protocol::kParams;
using protocol::ParamSpec;

constexpr TimeUs kBootUs = 1'250'000;
constexpr std::uint32_t kSerial = 77;

/// One servo on a store that outlives it; talks through broadcast 254 so an ID change does not matter.
class Bench {
 public:
  Bench(MemoryEepromStore& store, std::string model) : servo_(identity(std::move(model)), ServoTiming{}, store) {
    servo_.power_on(0);
    servo_.tick(kBootUs);
  }

  static ServoIdentity identity(std::string model) {
    ServoIdentity id;
    id.model = std::move(model);
    id.serial = kSerial;
    id.factory_id = 3;
    return id;
  }

  std::vector<std::string> send(const std::string& command) {
    std::vector<std::string> out;
    for (char c : "#254" + command + "\r")
      if (auto f = parser_.push(static_cast<std::uint8_t>(c)))
        servo_.on_frame(*f, kBootUs, [&](const protocol::Reply& r, TimeUs) { out.emplace_back(r.view()); });
    return out;
  }

  /// The row's value: by its query when it has one (variant 0 session, 1 EEPROM),
  /// else from the control API's maps. nullopt: no value to read.
  std::optional<std::int32_t> read(const ParamSpec& p, int variant) {
    const std::string key(p.key);
    if (!p.query.empty()) {
      const auto replies = send(std::string(p.query) + std::to_string(variant));
      if (replies.size() != 1) {
        ADD_FAILURE() << p.query << variant << ": " << replies.size() << " replies";
        return std::nullopt;
      }
      const std::string prefix = "*" + std::to_string(servo_.session_id()) + std::string(p.query);
      EXPECT_EQ(replies[0].rfind(prefix, 0), 0u) << replies[0];
      return std::stoi(replies[0].substr(prefix.size()));
    }
    const ServoSnapshot s = servo_.snapshot();
    const auto& m = variant == 1 || !p.session ? s.eeprom : s.session;
    auto it = m.find(key);
    if (it == m.end()) return std::nullopt;
    return it->second;
  }

  Servo& servo() { return servo_; }

 private:
  Servo servo_;
  protocol::Parser parser_;
};

/// A valid value of the row other than `not_this`.
std::int32_t other_value(const ParamSpec& p, std::int32_t not_this) {
  const std::int64_t candidates[] = {p.max, p.min, std::int64_t{not_this} + 1, std::int64_t{not_this} - 1};
  for (std::int64_t c : candidates)
    if (c != not_this && protocol::param_value_ok(p, c)) return static_cast<std::int32_t>(c);
  ADD_FAILURE() << p.key << ": no second valid value";
  return not_this;
}

std::int32_t factory_of(std::size_t row, const std::string& model) {
  const ServoIdentity id = Bench::identity(model);
  if (row == param::kId) return id.factory_id;
  if (row == param::kBaud) return static_cast<std::int32_t>(id.factory_baud);
  return model_spec(model).factory[row];
}

struct Case {
  std::string model;
  std::size_t row;
};

// gtest prints a parameter in the test listing: "LSS-HT1 ipe", not its bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << c.model << ' ' << kParams[c.row].key; }

// Every row of every model; the rows with action letters; the rows with config letters.
class ParameterRow : public ::testing::TestWithParam<Case> {};
class ActionRow : public ParameterRow {};
class ConfigRow : public ParameterRow {};

TEST_P(ParameterRow, FactoryValueAndMaps) {
  const auto& [model, row] = GetParam();
  const ParamSpec& p = kParams[row];
  MemoryEepromStore store;
  Bench b(store, model);
  const ServoSnapshot s = b.servo().snapshot();
  EXPECT_EQ(s.session.count(std::string(p.key)), p.session ? 1u : 0u);
  if (!p.stored) {
    EXPECT_EQ(s.eeprom.count(std::string(p.key)), 0u);  // session only: never in EEPROM
  }
  if (p.from == protocol::DefaultFrom::None) {
    EXPECT_EQ(s.eeprom.count(std::string(p.key)), 0u);
    return;
  }
  EXPECT_TRUE(protocol::param_value_ok(p, factory_of(row, model)));
  EXPECT_EQ(b.read(p, 1), factory_of(row, model));
  if (p.session) {
    EXPECT_EQ(b.read(p, 0), factory_of(row, model));
  }
}

TEST_P(ActionRow, SetsTheSessionOnly) {
  const auto& [model, row] = GetParam();
  const ParamSpec& p = kParams[row];
  const std::int32_t def = factory_of(row, model);
  const std::int32_t v = other_value(p, def);
  MemoryEepromStore store;
  {
    Bench b(store, model);
    EXPECT_TRUE(b.send(std::string(p.action) + std::to_string(v)).empty());  // never answered
    EXPECT_EQ(b.read(p, 0), v);
    // A session-only row has no EEPROM value: its query with modifier 1 reads the session.
    EXPECT_EQ(b.read(p, 1), p.stored ? def : v);
    if (!p.stored) {
      EXPECT_EQ(b.servo().eeprom().count(std::string(p.key)), 0u);
      b.send("RESET");  // RESET ends the session: back to the default
      b.servo().tick(2 * kBootUs);
      EXPECT_EQ(b.read(p, 0), def);
      b.send(std::string(p.action) + std::to_string(v));
      b.servo().power_off(2 * kBootUs);  // so does a power-off
      b.servo().power_on(2 * kBootUs);
      b.servo().tick(3 * kBootUs);
      EXPECT_EQ(b.read(p, 0), def);
    }
  }
  Bench again(store, model);
  EXPECT_EQ(again.read(p, 0), def);
}

TEST_P(ConfigRow, StoresAndSurvivesARestart) {
  const auto& [model, row] = GetParam();
  const ParamSpec& p = kParams[row];
  const std::int32_t def = factory_of(row, model);
  const std::int32_t v = other_value(p, def);
  MemoryEepromStore store;
  {
    Bench b(store, model);
    EXPECT_TRUE(b.send(std::string(p.config) + std::to_string(v)).empty());
    EXPECT_EQ(b.read(p, 1), v);
    if (p.session) {
      EXPECT_EQ(b.read(p, 0), p.config_changes_session ? v : def);
    }
  }
  Bench again(store, model);
  EXPECT_EQ(again.read(p, 1), v);
  if (p.session) {
    EXPECT_EQ(again.read(p, 0), v);
  }
}

TEST_P(ParameterRow, OutOfRangeFollowsTheRule) {
  const auto& [model, row] = GetParam();
  const ParamSpec& p = kParams[row];
  for (const std::string_view letters : {p.action, p.config}) {
    if (letters.empty()) continue;
    const bool config = letters == p.config;
    for (const std::int64_t bad : {std::int64_t{p.max} + 1, std::int64_t{p.min} - 1}) {
      if (bad > std::numeric_limits<std::int32_t>::max() || bad < std::numeric_limits<std::int32_t>::min()) continue;
      MemoryEepromStore store;
      Bench b(store, model);
      const std::int32_t def = factory_of(row, model);
      b.send(std::string(letters) + std::to_string(bad));
      const std::int32_t end = bad > p.max ? p.max : p.min;
      const bool clamped = p.rule == protocol::RangeRule::Clamp && protocol::param_value_ok(p, end);
      const std::int32_t want = clamped ? end : def;
      const int variant = config ? 1 : 0;
      EXPECT_EQ(b.read(p, variant), want) << letters << bad;
    }
  }
}

TEST_P(ConfigRow, WithoutAValue) {
  const auto& [model, row] = GetParam();
  const ParamSpec& p = kParams[row];
  MemoryEepromStore store;
  Bench b(store, model);
  const std::int32_t def = factory_of(row, model);
  const std::int32_t v = other_value(p, def);
  if (!p.action.empty()) b.send(std::string(p.action) + std::to_string(v));
  b.send(std::string(p.config));
  // Optional value: the session's value is stored; required: ignored.
  const bool stores = p.config_value == protocol::ValueUse::Optional;
  EXPECT_EQ(b.read(p, 1), stores && !p.action.empty() ? v : def);
}

std::vector<Case> rows_of_every_model(bool (*wanted)(const ParamSpec&)) {
  std::vector<Case> out;
  for (const char* model : {"LSS-ST1", "LSS-HS1", "LSS-HT1"})
    for (std::size_t i = 0; i < kParams.size(); ++i)
      if (wanted(kParams[i])) out.push_back({model, i});
  return out;
}

std::string case_name(const ::testing::TestParamInfo<Case>& i) {
  std::string s = i.param.model.substr(4) + "_" + std::string(kParams[i.param.row].key);
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return s;
}

INSTANTIATE_TEST_SUITE_P(EveryRow, ParameterRow,
                         ::testing::ValuesIn(rows_of_every_model([](const ParamSpec&) { return true; })), case_name);
INSTANTIATE_TEST_SUITE_P(EveryRow, ActionRow,
                         ::testing::ValuesIn(rows_of_every_model([](const ParamSpec& p) { return !p.action.empty(); })),
                         case_name);
INSTANTIATE_TEST_SUITE_P(EveryRow, ConfigRow,
                         ::testing::ValuesIn(rows_of_every_model([](const ParamSpec& p) { return !p.config.empty(); })),
                         case_name);

TEST(ParameterTable, EveryLetteredFormIsACommandRowOfItsParameter) {
  for (std::size_t i = 0; i < kParams.size(); ++i) {
    const ParamSpec& p = kParams[i];
    for (const std::string_view l : {p.action, p.config, p.query}) {
      if (l.empty()) continue;
      const protocol::CommandSpec* c = protocol::find_command(l);
      ASSERT_NE(c, nullptr) << l;
      EXPECT_EQ(c->cmd, protocol::Cmd::Parameter) << l;
      EXPECT_EQ(c->param, static_cast<std::int16_t>(i)) << l;
    }
  }
  for (const protocol::CommandSpec& c : protocol::command_table())
    EXPECT_EQ(c.cmd == protocol::Cmd::Parameter, c.param != protocol::kNoParam) << c.letters;
  EXPECT_EQ(protocol::check_parameters(), "");
}

}  // namespace
}  // namespace lss::servo::test
