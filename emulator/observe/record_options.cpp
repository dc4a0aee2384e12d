// Options <-> JSON for the record header (see record_options.hpp): the values'
// conversions (enums; a horn load and a servo entry from their key tables),
// then the walk over the options table that writes and reads each recorded
// option's field.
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

// A horn load and a servo entry: each key of their tables (load_keys(),
// servo_keys()) under its name; an optional field that is empty is null.
namespace {

template <class T>
nlohmann::json value_json(const T& v) {
  return v;
}
template <class T>
nlohmann::json value_json(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}
template <class T>
void value_from_json(const nlohmann::json& j, T& v) {
  j.get_to(v);
}
template <class T>
void value_from_json(const nlohmann::json& j, std::optional<T>& v) {
  if (j.is_null())
    v.reset();
  else
    v = j.get<T>();
}

template <class Owner, class Keys>
void keys_to_json(nlohmann::json& j, const Owner& o, const Keys& keys) {
  j = nlohmann::json::object();
  for (const auto& k : keys) std::visit([&](auto member) { j[std::string(k.key)] = value_json(o.*member); }, k.field);
}

template <class Owner, class Keys>
void keys_from_json(const nlohmann::json& j, Owner& o, const Keys& keys) {
  if (!j.is_object()) throw nlohmann::json::type_error::create(302, "expected an object", &j);
  for (const auto& k : keys)
    if (auto it = j.find(std::string(k.key)); it != j.end())
      std::visit([&](auto member) { value_from_json(*it, o.*member); }, k.field);
}

}  // namespace

void to_json(nlohmann::json& j, const LoadOptions& l) { keys_to_json(j, l, load_keys()); }
void from_json(const nlohmann::json& j, LoadOptions& l) { keys_from_json(j, l, load_keys()); }
void to_json(nlohmann::json& j, const ServoOptions& s) { keys_to_json(j, s, servo_keys()); }
void from_json(const nlohmann::json& j, ServoOptions& s) { keys_from_json(j, s, servo_keys()); }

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
