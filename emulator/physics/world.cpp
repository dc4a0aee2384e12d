// The world of a compiled MuJoCo model as plain data (world.hpp): bodies,
// geoms (a mesh as its bounding box) and body poses, for GET /v1/world.
#include <algorithm>
#include <cmath>
#include <limits>

#include "emulator/physics/physics.hpp"

namespace lss::physics {
namespace {

std::string name_of(const mjModel& m, mjtObj type, int id) {
  const char* n = mj_id2name(&m, type, id);
  return n ? n : "";
}

std::string geom_type_name(int type) {
  switch (type) {
    case mjGEOM_PLANE: return "plane";
    case mjGEOM_SPHERE: return "sphere";
    case mjGEOM_CAPSULE: return "capsule";
    case mjGEOM_ELLIPSOID: return "ellipsoid";
    case mjGEOM_CYLINDER: return "cylinder";
    case mjGEOM_MESH: return "mesh";
    default: return "box";  // box; a height field is drawn as its bounding box
  }
}

/// A mesh geom's bounding box in the geom's frame: half extents into g.size, its centre into g.pos.
void mesh_box(const mjModel& m, int mesh, WorldGeom& g) {
  const int first = m.mesh_vertadr[mesh], count = m.mesh_vertnum[mesh];
  if (count <= 0) return;
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = -lo[k];
  }
  for (int v = first; v < first + count; ++v)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], static_cast<double>(m.mesh_vert[3 * v + k]));
      hi[k] = std::max(hi[k], static_cast<double>(m.mesh_vert[3 * v + k]));
    }
  mjtNum centre[3], offset[3], quat[4];
  for (int k = 0; k < 3; ++k) {
    g.size[k] = (hi[k] - lo[k]) / 2;
    centre[k] = (hi[k] + lo[k]) / 2;
    quat[k + 1] = g.quat[k + 1];
  }
  quat[0] = g.quat[0];
  mju_rotVecQuat(offset, centre, quat);  // the mesh's vertices are in the geom's frame
  for (int k = 0; k < 3; ++k) g.pos[k] += offset[k];
}

}  // namespace

WorldGeometry describe_world(const mjModel& m) {
  WorldGeometry w;
  for (int b = 0; b < m.nbody; ++b) w.bodies.push_back({b, name_of(m, mjOBJ_BODY, b), m.body_parentid[b]});
  for (int i = 0; i < m.ngeom; ++i) {
    WorldGeom g;
    g.id = i;
    g.name = name_of(m, mjOBJ_GEOM, i);
    g.body = m.geom_bodyid[i];
    g.type = geom_type_name(m.geom_type[i]);
    for (int k = 0; k < 3; ++k) g.size[k] = m.geom_size[3 * i + k];
    for (int k = 0; k < 4; ++k) g.rgba[k] = m.geom_rgba[4 * i + k];
    // As MuJoCo draws it: a material's colour unless the geom sets its own (MuJoCo's default is 0.5 0.5 0.5 1).
    const int mat = m.geom_matid[i];
    if (mat >= 0 && g.rgba == std::array<double, 4>{0.5, 0.5, 0.5, 1.0})
      for (int k = 0; k < 4; ++k) g.rgba[k] = m.mat_rgba[4 * mat + k];
    for (int k = 0; k < 3; ++k) g.pos[k] = m.geom_pos[3 * i + k];
    for (int k = 0; k < 4; ++k) g.quat[k] = m.geom_quat[4 * i + k];
    if (m.geom_type[i] == mjGEOM_MESH && m.geom_dataid[i] >= 0) mesh_box(m, m.geom_dataid[i], g);
    w.geoms.push_back(std::move(g));
  }
  return w;
}

void read_body_poses(const mjModel& m, const mjData& d, BodyPoses& out) {
  out.t_us = std::llround(d.time * 1e6);
  out.poses.resize(static_cast<std::size_t>(m.nbody));
  for (int b = 0; b < m.nbody; ++b) {
    auto& p = out.poses[static_cast<std::size_t>(b)];
    for (int k = 0; k < 3; ++k) p[k] = d.xpos[3 * b + k];
    for (int k = 0; k < 4; ++k) p[3 + k] = d.xquat[4 * b + k];
  }
}

void MujocoPlant::body_poses(BodyPoses& out) const { read_body_poses(*m_, *d_, out); }

}  // namespace lss::physics
