// The world's JSON (see world_json.hpp).
#include "emulator/control/world_json.hpp"

#include <cmath>

namespace lss::control {
namespace {

/// Rounded to 1e-6: nlohmann prints the shortest text that reads back, so 0.1 stays "0.1".
double r6(double v) { return std::isfinite(v) ? std::round(v * 1e6) / 1e6 : 0.0; }

template <std::size_t N>
Json vec(const std::array<double, N>& a, std::size_t from = 0, std::size_t count = N) {
  Json j = Json::array();
  for (std::size_t k = from; k < from + count; ++k) j.push_back(r6(a[k]));
  return j;
}

}  // namespace

Json to_json(const physics::BodyPoses& p) {
  Json poses = Json::array();
  for (const auto& pose : p.poses) poses.push_back(vec(pose));
  return Json{{"t_us", p.t_us}, {"poses", std::move(poses)}};
}

Json world_json(const ControlTarget& bus, TimeUs now_us) {
  const physics::WorldGeometry* w = bus.world();
  if (w == nullptr)
    return Json{{"physics", "kinematic"}, {"t_us", now_us}, {"bodies", Json::array()}, {"geoms", Json::array()}};
  const physics::BodyPoses p = bus.body_poses();
  Json bodies = Json::array();
  for (const auto& b : w->bodies) {
    Json body = {{"id", b.id}, {"name", b.name}, {"parent", b.parent}};
    if (static_cast<std::size_t>(b.id) < p.poses.size()) {
      const auto& pose = p.poses[static_cast<std::size_t>(b.id)];
      body["pos"] = vec(pose, 0, 3);
      body["quat"] = vec(pose, 3, 4);
    }
    bodies.push_back(std::move(body));
  }
  Json geoms = Json::array();
  for (const auto& g : w->geoms)
    geoms.push_back({{"id", g.id}, {"name", g.name}, {"body", g.body}, {"type", g.type}, {"size", vec(g.size)},
                     {"rgba", vec(g.rgba)}, {"pos", vec(g.pos)}, {"quat", vec(g.quat)}});
  return Json{{"physics", "mujoco"}, {"t_us", p.t_us}, {"bodies", std::move(bodies)}, {"geoms", std::move(geoms)}};
}

Json poses_json(const ControlTarget& bus, TimeUs now_us) {
  if (bus.world() == nullptr) return Json{{"t_us", now_us}, {"poses", Json::array()}};
  return to_json(bus.body_poses());
}

}  // namespace lss::control
