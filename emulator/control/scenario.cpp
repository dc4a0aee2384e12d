// Scenario files: TOML → a validated, time-sorted list of control actions (see
// scenario.hpp and docs/control-api.md "Scenario files"). Fault entries use the
// very fields and checks of POST /v1/faults (the TOML table becomes JSON and
// goes through parse_fault_spec), so the API and the files cannot drift apart.
#include "emulator/control/scenario.hpp"

#include "emulator/io/asio.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "emulator/toml_text.hpp"

#include "emulator/control/actions.hpp"
#include "emulator/control/json.hpp"

namespace lss::control {
namespace {

using Action = ScenarioEvent::Action;

// Longest timeline accepted: a week, in seconds.
constexpr double kMaxAtS = 7.0 * 24 * 3600;

// Most times one event may repeat, and the most events a file may expand to.
constexpr std::int64_t kMaxTimes = 10'000;
constexpr std::size_t kMaxEvents = 100'000;

// Fields every event may have, whatever its action.
constexpr std::string_view kCommon[] = {"action", "at_s", "at_ms", "bus", "every_s", "every_ms", "times"};
constexpr std::string_view kPowerExtra[] = {"action", "at_s", "at_ms", "bus", "every_s", "every_ms", "times", "servo"};
constexpr std::string_view kFaultExtra[] = {"action", "at_s", "at_ms", "bus", "every_s", "every_ms", "times", "name"};

struct Context {
  std::string_view origin;
  std::size_t index;
  std::size_t line;
  std::string where() const {
    std::string s = std::string(origin) + ": event " + std::to_string(index);
    if (line > 0) s += " (line " + std::to_string(line) + ")";
    return s;
  }
  [[noreturn]] void fail(std::string_view field, const std::string& what) const {
    throw ScenarioError(where() + ": field '" + escape_for_log(field) + "': " + what);
  }
};

// A TOML value as JSON (scalars only: scenario entries are flat tables).
Json to_json_value(const toml::node& node, std::string_view key, const Context& ctx) {
  if (auto v = node.as_integer()) return v->get();
  if (auto v = node.as_floating_point()) return v->get();
  if (auto v = node.as_string()) return v->get();
  if (auto v = node.as_boolean()) return v->get();
  ctx.fail(key, "must be a number or a string, not a table, array or date");
}

// Labels of named fault events: label → index of the event that adds it.
using Labels = std::map<std::string, std::size_t>;

// How often an event runs: `times` occurrences in all, `every_us` apart, the first at at_us.
struct Repeat {
  TimeUs every_us = 0;
  std::int64_t times = 1;
};

// What an action's parser gets: the event as JSON and what it is checked against.
struct ActionInput {
  const Json& j;
  const std::string& action;
  const ScenarioBusInfo& bus;
  const Repeat& repeat;
  Labels& labels;
  const Context& ctx;
};

void check_servo(const ActionInput& in, std::uint8_t id) {
  if (std::find(in.bus.ids.begin(), in.bus.ids.end(), id) == in.bus.ids.end())
    in.ctx.fail("servo", "no servo with ID " + std::to_string(id) + " on bus '" + in.bus.name + "'");
}

// Fails on a field that is neither common to every event nor one of `allowed`.
void only(const ActionInput& in, std::initializer_list<std::string_view> allowed) {
  for (auto it = in.j.begin(); it != in.j.end(); ++it) {
    if (std::find(std::begin(kCommon), std::end(kCommon), it.key()) != std::end(kCommon)) continue;
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
      in.ctx.fail(it.key(), "unknown field for action '" + in.action + "'");
  }
}

void parse_fault_event(const ActionInput& in, ScenarioEvent& ev) {
  const Json& j = in.j;
  ev.action = Action::AddFault;
  ev.fault = parse_fault_spec(j, in.bus.baud, kFaultExtra);
  if (ev.fault.servo) check_servo(in, *ev.fault.servo);
  if (!j.contains("name")) return;
  if (!j["name"].is_string() || j["name"].get_ref<const std::string&>().empty()) in.ctx.fail("name", "must be a non-empty string");
  ev.name = j["name"].get<std::string>();
  if (in.repeat.times > 1)
    in.ctx.fail("name", "a repeated fault cannot be named (remove_fault removes one fault; give the fault a "
                        "duration_ms instead)");
  if (in.labels.count(ev.name))
    in.ctx.fail("name", "'" + escape_for_log(ev.name) + "' already names event " + std::to_string(in.labels[ev.name]));
  in.labels[ev.name] = ev.index;
}

void parse_remove_fault_event(const ActionInput& in, ScenarioEvent& ev) {
  ev.action = Action::RemoveFault;
  only(in, {"fault"});
  if (!in.j.contains("fault") || !in.j["fault"].is_string()) in.ctx.fail("fault", "is required: the name of an earlier fault event");
  ev.name = in.j["fault"].get<std::string>();
  if (!in.labels.count(ev.name)) in.ctx.fail("fault", "no earlier fault event is named '" + escape_for_log(ev.name) + "'");
}

void parse_clear_faults_event(const ActionInput& in, ScenarioEvent& ev) {
  ev.action = Action::ClearFaults;
  only(in, {});
}

void parse_environment_event(const ActionInput& in, ScenarioEvent& ev) {
  ev.action = Action::Environment;
  ev.environment = parse_environment(in.j, kCommon);
}

void parse_power_event(const ActionInput& in, ScenarioEvent& ev) {
  ev.action = Action::Power;
  only(in, {"servo", "power"});
  if (!in.j.contains("servo") || !in.j["servo"].is_number_integer()) in.ctx.fail("servo", "is required: a servo ID");
  auto id = in.j["servo"].get<std::int64_t>();
  if (id < 0 || id > bus::kMaxServoId) in.ctx.fail("servo", bus::between_text(0, bus::kMaxServoId, true));
  ev.servo = static_cast<std::uint8_t>(id);
  check_servo(in, ev.servo);
  ev.power = parse_power_action(in.j, "power", kPowerExtra);
}

// The actions a scenario event may take, by the name of its `action` field.
struct ActionKind {
  std::string_view name;
  void (*parse)(const ActionInput&, ScenarioEvent&);
};
constexpr ActionKind kActions[] = {
    {"fault", parse_fault_event},
    {"remove_fault", parse_remove_fault_event},
    {"clear_faults", parse_clear_faults_event},
    {"environment", parse_environment_event},
    {"power", parse_power_event},
};

// "\"fault\", ... or \"power\"": the action names, for error messages.
std::string action_names() {
  std::string s;
  const std::size_t n = std::size(kActions);
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) s += i + 1 == n ? " or " : ", ";
    s += "\"" + std::string(kActions[i].name) + "\"";
  }
  return s;
}

// at_s or at_ms, as microseconds from the start.
TimeUs parse_at(const Json& j, const Context& ctx) {
  bool has_s = j.contains("at_s"), has_ms = j.contains("at_ms");
  if (has_s == has_ms) ctx.fail("at_s", has_s ? "give at_s or at_ms, not both" : "is required (seconds from the start; or at_ms)");
  const std::string when = has_s ? "at_s" : "at_ms";
  if (!j[when].is_number()) ctx.fail(when, "must be a number");
  double at = j[when].get<double>();
  double at_s = has_s ? at : at / 1000.0;
  if (!std::isfinite(at_s) || at_s < 0 || at_s > kMaxAtS) ctx.fail(when, "must be between 0 and one week");
  return static_cast<TimeUs>(std::llround(at_s * 1e6));
}

// every_s/every_ms with times (occurrences in all, the first at at_us).
Repeat parse_repeat(const Json& j, TimeUs at_us, const Context& ctx) {
  const bool has_every_s = j.contains("every_s"), has_every_ms = j.contains("every_ms");
  Repeat r;
  if (has_every_s && has_every_ms) ctx.fail("every_s", "give every_s or every_ms, not both");
  if (has_every_s || has_every_ms) {
    const std::string every = has_every_s ? "every_s" : "every_ms";
    if (!j[every].is_number()) ctx.fail(every, "must be a number");
    const double e_s = has_every_s ? j[every].get<double>() : j[every].get<double>() / 1000.0;
    if (!std::isfinite(e_s) || e_s < 0.001) ctx.fail(every, "must be at least 1 ms");
    if (e_s > kMaxAtS) ctx.fail(every, "must be at most one week");
    r.every_us = static_cast<TimeUs>(std::llround(e_s * 1e6));
    if (!j.contains("times")) ctx.fail("times", "is required with " + every + " (how many times in all)");
  }
  if (j.contains("times")) {
    if (r.every_us == 0) ctx.fail("every_s", "is required with times (seconds between; or every_ms)");
    if (!j["times"].is_number_integer() || j["times"].get<std::int64_t>() < 1 || j["times"].get<std::int64_t>() > kMaxTimes)
      ctx.fail("times", "must be an integer from 1 to " + std::to_string(kMaxTimes));
    r.times = j["times"].get<std::int64_t>();
    const TimeUs last_us = at_us + (r.times - 1) * r.every_us;
    if (static_cast<double>(last_us) > kMaxAtS * 1e6)
      ctx.fail("times", "the last time (" + std::to_string(last_us / 1'000'000) + " s) is beyond one week");
  }
  return r;
}

// The index of the event's bus (0 without a `bus` field).
std::size_t parse_bus(const Json& j, std::span<const ScenarioBusInfo> buses, const Context& ctx) {
  if (!j.contains("bus")) return 0;
  if (!j["bus"].is_string()) ctx.fail("bus", "must be a bus name");
  const auto& name = j["bus"].get_ref<const std::string&>();
  auto it = std::find_if(buses.begin(), buses.end(), [&](const ScenarioBusInfo& b) { return b.name == name; });
  if (it == buses.end()) ctx.fail("bus", "no bus named '" + escape_for_log(name) + "'");
  return static_cast<std::size_t>(it - buses.begin());
}

// The `action` field and the fields of that action.
void parse_action(const Json& j, const ScenarioBusInfo& bus, const Repeat& repeat, Labels& labels, const Context& ctx,
                  ScenarioEvent& ev) {
  if (!j.contains("action")) ctx.fail("action", "is required: " + action_names());
  if (!j["action"].is_string()) ctx.fail("action", "must be " + action_names());
  const std::string action = j["action"].get<std::string>();
  const ActionInput in{j, action, bus, repeat, labels, ctx};
  try {
    for (const auto& kind : kActions)
      if (kind.name == action) return kind.parse(in, ev);
    ctx.fail("action", "unknown action '" + escape_for_log(action) + "' (expected " + action_names() + ")");
  } catch (const RequestError& e) {
    throw ScenarioError(ctx.where() + ": " + e.what());
  }
}

// One [[event]] table, validated; `labels` gains the name of a named fault.
std::pair<ScenarioEvent, Repeat> parse_event(const toml::table& t, std::size_t index, std::string_view origin,
                                             std::span<const ScenarioBusInfo> buses, Labels& labels) {
  Context ctx{origin, index, t.source().begin.line};
  Json j = Json::object();
  for (auto&& [key, node] : t) j[std::string(key.str())] = to_json_value(node, key.str(), ctx);
  ScenarioEvent ev;
  ev.index = index;
  ev.line = ctx.line;
  ev.at_us = parse_at(j, ctx);
  const Repeat repeat = parse_repeat(j, ev.at_us, ctx);
  ev.bus = parse_bus(j, buses, ctx);
  parse_action(j, buses[ev.bus], repeat, labels, ctx, ev);
  return {std::move(ev), repeat};
}

// The [[event]] array of a parsed file: the only top-level key allowed.
const toml::array& event_tables(const toml::table& root, const std::string& origin) {
  for (auto&& [key, node] : root) {
    if (key.str() != "event")
      throw ScenarioError(origin + ": unknown top-level key '" + escape_for_log(key.str()) +
                          "' (a scenario is a list of [[event]] tables)");
    (void)node;
  }
  const toml::node* events_node = root.get("event");
  if (events_node == nullptr) throw ScenarioError(origin + ": no [[event]] entries");
  const toml::array* events = events_node->as_array();
  if (events == nullptr || !events->is_array_of_tables())
    throw ScenarioError(origin + ": 'event' must be an array of tables ([[event]])");
  return *events;
}

// A removal must come after the fault it removes, in time (events sorted by time).
void check_removals_follow_adds(const std::vector<ScenarioEvent>& events, std::string_view origin) {
  std::map<std::string, TimeUs> added_at;
  for (const auto& ev : events) {
    if (ev.action == Action::AddFault && !ev.name.empty()) added_at[ev.name] = ev.at_us;
    if (ev.action == Action::RemoveFault && !added_at.count(ev.name))
      throw ScenarioError(Context{origin, ev.index, ev.line}.where() + ": field 'fault': '" + escape_for_log(ev.name) +
                          "' is added later than it is removed");
  }
}

}  // namespace

Scenario Scenario::load_file(const std::string& path, std::span<const ScenarioBusInfo> buses) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot read the scenario file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ScenarioError(path + ": cannot read the scenario file");
  return parse(text.str(), path, buses);
}

Scenario Scenario::parse(std::string_view text, std::string_view origin, std::span<const ScenarioBusInfo> buses) {
  if (buses.empty()) throw ScenarioError(std::string(origin) + ": no bus to run the scenario on");
  toml::table root;
  try {
    root = parse_toml(text, origin);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(std::string(origin) + ":" + std::to_string(e.source().begin.line) + ": invalid TOML: " +
                        escape_for_log(e.description(), 200));
  }

  Scenario sc;
  sc.origin_ = std::string(origin);
  const toml::array& events = event_tables(root, sc.origin_);
  Labels labels;
  for (std::size_t i = 0; i < events.size(); ++i) {
    auto [ev, repeat] = parse_event(*events.get(i)->as_table(), i + 1, sc.origin_, buses, labels);
    if (sc.events_.size() + static_cast<std::size_t>(repeat.times) > kMaxEvents)
      Context{sc.origin_, ev.index, ev.line}.fail("times", "the file would expand to more than " + std::to_string(kMaxEvents) + " events");
    for (std::int64_t k = 1; k < repeat.times; ++k) {
      ScenarioEvent again = ev;
      again.at_us = ev.at_us + k * repeat.every_us;
      sc.events_.push_back(std::move(again));
    }
    sc.events_.push_back(std::move(ev));
  }
  std::stable_sort(sc.events_.begin(), sc.events_.end(),
                   [](const ScenarioEvent& a, const ScenarioEvent& b) { return a.at_us < b.at_us; });
  check_removals_follow_adds(sc.events_, sc.origin_);
  return sc;
}

TimeUs Scenario::next_due_us() const {
  if (next_ >= events_.size()) return kNever;
  return start_us_ + events_[next_].at_us;
}

std::size_t Scenario::apply_due(TimeUs now_us, ControlTarget& bus) {
  ControlTarget* one[] = {&bus};
  return apply_due(now_us, one);
}

std::size_t Scenario::apply_due(TimeUs now_us, std::span<ControlTarget* const> buses) {
  std::size_t ran = 0;
  while (next_ < events_.size() && start_us_ + events_[next_].at_us <= now_us) {
    const ScenarioEvent& ev = events_[next_++];
    ++ran;
    const std::string source = "scenario event " + std::to_string(ev.index);
    if (ev.bus >= buses.size() || buses[ev.bus] == nullptr) {
      control_logger()->warn("{}: {}: bus {} is not running, skipped", origin_, source, ev.bus);
      continue;
    }
    ControlTarget& bus = *buses[ev.bus];
    try {
      switch (ev.action) {
        case Action::AddFault: {
          if (ev.fault.servo && !bus.slot_of(*ev.fault.servo)) {
            control_logger()->warn("{}: {}: no servo answers to ID {} now, fault skipped", origin_, source, int(*ev.fault.servo));
            break;
          }
          bus::ActiveFault f = add_fault_logged(bus, ev.fault, now_us, source);
          if (!ev.name.empty()) fault_ids_[ev.name] = {ev.bus, f.id};
          break;
        }
        case Action::RemoveFault: {
          auto it = fault_ids_.find(ev.name);
          if (it == fault_ids_.end() || !remove_fault_logged(*buses[it->second.first], it->second.second, now_us, source))
            control_logger()->info("{}: {}: fault '{}' is no longer active", origin_, source, ev.name);
          break;
        }
        case Action::ClearFaults:
          clear_faults_logged(bus, now_us, source);
          break;
        case Action::Environment:
          environment_logged(bus, ev.environment, now_us, source);
          break;
        case Action::Power: {
          auto slot = bus.slot_of(ev.servo);
          if (!slot) {
            control_logger()->warn("{}: {}: no servo answers to ID {} now, power skipped", origin_, source, int(ev.servo));
            break;
          }
          power_logged(bus, *slot, ev.power, now_us, source);
          break;
        }
      }
    } catch (const std::exception& e) {
      control_logger()->warn("{}: {} failed: {}", origin_, source, e.what());
    }
  }
  return ran;
}

// ---- ScenarioTimer ----------------------------------------------------------

struct ScenarioTimer::Impl : std::enable_shared_from_this<ScenarioTimer::Impl> {
  Impl(boost::asio::io_context& io, Scenario& s, std::vector<ControlTarget*> b, std::function<TimeUs()> now)
      : timer(io), scenario(s), buses(std::move(b)), now_us(std::move(now)) {}
  boost::asio::steady_timer timer;
  Scenario& scenario;
  std::vector<ControlTarget*> buses;
  std::function<TimeUs()> now_us;
  bool stopped = false;

  void arm() {
    if (stopped) return;
    TimeUs due = scenario.next_due_us();
    if (due == kNever) return;
    TimeUs wait = std::max<TimeUs>(0, due - now_us());
    timer.expires_after(std::chrono::microseconds(wait));
    timer.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
      if (ec || self->stopped) return;
      TimeUs now = self->now_us();
      if (self->scenario.next_due_us() <= now) {
        for (auto* b : self->buses)
          if (b) now = std::max(now, b->sync_now_us());
        self->scenario.apply_due(now, self->buses);
      }
      self->arm();
    });
  }
};

ScenarioTimer::ScenarioTimer(boost::asio::io_context& io, Scenario& scenario, std::vector<ControlTarget*> buses,
                             std::function<TimeUs()> now_us)
    : impl_(std::make_shared<Impl>(io, scenario, std::move(buses), std::move(now_us))) {}

ScenarioTimer::~ScenarioTimer() { stop(); }

void ScenarioTimer::start() { impl_->arm(); }

void ScenarioTimer::stop() {
  impl_->stopped = true;
  impl_->timer.cancel();
}

}  // namespace lss::control
