// What a bus's world looks like from outside (GET /v1/world): its bodies and
// geoms, fixed when the model is compiled, and every body's pose after a step.
// Plain data without MuJoCo types, so the plant interface and the control plane
// can carry it; physics.cpp fills it from the mjModel/mjData.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "emulator/time.hpp"

namespace lss::physics {

/// One body of the world (id 0 is MuJoCo's world body).
struct WorldBody {
  int id = 0;
  std::string name;  ///< "" when the MJCF gave none
  int parent = 0;    ///< id of the parent body (the world's parent is itself)
};

/// One geom, relative to its body.
struct WorldGeom {
  int id = 0;
  std::string name;
  int body = 0;
  std::string type;                     ///< plane, box, sphere, capsule, cylinder, ellipsoid, mesh
  std::array<double, 3> size{};         ///< MuJoCo's geom_size; mesh: half extents of its bounding box
  std::array<double, 4> rgba{};         ///< colour, 0..1
  std::array<double, 3> pos{};          ///< in its body's frame (mesh: the bounding box's centre)
  std::array<double, 4> quat{1, 0, 0, 0};  ///< w x y z, in its body's frame
};

/// The static geometry of a world.
struct WorldGeometry {
  std::vector<WorldBody> bodies;
  std::vector<WorldGeom> geoms;
};

/// Every body's pose at one time: x y z (m) and qw qx qy qz, world frame, by body id.
struct BodyPoses {
  TimeUs t_us = 0;
  std::vector<std::array<double, 7>> poses;
};

}  // namespace lss::physics
