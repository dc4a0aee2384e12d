// Per-model physical parameters of a servo (motor, gearbox, thermal, protection),
// loaded from the one data table models/servo-models.toml, which is embedded into
// the binary at build time. A bad table is a clear error, never a crash.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace lss::physics {

/// A data table, MJCF or joint binding the physics cannot use.
class PhysicsConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Winding resistance at a temperature: R(T) = R25 · (1 + tempco · (T − 25)).
/// (Also the plant's step, from its per-model copy of the two constants.)
inline double winding_resistance_ohm(double r25_ohm, double tempco_per_k, double winding_temp_c) {
  return r25_ohm * (1.0 + tempco_per_k * (winding_temp_c - 25.0));
}

/// One servo model's parameters, at the output shaft. Names carry units.
struct ServoModel {
  std::string name;                     ///< "LSS-ST1", "LSS-HS1", "LSS-HT1"
  double r25_ohm = 0.0;                 ///< winding resistance at 25 °C
  double ke_v_s_rad = 0.0;              ///< back-EMF constant at the output
  double efficiency = 0.0;              ///< Kt = efficiency · Ke (gear losses)
  double coulomb_friction_nm = 0.0;     ///< MuJoCo frictionloss
  double viscous_friction_nm_s_rad = 0.0;  ///< Kv, part of the joint damping
  double armature_kg_m2 = 0.0;          ///< reflected rotor inertia
  double duty_limit = 0.0;              ///< H-bridge maximum |duty|
  double idle_current_a = 0.0;          ///< electronics quiescent current I_q
  double resistance_tempco_per_k = 0.0; ///< R(T) = R25 · (1 + tempco · (T − 25))
  double r_wc_k_w = 0.0;                ///< thermal resistance winding → case
  double c_w_j_k = 0.0;                 ///< winding heat capacity
  double r_ca_k_w = 0.0;                ///< thermal resistance case → ambient
  double c_c_j_k = 0.0;                 ///< case heat capacity
  double max_case_temp_c = 0.0;         ///< safe mode (reason 3) at or above
  double min_voltage_v = 0.0;           ///< safe mode (reason 2) below
  double max_voltage_v = 0.0;           ///< safe mode (reason 2) above
  double peak_current_a = 0.0;          ///< safe mode (reason 1) above this ...
  double peak_current_time_s = 0.0;     ///< ... for longer than this
  double continuous_current_a = 0.0;    ///< I²t budget: RMS current allowed indefinitely
  double default_max_speed_deg_s = 0.0; ///< factory SD
  double ref_no_load_speed_12v_rad_s = 0.0;  ///< reference figure the fidelity tests check
  double ref_stall_torque_12v_nm = 0.0;      ///< reference figure the fidelity tests check
  double ref_stall_current_12v_a = 0.0;      ///< reference figure the fidelity tests check
  std::map<std::string, std::string> sources;  ///< key → provenance ("fact: ...", "assumed: ...")

  /// Torque constant at the output, N·m/A.
  double kt_nm_a() const { return efficiency * ke_v_s_rad; }
  /// Winding resistance at a temperature.
  double resistance_ohm(double winding_temp_c) const {
    return winding_resistance_ohm(r25_ohm, resistance_tempco_per_k, winding_temp_c);
  }
};

/// Physical facts of the bus as a whole and of the generated model's default horn.
struct BusPhysics {
  double supply_resistance_ohm = 0.0;  ///< V_bus = V_supply − R_supply · Σ I_bus
  double horn_mass_kg = 0.0;           ///< the horn body of a generated servo
  double horn_inertia_kg_m2 = 0.0;     ///< the horn's inertia about the axis
  std::map<std::string, std::string> sources;  ///< key → provenance
};

/// The models of a data table.
class ServoModelTable {
 public:
  /// Parses a table (TOML text). Throws PhysicsConfigError naming `origin`, the
  /// model and the key on any syntax error, missing/unknown key, bad source or
  /// out-of-range value.
  static ServoModelTable parse(std::string_view toml_text, std::string_view origin);
  /// The table embedded at build time from models/servo-models.toml.
  static const ServoModelTable& builtin();

  /// The model of that name, or nullptr.
  const ServoModel* find(std::string_view name) const;
  /// The model of that name; throws PhysicsConfigError listing the known names.
  const ServoModel& get(std::string_view name) const;
  /// Model names, sorted.
  std::vector<std::string> names() const;
  /// The [bus] section.
  const BusPhysics& bus() const { return bus_; }

 private:
  std::vector<ServoModel> models_;
  BusPhysics bus_;
};

/// The embedded text of models/servo-models.toml (generated at build time).
std::string_view builtin_servo_models_toml();

}  // namespace lss::physics
