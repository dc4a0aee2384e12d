// The servo's walks over the parameter table (see parameter_binding.hpp).
#include "emulator/servo/parameter_binding.hpp"

#include <algorithm>

namespace lss::servo {

using protocol::DefaultFrom;
using protocol::kParams;

const std::string& key_of(std::size_t row) {
  static const auto keys = [] {
    std::array<std::string, protocol::kParamCount> k;
    for (std::size_t i = 0; i < kParams.size(); ++i) k[i] = std::string(kParams[i].key);
    return k;
  }();
  return keys[row];
}

EepromImage factory_image(const FactoryValues& factory) {
  EepromImage img;
  for (std::size_t i = 0; i < kParams.size(); ++i)
    if (kParams[i].stored && kParams[i].from != DefaultFrom::None) img[key_of(i)] = factory[i];
  return img;
}

EepromImage fix_up_eeprom(const EepromImage& stored, const FactoryValues& factory) {
  // One pass: the stored image, each absent row with a factory value added
  // where it sorts, each present value checked.
  EepromImage img = stored;
  for (std::size_t i = 0; i < kParams.size(); ++i) {
    const protocol::ParamSpec& p = kParams[i];
    if (!p.stored) continue;  // a session-only key in a stored image is kept like any unknown key
    const std::string& key = key_of(i);
    auto it = img.lower_bound(key);
    if (it == img.end() || it->first != key) {
      if (p.from != DefaultFrom::None) img.emplace_hint(it, key, factory[i]);
      continue;
    }
    if (protocol::param_value_ok(p, it->second)) continue;
    it->second = p.from == DefaultFrom::None ? std::clamp(it->second, p.min, p.max) : factory[i];
  }
  return img;
}

Session session_from_eeprom(const EepromImage& image) {
  Session s;
  for (std::size_t i = 0; i < kParams.size(); ++i) {
    if (!kParams[i].session) continue;
    if (!kParams[i].stored) {
      s[i] = kParams[i].factory_default;  // session only: back to its default
      continue;
    }
    auto it = image.find(key_of(i));
    s[i] = it == image.end() ? 0 : it->second;
  }
  return s;
}

void clear_session_only(Session& session) {
  for (std::size_t i = 0; i < kParams.size(); ++i)
    if (!kParams[i].stored) session[i] = kParams[i].factory_default;
}

std::map<std::string, std::int32_t> session_map(const Session& session) {
  std::map<std::string, std::int32_t> m;
  for (std::size_t i = 0; i < kParams.size(); ++i)
    if (kParams[i].session) m[key_of(i)] = session[i];
  return m;
}

}  // namespace lss::servo
