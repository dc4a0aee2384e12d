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

#include <toml++/toml.h>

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

std::string action_names() { return "\"fault\", \"remove_fault\", \"clear_faults\", \"environment\" or \"power\""; }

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
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(std::string(origin) + ":" + std::to_string(e.source().begin.line) + ": invalid TOML: " +
                        std::string(e.description()));
  }

  Scenario sc;
  sc.origin_ = std::string(origin);
  for (auto&& [key, node] : root) {
    if (key.str() != "event")
      throw ScenarioError(sc.origin_ + ": unknown top-level key '" + escape_for_log(key.str()) +
                          "' (a scenario is a list of [[event]] tables)");
    (void)node;
  }
  const toml::node* events_node = root.get("event");
  if (events_node == nullptr) throw ScenarioError(sc.origin_ + ": no [[event]] entries");
  const toml::array* events = events_node->as_array();
  if (events == nullptr || !events->is_array_of_tables())
    throw ScenarioError(sc.origin_ + ": 'event' must be an array of tables ([[event]])");

  std::map<std::string, std::size_t> labels;  // label → index of the event that adds it
  for (std::size_t i = 0; i < events->size(); ++i) {
    const toml::table& t = *events->get(i)->as_table();
    Context ctx{sc.origin_, i + 1, t.source().begin.line};
    Json j = Json::object();
    for (auto&& [key, node] : t) j[std::string(key.str())] = to_json_value(node, key.str(), ctx);

    ScenarioEvent ev;
    ev.index = i + 1;
    ev.line = ctx.line;

    // When.
    bool has_s = j.contains("at_s"), has_ms = j.contains("at_ms");
    if (has_s == has_ms) ctx.fail("at_s", has_s ? "give at_s or at_ms, not both" : "is required (seconds from the start; or at_ms)");
    const std::string when = has_s ? "at_s" : "at_ms";
    if (!j[when].is_number()) ctx.fail(when, "must be a number");
    double at = j[when].get<double>();
    double at_s = has_s ? at : at / 1000.0;
    if (!std::isfinite(at_s) || at_s < 0 || at_s > kMaxAtS) ctx.fail(when, "must be between 0 and one week");
    ev.at_us = static_cast<TimeUs>(std::llround(at_s * 1e6));

    // How often: every_s/every_ms with times (occurrences in all, the first at at_s).
    const bool has_every_s = j.contains("every_s"), has_every_ms = j.contains("every_ms");
    TimeUs every_us = 0;
    std::int64_t times = 1;
    if (has_every_s && has_every_ms) ctx.fail("every_s", "give every_s or every_ms, not both");
    if (has_every_s || has_every_ms) {
      const std::string every = has_every_s ? "every_s" : "every_ms";
      if (!j[every].is_number()) ctx.fail(every, "must be a number");
      const double e_s = has_every_s ? j[every].get<double>() : j[every].get<double>() / 1000.0;
      if (!std::isfinite(e_s) || e_s < 0.001) ctx.fail(every, "must be at least 1 ms");
      if (e_s > kMaxAtS) ctx.fail(every, "must be at most one week");
      every_us = static_cast<TimeUs>(std::llround(e_s * 1e6));
      if (!j.contains("times")) ctx.fail("times", "is required with " + every + " (how many times in all)");
    }
    if (j.contains("times")) {
      if (every_us == 0) ctx.fail("every_s", "is required with times (seconds between; or every_ms)");
      if (!j["times"].is_number_integer() || j["times"].get<std::int64_t>() < 1 ||
          j["times"].get<std::int64_t>() > kMaxTimes)
        ctx.fail("times", "must be an integer from 1 to " + std::to_string(kMaxTimes));
      times = j["times"].get<std::int64_t>();
      const TimeUs last_us = ev.at_us + (times - 1) * every_us;
      if (static_cast<double>(last_us) > kMaxAtS * 1e6)
        ctx.fail("times", "the last time (" + std::to_string(last_us / 1'000'000) + " s) is beyond one week");
    }

    // Which bus.
    if (j.contains("bus")) {
      if (!j["bus"].is_string()) ctx.fail("bus", "must be a bus name");
      const auto& name = j["bus"].get_ref<const std::string&>();
      auto it = std::find_if(buses.begin(), buses.end(), [&](const ScenarioBusInfo& b) { return b.name == name; });
      if (it == buses.end()) ctx.fail("bus", "no bus named '" + escape_for_log(name) + "'");
      ev.bus = static_cast<std::size_t>(it - buses.begin());
    }
    const ScenarioBusInfo& bus = buses[ev.bus];
    auto check_servo = [&](std::uint8_t id) {
      if (std::find(bus.ids.begin(), bus.ids.end(), id) == bus.ids.end())
        ctx.fail("servo", "no servo with ID " + std::to_string(id) + " on bus '" + bus.name + "'");
    };

    // What.
    if (!j.contains("action")) ctx.fail("action", "is required: " + action_names());
    if (!j["action"].is_string()) ctx.fail("action", "must be " + action_names());
    const std::string action = j["action"].get<std::string>();
    auto only = [&](std::initializer_list<std::string_view> allowed) {
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (std::find(std::begin(kCommon), std::end(kCommon), it.key()) != std::end(kCommon)) continue;
        if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
          ctx.fail(it.key(), "unknown field for action '" + action + "'");
      }
    };

    try {
      if (action == "fault") {
        ev.action = Action::AddFault;
        ev.fault = parse_fault_spec(j, bus.baud, kFaultExtra);
        if (ev.fault.servo) check_servo(*ev.fault.servo);
        if (j.contains("name")) {
          if (!j["name"].is_string() || j["name"].get_ref<const std::string&>().empty()) ctx.fail("name", "must be a non-empty string");
          ev.name = j["name"].get<std::string>();
          if (times > 1)
            ctx.fail("name", "a repeated fault cannot be named (remove_fault removes one fault; give the fault a "
                             "duration_ms instead)");
          if (labels.count(ev.name)) ctx.fail("name", "'" + escape_for_log(ev.name) + "' already names event " + std::to_string(labels[ev.name]));
          labels[ev.name] = ev.index;
        }
      } else if (action == "remove_fault") {
        ev.action = Action::RemoveFault;
        only({"fault"});
        if (!j.contains("fault") || !j["fault"].is_string()) ctx.fail("fault", "is required: the name of an earlier fault event");
        ev.name = j["fault"].get<std::string>();
        auto it = labels.find(ev.name);
        if (it == labels.end()) ctx.fail("fault", "no earlier fault event is named '" + escape_for_log(ev.name) + "'");
      } else if (action == "clear_faults") {
        ev.action = Action::ClearFaults;
        only({});
      } else if (action == "environment") {
        ev.action = Action::Environment;
        ev.environment = parse_environment(j, kCommon);
      } else if (action == "power") {
        ev.action = Action::Power;
        only({"servo", "power"});
        if (!j.contains("servo") || !j["servo"].is_number_integer()) ctx.fail("servo", "is required: a servo ID");
        auto id = j["servo"].get<std::int64_t>();
        if (id < 0 || id > bus::kMaxServoId) ctx.fail("servo", bus::between_text(0, bus::kMaxServoId, true));
        ev.servo = static_cast<std::uint8_t>(id);
        check_servo(ev.servo);
        ev.power = parse_power_action(j, "power");
      } else {
        ctx.fail("action", "unknown action '" + escape_for_log(action) + "' (expected " + action_names() + ")");
      }
    } catch (const RequestError& e) {
      throw ScenarioError(ctx.where() + ": " + e.what());
    }
    if (sc.events_.size() + static_cast<std::size_t>(times) > kMaxEvents)
      ctx.fail("times", "the file would expand to more than " + std::to_string(kMaxEvents) + " events");
    for (std::int64_t k = 1; k < times; ++k) {
      ScenarioEvent again = ev;
      again.at_us = ev.at_us + k * every_us;
      sc.events_.push_back(std::move(again));
    }
    sc.events_.push_back(std::move(ev));
  }

  std::stable_sort(sc.events_.begin(), sc.events_.end(),
                   [](const ScenarioEvent& a, const ScenarioEvent& b) { return a.at_us < b.at_us; });
  // A removal must come after the fault it removes, in time.
  std::map<std::string, TimeUs> added_at;
  for (const auto& ev : sc.events_) {
    if (ev.action == Action::AddFault && !ev.name.empty()) added_at[ev.name] = ev.at_us;
    if (ev.action == Action::RemoveFault && !added_at.count(ev.name))
      throw ScenarioError(Context{sc.origin_, ev.index, ev.line}.where() + ": field 'fault': '" + escape_for_log(ev.name) +
                          "' is added later than it is removed");
  }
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
