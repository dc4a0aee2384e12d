// Options: defaults → TOML file → command line, then one validation pass.
// Values are read through option_input.hpp's Input and readers. Every option is ONE row of kOptions below: its TOML key (the command-line
// name is the key with '-' for '_'), where it may be given, its --help text and
// default, and the function that checks and stores a value. The CLI11 binding,
// the TOML loader, the key lists of "unknown key" messages and --help all walk
// that table. Every message has the shape "<where> = <value>: <problem>", where
// <where> is what the user wrote: "--tcp", or "c.toml: bus[1].tcp". A relative
// path written in a config file is relative to the file's directory (as_path);
// on the command line, to the working directory.
//
// Adding an option: add a field to Options or BusOptions (options.hpp) and one
// row to kOptions (bus rows set `bus`, the others `top`, and every row `record`:
// the field a record of the run keeps, or why a replay does without it); read
// the field where it is used. Nothing else lists options: the record's header
// (emulator/observe/record_options.*) walks option_keys().
#include "emulator/setup/options.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include <CLI/CLI.hpp>
#include "emulator/toml_text.hpp"

#include "emulator/bus/limits.hpp"
#include "emulator/setup/option_input.hpp"
#include "emulator/physics/servo_model.hpp"
#include "emulator/servo/eeprom_keys.hpp"
#include "protocol/bauds.hpp"
#include "protocol/parameter_table.hpp"
#include "protocol/printable.hpp"

namespace lss::daemon {
namespace {

using namespace detail;  // NOLINT: the readers are this file's vocabulary

// The servo models: the names of the model table (models/servo-models.toml).
std::vector<std::string> model_names() { return physics::ServoModelTable::builtin().names(); }
constexpr std::array<std::string_view, 7> kLogLevels = {"trace", "debug", "info", "warn", "error", "critical", "off"};
// The file's key of the [[bus]] tables (structure, not an option).
constexpr std::string_view kBusArrayKey = "bus";

std::vector<std::uint8_t> as_ids(const Input& in) {
  if (!in.from_file()) return parse_id_list(in.text, in.where);
  if (auto s = in.node->value_exact<std::string>()) return parse_id_list(*s, in.where);
  const auto* arr = in.node->as_array();
  if (!arr) in.fail("expected an ID list such as \"0-5,10\" or [0, 1, 2]");
  std::vector<std::string> parts;
  for (const auto& e : *arr) {
    auto v = e.value_exact<std::int64_t>();
    if (!v) in.fail("expected an ID list such as \"0-5,10\" or [0, 1, 2]");
    parts.push_back(std::to_string(*v));
  }
  return parse_id_list(join(parts, ","), in.where);
}

std::string as_model(const Input& in) {
  std::string v = as_string(in);
  const auto known = model_names();
  if (std::find(known.begin(), known.end(), v) == known.end()) in.fail("unknown model (known: " + join(known) + ")");
  return v;
}

// Checked now so the message names where it was written; loopback is checked by finalize.
std::string as_address(const Input& in) {
  std::string v = as_string(in);
  parse_listen_address(v, in.where, true);
  return v;
}

// A path as the daemon uses it: a relative path written in a config file is
// relative to that file's directory (where its author sees the file it names),
// one on the command line to the working directory (the shell has expanded its
// ~ already). In a file, "~" and "~/..." are the home directory ($HOME), as a
// shell would expand them ("~user" is not). Empty and "-" (stderr) stay.
std::string in_file_dir(const Input& in, std::string v) {
  if (!in.from_file() || v.empty() || v == "-") return v;
  if (v == "~" || v.starts_with("~/")) {
    const char* home = std::getenv("HOME");
    if (home == nullptr || *home == '\0') in.fail("~ is the home directory, but HOME is not set");
    const std::filesystem::path h(home);
    return (v == "~" ? h : h / v.substr(2)).lexically_normal().string();
  }
  const std::filesystem::path p(v);
  const std::filesystem::path dir = std::filesystem::path(in.file).parent_path();
  if (p.is_absolute() || dir.empty()) return v;
  return (dir / p).lexically_normal().string();
}
std::string as_path(const Input& in) { return in_file_dir(in, as_string(in)); }

// A file to write ("-": stderr): not empty; whether it can be created is checked when the daemon opens it.
std::string as_output_path(const Input& in) {
  std::string v = as_string(in);
  if (v.empty()) in.fail("expected a file name, or - for stderr");
  return in_file_dir(in, std::move(v));
}

// --- the structured values of a file: a horn load, a [[servo]] entry ---------------------------

// The keys of a horn load, one row each: the field it sets (the record writes
// it under the key) and, for a number, its range.
struct LoadRow {
  std::string_view key;
  LoadField field;
  double max = 0.0;
  std::string_view unit{};
};
constexpr std::array<LoadRow, 5> kLoadFields = {{{"inertia_kg_m2", &LoadOptions::inertia_kg_m2, 1.0, "kg·m²"},
                                                 {"mass_kg", &LoadOptions::mass_kg, 10.0, "kg"},
                                                 {"arm_m", &LoadOptions::arm_m, 1.0, "m"},
                                                 {"friction_nm", &LoadOptions::friction_nm, 10.0, "N·m"},
                                                 {"gravity", &LoadOptions::gravity}}};

LoadOptions parse_load(const Input& in, LoadOptions base) {
  for (const auto& [k, v] : as_table(in)) {
    const std::string key = normalize_key(k.str());
    const Input e = in.child(k.str(), v);
    auto f = std::find_if(kLoadFields.begin(), kLoadFields.end(), [&](const LoadRow& lf) { return lf.key == key; });
    if (f == kLoadFields.end()) {
      std::vector<std::string_view> keys;
      for (const auto& lf : kLoadFields) keys.push_back(lf.key);
      e.fail("unknown key (known: " + join(keys) + ")");
    }
    std::visit(
        [&](auto member) {
          if constexpr (std::is_same_v<decltype(member), double LoadOptions::*>) {
            const double x = as_number(e);
            if (x < 0 || x > f->max)
              e.fail("expected 0 to " + node_text(toml::value<double>(f->max)) + " " + std::string(f->unit));
            base.*member = x;
          } else {
            static_assert(std::is_same_v<decltype(member), bool LoadOptions::*>, "a load field of a new type: read it here");
            base.*member = as_bool(e);
          }
        },
        f->field);
  }
  return base;
}

// The keys of a [[servo]] entry, one row each: the function that checks and
// stores its value, and the field it sets (the record writes it under the key).
struct ServoRow {
  std::string_view key;
  void (*read)(const Input& e, ServoOptions& s);
  ServoField field;
};
constexpr std::array<ServoRow, 6> kServoFields = {{
    {"id", [](const Input& e, ServoOptions& s) { s.id = static_cast<std::uint8_t>(in_range(e, as_int(e), 0, max_bus_id())); },
     &ServoOptions::id},
    {"model", [](const Input& e, ServoOptions& s) { s.model = as_model(e); }, &ServoOptions::model},
    {"serial",
     [](const Input& e, ServoOptions& s) { s.serial = static_cast<std::uint32_t>(in_range(e, as_int(e), 1, 2'000'000'000)); },
     &ServoOptions::serial},
    {"eeprom",
     [](const Input& e, ServoOptions& s) {
       for (const auto& [ek, ev] : as_table(e)) {
         const Input ee = e.child(ek.str(), ev);
         const auto& keys = servo::key::kAll;
         if (std::find(keys.begin(), keys.end(), ek.str()) == keys.end())
           ee.fail("unknown EEPROM key (known: " + join(keys) + ")");
         s.eeprom[std::string(ek.str())] = static_cast<std::int32_t>(in_range(ee, as_int(ee), INT32_MIN, INT32_MAX));
       }
     },
     &ServoOptions::eeprom},
    {"load", [](const Input& e, ServoOptions& s) { s.load = parse_load(e, LoadOptions{}); }, &ServoOptions::load},
    {"joint",
     [](const Input& e, ServoOptions& s) {
       s.joint = as_string(e);
       if (s.joint.empty()) e.fail("a joint name (empty: leave the key out for lss_<id>)");
     },
     &ServoOptions::joint},
}};

// Every row names its field (a row added without one does not compile).
template <class Rows>
consteval bool every_row_has_its_field(const Rows& rows) {
  for (const auto& r : rows)
    if (std::visit([](auto member) { return member == nullptr; }, r.field)) return false;
  return true;
}
static_assert(every_row_has_its_field(kLoadFields), "a row of kLoadFields needs its &LoadOptions::field");
static_assert(every_row_has_its_field(kServoFields), "a row of kServoFields needs its &ServoOptions::field");

ServoOptions parse_servo(const Input& in) {
  ServoOptions s;
  bool have_id = false;
  for (const auto& [k, v] : as_table(in)) {
    const std::string key = normalize_key(k.str());
    const Input e = in.child(k.str(), v);
    auto f = std::find_if(kServoFields.begin(), kServoFields.end(), [&](const ServoRow& sf) { return sf.key == key; });
    if (f == kServoFields.end()) {
      std::vector<std::string_view> keys;
      for (const auto& sf : kServoFields) keys.push_back(sf.key);
      e.fail("unknown key (known: " + join(keys) + ")");
    }
    f->read(e, s);
    have_id = have_id || f->key == "id";
  }
  if (!have_id) fail(in.where + ".id", "(missing)", "every servo entry needs an id");
  return s;
}

// --- THE table of options ----------------------------------------------------------------------

enum class Place : std::uint8_t { Both, CommandLine, File };

struct OptionDef {
  std::string_view key;                 // TOML key; on the command line "--" + key with '-' for '_'
  Place place = Place::Both;
  std::string_view type_name{};         // --help's value name; empty: a flag (no value)
  std::string_view help{};
  std::string (*help_tail)() = nullptr;  // appended to help (lists from other tables), or null
  std::string_view default_text{};                        // --help's default ...
  std::string (*default_of)(const Options& d) = nullptr;  // ... or taken from the built-in defaults
  void (*top)(const Input&, Options&) = nullptr;          // sets an Options field, or
  void (*bus)(const Input&, BusOptions&) = nullptr;       // a BusOptions field (first bus on the command line)
  OptionRecord record{};  // how a record of the run keeps it: recorded(...) or not_recorded(...), never left out
};

// The field a record of the run writes under `name` (the header's member; the
// record's format: keep it when the key is renamed) and a replay reads back.
template <class Field>
constexpr OptionRecord recorded(std::string_view name, Field field) {
  return {.name = name, .field = field};
}
// Why a replay does without an option.
constexpr OptionRecord not_recorded(std::string_view because) { return {.not_recorded_because = because}; }
constexpr std::string_view kOwnOutput = "a live run's output: replay takes its own --sniff/--trace";
constexpr std::string_view kExitsAtOnce = "exits before any bus exists: never part of a recorded run";

constexpr OptionDef kOptions[] = {
    {.key = "config", .place = Place::CommandLine, .type_name = "FILE",
     .help = "TOML bus description (several buses, per-servo settings)", .default_text = "embedded default",
     .top = [](const Input& in, Options& o) {
       o.config_file = in.text;
       load_config_file(in.text, o);
     },
     .record = recorded("config_file", &Options::config_file)},
    {.key = "pty", .type_name = "PATH", .help = "create a pty and symlink it at PATH ('none': no pty)",
     .default_of = [](const Options& d) { return d.buses[0].pty; },
     .bus = [](const Input& in, BusOptions& b) {
       b.pty = as_string(in);
       if (b.pty == "none") b.pty.clear();
       b.pty = in_file_dir(in, b.pty);
     },
     .record = recorded("pty", &BusOptions::pty)},
    {.key = "tcp", .type_name = "HOST:PORT", .help = "raw TCP endpoint, pyserial's socket://HOST:PORT (port 0 picks one)", .default_text = "off",
     .bus = [](const Input& in, BusOptions& b) { b.tcp = as_address(in); },
     .record = recorded("tcp", &BusOptions::tcp)},
    {.key = "rfc2217", .type_name = "HOST:PORT",
     .help = "RFC 2217 (Telnet COM port) endpoint, pyserial's rfc2217://HOST:PORT; the client's baud applies "
             "(port 0 picks one)",
     .default_text = "off", .bus = [](const Input& in, BusOptions& b) { b.rfc2217 = as_address(in); },
     .record = recorded("rfc2217", &BusOptions::rfc2217)},
    {.key = "control", .type_name = "HOST:PORT", .help = "HTTP/JSON control API (port 0 picks one)",
     .default_text = "off", .top = [](const Input& in, Options& o) { o.control = as_address(in); },
     .record = recorded("control", &Options::control)},
    {.key = "servos", .type_name = "LIST", .help = "IDs on the bus, e.g. 0-5,10 ",
     .help_tail = [] { return "(IDs 0-" + std::to_string(max_bus_id()) + ")"; },
     .default_text = "0-5",
     .bus = [](const Input& in, BusOptions& b) {
       b.ids = as_ids(in);
       // On the command line, file entries for IDs no longer on the bus are dropped with the ID.
       if (!in.from_file())
         std::erase_if(b.servos, [&](const ServoOptions& s) {
           return std::find(b.ids.begin(), b.ids.end(), s.id) == b.ids.end();
         });
     },
     .record = recorded("ids", &BusOptions::ids)},
    {.key = "model", .type_name = "NAME", .help = "servo model: ", .help_tail = [] { return join(model_names()); },
     .default_of = [](const Options& d) { return d.buses[0].model; },
     .bus = [](const Input& in, BusOptions& b) {
       b.model = as_model(in);
       if (!in.from_file())  // the command line wins over the file's per-servo models too
         for (auto& s : b.servos) s.model.clear();
     },
     .record = recorded("model", &BusOptions::model)},
    {.key = "baud", .type_name = "N", .help = "bus (factory) baud: ",
     .help_tail = [] { return join(protocol::kSupportedBauds); },
     .default_of = [](const Options& d) { return std::to_string(d.buses[0].baud); },
     .bus = [](const Input& in, BusOptions& b) {
       auto v = as_int(in);
       if (v < 0 || v > 10'000'000 || !protocol::is_supported_baud(static_cast<std::uint32_t>(v)))
         in.fail("unsupported baud (supported: " + join(protocol::kSupportedBauds) + ")");
       b.baud = static_cast<std::uint32_t>(v);
     },
     .record = recorded("baud", &BusOptions::baud)},
    {.key = "state_dir", .type_name = "DIR", .help = "where EEPROM files live (one subdirectory per bus)",
     .default_text = "$XDG_STATE_HOME/lss-emu or ~/.local/state/lss-emu",
     .top = [](const Input& in, Options& o) { o.state_dir = as_path(in); },
     .record = recorded("state_dir", &Options::state_dir)},
    {.key = "boot_delay", .type_name = "SECONDS", .help = "power-on/RESET silence (0 to 60)",
     .default_of = [](const Options& d) { return node_text(toml::value<double>(d.boot_delay_s)); },
     .top = [](const Input& in, Options& o) {
       double v = as_number(in);
       if (!(v >= 0.0 && v <= 60.0)) in.fail("expected seconds between 0 and 60");
       o.boot_delay_s = v;
     },
     .record = recorded("boot_delay_s", &Options::boot_delay_s)},
    {.key = "mjcf", .type_name = "FILE", .help = "MuJoCo model; joints named lss_<id> drive servo <id>",
     .default_text = "generated", .bus = [](const Input& in, BusOptions& b) { b.mjcf = as_path(in); },
     .record = recorded("mjcf", &BusOptions::mjcf)},
    {.key = "timing", .type_name = "real|fast",
     .help = "real, or fast: the wire and firmware latency 1000 times faster, same bytes",
     .default_text = "real",
     .top = [](const Input& in, Options& o) {
       o.timing = as_choice(in, std::array<std::string_view, 2>{"real", "fast"}) == "fast" ? bus::Timing::Fast
                                                                                        : bus::Timing::Real;
     },
     .record = recorded("timing", &Options::timing)},
    {.key = "physics", .type_name = "mujoco|kinematic",
     .help = "mujoco, or kinematic: ideal joints, no MuJoCo (tests, debugging)", .default_text = "mujoco",
     .top = [](const Input& in, Options& o) {
       o.physics = as_choice(in, std::array<std::string_view, 2>{"mujoco", "kinematic"}) == "kinematic"
                       ? PhysicsKind::Kinematic
                       : PhysicsKind::Mujoco;
     },
     .record = recorded("physics", &Options::physics)},
    {.key = "seed", .type_name = "N", .help = "seed of every random choice (faults, noise)",
     .default_of = [](const Options& d) { return std::to_string(d.seed); },
     .top = [](const Input& in, Options& o) { o.seed = as_uint64(in); },
     .record = recorded("seed", &Options::seed)},
    {.key = "scenario", .type_name = "FILE", .help = "TOML timeline of faults and environment changes",
     .default_text = "none", .top = [](const Input& in, Options& o) { o.scenario = as_path(in); },
     .record = recorded("scenario", &Options::scenario)},
    {.key = "record", .type_name = "FILE",
     .help = "write every host byte and control action, in virtual time, to FILE (lss-emu replay FILE)",
     .default_text = "off", .top = [](const Input& in, Options& o) { o.record = as_path(in); },
     .record = recorded("record", &Options::record)},
    {.key = "sniff", .type_name = "FILE", .help = "write every frame and bus event as JSON lines to FILE ('-': stderr)",
     .default_text = "off", .bus = [](const Input& in, BusOptions& b) { b.sniff = as_output_path(in); },
     .record = not_recorded(kOwnOutput)},
    {.key = "sniff_format", .type_name = "json|text", .help = "json, or text: aligned human-readable lines",
     .default_of = [](const Options& d) { return d.sniff_format; },
     .top = [](const Input& in, Options& o) {
       o.sniff_format = as_choice(in, std::array<std::string_view, 2>{"json", "text"});
     },
     .record = not_recorded(kOwnOutput)},
    {.key = "trace", .type_name = "FILE.csv", .help = "write one CSV row per servo per sample to FILE ('-': stderr)",
     .default_text = "off", .bus = [](const Input& in, BusOptions& b) { b.trace = as_output_path(in); },
     .record = not_recorded(kOwnOutput)},
    {.key = "trace_rate", .type_name = "HZ", .help = "trace samples per second of virtual time (0 < HZ <= 1000)",
     .default_of = [](const Options& d) { return node_text(toml::value<double>(d.buses[0].trace_rate_hz)); },
     .bus = [](const Input& in, BusOptions& b) {
       const double v = as_number(in);
       if (!(v > 0.0 && v <= 1000.0)) in.fail("expected samples per second above 0, at most 1000 (the physics rate)");
       b.trace_rate_hz = v;
     },
     .record = not_recorded(kOwnOutput)},
    {.key = "allow_remote", .help = "permit non-loopback listen addresses",
     .top = [](const Input& in, Options& o) { o.allow_remote = as_bool(in); },
     .record = recorded("allow_remote", &Options::allow_remote)},
    {.key = "control_token_file", .type_name = "FILE",
     .help = "the control API requires 'Authorization: Bearer <the file's token>'", .default_text = "none",
     .top = [](const Input& in, Options& o) { o.control_token_file = as_path(in); },
     .record = recorded("control_token_file", &Options::control_token_file)},
    {.key = "no_auth", .help = "with --allow-remote: run the control API without a token (anyone who reaches it drives the bus)",
     .top = [](const Input& in, Options& o) { o.no_auth = as_bool(in); },
     .record = recorded("no_auth", &Options::no_auth)},
    {.key = "log_level", .type_name = "LEVEL", .help = "", .help_tail = [] { return join(kLogLevels); },
     .default_of = [](const Options& d) { return d.log_level; },
     .top = [](const Input& in, Options& o) { o.log_level = as_choice(in, kLogLevels); },
     .record = recorded("log_level", &Options::log_level)},
    {.key = "version", .place = Place::CommandLine, .help = "print the version and exit",
     .top = [](const Input&, Options& o) { o.print_version = true; },
     .record = not_recorded(kExitsAtOnce)},
    {.key = "list_options", .place = Place::CommandLine, .help = "print this table of options (Markdown) and exit",
     .top = [](const Input&, Options& o) { o.list_options = true; },
     .record = not_recorded(kExitsAtOnce)},
    {.key = "list_commands", .place = Place::CommandLine, .help = "print the command table (Markdown) and exit",
     .top = [](const Input&, Options& o) { o.list_commands = true; },
     .record = not_recorded(kExitsAtOnce)},
    {.key = "list_faults", .place = Place::CommandLine, .help = "print the fault-kind table (Markdown) and exit",
     .top = [](const Input&, Options& o) { o.list_faults = true; },
     .record = not_recorded(kExitsAtOnce)},
    {.key = "write_mjcf", .place = Place::CommandLine, .type_name = "FILE",
     .help = "write the model the first bus simulates to FILE and exit: its generated MJCF, or its --mjcf merged, "
             "with the plant's per-joint motor edits in it (docs/daemon.md)", .default_text = "off",
     .top = [](const Input& in, Options& o) {
       o.write_mjcf = as_string(in);
       if (o.write_mjcf.empty()) in.fail("a file name");
     },
     .record = not_recorded(kExitsAtOnce)},
    {.key = "name", .place = Place::File, .bus = [](const Input& in, BusOptions& b) {
       b.name = as_string(in);
       if (b.name.empty() || b.name.size() > 64 || !std::all_of(b.name.begin(), b.name.end(), [](char ch) {
             return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
           }))
         in.fail("expected 1-64 letters, digits, '_' or '-'");
     },
     .record = recorded("name", &BusOptions::name)},
    {.key = "supply_mv", .place = Place::File, .bus = [](const Input& in, BusOptions& b) {
       b.supply_mv = static_cast<std::int32_t>(in_range(in, as_int(in), bus::kSupplyMvRange.min, bus::kSupplyMvRange.max, "mV"));
     },
     .record = recorded("supply_mv", &BusOptions::supply_mv)},
    {.key = "ambient_dc", .place = Place::File, .bus = [](const Input& in, BusOptions& b) {
       b.ambient_dc = static_cast<std::int32_t>(in_range(in, as_int(in), bus::kAmbientDcRange.min, bus::kAmbientDcRange.max, "(0.1 °C)"));
     },
     .record = recorded("ambient_dc", &BusOptions::ambient_dc)},
    {.key = "load", .place = Place::File,
     .bus = [](const Input& in, BusOptions& b) { b.load = parse_load(in, b.load); },
     .record = recorded("load", &BusOptions::load)},
    {.key = "servo", .place = Place::File, .bus = [](const Input& in, BusOptions& b) {
       const auto* arr = in.node->as_array();
       if (!arr) in.fail("expected [[servo]] tables");
       std::size_t i = 0;
       for (const auto& e : *arr) b.servos.push_back(parse_servo(in.element(i++, e)));
     },
     .record = recorded("servos", &BusOptions::servos)},
};

// A row that does not say how the record keeps it, or records a field of the
// wrong struct (a bus option's value is a BusOptions field): -1 when none.
consteval int first_row_without_its_record() {
  for (int i = 0; i < static_cast<int>(std::size(kOptions)); ++i) {
    const OptionRecord& r = kOptions[i].record;
    if (r.name.empty() == r.not_recorded_because.empty()) return i;
    if (r.name.empty()) continue;
    const bool bus_field = std::visit(
        [](auto member) { return std::is_same_v<field_owner_t<decltype(member)>, BusOptions>; },
        r.field);
    if (bus_field != (kOptions[i].bus != nullptr)) return i;
  }
  return -1;
}
static_assert(first_row_without_its_record() == -1,
              "a row of kOptions (index: first_row_without_its_record()) needs .record = recorded(\"member\", "
              "&Options::field, a bus option's &BusOptions::field) or not_recorded(\"why a replay does without it\")");

std::string cli_name(const OptionDef& d) {
  std::string s = "--" + std::string(d.key);
  std::replace(s.begin(), s.end(), '_', '-');
  return s;
}

const OptionDef* find_option(std::string_view key) {
  for (const auto& d : kOptions)
    if (d.key == key) return &d;
  return nullptr;
}

// The keys a file may use at the top level (bus_keys false) or in a [[bus]] table.
std::string file_keys_text(bool bus_keys) {
  std::vector<std::string_view> keys;
  for (const auto& d : kOptions)
    if (d.place != Place::CommandLine && (d.bus != nullptr) == bus_keys) keys.push_back(d.key);
  return join(keys);
}

}  // namespace

namespace {

/// Each row's key and field, as the record writer and reader walk them.
template <class Key, class Row, std::size_t N>
constexpr std::array<Key, N> keys_of(const std::array<Row, N>& rows) {
  std::array<Key, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = {rows[i].key, rows[i].field};
  return out;
}

}  // namespace

std::span<const LoadKey> load_keys() {
  static const auto keys = keys_of<LoadKey>(kLoadFields);
  return keys;
}

std::span<const ServoKey> servo_keys() {
  static const auto keys = keys_of<ServoKey>(kServoFields);
  return keys;
}

std::span<const OptionKey> option_keys() {
  static const std::vector<OptionKey> keys = [] {
    std::vector<OptionKey> out;
    for (const auto& d : kOptions) out.push_back({.key = d.key, .bus = d.bus != nullptr, .record = d.record});
    return out;
  }();
  return keys;
}

namespace {

// --- the command line's names ------------------------------------------------------------------

// Edit distance (insertions, deletions, substitutions) between two option names.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The first argument that is no option of the table ("--servo", "1" where no value is due), as the one
// line that names it and the closest option name (a typo of a third of its letters at most); empty: none.
std::string unknown_argument(int argc, const char* const* argv) {
  std::vector<std::string> names = {"--help"};
  for (const auto& d : kOptions)
    if (d.place != Place::File) names.push_back(cli_name(d));
  auto takes_value = [](std::string_view name) {
    const OptionDef* d = find_option(normalize_key(std::string(name.substr(2))));
    return d != nullptr && !d->type_name.empty();
  };
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "-h") continue;
    if (!arg.starts_with("--")) return "unexpected argument " + std::string(arg) + " (options start with --; see --help)";
    const std::string_view name = arg.substr(0, arg.find('='));
    if (std::find(names.begin(), names.end(), name) != names.end()) {
      if (name.size() == arg.size() && takes_value(name)) ++i;  // its value follows
      continue;
    }
    std::string best;
    std::size_t best_d = std::string::npos;
    for (const auto& n : names)
      if (const std::size_t d = edit_distance(name, n); d < best_d) best_d = d, best = n;
    std::string line = "unknown option " + std::string(name);
    if (best_d <= std::max<std::size_t>(1, (name.size() - 2) / 3)) return line + " (did you mean " + best + "?)";
    return line + " (see --help)";
  }
  return {};
}

// --- the file ----------------------------------------------------------------------------------

// One key of a file's top level (in_bus_table false) or of a [[bus]] table.
void apply_file_key(const Input& in, std::string_view key, Options& o, BusOptions& b, bool in_bus_table) {
  const OptionDef* d = find_option(key);
  if (d && d->place == Place::CommandLine) in.fail("only on the command line (" + cli_name(*d) + ")");
  if (!d || (d->top && in_bus_table)) {
    if (in_bus_table) in.fail("unknown key (known: " + file_keys_text(true) + ")");
    in.fail("unknown key (known: " + file_keys_text(false) + ", " + std::string(kBusArrayKey) +
            ", and the bus keys: " + file_keys_text(true) + ")");
  }
  if (d->top) {
    d->top(in, o);
    o.origin[std::string(key)] = in.origin();
  } else {
    d->bus(in, b);
    b.origin[std::string(key)] = in.origin();
  }
}

void check_ids_cover_servo_entries(const std::string& file, std::string_view path, BusOptions& b) {
  if (!b.origin.contains("servos") && !b.servos.empty()) {
    b.ids.clear();
    for (const auto& s : b.servos) b.ids.push_back(s.id);
    std::sort(b.ids.begin(), b.ids.end());
  }
  std::set<std::uint8_t> seen;
  const std::string where = file + ": " + std::string(path) + "servo.id";
  for (const auto& s : b.servos) {
    if (std::find(b.ids.begin(), b.ids.end(), s.id) == b.ids.end())
      fail(where, std::to_string(s.id), "not in this bus's servos list");
    if (!seen.insert(s.id).second) fail(where, std::to_string(s.id), "two servo entries with this id");
  }
}

void load_table(const toml::table& root, const std::string& file, Options& opts) {
  BusOptions defaults = opts.buses.empty() ? BusOptions{} : opts.buses.front();
  defaults.servos.clear();
  const toml::node* bus_array = nullptr;
  for (const auto& [k, v] : root) {
    const std::string key = normalize_key(k.str());
    if (key == kBusArrayKey)
      bus_array = &v;
    else
      apply_file_key(Input::at(file, std::string(k.str()), v), key, opts, defaults, false);
  }
  std::vector<BusOptions> buses;
  if (!bus_array) {
    check_ids_cover_servo_entries(file, "", defaults);
    buses.push_back(defaults);
  } else {
    const Input all = Input::at(file, std::string(kBusArrayKey), *bus_array);
    const auto* arr = bus_array->as_array();
    if (!arr || arr->empty()) all.fail("expected one or more [[bus]] tables");
    std::size_t i = 0;
    for (const auto& e : *arr) {
      const Input bus_in = all.element(i, e);
      BusOptions b = defaults;
      if (!defaults.origin.contains("pty")) b.pty = "/tmp/ttyLSS" + std::to_string(i);
      if (!defaults.origin.contains("name")) b.name = "bus" + std::to_string(i);
      for (const auto& [k, v] : as_table(bus_in)) apply_file_key(bus_in.child(k.str(), v), normalize_key(k.str()), opts, b, true);
      check_ids_cover_servo_entries(file, bus_in.path + ".", b);
      buses.push_back(std::move(b));
      ++i;
    }
  }
  opts.buses = std::move(buses);
}

// A finalize() message about `key`, naming where the user set it (else `fallback` + key, the default).
[[noreturn]] void fail_at(const Origins& origins, std::string_view key, const std::string& fallback,
                          const std::string& value, std::string_view problem) {
  if (auto it = origins.find(key); it != origins.end()) fail(it->second.where, it->second.shown, problem);
  fail(fallback + std::string(key), value, problem);
}

// "" or, when a config file's directory made `path` of what the user wrote for `key`, the path looked at.
std::string looked_at(const Origins& origins, std::string_view key, const std::string& path) {
  const auto it = origins.find(key);
  if (it == origins.end() || it->second.shown == path || it->second.shown == "\"" + path + "\"") return "";
  return " (looked at " + path + ": a relative path in a config file is relative to the file's directory)";
}

// A file the daemon reads at start (`key` names it in messages): it must exist and be a file.
void check_readable_file(const Origins& origins, std::string_view key, const std::string& path,
                         const std::string& fallback = "") {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  const std::string looked = looked_at(origins, key, path);
  if (st.type() == std::filesystem::file_type::not_found) fail_at(origins, key, fallback, path, "no such file" + looked);
  if (ec) fail_at(origins, key, fallback, path, "cannot read it (" + ec.message() + ")" + looked);
  if (std::filesystem::is_directory(st)) fail_at(origins, key, fallback, path, "a directory, not a file" + looked);
}

}  // namespace

std::uint8_t max_bus_id() { return static_cast<std::uint8_t>(protocol::kParams[protocol::param_index("id")].max); }

std::vector<std::uint8_t> parse_id_list(std::string_view text, std::string_view key) {
  const int max_id = max_bus_id();
  const std::string shape = "expected IDs 0-" + std::to_string(max_id) + " such as \"0-5,10\"";
  std::vector<std::uint8_t> ids;
  std::set<int> seen;
  std::string t(text);
  if (trim(t).empty()) fail(key, "\"" + t + "\"", shape);
  std::size_t start = 0;
  while (start <= t.size()) {
    std::size_t comma = t.find(',', start);
    std::string part = t.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    std::size_t dash = part.find('-');
    std::optional<int> lo, hi;
    if (dash == std::string::npos) {
      lo = hi = to_int<int>(part);
    } else {
      lo = to_int<int>(std::string_view(part).substr(0, dash));
      hi = to_int<int>(std::string_view(part).substr(dash + 1));
    }
    if (!lo || !hi) fail(key, "\"" + t + "\"", shape + " (bad part \"" + trim(part) + "\")");
    if (*lo < 0 || *hi > max_id || *lo > *hi) fail(key, "\"" + t + "\"", shape + " (bad range \"" + trim(part) + "\")");
    for (int id = *lo; id <= *hi; ++id) {
      if (!seen.insert(id).second) fail(key, "\"" + t + "\"", "ID " + std::to_string(id) + " is listed twice");
      ids.push_back(static_cast<std::uint8_t>(id));
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

ListenAddress parse_listen_address(std::string_view text, std::string_view key, bool allow_remote) {
  const std::string shown = "\"" + std::string(text) + "\"";
  ListenAddress a;
  try {
    a = io::parse_listen_address(text);
  } catch (const io::HostPortError& e) {
    fail(key, shown, e.what());
  }
  if (!a.loopback && !allow_remote)
    fail(key, shown, "not a loopback address; pass --allow-remote to listen on other interfaces");
  return a;
}

std::string default_state_dir() {
  if (const char* x = std::getenv("XDG_STATE_HOME"); x && *x) return std::string(x) + "/lss-emu";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.local/state/lss-emu";
  return "/tmp/lss-emu-state";
}

void load_config_text(std::string_view text, std::string_view origin, Options& opts) {
  toml::table root;
  try {
    root = parse_toml(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << origin << ":" << e.source().begin.line << ":" << e.source().begin.column << ": invalid TOML: "
       << protocol::printable(e.description());
    throw ConfigError(os.str());
  }
  load_table(root, std::string(origin), opts);
}

void load_config_file(const std::string& path, Options& opts) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("--config", path, std::string("cannot read the file (") + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) fail("--config", path, "cannot read the file");
  load_config_text(ss.str(), path, opts);
}

void finalize(Options& opts) {
  if (opts.state_dir.empty()) opts.state_dir = default_state_dir();
  if (std::error_code ec; std::filesystem::exists(opts.state_dir, ec) && !std::filesystem::is_directory(opts.state_dir, ec))
    fail_at(opts.origin, "state_dir", "", opts.state_dir, "not a directory" + looked_at(opts.origin, "state_dir", opts.state_dir));
  // Files read at start: each one missing is named now, before anything is created.
  for (const auto& [key, path] : {std::pair{"scenario", &opts.scenario}, std::pair{"control_token_file", &opts.control_token_file}})
    if (!path->empty()) check_readable_file(opts.origin, key, *path);
  if (!opts.control.empty()) {
    auto it = opts.origin.find("control");
    parse_listen_address(opts.control, it != opts.origin.end() ? it->second.where : "control", opts.allow_remote);
  }
  if (opts.allow_remote && !opts.control.empty() && opts.control_token_file.empty() && !opts.no_auth) {
    auto it = opts.origin.find("allow_remote");
    throw ConfigError((it != opts.origin.end() ? it->second.where : std::string("--allow-remote")) +
                      ": the control API would take orders from the network without a token: give "
                      "--control-token-file FILE (or --no-auth to run it open)");
  }
  if (opts.buses.empty()) throw ConfigError("config: no bus defined");
  std::set<std::string> names, ptys, tcps;
  for (std::size_t i = 0; i < opts.buses.size(); ++i) {
    auto& b = opts.buses[i];
    const std::string bp = opts.buses.size() > 1 ? "bus[" + std::to_string(i) + "]." : "";
    if (!names.insert(b.name).second) fail_at(b.origin, "name", bp, "\"" + b.name + "\"", "two buses with this name");
    if (!b.pty.empty() && !ptys.insert(b.pty).second)
      fail_at(b.origin, "pty", bp, "\"" + b.pty + "\"", "two buses use this pty");
    for (const auto& [key, address] : {std::pair{"tcp", &b.tcp}, std::pair{"rfc2217", &b.rfc2217}}) {
      if (address->empty()) continue;
      auto it = b.origin.find(key);
      auto a = parse_listen_address(*address, it != b.origin.end() ? it->second.where : bp + key, opts.allow_remote);
      if (a.port != 0 && !tcps.insert(*address).second)
        fail_at(b.origin, key, bp, "\"" + *address + "\"", "two endpoints use it");
    }
    if (b.pty.empty() && b.tcp.empty() && b.rfc2217.empty())
      fail_at(b.origin, "pty", bp, "\"\"", "this bus has no endpoint: give it a pty, a tcp or an rfc2217 address");
    if (b.ids.empty()) fail_at(b.origin, "servos", bp, "[]", "a bus needs at least one servo");
    // (With --write-mjcf, writing the model reports a missing --mjcf itself, naming both options.)
    if (!b.mjcf.empty() && opts.write_mjcf.empty()) check_readable_file(b.origin, "mjcf", b.mjcf, bp);
    // One entry per ID, in ID order; file entries refine the defaults.
    std::vector<ServoOptions> full;
    for (auto id : b.ids) {
      ServoOptions s;
      s.id = id;
      for (const auto& e : b.servos)
        if (e.id == id) s = e;
      if (s.model.empty()) s.model = b.model;
      if (!s.load) s.load = b.load;
      full.push_back(std::move(s));
    }
    b.servos = std::move(full);
  }
}

std::string options_markdown() {
  auto cell = [](std::string text) {  // a table cell: '|' escaped, '<' '>' as entities (not HTML tags)
    std::string out;
    for (char c : text) out += c == '|' ? "\\|" : c == '<' ? "&lt;" : c == '>' ? "&gt;" : std::string(1, c);
    return out;
  };
  const Options defaults;
  std::ostringstream os;
  os << "| option | meaning | default |\n| --- | --- | --- |\n";
  for (const auto& d : kOptions) {
    if (d.place == Place::File) continue;
    std::string name = cli_name(d) + (d.type_name.empty() ? "" : " " + std::string(d.type_name));
    std::string help = std::string(d.help) + (d.help_tail ? d.help_tail() : "");
    // A default taken from the built-in values is a value (code); a default_text is words ("off").
    const std::string def = d.default_of ? "`" + d.default_of(defaults) + "`" : cell(std::string(d.default_text));
    for (std::size_t at = name.find('|'); at != std::string::npos; at = name.find('|', at + 2)) name.insert(at, "\\");
    os << "| `" << name << "` | " << cell(help) << " | " << def << " |\n";
  }
  return os.str();
}

CommandLine parse_command_line(int argc, const char* const* argv) {
  CommandLine out;
  CLI::App app{
      "lss-emu: an emulated bus of Lynxmotion Smart Servos (LSS) on a pty and/or TCP port.\n"
      "Bus options on the command line apply to the first bus of --config; the command line wins over the file."};
  app.get_formatter()->column_width(34);

  const Options defaults;
  std::vector<std::string> texts(std::size(kOptions));
  for (std::size_t i = 0; i < std::size(kOptions); ++i) {
    const OptionDef& d = kOptions[i];
    if (d.place == Place::File) continue;
    const std::string help = std::string(d.help) + (d.help_tail ? d.help_tail() : "");  // const: CLI11 binds a non-const one as the flag's variable
    if (d.type_name.empty()) {
      app.add_flag(cli_name(d), help);
      continue;
    }
    app.add_option(cli_name(d), texts[i], help)
        ->type_name(std::string(d.type_name))
        ->default_str(d.default_of ? d.default_of(defaults) : std::string(d.default_text));
  }

  if (const std::string bad = unknown_argument(argc, argv); !bad.empty()) {
    std::cerr << "lss-emu: error: " << bad << "\n";
    out.exit_code = 2;
    return out;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    out.exit_code = app.exit(e);
    return out;
  } catch (const CLI::CallForAllHelp& e) {
    out.exit_code = app.exit(e);
    return out;
  } catch (const CLI::ParseError& e) {
    std::cerr << "lss-emu: error: " << e.what() << " (see --help)\n";
    out.exit_code = 2;
    return out;
  }

  Options& o = out.options;
  try {
    // In table order: --config first, so every other option wins over the file.
    for (std::size_t i = 0; i < std::size(kOptions); ++i) {
      const OptionDef& d = kOptions[i];
      if (d.place == Place::File || app.count(cli_name(d)) == 0) continue;
      const Input in = Input::cli(cli_name(d), texts[i]);
      if (d.top) {
        d.top(in, o);
        o.origin[std::string(d.key)] = in.origin();
      } else {
        if (o.buses.empty()) o.buses.emplace_back();
        d.bus(in, o.buses.front());
        o.buses.front().origin[std::string(d.key)] = in.origin();
      }
    }
    if (o.print_version || o.list_options || o.list_commands || o.list_faults) return out;
    finalize(o);
  } catch (const ConfigError& e) {
    std::cerr << "lss-emu: error: " << e.what() << "\n";
    out.exit_code = 2;
  }
  return out;
}

}  // namespace lss::daemon
