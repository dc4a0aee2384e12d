// The written model is the simulated model (--write-mjcf): the generated MJCF
// holds the plant's per-joint edits exactly and is marked so, a plant loading it
// adds nothing and runs bit for bit as the default; a user's model gets the
// edits on its servo joints, and the merged file written from it is not edited
// a second time when loaded. Virtual time.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>

#include "emulator/physics/plant_edits.hpp"
#include "tests/physics/test_support.hpp"

namespace lss::physics {
namespace {

PlantJoint joint(int id, std::string model = "LSS-ST1", HornLoad load = {}) {
  PlantJoint j;
  j.servo_id = static_cast<std::uint8_t>(id);
  j.model = std::move(model);
  j.load = load;
  return j;
}

PlantConfig bus_of_three() {
  PlantConfig c;
  c.joints = {joint(1), joint(2, "LSS-HS1", {.mass_kg = 0.2, .arm_m = 0.05, .friction_nm = 0.01}),
              joint(3, "LSS-HT1", {.inertia_kg_m2 = 1e-4, .gravity = false})};
  return c;
}

// A user's robot: two servo joints with their own armature, damping and friction.
constexpr char kUserRobot[] = R"(<mujoco model="robot">
  <compiler angle="radian"/>
  <worldbody>
    <body name="a" pos="0 0 0.1">
      <joint name="lss_1" type="hinge" axis="0 1 0" armature="0.001" damping="0.02" frictionloss="0.003"/>
      <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.01" mass="0.05" contype="0" conaffinity="0"/>
      <body name="b" pos="0.1 0 0">
        <joint name="lss_2" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.08 0 0" size="0.01" mass="0.03" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
)";

PlantConfig user_robot() {
  PlantConfig c;
  c.mjcf_text = kUserRobot;
  c.joints = {joint(1), joint(2, "LSS-HS1")};
  return c;
}

std::string temp_path(const char* name) {
  return (testing::TempDir().empty() ? std::string("/tmp/") : testing::TempDir()) + name + "-" +
         std::to_string(::getpid()) + ".xml";
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void drive(Plant& p, int steps) {
  for (int k = 0; k < steps; ++k) {
    for (std::size_t j = 0; j < p.joint_count(); ++j) {
      p.command(j, {.bridge_enabled = true, .duty = 0.3 * std::sin(0.01 * k + static_cast<double>(j))});
    }
    p.step();
  }
}

TEST(WrittenModel, GeneratedJointsHoldThePlantsEditsAndAreMarked) {
  const PlantConfig c = bus_of_three();
  const ModelPtr written = load_mjcf_text(generate_bus_mjcf(c.joints, ServoModelTable::builtin(), 1000), "written");
  EXPECT_EQ(marked_joints(*written),
            (std::map<std::string, std::string>{{"lss_1", "LSS-ST1"}, {"lss_2", "LSS-HS1"}, {"lss_3", "LSS-HT1"}}));
  const MujocoPlant plant(c);
  for (int dof = 0; dof < 3; ++dof) {
    const ServoModel& sm = plant.servo_model(static_cast<std::size_t>(dof));
    EXPECT_GT(written->dof_armature[dof], 0.0);
    // Exactly what the plant simulates: the same doubles, and nothing added twice.
    EXPECT_EQ(written->dof_armature[dof], plant.model().dof_armature[dof]);
    EXPECT_EQ(written->dof_damping[dof], plant.model().dof_damping[dof]);
    EXPECT_EQ(written->dof_frictionloss[dof], plant.model().dof_frictionloss[dof]);
    EXPECT_EQ(written->dof_armature[dof], sm.armature_kg_m2);
    EXPECT_EQ(written->dof_damping[dof], sm.viscous_friction_nm_s_rad);
  }
  EXPECT_EQ(written->dof_frictionloss[1], 0.01 + plant.servo_model(1).coulomb_friction_nm);
}

TEST(WrittenModel, LoadingTheWrittenFileRunsBitForBitAsTheDefault) {
  test::WarningGuard guard;
  const std::string path = temp_path("lss-written-default");
  write_simulated_mjcf(bus_of_three(), path);
  PlantConfig from_file = bus_of_three();
  from_file.mjcf_path = path;
  MujocoPlant a(bus_of_three());
  MujocoPlant b(from_file);
  drive(a, 2000);
  drive(b, 2000);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(a.reading(j).position_rad, b.reading(j).position_rad) << j;
    EXPECT_EQ(a.reading(j).velocity_rad_s, b.reading(j).velocity_rad_s) << j;
    EXPECT_EQ(a.reading(j).winding_temp_c, b.reading(j).winding_temp_c) << j;
  }
  EXPECT_NE(a.reading(0).position_rad, 0.0);  // it moved
  std::remove(path.c_str());
}

TEST(WrittenModel, UserJointsGetTheEditsOnTheirOwnValues) {
  const MujocoPlant plant(user_robot());
  const ServoModel& st1 = plant.servo_model(0);
  EXPECT_DOUBLE_EQ(plant.model().dof_armature[0], 0.001 + st1.armature_kg_m2);
  EXPECT_DOUBLE_EQ(plant.model().dof_damping[0], 0.02 + st1.viscous_friction_nm_s_rad);
  EXPECT_DOUBLE_EQ(plant.model().dof_frictionloss[0], 0.003 + st1.coulomb_friction_nm);
}

TEST(WrittenModel, MergedUserModelIsWrittenWithTheEditsAndNotEditedAgain) {
  test::WarningGuard guard;
  const std::string path = temp_path("lss-written-user");
  write_simulated_mjcf(user_robot(), path);
  const std::string text = read_text(path);
  EXPECT_NE(text.find(kEditsMarker), std::string::npos) << text;
  EXPECT_NE(text.find("model=\"robot\""), std::string::npos) << text;
  const MujocoPlant original(user_robot());
  PlantConfig again = user_robot();
  again.mjcf_text.clear();
  again.mjcf_path = path;
  const MujocoPlant reloaded(again);
  for (int dof = 0; dof < 2; ++dof) {
    // MuJoCo's writer keeps 6 significant digits: the same model to that precision, edited once.
    EXPECT_NEAR(reloaded.model().dof_armature[dof], original.model().dof_armature[dof],
                1e-5 * original.model().dof_armature[dof]);
    EXPECT_NEAR(reloaded.model().dof_damping[dof], original.model().dof_damping[dof],
                1e-5 * original.model().dof_damping[dof]);
    EXPECT_NEAR(reloaded.model().dof_frictionloss[dof], original.model().dof_frictionloss[dof],
                1e-5 * original.model().dof_frictionloss[dof]);
  }
  // Writing the written file again keeps one marker and the same values.
  const std::string path2 = temp_path("lss-written-user-2");
  write_simulated_mjcf(again, path2);
  const std::string text2 = read_text(path2);
  EXPECT_EQ(text2.find(kEditsMarker), text2.rfind(kEditsMarker)) << text2;
  PlantConfig third = again;
  third.mjcf_path = path2;
  const MujocoPlant twice(third);
  EXPECT_NEAR(twice.model().dof_armature[1], original.model().dof_armature[1], 1e-5 * original.model().dof_armature[1]);
  std::remove(path.c_str());
  std::remove(path2.c_str());
}

TEST(WrittenModel, AMarkedJointRefusesAServoOfAnotherModel) {
  PlantConfig c = bus_of_three();
  c.mjcf_text = generate_bus_mjcf(c.joints, ServoModelTable::builtin(), 1000);
  c.joints[0].model = "LSS-HT1";
  try {
    MujocoPlant plant(c);
    FAIL() << "a marked joint took another model's servo";
  } catch (const PhysicsConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lss_1"), std::string::npos) << what;
    EXPECT_NE(what.find("LSS-ST1"), std::string::npos) << what;
    EXPECT_NE(what.find("LSS-HT1"), std::string::npos) << what;
  }
}

TEST(WrittenModel, MarkerTextRoundTripsAndRefusesWhatItCannotList) {
  EXPECT_EQ(edits_marker_data({{"lss_1", "LSS-ST1"}, {"elbow", "LSS-HS1"}}), "lss_1=LSS-ST1 elbow=LSS-HS1");
  EXPECT_THROW(edits_marker_data({{"my joint", "LSS-ST1"}}), PhysicsConfigError);
  EXPECT_THROW(edits_marker_data({{"a=b", "LSS-ST1"}}), PhysicsConfigError);
  const std::string bad = std::string("<mujoco><worldbody/><custom><text name=\"") + kEditsMarker +
                          "\" data=\"lss_1\"/></custom></mujoco>";
  const ModelPtr m = load_mjcf_text(bad, "bad marker");
  EXPECT_THROW(marked_joints(*m), PhysicsConfigError);
  const std::string replaced = with_edits_marker(std::string("<mujoco>\n  <custom>\n    <text name=\"") + kEditsMarker +
                                                     "\" data=\"old=X\"/>\n  </custom>\n</mujoco>\n",
                                                 "lss_1=LSS-ST1");
  EXPECT_NE(replaced.find("data=\"lss_1=LSS-ST1\""), std::string::npos) << replaced;
  EXPECT_EQ(replaced.find("old=X"), std::string::npos) << replaced;
}

}  // namespace
}  // namespace lss::physics
