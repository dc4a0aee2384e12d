// GET /v1/fault-kinds and GET /v1/schema (see schema_json.hpp).
#include "emulator/control/schema_json.hpp"

#include "emulator/bus/faults.hpp"
#include "protocol/parameter_table.hpp"
#include "protocol/vocabulary.hpp"

namespace lss::control {
namespace {

std::string_view servo_rule_name(bus::FaultServo s) {
  switch (s) {
    case bus::FaultServo::Optional: return "optional";
    case bus::FaultServo::Required: return "required";
    case bus::FaultServo::Forbidden: return "forbidden";
  }
  return "optional";
}

Json number(const bus::FaultParam& p, double v) { return p.integer ? Json(static_cast<long long>(v)) : Json(v); }

Json param_json(const bus::FaultParam& p, std::uint32_t bus_baud) {
  const bus::FaultLimits lim = bus::fault_param_limits(p, bus_baud);
  return Json{{"name", p.name},
              {"type", p.integer ? "integer" : "number"},
              {"unit", p.unit},
              {"min", number(p, lim.min)},
              {"max", number(p, lim.max)},
              {"default", p.default_value ? number(p, *p.default_value) : Json(nullptr)},
              {"required", p.required},
              {"doc", p.doc}};
}

template <std::size_t N>
Json named(const std::array<protocol::NamedCode, N>& rows) {
  Json j = Json::array();
  for (const auto& r : rows) j.push_back({{"code", r.code}, {"name", r.name}});
  return j;
}

}  // namespace

Json fault_kinds_json(std::uint32_t bus_baud) {
  Json kinds = Json::array();
  for (const bus::FaultKindInfo& k : bus::fault_kinds()) {
    Json params = Json::array();
    for (const bus::FaultParam& p : k.params) params.push_back(param_json(p, bus_baud));
    kinds.push_back({{"kind", k.name},
                     {"acts_on", bus::acts_on_name(k.acts_on)},
                     {"servo", servo_rule_name(k.servo)},
                     {"per_event", k.per_event},
                     {"doc", k.doc},
                     {"params", std::move(params)}});
  }
  return kinds;
}

Json schema_json() {
  Json leds = Json::array();
  for (const auto& c : protocol::kLedColors) leds.push_back({{"code", c.code}, {"name", c.name}, {"rgb", c.rgb}});
  Json params = Json::array();
  for (const protocol::ParamSpec& p : protocol::kParams) {
    std::string letters;
    for (std::string_view l : {p.action, p.config, p.query})
      if (!l.empty()) letters += (letters.empty() ? "" : " ") + std::string(l);
    params.push_back({{"key", p.key},
                      {"letters", letters},
                      {"action", p.action},
                      {"config", p.config},
                      {"query", p.query},
                      {"min", p.min},
                      {"max", p.max},
                      {"unit", p.units},
                      {"doc", p.summary},
                      {"session", p.session},
                      {"eeprom", p.stored}});
  }
  return Json{{"statuses", named(protocol::kStatusNames)},
              {"safe_mode_reasons", named(protocol::kSafeModeReasons)},
              {"led_colors", std::move(leds)},
              {"parameters", std::move(params)},
              {"modes", Json::array({servo_mode_name(0), servo_mode_name(1), servo_mode_name(2)})}};
}

}  // namespace lss::control
