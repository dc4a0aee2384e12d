// Loader of the servo model data table (models/servo-models.toml): every key is
// required, must be { value = number, source = "fact|derived|assumed: ..." } and
// within a sane range; anything else is a PhysicsConfigError that says where.
#include "emulator/physics/servo_model.hpp"

#include "emulator/toml_text.hpp"

#include <cmath>
#include <sstream>

namespace lss::physics {
namespace {

template <typename Record>
struct KeySpec {
  const char* key;
  double Record::*field;
  double min;  ///< inclusive bounds of a plausible value
  double max;
};

// The schema: one row per key.
constexpr KeySpec<ServoModel> kModelKeys[] = {
    {"r25_ohm", &ServoModel::r25_ohm, 0.05, 100.0},
    {"ke_v_s_rad", &ServoModel::ke_v_s_rad, 0.01, 20.0},
    {"efficiency", &ServoModel::efficiency, 0.01, 1.0},
    {"coulomb_friction_nm", &ServoModel::coulomb_friction_nm, 0.0, 5.0},
    {"viscous_friction_nm_s_rad", &ServoModel::viscous_friction_nm_s_rad, 0.0, 5.0},
    {"armature_kg_m2", &ServoModel::armature_kg_m2, 1e-6, 1.0},
    {"duty_limit", &ServoModel::duty_limit, 0.05, 1.0},
    {"idle_current_a", &ServoModel::idle_current_a, 0.0, 1.0},
    {"resistance_tempco_per_k", &ServoModel::resistance_tempco_per_k, 0.0, 0.01},
    {"r_wc_k_w", &ServoModel::r_wc_k_w, 0.01, 1000.0},
    {"c_w_j_k", &ServoModel::c_w_j_k, 0.01, 10000.0},
    {"r_ca_k_w", &ServoModel::r_ca_k_w, 0.01, 1000.0},
    {"c_c_j_k", &ServoModel::c_c_j_k, 0.01, 100000.0},
    {"max_case_temp_c", &ServoModel::max_case_temp_c, 30.0, 200.0},
    {"min_voltage_v", &ServoModel::min_voltage_v, 0.0, 30.0},
    {"max_voltage_v", &ServoModel::max_voltage_v, 1.0, 60.0},
    {"peak_current_a", &ServoModel::peak_current_a, 0.01, 100.0},
    {"peak_current_time_s", &ServoModel::peak_current_time_s, 0.001, 100.0},
    {"continuous_current_a", &ServoModel::continuous_current_a, 0.01, 100.0},
    {"default_max_speed_deg_s", &ServoModel::default_max_speed_deg_s, 1.0, 10000.0},
    {"ref_no_load_speed_12v_rad_s", &ServoModel::ref_no_load_speed_12v_rad_s, 0.01, 1000.0},
    {"ref_stall_torque_12v_nm", &ServoModel::ref_stall_torque_12v_nm, 0.001, 100.0},
    {"ref_stall_current_12v_a", &ServoModel::ref_stall_current_12v_a, 0.001, 100.0},
};

constexpr KeySpec<BusPhysics> kBusKeys[] = {
    {"supply_resistance_ohm", &BusPhysics::supply_resistance_ohm, 0.0, 100.0},
    {"horn_mass_kg", &BusPhysics::horn_mass_kg, 1e-5, 10.0},
    {"horn_inertia_kg_m2", &BusPhysics::horn_inertia_kg_m2, 1e-9, 1.0},
};

[[noreturn]] void fail(std::string_view origin, std::string_view model, std::string_view key, std::string_view what) {
  std::ostringstream msg;
  msg << "servo model table " << origin;
  if (!model.empty()) msg << ", model " << model;
  if (!key.empty()) msg << ", key " << key;
  msg << ": " << what;
  throw PhysicsConfigError(msg.str());
}

bool has_known_provenance(std::string_view source) {
  for (std::string_view prefix : {"fact:", "derived:", "assumed"}) {
    if (source.substr(0, prefix.size()) == prefix) return true;
  }
  return false;
}

// Reads every key of `specs` from `entries` into `record`; rejects unknown keys.
template <typename Record, std::size_t N>
void read_entries(const toml::table& entries, const KeySpec<Record> (&specs)[N], Record& record,
                  std::string_view origin, std::string_view section) {
  for (const KeySpec<Record>& spec : specs) {
    const toml::node* node = entries.get(spec.key);
    if (node == nullptr) fail(origin, section, spec.key, "missing");
    const toml::table* entry = node->as_table();
    if (entry == nullptr) fail(origin, section, spec.key, "expected { value = <number>, source = \"...\" }");
    const std::optional<double> value = (*entry)["value"].value<double>();
    const std::optional<std::string> source = (*entry)["source"].value<std::string>();
    if (!value) fail(origin, section, spec.key, "value missing or not a number");
    if (!source || !has_known_provenance(*source)) {
      fail(origin, section, spec.key, "source missing or not starting with fact:, derived: or assumed");
    }
    if (entry->size() != 2) fail(origin, section, spec.key, "only value and source are allowed");
    if (!std::isfinite(*value) || *value < spec.min || *value > spec.max) {
      std::ostringstream what;
      what << "value " << *value << " outside [" << spec.min << ", " << spec.max << "]";
      fail(origin, section, spec.key, what.str());
    }
    record.*spec.field = *value;
    record.sources.emplace(spec.key, *source);
  }
  for (const auto& [key, node] : entries) {
    (void)node;
    if (record.sources.find(std::string(key.str())) == record.sources.end()) {
      fail(origin, section, key.str(), "unknown key");
    }
  }
}

}  // namespace

ServoModelTable ServoModelTable::parse(std::string_view toml_text, std::string_view origin) {
  toml::table root;
  try {
    root = parse_toml(toml_text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream what;
    what << e.description() << " at line " << e.source().begin.line << ", column " << e.source().begin.column;
    fail(origin, "", "", what.str());
  }
  for (const auto& [key, node] : root) {
    (void)node;
    if (key.str() != "bus" && key.str() != "models") fail(origin, key.str(), "", "unknown section");
  }

  ServoModelTable table;
  const toml::table* bus = root["bus"].as_table();
  if (bus == nullptr) fail(origin, "bus", "", "missing [bus] table");
  read_entries(*bus, kBusKeys, table.bus_, origin, "bus");

  const toml::table* models = root["models"].as_table();
  if (models == nullptr || models->empty()) fail(origin, "models", "", "no [models.<name>] tables");
  for (const auto& [model_key, model_node] : *models) {
    const std::string name(model_key.str());
    const toml::table* entries = model_node.as_table();
    if (entries == nullptr) fail(origin, name, "", "expected a table of parameters");
    ServoModel model;
    model.name = name;
    read_entries(*entries, kModelKeys, model, origin, name);
    if (model.min_voltage_v >= model.max_voltage_v) fail(origin, name, "min_voltage_v", "not below max_voltage_v");
    if (model.continuous_current_a > model.peak_current_a) {
      fail(origin, name, "continuous_current_a", "above peak_current_a");
    }
    table.models_.push_back(std::move(model));
  }
  return table;
}

const ServoModelTable& ServoModelTable::builtin() {
  static const ServoModelTable table = parse(builtin_servo_models_toml(), "models/servo-models.toml (embedded)");
  return table;
}

const ServoModel* ServoModelTable::find(std::string_view name) const {
  for (const ServoModel& m : models_) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

const ServoModel& ServoModelTable::get(std::string_view name) const {
  if (const ServoModel* m = find(name)) return *m;
  std::ostringstream msg;
  msg << "unknown servo model \"" << name << "\"; known:";
  for (const ServoModel& m : models_) msg << ' ' << m.name;
  throw PhysicsConfigError(msg.str());
}

std::vector<std::string> ServoModelTable::names() const {
  std::vector<std::string> out;
  for (const ServoModel& m : models_) out.push_back(m.name);
  return out;
}

}  // namespace lss::physics
