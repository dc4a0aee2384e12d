// The daemon's options: one struct, filled from built-in defaults, then the TOML
// file (--config), then the command line (the CLI wins). The run function takes
// the finished struct. Every option is declared once, in the table of
// options.cpp (CLI binding, TOML key, validation, key lists). Every invalid value
// is reported as one ConfigError line that names what the user wrote (the
// option, or the file and key) and the value; main turns it into exit status 2.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <map>

#include "emulator/bus/bus.hpp"
#include "emulator/io/host_port.hpp"
#include "emulator/servo/eeprom.hpp"

namespace lss::daemon {

/// A configuration mistake of the user: the message names the key and the value.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Which plant drives the joints.
enum class PhysicsKind : std::uint8_t { Mujoco, Kinematic };

/// Where a setting came from, for messages: "--tcp" / "none", or "c.toml: bus[1].tcp" / "\"1.2.3.4:5\"".
struct Origin {
  std::string where;  ///< the option or "file: key"
  std::string shown;  ///< the value as the user wrote it
};
/// Key (as in the TOML file) → where it was last set; absent: the built-in default.
using Origins = std::map<std::string, Origin, std::less<>>;

/// What a servo's horn carries (the physics layer turns it into MuJoCo bodies).
struct LoadOptions {
  double inertia_kg_m2 = 0.0;  ///< extra inertia about the axis (a flywheel, a wheel)
  double mass_kg = 0.0;        ///< point mass on an arm ...
  double arm_m = 0.0;          ///< ... at this distance from the axis
  double friction_nm = 0.0;    ///< extra Coulomb friction of the load
  bool gravity = true;         ///< horizontal axis: the arm's mass feels gravity
};

/// One servo of a bus, as the config file may refine it.
struct ServoOptions {
  std::uint8_t id = 0;                    ///< factory ID (the EEPROM may say otherwise later)
  std::string model;                      ///< empty: the bus's model
  std::optional<std::uint32_t> serial;    ///< empty: derived by the bus from its name and the slot (stable)
  servo::EepromImage eeprom;              ///< initial EEPROM values of a factory-fresh servo
  std::optional<LoadOptions> load;        ///< empty: the bus's load
  std::string joint;                      ///< the MJCF hinge it drives; empty: lss_<id>
};

/// One bus: its endpoints, its servos and its physical surroundings.
struct BusOptions {
  std::string name = "bus0";              ///< also the state subdirectory
  std::string pty = "/tmp/ttyLSS0";       ///< empty: no pty
  std::string tcp;                        ///< "HOST:PORT"; empty: no TCP endpoint
  std::string rfc2217;                    ///< RFC 2217 (Telnet COM port) "HOST:PORT"; empty: none
  std::uint32_t baud = 115200;            ///< factory baud of every servo
  std::string model = "LSS-ST1";          ///< default model of its servos
  std::vector<std::uint8_t> ids = {0, 1, 2, 3, 4, 5};
  std::string mjcf;                       ///< empty: generated model
  std::int32_t supply_mv = 11100;         ///< supply before sag, mV (3S LiPo nominal, as bus::Environment)
  std::int32_t ambient_dc = 250;          ///< ambient temperature, 0.1 °C
  LoadOptions load;                       ///< default horn load of its servos
  std::string sniff;                      ///< sniffer output ("-": stderr); empty: none
  std::string trace;                      ///< state trace CSV ("-": stderr); empty: none
  double trace_rate_hz = 100.0;           ///< trace samples per second of virtual time
  std::vector<ServoOptions> servos;       ///< one per ID, in ID order (filled by finalize)
  Origins origin;                         ///< where its keys were set (messages of finalize)
};

/// Everything the daemon needs to run.
struct Options {
  std::string config_file;                ///< empty: embedded default
  std::string control;                    ///< HTTP control API "HOST:PORT"; empty: off
  std::string scenario;                   ///< scenario TOML; empty: none
  std::string record;                     ///< --record FILE: every input and output of the run, for replay; empty: off
  std::string state_dir;                  ///< EEPROM files (per-bus subdirectory); see default_state_dir()
  std::uint64_t seed = bus::kDefaultSeed; ///< seed of every random choice
  bool allow_remote = false;              ///< permit non-loopback listen addresses
  std::string control_token_file;         ///< the control API's bearer token is in this file; empty: no token
  bool no_auth = false;                   ///< allow_remote without a token, explicitly
  std::string log_level = "info";
  std::string sniff_format = "json";      ///< "json" or "text" (every bus's sniff file)
  bool print_version = false;             ///< --version: print "lss-emu <version>" and exit
  bool list_options = false;              ///< --list-options: print the options table (Markdown) and exit
  bool list_commands = false;
  bool list_faults = false;               ///< --list-faults: print the fault-kind table and exit
  std::string write_mjcf;                 ///< --write-mjcf FILE: write the first bus's generated MJCF and exit
  bus::Timing timing = bus::Timing::Real;
  double boot_delay_s = 1.25;
  PhysicsKind physics = PhysicsKind::Mujoco;
  std::vector<BusOptions> buses = {BusOptions{}};
  Origins origin;                         ///< where its top-level keys were set
};

/// The highest ID a servo on a bus may have (the "id" parameter's range, as CID allows: 250).
std::uint8_t max_bus_id();

/// Parses an ID list such as "0-5,10" (IDs 0..max_bus_id(), no duplicates). Throws ConfigError naming `key`.
std::vector<std::uint8_t> parse_id_list(std::string_view text, std::string_view key);

/// A listen address "HOST:PORT" checked and split (io::parse_listen_address),
/// non-loopback only with allow_remote. Throws ConfigError naming `key`.
using ListenAddress = io::ListenAddress;
ListenAddress parse_listen_address(std::string_view text, std::string_view key, bool allow_remote);

/// $XDG_STATE_HOME/lss-emu, else $HOME/.local/state/lss-emu, else /tmp/lss-emu-state.
std::string default_state_dir();

/// Reads a TOML config file into `opts` (on top of what is there). Throws ConfigError.
void load_config_file(const std::string& path, Options& opts);
/// Same, from TOML text (`origin` names it in messages).
void load_config_text(std::string_view text, std::string_view origin, Options& opts);

/// Checks everything that can be checked before starting, fills BusOptions::servos
/// (one entry per ID, refined by the file) and defaults. Throws ConfigError.
void finalize(Options& opts);

/// The field of Options (a top-level option) or of every BusOptions (a bus
/// option) that holds an option's value, as a member pointer: what the record
/// (emulator/observe/record_options.*) writes and reads for it. A new option
/// whose field has a type not listed here adds it here (and, if nlohmann::json
/// cannot convert it yet, a to_json/from_json beside the record's others).
using OptionField = std::variant<std::string Options::*, bool Options::*, std::uint64_t Options::*, double Options::*,
                                 bus::Timing Options::*, PhysicsKind Options::*, std::string BusOptions::*,
                                 std::uint32_t BusOptions::*, std::int32_t BusOptions::*,
                                 std::vector<std::uint8_t> BusOptions::*, LoadOptions BusOptions::*,
                                 std::vector<ServoOptions> BusOptions::*>;

/// The field of a horn load a `load = {...}` key sets, and of a servo entry a
/// `[[servo]]` key sets: the record writes each under its key (the tables of
/// load_keys() and servo_keys()), so a key added there is recorded too.
using LoadField = std::variant<double LoadOptions::*, bool LoadOptions::*>;
using ServoField = std::variant<std::uint8_t ServoOptions::*, std::string ServoOptions::*,
                                std::optional<std::uint32_t> ServoOptions::*, servo::EepromImage ServoOptions::*,
                                std::optional<LoadOptions> ServoOptions::*>;
/// One key of a horn load (`load = { mass_kg = 0.1 }`) and the field it sets.
struct LoadKey {
  std::string_view key;
  LoadField field;
};
/// One key of a `[[servo]]` entry and the field it sets.
struct ServoKey {
  std::string_view key;
  ServoField field;
};
/// The keys of a horn load, in table order.
std::span<const LoadKey> load_keys();
/// The keys of a `[[servo]]` entry, in table order.
std::span<const ServoKey> servo_keys();

/// The struct a field of OptionField belongs to: Options or BusOptions.
template <class Member>
struct field_owner;
template <class T, class Owner>
struct field_owner<T Owner::*> {
  using type = Owner;
};
template <class Member>
using field_owner_t = typename field_owner<Member>::type;

/// How a record of a run keeps an option: the field it writes under `name`, or
/// why a replay does without it.
struct OptionRecord {
  std::string_view name{};                  ///< the record header's member; empty: not recorded
  OptionField field{};                      ///< meaningful when `name` is set
  std::string_view not_recorded_because{};  ///< set when `name` is empty
};

/// One row of the options table: its key, whether it sets a bus's field (else
/// a field of Options itself), and how the record keeps it.
struct OptionKey {
  std::string_view key;
  bool bus = false;
  OptionRecord record;
};
/// Every row of the options table, in table order: what reads or writes the
/// options elsewhere (the record's header) walks this, so it lists no option itself.
std::span<const OptionKey> option_keys();
/// The command-line options as a Markdown table (option, meaning, default), from
/// the one table of options: README.md's, spliced by scripts/update-readme-table.sh.
std::string options_markdown();

/// The outcome of parsing a command line.
struct CommandLine {
  std::optional<int> exit_code;  ///< set: exit now with this status (help printed, or error reported)
  Options options;
};
/// Parses argv: defaults, then --config's file, then the other options, then finalize().
/// Prints --help / errors itself (errors: one line on stderr, exit code 2).
CommandLine parse_command_line(int argc, const char* const* argv);

}  // namespace lss::daemon
