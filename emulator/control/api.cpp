// Routing and handlers of the control API (see api.hpp, docs/control-api.md).
#include "emulator/control/api.hpp"

#include <charconv>
#include <exception>

#include "emulator/control/actions.hpp"
#include "emulator/control/query.hpp"
#include "emulator/control/schema_json.hpp"
#include "emulator/control/world_json.hpp"

namespace lss::control {
namespace {

ApiResponse error(unsigned status, const std::string& message) { return {status, Json{{"error", message}}, {}}; }

ApiResponse not_allowed(std::string allow) {
  ApiResponse r = error(405, "method not allowed (allowed: " + allow + ")");
  r.allow = std::move(allow);
  return r;
}

std::vector<std::string_view> split_path(std::string_view path) {
  std::vector<std::string_view> parts;
  while (!path.empty()) {
    auto slash = path.find('/');
    std::string_view part = path.substr(0, slash);
    if (!part.empty()) parts.push_back(part);
    if (slash == std::string_view::npos) break;
    path.remove_prefix(slash + 1);
  }
  return parts;
}

std::optional<std::uint8_t> parse_servo_id(std::string_view s) {
  unsigned v = 0;
  if (s.empty() || s.size() > 3) return std::nullopt;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size() || v > bus::kMaxServoId) return std::nullopt;
  return static_cast<std::uint8_t>(v);
}

}  // namespace

Api::Api(std::vector<ControlTarget*> targets, std::string version) : targets_(std::move(targets)), version_(std::move(version)) {}

ApiResponse Api::handle(std::string_view method, std::string_view target, std::string_view body) {
  try {
    auto q = target.find_first_of("?#");
    target_ = target;
    return route(method, target.substr(0, q), body);
  } catch (const RequestError& e) {
    return error(400, e.what());
  } catch (const TargetError& e) {
    return error(400, e.what());
  } catch (const std::exception& e) {
    control_logger()->error("internal error handling {} {}: {}", escape_for_log(method), escape_for_log(target), e.what());
    return error(500, std::string("internal error: ") + e.what());
  }
}

ApiResponse Api::route(std::string_view method, std::string_view path, std::string_view body) {
  auto parts = split_path(path);
  if (parts.empty() || parts[0] != "v1") return error(404, "no such endpoint (the API lives under /v1/)");
  if (targets_.empty()) return error(503, "no bus");
  if (parts.size() == 1) return error(404, "no such endpoint (try GET /v1/health)");

  if (parts[1] == "health" && parts.size() == 2) {
    if (method != "GET") return not_allowed("GET");
    Json buses = Json::array();
    for (auto* t : targets_) buses.push_back(t->name());
    return {200, Json{{"status", "ok"}, {"version", version_}, {"buses", buses}, {"now_us", targets_[0]->sync_now_us()}}, {}};
  }
  if (parts[1] == "buses") {
    if (parts.size() == 2) {
      if (method != "GET") return not_allowed("GET");
      Json list = Json::array();
      for (auto* t : targets_) {
        t->sync_now_us();
        list.push_back(bus_json(*t));
      }
      return {200, list, {}};
    }
    ControlTarget* bus = nullptr;
    for (auto* t : targets_)
      if (t->name() == parts[2]) bus = t;
    if (bus == nullptr) return error(404, "no bus named '" + escape_for_log(parts[2]) + "'");
    if (parts.size() == 3) {
      if (method != "GET") return not_allowed("GET");
      bus->sync_now_us();
      return {200, bus_json(*bus), {}};
    }
    return route_bus(*bus, method, parts, 3, body);
  }
  return route_bus(*targets_[0], method, parts, 1, body);
}

ApiResponse Api::route_bus(ControlTarget& bus, std::string_view method, const std::vector<std::string_view>& parts,
                           std::size_t first, std::string_view body) {
  const std::size_t n = parts.size() - first;
  const std::string_view what = parts[first];

  if (what == "bus" && n == 1) {
    if (method != "GET") return not_allowed("GET");
    bus.sync_now_us();
    return {200, bus_json(bus), {}};
  }

  if (what == "servos") {
    if (n == 1) {
      if (method != "GET") return not_allowed("GET");
      bus.sync_now_us();
      Json list = Json::array();
      if (query_param(target_, "brief").value_or("0") != "0") {
        for (const auto& s : bus.servos_brief()) list.push_back(to_json(s, true));
      } else {
        for (const auto& s : bus.servos()) list.push_back(to_json(s));
      }
      return {200, list, {}};
    }
    auto id = parse_servo_id(parts[first + 1]);
    if (!id) return error(404, "no servo '" + escape_for_log(parts[first + 1]) + "' (IDs are 0-" + std::to_string(bus::kMaxServoId) + ")");
    if (n == 2) {
      if (method != "GET") return not_allowed("GET");
      bus.sync_now_us();
      auto slot = bus.slot_of(*id);
      if (!slot) return error(404, "no servo with ID " + std::to_string(*id) + " on bus '" + bus.name() + "'");
      return {200, to_json(bus.servo(*slot)), {}};
    }
    if (n == 3 && parts[first + 2] == "power") {
      if (method != "POST") return not_allowed("POST");
      PowerAction action = parse_power_action(parse_body(body));
      TimeUs now = bus.sync_now_us();
      auto slot = bus.slot_of(*id);
      if (!slot) return error(404, "no servo with ID " + std::to_string(*id) + " on bus '" + bus.name() + "'");
      power_logged(bus, *slot, action, now, "api");
      return {200, to_json(bus.servo(*slot)), {}};
    }
    if (n == 3 && parts[first + 2] == "mode") {
      if (method != "POST") return not_allowed("POST");
      const std::int32_t mode = parse_servo_mode(parse_body(body));
      TimeUs now = bus.sync_now_us();
      auto slot = bus.slot_of(*id);
      if (!slot) return error(404, "no servo with ID " + std::to_string(*id) + " on bus '" + bus.name() + "'");
      set_stored_mode_logged(bus, *slot, mode, now, "api");
      return {200, to_json(bus.servo(*slot)), {}};
    }
    return error(404, "no such endpoint");
  }

  if (what == "console" && n == 1) {
    if (method != "POST") return not_allowed("POST");
    const std::string line = parse_console_line(parse_body(body));
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(line.data());
    bus.host_write(std::span<const std::uint8_t>(bytes, line.size()), bus.sync_now_us());
    control_logger()->info("[{}] console: {} byte(s) onto the host line: {}", bus.name(), line.size(), escape_for_log(line));
    return {200, Json{{"bytes", line.size()}}, {}};
  }

  if (what == "fault-kinds" && n == 1) {
    if (method != "GET") return not_allowed("GET");
    return {200, fault_kinds_json(bus.baud()), {}};
  }

  if (what == "schema" && n == 1) {
    if (method != "GET") return not_allowed("GET");
    return {200, schema_json(), {}};
  }

  if (what == "world" && (n == 1 || (n == 2 && parts[first + 1] == "poses"))) {
    if (method != "GET") return not_allowed("GET");
    const TimeUs now = bus.sync_now_us();
    return {200, n == 1 ? world_json(bus, now) : poses_json(bus, now), {}};
  }

  if (what == "environment" && n == 1) {
    if (method == "GET") return {200, to_json(bus.environment()), {}};
    if (method != "PUT" && method != "PATCH") return not_allowed("GET, PUT");
    EnvironmentChange change = parse_environment(parse_body(body));
    environment_logged(bus, change, bus.sync_now_us(), "api");
    return {200, to_json(bus.environment()), {}};
  }

  if (what == "faults") {
    if (n == 1) {
      if (method == "GET") {
        TimeUs now = bus.sync_now_us();
        Json list = Json::array();
        for (const auto& f : bus.faults()) list.push_back(to_json(f, now));
        return {200, list, {}};
      }
      if (method == "POST") {
        bus::FaultSpec spec = parse_fault_spec(parse_body(body), bus.baud());
        TimeUs now = bus.sync_now_us();
        if (spec.servo && !bus.slot_of(*spec.servo))
          return error(404, "field 'servo': no servo with ID " + std::to_string(*spec.servo) + " on bus '" + bus.name() + "'");
        bus::ActiveFault f = add_fault_logged(bus, spec, now, "api");
        return {201, to_json(f, now), {}};
      }
      if (method == "DELETE") {
        std::size_t removed = clear_faults_logged(bus, bus.sync_now_us(), "api");
        return {200, Json{{"removed", removed}}, {}};
      }
      return not_allowed("GET, POST, DELETE");
    }
    if (n == 2) {
      std::string fid(parts[first + 1]);
      TimeUs now = bus.sync_now_us();
      if (method == "GET") {
        for (const auto& f : bus.faults())
          if (f.id == fid) return {200, to_json(f, now), {}};
        return error(404, "no active fault '" + escape_for_log(fid) + "'");
      }
      if (method == "DELETE") {
        if (!remove_fault_logged(bus, fid, now, "api")) return error(404, "no active fault '" + escape_for_log(fid) + "'");
        return {200, Json{{"removed", fid}}, {}};
      }
      return not_allowed("GET, DELETE");
    }
    return error(404, "no such endpoint");
  }

  return error(404, "no such endpoint");
}

}  // namespace lss::control
