// The `lss-emu ctl` client (see ctl.hpp and docs/control-api.md "Command-line client").
#include "emulator/control/ctl.hpp"

#include "emulator/io/asio.hpp"

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <vector>

#include <CLI/CLI.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "emulator/control/auth.hpp"
#include "emulator/control/json.hpp"
#include "emulator/control/server.hpp"
#include "emulator/io/host_port.hpp"

namespace lss::control {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
using tcp = boost::asio::ip::tcp;

/// Prints rows as aligned columns; the first row is the header.
void print_table(std::ostream& out, const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width;
  for (const auto& r : rows)
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (width.size() <= i) width.push_back(0);
      width[i] = std::max(width[i], r[i].size());
    }
  for (const auto& r : rows) {
    std::string line;
    for (std::size_t i = 0; i < r.size(); ++i) {
      line += r[i];
      if (i + 1 < r.size()) line += std::string(width[i] - r[i].size() + 2, ' ');
    }
    out << line << '\n';
  }
}

std::string text_of(const Json& v) {
  if (v.is_null()) return "-";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  return dump(v);
}

std::vector<std::string> servo_header() {
  return {"ID", "MODEL", "POWER", "STATUS", "SAFE", "POS_DDEG", "TARGET_DDEG", "VEL_DDEG_S", "CURRENT_MA", "VOLTAGE_MV", "TEMP_DC", "LED"};
}
std::vector<std::string> servo_row(const Json& s) {
  return {text_of(s.value("id", Json())),          text_of(s.value("model", Json())),
          text_of(s.value("power_state", Json())), text_of(s.value("status", Json())),
          text_of(s.value("safe_mode_reason", Json())), text_of(s.value("position_ddeg", Json())),
          text_of(s.value("target_ddeg", Json())),  text_of(s.value("velocity_ddeg_s", Json())),
          text_of(s.value("current_ma", Json())),   text_of(s.value("voltage_mv", Json())),
          text_of(s.value("temperature_dc", Json())), text_of(s.value("led", Json()))};
}

std::vector<std::string> fault_header() { return {"ID", "KIND", "SERVO", "PROBABILITY", "REMAINING_MS", "PARAMS"}; }
std::vector<std::string> fault_row(const Json& f) {
  static const std::vector<std::string> common = {"id", "kind", "servo", "probability", "duration_ms", "added_us", "expires_us", "remaining_ms"};
  std::string params;
  for (auto it = f.begin(); it != f.end(); ++it) {
    if (std::find(common.begin(), common.end(), it.key()) != common.end()) continue;
    params += (params.empty() ? "" : " ") + it.key() + "=" + text_of(it.value());
  }
  return {text_of(f.value("id", Json())), text_of(f.value("kind", Json())), f.value("servo", Json()).is_null() ? "bus" : text_of(f["servo"]),
          text_of(f.value("probability", Json())), f.value("remaining_ms", Json()).is_null() ? "until removed" : text_of(f["remaining_ms"]),
          params.empty() ? "-" : params};
}

void print_object(std::ostream& out, const Json& j, const std::string& indent = "") {
  std::vector<std::vector<std::string>> rows;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.value().is_object()) continue;
    rows.push_back({indent + it.key(), text_of(it.value())});
  }
  print_table(out, rows);
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!it.value().is_object()) continue;
    out << indent << it.key() << ":\n";
    print_object(out, it.value(), indent + "  ");
  }
}

std::string param_text(const bus::FaultParam& p) {
  std::string s = std::string(p.name) + " " + bus::fault_param_range_text(p);
  if (!p.unit.empty()) s += " " + std::string(p.unit);
  if (p.required) s += " required";
  else if (p.default_value) s += " default " + dump(p.integer ? Json(static_cast<long long>(*p.default_value)) : Json(*p.default_value));
  return s;
}

/// `ctl kinds`: every kind of the fault-kind table, then the fields every kind has.
void print_kinds(std::ostream& out) {
  std::vector<std::vector<std::string>> rows{{"KIND", "ACTS_ON", "PARAMETERS", "WHAT"}};
  for (const auto& k : bus::fault_kinds()) {
    std::string ps;
    for (const auto& p : k.params) ps += (ps.empty() ? "" : "; ") + param_text(p);
    if (k.servo == bus::FaultServo::Required) ps += (ps.empty() ? "" : "; ") + std::string("needs --servo");
    if (k.servo == bus::FaultServo::Forbidden) ps += (ps.empty() ? "" : "; ") + std::string("whole bus: no --servo");
    if (!k.per_event) ps += (ps.empty() ? "" : "; ") + std::string("steady: probability 1");
    rows.push_back({std::string(k.name), std::string(bus::acts_on_name(k.acts_on)), ps.empty() ? "-" : ps, std::string(k.doc)});
  }
  print_table(out, rows);
  out << "\nevery kind:";
  for (const auto& p : bus::common_fault_params()) out << "\n  " << param_text(p) << ": " << p.doc;
  out << '\n';
}

/// A --param k=v value: a number when it reads as one, else a string.
Json param_value(const std::string& text) {
  Json j = Json::parse(text, nullptr, false);
  if (!j.is_discarded() && j.is_number()) return j;
  return text;
}

std::string strip_url(std::string url) {
  if (url.rfind("http://", 0) == 0) url = url.substr(7);
  while (!url.empty() && url.back() == '/') url.pop_back();
  return url;
}

}  // namespace

HttpReply http_request(const std::string& url, const std::string& method, const std::string& path,
                       const std::string& body, std::uint32_t timeout_ms, const std::string& token) {
  std::string hostport = strip_url(url);
  if (hostport.find('/') != std::string::npos) throw std::runtime_error("control URL must be http://HOST:PORT, got '" + url + "'");
  io::HostPort hp;
  try {
    hp = io::parse_host_port(hostport);
  } catch (const io::HostPortError& e) {
    throw std::runtime_error("control URL '" + url + "': " + e.what());
  }
  const auto& [host, port] = hp;
  boost::asio::io_context io;
  tcp::resolver resolver(io);
  beast::tcp_stream stream(io);
  beast::error_code ec;
  auto results = resolver.resolve(host, std::to_string(port), ec);
  if (ec) throw std::runtime_error("cannot resolve " + host + ": " + ec.message());
  stream.expires_after(std::chrono::milliseconds(timeout_ms));
  stream.connect(results, ec);
  if (ec) throw std::runtime_error("cannot connect to " + url + ": " + ec.message());

  http::request<http::string_body> req{http::string_to_verb(method), path, 11};
  req.set(http::field::host, host);
  req.set(http::field::user_agent, "lss-emu-ctl");
  if (!token.empty()) req.set(http::field::authorization, "Bearer " + token);
  if (!body.empty()) {
    req.set(http::field::content_type, "application/json");
    req.body() = body;
  }
  req.prepare_payload();
  http::write(stream, req, ec);
  if (ec) throw std::runtime_error("sending to " + url + ": " + ec.message());
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(64 * 1024 * 1024);
  http::read(stream, buffer, parser, ec);
  if (ec) throw std::runtime_error("reading the answer of " + url + ": " + ec.message());
  stream.socket().shutdown(tcp::socket::shutdown_both, ec);
  return {parser.get().result_int(), parser.get().body()};
}

namespace {

/// How a reply is printed when --json is not given.
enum class Show { Servos, Servo, Faults, Fault, Object, Removed };

/// One call of the control API, and how to print its answer.
struct Request {
  std::string method = "GET";
  std::string path;
  std::string body;
  Show show = Show::Object;
};

/// Every option and argument of every subcommand (CLI11 writes into these).
struct Options {
  std::string url;
  std::string token_file;
  std::string bus;
  bool json_out = false;
  std::uint32_t timeout_ms = 5000;
  int servo_id = 0;
  std::string power_action;
  std::string mode_name;
  std::optional<int> supply_mv, ambient_dc;
  std::string kind;
  std::optional<int> fault_servo, duration_ms;
  std::optional<double> probability;
  std::vector<std::string> params;
  std::string fault_id;
  bool kinds_markdown = false;

  /// The path prefix of the chosen bus.
  std::string prefix() const { return bus.empty() ? "/v1" : "/v1/buses/" + bus; }
};

/// A bad option value found after parsing; run_ctl prints it and exits 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A subcommand that calls the daemon: its CLI11 node and the request it makes.
struct Command {
  CLI::App* app;
  Request (*request)(const Options&);
};

void add_global_options(CLI::App& app, Options& o) {
  app.add_option("--control,-c", o.url, "control URL, e.g. http://127.0.0.1:7070 (default: $LSS_EMU_CONTROL)");
  app.add_option("--token-file", o.token_file,
                 "the daemon's --control-token-file: sent as 'Authorization: Bearer ...' "
                 "(default: $LSS_EMU_CONTROL_TOKEN_FILE)");
  app.add_option("--bus", o.bus, "bus name when the daemon runs several (default: the first)");
  app.add_flag("--json", o.json_out, "print the API's JSON instead of a table");
  app.add_option("--timeout-ms", o.timeout_ms, "give up on the daemon after this long")->capture_default_str()->check(CLI::Range(1u, 600000u));
}

void add_servo_id(CLI::App* cmd, int& id) {
  cmd->add_option("ID", id, "servo ID")->required()->check(CLI::Range(0, int(bus::kMaxServoId)));
}

Request servos_request(const Options& o) { return {"GET", o.prefix() + "/servos", "", Show::Servos}; }
Request servo_request(const Options& o) { return {"GET", o.prefix() + "/servos/" + std::to_string(o.servo_id), "", Show::Servo}; }
Request power_request(const Options& o) {
  return {"POST", o.prefix() + "/servos/" + std::to_string(o.servo_id) + "/power", dump(Json{{"action", o.power_action}}), Show::Servo};
}
Request mode_request(const Options& o) {
  return {"POST", o.prefix() + "/servos/" + std::to_string(o.servo_id) + "/mode", dump(Json{{"mode", o.mode_name}}), Show::Servo};
}
Request env_request(const Options& o) {
  Request r{"GET", o.prefix() + "/environment", "", Show::Object};
  if (o.supply_mv || o.ambient_dc) {
    r.method = "PUT";
    Json j = Json::object();
    if (o.supply_mv) j["supply_mv"] = *o.supply_mv;
    if (o.ambient_dc) j["ambient_dc"] = *o.ambient_dc;
    r.body = dump(j);
  }
  return r;
}

/// `servos`, `servo`, `power`, `mode`, `env`.
void add_servo_commands(CLI::App& app, Options& o, std::vector<Command>& commands) {
  commands.push_back({app.add_subcommand("servos", "every servo's state"), servos_request});

  auto* servo = app.add_subcommand("servo", "one servo's full state (session and EEPROM too)");
  add_servo_id(servo, o.servo_id);
  commands.push_back({servo, servo_request});

  auto* power = app.add_subcommand("power", "power a servo off, on, or cycle it (boot silence, session lost)");
  power->add_option("ACTION", o.power_action, "off, on or cycle")->required()->check(CLI::IsMember({"off", "on", "cycle"}));
  add_servo_id(power, o.servo_id);
  commands.push_back({power, power_request});

  auto* mode = app.add_subcommand("mode", "store a servo's mode (the button menu): in force after a power cycle");
  mode->add_option("MODE", o.mode_name, "serial, rc_position or rc_wheel")
      ->required()
      ->check(CLI::IsMember({"serial", "rc_position", "rc_wheel"}));
  add_servo_id(mode, o.servo_id);
  commands.push_back({mode, mode_request});

  auto* env = app.add_subcommand("env", "show, or set, the supply voltage and ambient temperature");
  env->add_option("--supply-mv", o.supply_mv, "supply voltage, mV");
  env->add_option("--ambient-dc", o.ambient_dc, "ambient temperature, tenths of °C");
  commands.push_back({env, env_request});
}

Request fault_add_request(const Options& o) {
  Json j = {{"kind", o.kind}};
  if (o.fault_servo) j["servo"] = *o.fault_servo;
  if (o.probability) j["probability"] = *o.probability;
  if (o.duration_ms) j["duration_ms"] = *o.duration_ms;
  for (const auto& p : o.params) {
    auto eq = p.find('=');
    if (eq == std::string::npos || eq == 0) throw UsageError("--param wants k=v, got '" + p + "'");
    j[p.substr(0, eq)] = param_value(p.substr(eq + 1));
  }
  return {"POST", o.prefix() + "/faults", dump(j), Show::Fault};
}
Request fault_list_request(const Options& o) { return {"GET", o.prefix() + "/faults", "", Show::Faults}; }
Request fault_rm_request(const Options& o) { return {"DELETE", o.prefix() + "/faults/" + o.fault_id, "", Show::Removed}; }
Request fault_clear_request(const Options& o) { return {"DELETE", o.prefix() + "/faults", "", Show::Removed}; }

/// `fault add|list|rm|clear`.
void add_fault_commands(CLI::App& app, Options& o, std::vector<Command>& commands) {
  auto* fault = app.add_subcommand("fault", "add, list, remove faults");
  fault->require_subcommand(1);
  auto* add = fault->add_subcommand("add", "add a fault (kinds: lss-emu ctl kinds)");
  add->add_option("KIND", o.kind, "fault kind")->required();
  add->add_option("--servo", o.fault_servo, "target servo ID (default: the whole bus)");
  add->add_option("--probability", o.probability, "chance per reply/frame, 0..1 (default 1)");
  add->add_option("--duration-ms", o.duration_ms, "lifetime (default: until removed)");
  add->add_option("--param,-p", o.params, "a parameter of the kind, k=v (e.g. delay_ms=20)");
  commands.push_back({add, fault_add_request});
  commands.push_back({fault->add_subcommand("list", "active faults"), fault_list_request});
  auto* rm = fault->add_subcommand("rm", "remove one fault");
  rm->add_option("ID", o.fault_id, "fault id (f1, ...)")->required();
  commands.push_back({rm, fault_rm_request});
  commands.push_back({fault->add_subcommand("clear", "remove every fault"), fault_clear_request});
}

Request bus_request(const Options& o) { return {"GET", o.bus.empty() ? "/v1/bus" : "/v1/buses/" + o.bus, "", Show::Object}; }
Request health_request(const Options&) { return {"GET", "/v1/health", "", Show::Object}; }

/// `bus`, `health`.
void add_daemon_commands(CLI::App& app, std::vector<Command>& commands) {
  commands.push_back({app.add_subcommand("bus", "baud, wire counters, real-time figures"), bus_request});
  commands.push_back({app.add_subcommand("health", "is the daemon up"), health_request});
}

/// Prints an API answer as a table (or key/value lines).
void print_reply(std::ostream& out, Show show, const Json& j) {
  switch (show) {
    case Show::Servos: {
      std::vector<std::vector<std::string>> rows{servo_header()};
      for (const auto& s : j) rows.push_back(servo_row(s));
      print_table(out, rows);
      break;
    }
    case Show::Faults: {
      std::vector<std::vector<std::string>> rows{fault_header()};
      for (const auto& f : j) rows.push_back(fault_row(f));
      if (rows.size() == 1) out << "no active faults\n";
      else print_table(out, rows);
      break;
    }
    case Show::Fault:
      print_table(out, {fault_header(), fault_row(j)});
      break;
    case Show::Removed:
      out << "removed " << text_of(j.value("removed", Json())) << '\n';
      break;
    case Show::Servo:
    case Show::Object:
      print_object(out, j);
      break;
  }
}

/// Sends the request and prints the answer; returns the exit status.
int call_daemon(const Options& o, const Request& r) {
  std::string token;
  if (!o.token_file.empty()) {
    try {
      token = read_token_file(o.token_file, "--token-file");
    } catch (const std::exception& e) {
      std::cerr << "lss-emu ctl: " << e.what() << '\n';
      return 2;
    }
  }
  HttpReply reply;
  try {
    reply = http_request(o.url, r.method, r.path, r.body, o.timeout_ms, token);
  } catch (const std::exception& e) {
    std::cerr << "lss-emu ctl: " << e.what() << '\n';
    return 3;
  }
  Json j = Json::parse(reply.body, nullptr, false);
  if (reply.status >= 400 || j.is_discarded()) {
    std::string msg = (!j.is_discarded() && j.is_object() && j.contains("error")) ? text_of(j["error"]) : reply.body;
    if (reply.status == 401)
      msg += token.empty() ? " (the daemon wants its token: --token-file FILE or $LSS_EMU_CONTROL_TOKEN_FILE)"
                           : " (it refused the token of --token-file)";
    std::cerr << "lss-emu ctl: " << r.method << ' ' << r.path << ": HTTP " << reply.status << ": " << msg << '\n';
    return 1;
  }
  if (o.json_out) std::cout << j.dump(2, ' ', false, Json::error_handler_t::replace) << '\n';
  else print_reply(std::cout, r.show, j);
  return 0;
}

/// argv without the program name (and without a leading "ctl" word), reversed for CLI11.
std::vector<std::string> ctl_args(int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
  if (!args.empty() && args.front() == "ctl" && argc > 0 && std::string(argv[0]) != "ctl") args.erase(args.begin());
  std::reverse(args.begin(), args.end());  // CLI11 takes a reversed vector
  return args;
}

}  // namespace

int run_ctl(int argc, char** argv) {
  std::vector<std::string> args = ctl_args(argc, argv);
  CLI::App app{"lss-emu ctl: drive a running lss-emu through its control API", "lss-emu ctl"};
  app.require_subcommand(1);
  Options o;
  const char* env_url = std::getenv("LSS_EMU_CONTROL");
  o.url = env_url ? env_url : "";
  const char* env_token = std::getenv("LSS_EMU_CONTROL_TOKEN_FILE");
  o.token_file = env_token ? env_token : "";
  add_global_options(app, o);
  std::vector<Command> commands;
  add_servo_commands(app, o, commands);
  add_fault_commands(app, o, commands);
  add_daemon_commands(app, commands);
  auto* kinds = app.add_subcommand("kinds", "the fault kinds and their parameters, units and ranges (offline)");
  kinds->add_flag("--markdown", o.kinds_markdown, "print the Markdown table of README.md and docs/control-api.md");

  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::string what = e.what();  // one line, with ctl's prefix (CLI11's own exit() adds a second)
    std::replace(what.begin(), what.end(), '\n', ' ');
    std::cerr << "lss-emu ctl: error: " << what << " (see lss-emu ctl --help)\n";
    return 2;
  }
  if (kinds->parsed()) {
    if (o.kinds_markdown) std::cout << bus::fault_kinds_markdown();
    else print_kinds(std::cout);
    return 0;
  }
  if (o.url.empty()) {
    std::cerr << "lss-emu ctl: give --control URL (the \"control\" field of the daemon's READY line) or set LSS_EMU_CONTROL\n";
    return 2;
  }
  auto chosen = std::find_if(commands.begin(), commands.end(), [](const Command& c) { return c.app->parsed(); });
  if (chosen == commands.end()) return 2;
  try {
    return call_daemon(o, chosen->request(o));
  } catch (const UsageError& e) {
    std::cerr << "lss-emu ctl: " << e.what() << '\n';
    return 2;
  }
}

}  // namespace lss::control
