// Options <-> JSON for the record header (see record_options.hpp).
#include "emulator/observe/record_options.hpp"

namespace lss::daemon {

NLOHMANN_JSON_SERIALIZE_ENUM(PhysicsKind, {{PhysicsKind::Mujoco, "mujoco"}, {PhysicsKind::Kinematic, "kinematic"}})
}  // namespace lss::daemon

namespace lss::bus {
NLOHMANN_JSON_SERIALIZE_ENUM(Timing, {{Timing::Real, "real"}, {Timing::Fast, "fast"}})
}  // namespace lss::bus

namespace lss::daemon {

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(LoadOptions, inertia_kg_m2, mass_kg, arm_m, friction_nm, gravity)

void to_json(nlohmann::json& j, const ServoOptions& s) {
  j = {{"id", s.id}, {"model", s.model}, {"eeprom", s.eeprom}, {"joint", s.joint}};
  j["serial"] = s.serial ? nlohmann::json(*s.serial) : nlohmann::json();
  j["load"] = s.load ? nlohmann::json(*s.load) : nlohmann::json();
}

void from_json(const nlohmann::json& j, ServoOptions& s) {
  s.id = j.value("id", s.id);
  s.model = j.value("model", s.model);
  s.eeprom = j.value("eeprom", s.eeprom);
  s.joint = j.value("joint", s.joint);
  if (j.contains("serial") && !j["serial"].is_null()) s.serial = j["serial"].get<std::uint32_t>();
  if (j.contains("load") && !j["load"].is_null()) s.load = j["load"].get<LoadOptions>();
}

// What a replay needs to rebuild the buses: the members of recorded_options()
// below (the origins are left out too: where a key was set only matters to
// finalize()'s messages).
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(BusOptions, name, pty, tcp, rfc2217, baud, model, ids, mjcf, supply_mv,
                                                ambient_dc, load, servos)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(Options, config_file, control, scenario, record, state_dir, seed,
                                                allow_remote, control_token_file, no_auth, log_level,
                                                list_commands, list_faults, timing, boot_delay_s,
                                                physics, buses)

}  // namespace lss::daemon

namespace lss::observe {

namespace {

constexpr std::string_view kOwnOutputs = "a live run's output: replay takes its own --sniff/--trace";

// One row per option of the options table; the test RecordOptions.* checks it
// against daemon::option_keys() and against the members written above.
constexpr RecordedOption kRecorded[] = {
    {"config", "config_file", ""},
    {"pty", "pty", ""},
    {"tcp", "tcp", ""},
    {"rfc2217", "rfc2217", ""},
    {"control", "control", ""},
    {"servos", "ids", ""},
    {"model", "model", ""},
    {"baud", "baud", ""},
    {"state_dir", "state_dir", ""},
    {"boot_delay", "boot_delay_s", ""},
    {"mjcf", "mjcf", ""},
    {"timing", "timing", ""},
    {"physics", "physics", ""},
    {"seed", "seed", ""},
    {"scenario", "scenario", ""},
    {"record", "record", ""},
    {"sniff", "", kOwnOutputs},
    {"sniff_format", "", kOwnOutputs},
    {"trace", "", kOwnOutputs},
    {"trace_rate", "", kOwnOutputs},
    {"allow_remote", "allow_remote", ""},
    {"control_token_file", "control_token_file", ""},
    {"no_auth", "no_auth", ""},
    {"log_level", "log_level", ""},
    {"version", "", "exits before any bus exists: never part of a recorded run"},
    {"list_options", "", "exits before any bus exists: never part of a recorded run"},
    {"list_commands", "list_commands", ""},
    {"list_faults", "list_faults", ""},
    {"write_mjcf", "", "exits before any bus exists: never part of a recorded run"},
    {"name", "name", ""},
    {"supply_mv", "supply_mv", ""},
    {"ambient_dc", "ambient_dc", ""},
    {"load", "load", ""},
    {"servo", "servos", ""},
};

}  // namespace

std::span<const RecordedOption> recorded_options() { return kRecorded; }

nlohmann::json options_to_json(const daemon::Options& opts) { return opts; }

daemon::Options options_from_json(const nlohmann::json& j) { return j.get<daemon::Options>(); }

}  // namespace lss::observe
