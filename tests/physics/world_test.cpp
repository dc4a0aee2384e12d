// The world as GET /v1/world reports it, from inline MJCF: bodies with names
// and parents, every geom type with its size, colour (own or material) and
// pose in its body, a mesh as its bounding box, and body poses that follow a
// joint as it turns; the same through a ThreadedPlant; the generated model too.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "emulator/physics/physics.hpp"
#include "emulator/physics/threaded_plant.hpp"
#include "tests/physics/test_support.hpp"

namespace lss::physics {
namespace {

const char* kWorld = R"(<mujoco>
  <asset>
    <material name="red" rgba="1 0 0 1"/>
    <mesh name="wedge" vertex="0 0 0  0.2 0 0  0 0.1 0  0 0 0.4"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="1 2 0.1" rgba="0.2 0.3 0.4 1"/>
    <body name="base" pos="0 0 0.5">
      <joint name="lss_1" type="hinge" axis="0 0 1"/>
      <geom name="cube" type="box" size="0.1 0.2 0.3" material="red" mass="1"/>
      <body name="arm" pos="0.5 0 0">
        <geom name="ball" type="sphere" size="0.05" pos="0.1 0 0" mass="0.1"/>
        <geom name="rod" type="capsule" size="0.01 0.2" mass="0.1"/>
        <geom name="can" type="cylinder" size="0.02 0.03" mass="0.1"/>
        <geom name="egg" type="ellipsoid" size="0.01 0.02 0.03" mass="0.1"/>
        <geom name="wedge" type="mesh" mesh="wedge" mass="0.1"/>
      </body>
    </body>
  </worldbody>
</mujoco>)";

PlantConfig config() {
  PlantConfig c;
  c.mjcf_text = kWorld;
  PlantJoint j;
  j.servo_id = 1;
  c.joints.push_back(j);
  return c;
}

const WorldGeom& geom(const WorldGeometry& w, const std::string& name) {
  for (const auto& g : w.geoms)
    if (g.name == name) return g;
  ADD_FAILURE() << "no geom " << name;
  return w.geoms.front();
}

TEST(World, BodiesAndGeomsAsTheModelDescribesThem) {
  test::WarningGuard guard;
  MujocoPlant plant(config());
  const WorldGeometry* w = plant.world();
  ASSERT_NE(w, nullptr);
  ASSERT_EQ(w->bodies.size(), 3u);
  EXPECT_EQ(w->bodies[0].name, "world");
  EXPECT_EQ(w->bodies[1].name, "base");
  EXPECT_EQ(w->bodies[1].parent, 0);
  EXPECT_EQ(w->bodies[2].name, "arm");
  EXPECT_EQ(w->bodies[2].parent, 1);

  const WorldGeom& floor = geom(*w, "floor");
  EXPECT_EQ(floor.type, "plane");
  EXPECT_EQ(floor.body, 0);
  EXPECT_DOUBLE_EQ(floor.size[1], 2.0);
  EXPECT_FLOAT_EQ(static_cast<float>(floor.rgba[2]), 0.4f);
  const WorldGeom& cube = geom(*w, "cube");
  EXPECT_EQ(cube.type, "box");
  EXPECT_EQ(cube.body, 1);
  EXPECT_DOUBLE_EQ(cube.size[2], 0.3);
  EXPECT_EQ(cube.rgba, (std::array<double, 4>{1, 0, 0, 1}));  // the material's colour
  EXPECT_EQ(geom(*w, "ball").type, "sphere");
  EXPECT_DOUBLE_EQ(geom(*w, "ball").pos[0], 0.1);
  EXPECT_EQ(geom(*w, "rod").type, "capsule");
  EXPECT_DOUBLE_EQ(geom(*w, "rod").size[1], 0.2);
  EXPECT_EQ(geom(*w, "can").type, "cylinder");
  EXPECT_EQ(geom(*w, "egg").type, "ellipsoid");
  // The mesh: a box in the geom's frame (MuJoCo moves a mesh to its centroid and principal axes)
  // that holds every vertex given in the MJCF, each face touched by one.
  const WorldGeom& wedge = geom(*w, "wedge");
  EXPECT_EQ(wedge.type, "mesh");
  const double verts[4][3] = {{0, 0, 0}, {0.2, 0, 0}, {0, 0.1, 0}, {0, 0, 0.4}};
  double reach[3] = {0, 0, 0};
  for (const auto& v : verts) {
    // u = conj(q) * (v - pos) * q: the vertex in the box's frame.
    const double d[3] = {v[0] - wedge.pos[0], v[1] - wedge.pos[1], v[2] - wedge.pos[2]};
    const double qw = wedge.quat[0], qx = -wedge.quat[1], qy = -wedge.quat[2], qz = -wedge.quat[3];
    const double tx = 2 * (qy * d[2] - qz * d[1]), ty = 2 * (qz * d[0] - qx * d[2]), tz = 2 * (qx * d[1] - qy * d[0]);
    const double u[3] = {d[0] + qw * tx + (qy * tz - qz * ty), d[1] + qw * ty + (qz * tx - qx * tz),
                         d[2] + qw * tz + (qx * ty - qy * tx)};
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(std::abs(u[k]), wedge.size[k] + 1e-6) << "vertex outside the box on axis " << k;
      reach[k] = std::max(reach[k], std::abs(u[k]));
    }
  }
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(reach[k], wedge.size[k], 1e-6) << "the box is not tight on axis " << k;
}

TEST(World, PosesFollowTheJoint) {
  test::WarningGuard guard;
  MujocoPlant plant(config());
  BodyPoses p;
  plant.body_poses(p);
  ASSERT_EQ(p.poses.size(), 3u);
  EXPECT_EQ(p.t_us, 0);
  EXPECT_DOUBLE_EQ(p.poses[1][2], 0.5);  // base at z 0.5
  EXPECT_NEAR(p.poses[2][0], 0.5, 1e-9);  // the arm 0.5 m along x
  EXPECT_NEAR(p.poses[2][1], 0.0, 1e-9);
  plant.set_position_rad(0, M_PI / 2);  // a quarter turn about z: the arm goes to +y
  plant.step();
  plant.step();
  plant.body_poses(p);
  EXPECT_EQ(p.t_us, 2 * plant.period_us());
  EXPECT_NEAR(p.poses[2][0], 0.0, 1e-3);
  EXPECT_NEAR(p.poses[2][1], 0.5, 1e-3);
  EXPECT_NEAR(p.poses[1][3], std::cos(M_PI / 4), 1e-3);  // qw of a quarter turn
  EXPECT_NEAR(p.poses[1][6], std::sin(M_PI / 4), 1e-3);  // qz
}

TEST(World, ThreadedPlantGivesTheWrappedPlantsWorldAfterItsStep) {
  test::WarningGuard guard;
  auto inner = std::make_unique<MujocoPlant>(config());
  MujocoPlant* raw = inner.get();
  raw->set_position_rad(0, 1.0);
  ThreadedPlant threaded(std::move(inner));
  EXPECT_EQ(threaded.world(), raw->world());
  threaded.step();
  BodyPoses via, direct;
  threaded.body_poses(via);  // waits for the step in flight
  raw->body_poses(direct);
  EXPECT_EQ(via.t_us, 1000);
  EXPECT_EQ(via.poses, direct.poses);
}

TEST(World, TheGeneratedModelHasABodyPerServo) {
  test::WarningGuard guard;
  PlantConfig c;
  for (int id : {1, 2}) {
    PlantJoint j;
    j.servo_id = static_cast<std::uint8_t>(id);
    c.joints.push_back(j);
  }
  MujocoPlant plant(c);
  const WorldGeometry* w = plant.world();
  ASSERT_NE(w, nullptr);
  EXPECT_EQ(w->bodies[1].name, "servo_1");
  EXPECT_EQ(w->bodies[2].name, "servo_2");
  EXPECT_GE(w->geoms.size(), 2u);
}

}  // namespace
}  // namespace lss::physics
