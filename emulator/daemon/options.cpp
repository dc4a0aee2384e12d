// Options: defaults → TOML file → command line, then one validation pass.
// Every message has the shape "<where> <key> = <value>: <problem>" so a user
// sees at once which setting is wrong.
#include "emulator/daemon/options.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include <CLI/CLI.hpp>
#include <toml++/toml.h>

#include "emulator/io/asio.hpp"
#include "emulator/servo/eeprom_keys.hpp"
#include "protocol/bauds.hpp"

namespace lss::daemon {
namespace {

constexpr auto& kBauds = protocol::kSupportedBauds;
constexpr std::array<std::string_view, 3> kModels = {"LSS-ST1", "LSS-HS1", "LSS-HT1"};
constexpr std::array<std::string_view, 7> kLogLevels = {"trace", "debug", "info", "warn", "error", "critical", "off"};
// The firmware's EEPROM keys: initial values must use them.
constexpr auto& kEepromKeys = servo::key::kAll;

[[noreturn]] void fail(std::string_view where, std::string_view value, std::string_view problem) {
  std::string msg(where);
  msg += " = ";
  msg += value;
  msg += ": ";
  msg += problem;
  throw ConfigError(msg);
}

std::string trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return std::string(s);
}

template <class Int>
std::optional<Int> to_int(std::string_view s) {
  std::string t = trim(s);
  Int v{};
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc{} || p != t.data() + t.size()) return std::nullopt;
  return v;
}

std::optional<double> to_double(std::string_view s) {
  std::string t = trim(s);
  if (t.empty()) return std::nullopt;
  char* end = nullptr;
  double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string normalize_key(std::string_view k) {
  std::string s(k);
  std::replace(s.begin(), s.end(), '-', '_');
  return s;
}

// --- value checkers shared by the CLI and the file --------------------------------------------

std::uint32_t check_baud(std::int64_t v, std::string_view where, std::string_view text) {
  if (v < 0 || v > 10'000'000 || !supported_baud(static_cast<std::uint32_t>(v)))
    fail(where, text, "unsupported baud (supported: " + supported_bauds_text() + ")");
  return static_cast<std::uint32_t>(v);
}

std::string check_model(std::string_view v, std::string_view where) {
  if (!known_model(v)) fail(where, v, "unknown model (known: LSS-ST1, LSS-HS1, LSS-HT1)");
  return std::string(v);
}

TimingMode check_timing(std::string_view v, std::string_view where) {
  if (v == "real") return TimingMode::Real;
  if (v == "fast") return TimingMode::Fast;
  fail(where, v, "expected real or fast");
}

PhysicsKind check_physics(std::string_view v, std::string_view where) {
  if (v == "mujoco") return PhysicsKind::Mujoco;
  if (v == "kinematic") return PhysicsKind::Kinematic;
  fail(where, v, "expected mujoco or kinematic");
}

std::string check_log_level(std::string_view v, std::string_view where) {
  if (std::find(kLogLevels.begin(), kLogLevels.end(), v) == kLogLevels.end())
    fail(where, v, "expected one of trace, debug, info, warn, error, critical, off");
  return std::string(v);
}

double check_boot_delay(double v, std::string_view where, std::string_view text) {
  if (!(v >= 0.0 && v <= 60.0)) fail(where, text, "expected seconds between 0 and 60");
  return v;
}

std::int32_t check_range(std::int64_t v, std::int64_t lo, std::int64_t hi, std::string_view where,
                         std::string_view text, std::string_view unit) {
  if (v < lo || v > hi)
    fail(where, text, "expected " + std::to_string(lo) + " to " + std::to_string(hi) + " " + std::string(unit));
  return static_cast<std::int32_t>(v);
}

// --- TOML -------------------------------------------------------------------------------------

struct TomlCtx {
  std::string origin;  // file name for messages
};

std::string node_text(const toml::node& n) {
  std::ostringstream os;
  if (n.is_string())
    os << '"' << *n.value<std::string>() << '"';
  else if (n.is_table())
    os << "{...}";
  else if (n.is_array())
    os << "[...]";
  else
    n.visit([&](const auto& v) { os << v; });
  return os.str();
}

std::string where_of(const TomlCtx& c, std::string_view path) { return c.origin + ": " + std::string(path); }

std::string need_string(const TomlCtx& c, const toml::node& n, std::string_view path) {
  if (auto s = n.value_exact<std::string>()) return *s;
  fail(where_of(c, path), node_text(n), "expected a string");
}

std::int64_t need_int(const TomlCtx& c, const toml::node& n, std::string_view path) {
  if (auto v = n.value_exact<std::int64_t>()) return *v;
  fail(where_of(c, path), node_text(n), "expected an integer");
}

double need_number(const TomlCtx& c, const toml::node& n, std::string_view path) {
  if (auto v = n.value_exact<std::int64_t>()) return static_cast<double>(*v);
  if (auto v = n.value_exact<double>()) {
    if (!std::isfinite(*v)) fail(where_of(c, path), node_text(n), "expected a finite number");
    return *v;
  }
  fail(where_of(c, path), node_text(n), "expected a number");
}

bool need_bool(const TomlCtx& c, const toml::node& n, std::string_view path) {
  if (auto v = n.value_exact<bool>()) return *v;
  fail(where_of(c, path), node_text(n), "expected true or false");
}

const toml::table& need_table(const TomlCtx& c, const toml::node& n, std::string_view path) {
  if (const auto* t = n.as_table()) return *t;
  fail(where_of(c, path), node_text(n), "expected a table");
}

std::vector<std::uint8_t> need_ids(const TomlCtx& c, const toml::node& n, std::string_view path) {
  if (auto s = n.value_exact<std::string>()) return parse_id_list(*s, where_of(c, path));
  if (const auto* arr = n.as_array()) {
    std::string list;
    for (const auto& e : *arr) {
      auto v = e.value_exact<std::int64_t>();
      if (!v) fail(where_of(c, path), node_text(n), "expected an ID list such as \"0-5,10\" or [0, 1, 2]");
      if (!list.empty()) list += ",";
      list += std::to_string(*v);
    }
    return parse_id_list(list, where_of(c, path));
  }
  fail(where_of(c, path), node_text(n), "expected an ID list such as \"0-5,10\" or [0, 1, 2]");
}

LoadOptions parse_load(const TomlCtx& c, const toml::node& n, std::string_view path, LoadOptions base) {
  const auto& t = need_table(c, n, path);
  for (const auto& [k, v] : t) {
    std::string key = normalize_key(k.str());
    std::string p = std::string(path) + "." + std::string(k.str());
    auto non_negative = [&](double hi, std::string_view unit) {
      double x = need_number(c, v, p);
      if (x < 0 || x > hi) fail(where_of(c, p), node_text(v), "expected 0 to " + node_text(toml::value<double>(hi)) + " " + std::string(unit));
      return x;
    };
    if (key == "inertia_kg_m2") {
      base.inertia_kg_m2 = non_negative(1.0, "kg·m²");
    } else if (key == "mass_kg") {
      base.mass_kg = non_negative(10.0, "kg");
    } else if (key == "arm_m") {
      base.arm_m = non_negative(1.0, "m");
    } else if (key == "friction_nm") {
      base.friction_nm = non_negative(10.0, "N·m");
    } else if (key == "gravity") {
      base.gravity = need_bool(c, v, p);
    } else {
      fail(where_of(c, p), node_text(v), "unknown key (known: inertia_kg_m2, mass_kg, arm_m, friction_nm, gravity)");
    }
  }
  return base;
}

ServoOptions parse_servo(const TomlCtx& c, const toml::table& t, std::string_view path) {
  ServoOptions s;
  bool have_id = false;
  for (const auto& [k, v] : t) {
    std::string key = normalize_key(k.str());
    std::string p = std::string(path) + "." + std::string(k.str());
    if (key == "id") {
      s.id = static_cast<std::uint8_t>(check_range(need_int(c, v, p), 0, 253, where_of(c, p), node_text(v), ""));
      have_id = true;
    } else if (key == "model") {
      s.model = check_model(need_string(c, v, p), where_of(c, p));
    } else if (key == "serial") {
      s.serial = static_cast<std::uint32_t>(
          check_range(need_int(c, v, p), 1, 2'000'000'000, where_of(c, p), node_text(v), ""));
    } else if (key == "eeprom") {
      for (const auto& [ek, ev] : need_table(c, v, p)) {
        std::string ep = p + "." + std::string(ek.str());
        if (!known_eeprom_key(ek.str()))
          fail(where_of(c, ep), node_text(ev), "unknown EEPROM key (known: " + known_eeprom_keys_text() + ")");
        s.eeprom[std::string(ek.str())] =
            check_range(need_int(c, ev, ep), INT32_MIN, INT32_MAX, where_of(c, ep), node_text(ev), "");
      }
    } else if (key == "load") {
      s.load = parse_load(c, v, p, LoadOptions{});
    } else if (key == "joint") {
      s.joint = need_string(c, v, p);
      if (s.joint.empty()) fail(where_of(c, p), node_text(v), "a joint name (empty: leave the key out for lss_<id>)");
    } else {
      fail(where_of(c, p), node_text(v), "unknown key (known: id, model, serial, eeprom, load, joint)");
    }
  }
  if (!have_id) fail(where_of(c, std::string(path) + ".id"), "(missing)", "every servo entry needs an id");
  return s;
}

// Applies one bus key; returns false when `key` is not a bus key.
bool apply_bus_key(const TomlCtx& c, const std::string& key, const toml::node& v, std::string_view p, BusOptions& b,
                   bool& ids_given) {
  if (key == "name") {
    b.name = need_string(c, v, p);
  } else if (key == "pty") {
    b.pty = need_string(c, v, p);
  } else if (key == "tcp") {
    b.tcp = need_string(c, v, p);
  } else if (key == "baud") {
    b.baud = check_baud(need_int(c, v, p), where_of(c, p), node_text(v));
  } else if (key == "model") {
    b.model = check_model(need_string(c, v, p), where_of(c, p));
  } else if (key == "servos") {
    b.ids = need_ids(c, v, p);
    ids_given = true;
  } else if (key == "mjcf") {
    b.mjcf = need_string(c, v, p);
  } else if (key == "supply_mv") {
    b.supply_mv = check_range(need_int(c, v, p), 0, 20000, where_of(c, p), node_text(v), "mV");
  } else if (key == "ambient_dc") {
    b.ambient_dc = check_range(need_int(c, v, p), -400, 1000, where_of(c, p), node_text(v), "(0.1 °C)");
  } else if (key == "load") {
    b.load = parse_load(c, v, p, b.load);
  } else if (key == "servo") {
    const auto* arr = v.as_array();
    if (!arr) fail(where_of(c, p), node_text(v), "expected [[servo]] tables");
    std::size_t i = 0;
    for (const auto& e : *arr) {
      std::string ep = std::string(p) + "[" + std::to_string(i++) + "]";
      b.servos.push_back(parse_servo(c, need_table(c, e, ep), ep));
    }
  } else {
    return false;
  }
  return true;
}

constexpr std::string_view kBusKeys =
    "name, pty, tcp, baud, model, servos, mjcf, supply_mv, ambient_dc, load, servo";
constexpr std::string_view kTopKeys =
    "control, scenario, state_dir, seed, allow_remote, log_level, timing, boot_delay, physics, bus, and the bus "
    "keys";

void check_ids_cover_servo_entries(const TomlCtx& c, std::string_view path, BusOptions& b, bool ids_given) {
  if (!ids_given && !b.servos.empty()) {
    b.ids.clear();
    for (const auto& s : b.servos) b.ids.push_back(s.id);
    std::sort(b.ids.begin(), b.ids.end());
  }
  std::set<std::uint8_t> seen;
  for (const auto& s : b.servos) {
    if (std::find(b.ids.begin(), b.ids.end(), s.id) == b.ids.end())
      fail(where_of(c, std::string(path) + "servo.id"), std::to_string(s.id), "not in this bus's servos list");
    if (!seen.insert(s.id).second)
      fail(where_of(c, std::string(path) + "servo.id"), std::to_string(s.id), "two servo entries with this id");
  }
}

void load_table(const toml::table& root, const TomlCtx& c, Options& opts) {
  BusOptions defaults = opts.buses.empty() ? BusOptions{} : opts.buses.front();
  defaults.servos.clear();
  bool top_ids_given = false;
  bool top_pty_given = false, top_name_given = false;
  const toml::node* bus_array = nullptr;

  for (const auto& [k, v] : root) {
    std::string key = normalize_key(k.str());
    std::string p(k.str());
    if (key == "control") {
      opts.control = need_string(c, v, p);
    } else if (key == "scenario") {
      opts.scenario = need_string(c, v, p);
    } else if (key == "state_dir") {
      opts.state_dir = need_string(c, v, p);
    } else if (key == "seed") {
      auto s = need_int(c, v, p);
      if (s < 0) fail(where_of(c, p), node_text(v), "expected a non-negative integer");
      opts.seed = static_cast<std::uint64_t>(s);
    } else if (key == "allow_remote") {
      opts.allow_remote = need_bool(c, v, p);
    } else if (key == "log_level") {
      opts.log_level = check_log_level(need_string(c, v, p), where_of(c, p));
    } else if (key == "timing") {
      opts.timing = check_timing(need_string(c, v, p), where_of(c, p));
    } else if (key == "boot_delay") {
      opts.boot_delay_s = check_boot_delay(need_number(c, v, p), where_of(c, p), node_text(v));
    } else if (key == "physics") {
      opts.physics = check_physics(need_string(c, v, p), where_of(c, p));
    } else if (key == "bus") {
      bus_array = &v;
    } else if (key == "config") {
      fail(where_of(c, p), node_text(v), "a config file cannot name another config file");
    } else if (!apply_bus_key(c, key, v, p, defaults, top_ids_given)) {
      fail(where_of(c, p), node_text(v), "unknown key (known: " + std::string(kTopKeys) + ": " +
                                             std::string(kBusKeys) + ")");
    }
    if (key == "pty") top_pty_given = true;
    if (key == "name") top_name_given = true;
  }

  std::vector<BusOptions> buses;
  if (!bus_array) {
    check_ids_cover_servo_entries(c, "", defaults, top_ids_given);
    buses.push_back(defaults);
  } else {
    const auto* arr = bus_array->as_array();
    if (!arr || arr->empty()) fail(where_of(c, "bus"), node_text(*bus_array), "expected one or more [[bus]] tables");
    std::size_t i = 0;
    for (const auto& e : *arr) {
      std::string bp = "bus[" + std::to_string(i) + "]";
      BusOptions b = defaults;
      if (!top_pty_given) b.pty = "/tmp/ttyLSS" + std::to_string(i);
      if (!top_name_given) b.name = "bus" + std::to_string(i);
      if (!defaults.servos.empty()) b.servos = defaults.servos;
      bool ids_given = top_ids_given;
      for (const auto& [k, v] : need_table(c, e, bp)) {
        std::string key = normalize_key(k.str());
        std::string p = bp + "." + std::string(k.str());
        if (!apply_bus_key(c, key, v, p, b, ids_given))
          fail(where_of(c, p), node_text(v), "unknown key (known: " + std::string(kBusKeys) + ")");
      }
      check_ids_cover_servo_entries(c, bp + ".", b, ids_given);
      buses.push_back(std::move(b));
      ++i;
    }
  }
  opts.buses = std::move(buses);
}

}  // namespace

bool supported_baud(std::uint32_t baud) { return protocol::is_supported_baud(baud); }

std::string supported_bauds_text() {
  std::string s;
  for (auto b : kBauds) {
    if (!s.empty()) s += ", ";
    s += std::to_string(b);
  }
  return s;
}

std::string known_eeprom_keys_text() {
  std::string s;
  for (auto k : kEepromKeys) s += (s.empty() ? "" : ", ") + std::string(k);
  return s;
}

bool known_eeprom_key(std::string_view key) {
  return std::find(kEepromKeys.begin(), kEepromKeys.end(), key) != kEepromKeys.end();
}

bool known_model(std::string_view model) {
  return std::find(kModels.begin(), kModels.end(), model) != kModels.end();
}

std::vector<std::uint8_t> parse_id_list(std::string_view text, std::string_view key) {
  const std::string_view shape = "expected IDs 0-253 such as \"0-5,10\"";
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
    if (!lo || !hi) fail(key, "\"" + t + "\"", std::string(shape) + " (bad part \"" + trim(part) + "\")");
    if (*lo < 0 || *hi > 253 || *lo > *hi)
      fail(key, "\"" + t + "\"", std::string(shape) + " (bad range \"" + trim(part) + "\")");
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
  std::string t = trim(text);
  std::size_t colon = t.rfind(':');
  if (colon == std::string::npos || colon == 0)
    fail(key, shown, "expected HOST:PORT, e.g. 127.0.0.1:0 (port 0 picks one)");
  std::string host = t.substr(0, colon);
  auto port = to_int<int>(std::string_view(t).substr(colon + 1));
  if (!port || *port < 0 || *port > 65535) fail(key, shown, "port must be 0 to 65535");
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  if (host == "localhost") host = "127.0.0.1";
  boost::system::error_code ec;
  auto addr = boost::asio::ip::make_address(host, ec);
  if (ec) fail(key, shown, "host must be an IP address or localhost");
  ListenAddress a{addr.to_string(), static_cast<std::uint16_t>(*port), addr.is_loopback()};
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
  TomlCtx c{std::string(origin)};
  toml::table root;
  try {
    root = toml::parse(text, std::string(origin));
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << origin << ":" << e.source().begin.line << ":" << e.source().begin.column << ": invalid TOML: "
       << e.description();
    throw ConfigError(os.str());
  }
  load_table(root, c, opts);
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
  if (!opts.control.empty()) parse_listen_address(opts.control, "control", opts.allow_remote);
  if (opts.buses.empty()) throw ConfigError("config: no bus defined");
  std::set<std::string> names, ptys, tcps;
  for (std::size_t i = 0; i < opts.buses.size(); ++i) {
    auto& b = opts.buses[i];
    std::string bp = opts.buses.size() > 1 ? "bus[" + std::to_string(i) + "]." : "";
    if (b.name.empty() || b.name.size() > 64 ||
        !std::all_of(b.name.begin(), b.name.end(), [](char ch) {
          return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
        }))
      fail(bp + "name", "\"" + b.name + "\"", "expected 1-64 letters, digits, '_' or '-'");
    if (!names.insert(b.name).second) fail(bp + "name", "\"" + b.name + "\"", "two buses with this name");
    if (b.pty == "none") b.pty.clear();
    if (!b.pty.empty() && !ptys.insert(b.pty).second) fail(bp + "pty", "\"" + b.pty + "\"", "two buses use this pty");
    if (!b.tcp.empty()) {
      auto a = parse_listen_address(b.tcp, bp + "tcp", opts.allow_remote);
      if (a.port != 0 && !tcps.insert(b.tcp).second) fail(bp + "tcp", "\"" + b.tcp + "\"", "two buses use it");
    }
    if (b.pty.empty() && b.tcp.empty())
      fail(bp + "pty", "\"\"", "this bus has no endpoint: give it a pty or a tcp address");
    if (b.ids.empty()) fail(bp + "servos", "[]", "a bus needs at least one servo");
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

CommandLine parse_command_line(int argc, const char* const* argv) {
  CommandLine out;
  CLI::App app{
      "lss-emu: an emulated bus of Lynxmotion Smart Servos (LSS) on a pty and/or TCP port.\n"
      "Bus options on the command line apply to the first bus of --config; the command line wins over the file."};
  app.get_formatter()->column_width(34);

  std::string config, pty, tcp, control, servos, model, baud, state_dir, boot_delay, mjcf, timing, seed, scenario,
      log_level, physics;
  bool allow_remote = false, list_commands = false;
  const Options d;
  app.add_option("--config", config, "TOML bus description (several buses, per-servo settings)")
      ->type_name("FILE")
      ->default_str("embedded default");
  app.add_option("--pty", pty, "create a pty and symlink it at PATH ('none': no pty)")
      ->type_name("PATH")
      ->default_str(d.buses[0].pty);
  app.add_option("--tcp", tcp, "raw TCP endpoint (port 0 picks one)")->type_name("HOST:PORT")->default_str("off");
  app.add_option("--control", control, "HTTP/JSON control API (port 0 picks one)")
      ->type_name("HOST:PORT")
      ->default_str("off");
  app.add_option("--servos", servos, "IDs on the bus, e.g. 0-5,10")->type_name("LIST")->default_str("0-5");
  app.add_option("--model", model, "LSS-ST1, LSS-HS1 or LSS-HT1")->type_name("NAME")->default_str(d.buses[0].model);
  app.add_option("--baud", baud, "bus (factory) baud: " + supported_bauds_text())
      ->type_name("N")
      ->default_str(std::to_string(d.buses[0].baud));
  app.add_option("--state-dir", state_dir, "where EEPROM files live (one subdirectory per bus)")
      ->type_name("DIR")
      ->default_str("$XDG_STATE_HOME/lss-emu or ~/.local/state/lss-emu");
  app.add_option("--boot-delay", boot_delay, "power-on/RESET silence")->type_name("SECONDS")->default_str("1.25");
  app.add_option("--mjcf", mjcf, "MuJoCo model; joints named lss_<id> drive servo <id>")
      ->type_name("FILE")
      ->default_str("generated");
  app.add_option("--timing", timing, "real, or fast: the wire and firmware latency 1000 times faster, same bytes")
      ->type_name("real|fast")
      ->default_str("real");
  app.add_option("--physics", physics, "mujoco, or kinematic: ideal joints, no MuJoCo (tests, debugging)")
      ->type_name("mujoco|kinematic")
      ->default_str("mujoco");
  app.add_option("--seed", seed, "seed of every random choice (faults, noise)")
      ->type_name("N")
      ->default_str(std::to_string(Options::kDefaultSeed));
  app.add_option("--scenario", scenario, "TOML timeline of faults and environment changes")
      ->type_name("FILE")
      ->default_str("none");
  app.add_flag("--allow-remote", allow_remote, "permit non-loopback listen addresses");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical, off")
      ->type_name("LEVEL")
      ->default_str("info");
  app.add_flag("--list-commands", list_commands, "print the command table (Markdown) and exit");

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
    if (app.count("--config")) {
      o.config_file = config;
      load_config_file(config, o);
    }
    if (o.buses.empty()) o.buses.emplace_back();
    BusOptions& b = o.buses.front();
    if (app.count("--pty")) b.pty = pty;
    if (app.count("--tcp")) b.tcp = tcp;
    if (app.count("--control")) o.control = control;
    if (app.count("--servos")) {
      b.ids = parse_id_list(servos, "--servos");
      // File entries for IDs no longer on the bus are dropped with the ID.
      std::erase_if(b.servos, [&](const ServoOptions& s) {
        return std::find(b.ids.begin(), b.ids.end(), s.id) == b.ids.end();
      });
    }
    if (app.count("--model")) {
      b.model = check_model(model, "--model");
      for (auto& s : b.servos) s.model.clear();
    }
    if (app.count("--baud")) {
      auto v = to_int<std::int64_t>(baud);
      if (!v) fail("--baud", baud, "expected an integer (supported: " + supported_bauds_text() + ")");
      b.baud = check_baud(*v, "--baud", baud);
    }
    if (app.count("--state-dir")) o.state_dir = state_dir;
    if (app.count("--boot-delay")) {
      auto v = to_double(boot_delay);
      if (!v) fail("--boot-delay", boot_delay, "expected seconds between 0 and 60");
      o.boot_delay_s = check_boot_delay(*v, "--boot-delay", boot_delay);
    }
    if (app.count("--mjcf")) b.mjcf = mjcf;
    if (app.count("--timing")) o.timing = check_timing(timing, "--timing");
    if (app.count("--physics")) o.physics = check_physics(physics, "--physics");
    if (app.count("--seed")) {
      auto v = to_int<std::uint64_t>(seed);
      if (!v) fail("--seed", seed, "expected a non-negative integer");
      o.seed = *v;
    }
    if (app.count("--scenario")) o.scenario = scenario;
    if (allow_remote) o.allow_remote = true;
    if (app.count("--log-level")) o.log_level = check_log_level(log_level, "--log-level");
    o.list_commands = list_commands;
    if (o.list_commands) return out;
    finalize(o);
  } catch (const ConfigError& e) {
    std::cerr << "lss-emu: error: " << e.what() << "\n";
    out.exit_code = 2;
  }
  return out;
}

}  // namespace lss::daemon
