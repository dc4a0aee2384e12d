// Options <-> JSON for the record header (see record_options.hpp): the values'
// conversions (enums, the horn load, a servo entry), then the walk over the
// options table that writes and reads each recorded option's field.
#include "emulator/observe/record_options.hpp"

#include <type_traits>
#include <variant>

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

}  // namespace lss::daemon

namespace lss::observe {

namespace {

// The header member holding the buses (structure, not an option).
constexpr const char* kBuses = "buses";

// Calls f(member) for each recorded option whose field is a member of Owner
// (daemon::Options or daemon::BusOptions), with the header's name.
template <class Owner, class F>
void for_each_recorded(F&& f) {
  for (const daemon::OptionKey& k : daemon::option_keys()) {
    if (k.record.name.empty()) continue;
    std::visit(
        [&](auto member) {
          if constexpr (std::is_same_v<daemon::field_owner_t<decltype(member)>, Owner>) f(k.record.name, member);
        },
        k.record.field);
  }
}

template <class Owner>
nlohmann::json write_fields(const Owner& o) {
  nlohmann::json j = nlohmann::json::object();
  for_each_recorded<Owner>([&](std::string_view name, auto member) { j[std::string(name)] = o.*member; });
  return j;
}

template <class Owner>
void read_fields(const nlohmann::json& j, Owner& o) {
  for_each_recorded<Owner>([&](std::string_view name, auto member) {
    if (auto it = j.find(std::string(name)); it != j.end()) it->get_to(o.*member);
  });
}

}  // namespace

nlohmann::json options_to_json(const daemon::Options& opts) {
  nlohmann::json j = write_fields(opts);
  nlohmann::json& buses = j[kBuses] = nlohmann::json::array();
  for (const daemon::BusOptions& b : opts.buses) buses.push_back(write_fields(b));
  return j;
}

daemon::Options options_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw nlohmann::json::type_error::create(302, "the options are not an object", &j);
  daemon::Options o;
  read_fields(j, o);
  if (auto it = j.find(kBuses); it != j.end()) {
    o.buses.clear();
    for (const nlohmann::json& bj : it->get_ref<const nlohmann::json::array_t&>()) {
      if (!bj.is_object()) throw nlohmann::json::type_error::create(302, "a bus's options are not an object", &bj);
      daemon::BusOptions b;
      read_fields(bj, b);
      o.buses.push_back(std::move(b));
    }
  }
  return o;
}

}  // namespace lss::observe
