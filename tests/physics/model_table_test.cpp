// The servo model data table: the embedded table loads with every key sourced,
// and bad tables are refused with an error that names the model and the key.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "emulator/physics/servo_model.hpp"

namespace lss::physics {
namespace {

std::string builtin_text() { return std::string(builtin_servo_models_toml()); }

/// Replaces the first occurrence of `from` (which must exist) with `to`.
std::string edited(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string error_of(const std::string& text) {
  try {
    ServoModelTable::parse(text, "test.toml");
  } catch (const PhysicsConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ServoModelTable, EmbeddedTableIsTheFileInModels) {
  std::ifstream file(std::string(LSS_MODELS_DIR) + "/servo-models.toml");
  std::stringstream ss;
  ss << file.rdbuf();
  EXPECT_EQ(ss.str(), builtin_text());
}

TEST(ServoModelTable, BuiltinHasTheThreeModelsWithProvenance) {
  const ServoModelTable& t = ServoModelTable::builtin();
  EXPECT_EQ(t.names(), (std::vector<std::string>{"LSS-HS1", "LSS-HT1", "LSS-ST1"}));
  for (const std::string& name : t.names()) {
    const ServoModel& m = t.get(name);
    EXPECT_EQ(m.sources.size(), 23u) << name;
    for (const auto& [key, source] : m.sources) EXPECT_FALSE(source.empty()) << name << " " << key;
  }
  // The vendor staff's HT1 figures: Kt 0.6 N·m/A, R 3.00 Ω, Ke 1.5 V·s/rad.
  const ServoModel& ht1 = t.get("LSS-HT1");
  EXPECT_NEAR(ht1.kt_nm_a(), 0.6, 1e-9);
  EXPECT_DOUBLE_EQ(ht1.r25_ohm, 3.0);
  EXPECT_EQ(ht1.sources.at("ke_v_s_rad").rfind("fact:", 0), 0u);
  EXPECT_EQ(t.get("LSS-ST1").sources.at("ke_v_s_rad").rfind("assumed:", 0), 0u);
  EXPECT_GT(t.bus().supply_resistance_ohm, 0.0);
  EXPECT_EQ(t.bus().sources.size(), 3u);
}

TEST(ServoModelTable, ResistanceRisesWithTemperature) {
  const ServoModel& m = ServoModelTable::builtin().get("LSS-ST1");
  EXPECT_DOUBLE_EQ(m.resistance_ohm(25.0), m.r25_ohm);
  EXPECT_NEAR(m.resistance_ohm(85.0), m.r25_ohm * (1.0 + 0.0039 * 60.0), 1e-12);
}

TEST(ServoModelTable, UnknownModelListsTheKnownOnes) {
  try {
    ServoModelTable::builtin().get("LSS-XX9");
    FAIL() << "no error";
  } catch (const PhysicsConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("LSS-ST1"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ServoModelTable::builtin().find("LSS-XX9"), nullptr);
}

struct BadTable {
  const char* what;
  std::string from;
  std::string to;
  std::string expect_in_error;
};

class ServoModelTableBad : public ::testing::TestWithParam<BadTable> {};

TEST_P(ServoModelTableBad, IsRefusedWithAClearError) {
  const BadTable& b = GetParam();
  const std::string err = error_of(edited(builtin_text(), b.from, b.to));
  ASSERT_FALSE(err.empty()) << b.what;
  EXPECT_NE(err.find(b.expect_in_error), std::string::npos) << b.what << ": " << err;
  EXPECT_NE(err.find("test.toml"), std::string::npos) << err;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ServoModelTableBad,
    ::testing::Values(
        BadTable{"syntax", "[models.LSS-ST1]", "[models.LSS-ST1", "line"},
        BadTable{"missing key", "r25_ohm                   = { value = 3.0,    source = \"assumed: the HT1 motor",
                 "x_r25_ohm = { value = 3.0, source = \"assumed: the HT1 motor", "key r25_ohm: missing"},
        BadTable{"not a number", "efficiency                = { value = 0.4,",
                 "efficiency                = { value = \"0.4\",", "key efficiency"},
        BadTable{"no provenance", "coulomb_friction_nm       = { value = 0.023,  source = \"assumed\" }",
                 "coulomb_friction_nm       = { value = 0.023,  source = \"guess\" }", "key coulomb_friction_nm"},
        BadTable{"out of range", "duty_limit                = { value = 0.97,",
                 "duty_limit                = { value = 1.7,", "key duty_limit: value 1.7 outside"},
        BadTable{"negative", "armature_kg_m2            = { value = 0.003,",
                 "armature_kg_m2            = { value = -0.003,", "key armature_kg_m2"},
        BadTable{"extra field", "idle_current_a            = { value = 0.070,",
                 "idle_current_a            = { unit = \"A\", value = 0.070,", "only value and source"},
        BadTable{"bare value", "r_wc_k_w                  = { value = 6.0,    source = \"assumed: winding to case, tau_w = 9 s\" }",
                 "r_wc_k_w = 6.0", "key r_wc_k_w: expected"},
        BadTable{"unknown section", "[bus]", "[buss]", "unknown section"},
        BadTable{"voltage range", "max_voltage_v             = { value = 13.5,",
                 "max_voltage_v             = { value = 5.0,", "min_voltage_v"}));

TEST(ServoModelTable, UnknownKeyIsRefused) {
  const std::string text = edited(builtin_text(), "[models.LSS-HT1]\n", "[models.LSS-HT1]\nr26_ohm = { value = 1.0, source = \"assumed\" }\n");
  const std::string err = error_of(text);
  EXPECT_NE(err.find("model LSS-HT1, key r26_ohm: unknown key"), std::string::npos) << err;
}

TEST(ServoModelTable, EmptyAndGarbageAreRefused) {
  EXPECT_FALSE(error_of("").empty());
  EXPECT_FALSE(error_of("\x01\x02\xff garbage = = =").empty());
  EXPECT_FALSE(error_of("[bus]\n").empty());
}

}  // namespace
}  // namespace lss::physics
