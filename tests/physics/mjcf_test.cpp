// User MJCF models: the shipped models load with their joints mapped and behave
// (the arm's joints feel gravity and each other); bad models and bad bindings
// are refused at start-up with a clear error.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "tests/physics/test_support.hpp"

namespace lss::physics {
namespace {

std::string models_dir() { return LSS_MODELS_DIR; }

PlantConfig user_model(const std::string& path, std::initializer_list<int> ids) {
  PlantConfig c;
  c.mjcf_path = path;
  for (const int id : ids) {
    PlantJoint j;
    j.servo_id = static_cast<std::uint8_t>(id);
    c.joints.push_back(j);
  }
  return c;
}

std::string error_of(const PlantConfig& c) {
  try {
    MujocoPlant plant(c);
  } catch (const PhysicsConfigError& e) {
    return e.what();
  }
  return "";
}

PlantJoint pj(int id, std::string joint_name = "", std::string model = "LSS-ST1", HornLoad load = {}) {
  PlantJoint j;
  j.servo_id = static_cast<std::uint8_t>(id);
  j.joint_name = std::move(joint_name);
  j.model = std::move(model);
  j.load = load;
  return j;
}

servo::ControlInput hold_at(double rad) {
  servo::ControlInput in;
  in.mode = servo::DriveMode::Position;
  in.target_position_rad = rad;
  return in;
}

TEST(UserMjcf, SingleServoArmHoldsItsLoadAgainstGravity) {
  test::WarningGuard guard;
  MujocoPlant plant(user_model(models_dir() + "/single-servo-arm.xml", {0}));
  ASSERT_EQ(plant.joint_count(), 1u);
  EXPECT_EQ(plant.joint_name(0), "lss_0");
  // Limp, the arm falls from horizontal towards hanging down (−π/2 about +y is down).
  for (int k = 0; k < 1000; ++k) plant.step();
  EXPECT_GT(std::abs(plant.reading(0).position_rad), 0.5);
  // Powered and holding horizontal, it needs ~0.11 kg · 9.81 · ~0.1 m ≈ 0.1 N·m.
  plant.set_position_rad(0, 0.0);
  test::run_closed_loop(plant, 3000, [](double) { return hold_at(0.0); });
  EXPECT_LT(std::abs(plant.reading(0).position_rad), 0.05);
  const double kt = plant.servo_model(0).kt_nm_a();
  EXPECT_NEAR(std::abs(plant.reading(0).motor_current_a) * kt, 0.104 * 9.81 * 0.0985, 0.03);
  EXPECT_EQ(plant.warning_count(), 0);
}

/// The hexapod's 18 joints J11 ... J63 on servos 11 ... 63 (as models/hexapod.toml maps them).
PlantConfig hexapod(const std::string& path) {
  PlantConfig c;
  c.mjcf_path = path;
  for (int leg = 1; leg <= 6; ++leg) {
    for (int j = 1; j <= 3; ++j) c.joints.push_back(pj(10 * leg + j, "J" + std::to_string(10 * leg + j)));
  }
  return c;
}

/// Holds every joint at the stand pose (the walker's: feet 6 cm beyond the femur axis,
/// 9 cm below it) for `steps` ms; returns the torso's height.
double hold_stand_pose(MujocoPlant& plant, int steps) {
  const double pose[3] = {0.0, 0.1536, -0.1955};  // coxa, femur, tibia (rad)
  std::vector<servo::ControllerState> states(plant.joint_count());
  for (std::size_t i = 0; i < plant.joint_count(); ++i) plant.set_position_rad(i, pose[i % 3]);
  for (int k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i < plant.joint_count(); ++i) {
      plant.command(i, servo::control_step(hold_at(pose[i % 3]), plant.reading(i),
                                           test::motor_of(plant.servo_model(i)), 0.001, states[i]));
    }
    plant.step();
  }
  const int torso = mj_name2id(&plant.model(), mjOBJ_BODY, "torso");
  return plant.data().xpos[3 * torso + 2];
}

double femur_current_a(const MujocoPlant& plant) {
  double sum = 0.0;
  for (std::size_t i = 1; i < plant.joint_count(); i += 3) sum += std::abs(plant.reading(i).motor_current_a);
  return sum / 6.0;
}

TEST(UserMjcf, HexapodStandsOnItsFeetAndItsFemursCarryIt) {
  test::WarningGuard guard;
  MujocoPlant plant(hexapod(models_dir() + "/hexapod.xml"));
  ASSERT_EQ(plant.joint_count(), 18u);
  EXPECT_EQ(plant.joint_name(4), "J22");
  double mass = 0.0;
  for (int b = 0; b < plant.model().nbody; ++b) mass += plant.model().body_mass[b];
  EXPECT_NEAR(mass, 1.5, 0.01);
  // Standing height: the torso centre 0.10 m above the floor (models/README.md), on six feet only.
  EXPECT_NEAR(hold_stand_pose(plant, 2000), 0.10, 0.005);
  EXPECT_EQ(plant.data().ncon, 6);
  const double standing = femur_current_a(plant);
  // Each femur carries a sixth of 1.5 kg on a 6 cm lever, less its own leg: about 0.1 N m.
  EXPECT_GT(standing * plant.servo_model(1).kt_nm_a(), 0.08);
  EXPECT_LT(standing, 0.9) << "below the continuous current limit";

  // The same robot with its torso welded 0.5 m up: the femurs carry only their legs.
  std::ifstream in(models_dir() + "/hexapod.xml");
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"<freejoint name=\"torso\"/>", ""},
                                 {"<body name=\"torso\" pos=\"0 0 0.125\">", "<body name=\"torso\" pos=\"0 0 0.5\">"}}) {
    const auto at = xml.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    xml.replace(at, from.size(), to);
  }
  PlantConfig held = hexapod("");
  held.mjcf_text = xml;
  MujocoPlant in_air(held);
  EXPECT_NEAR(hold_stand_pose(in_air, 1000), 0.5, 1e-9);
  EXPECT_EQ(in_air.data().ncon, 0);
  // In the air each femur holds its own leg out (~0.05 N m); standing, the floor pushes back
  // with a sixth of the weight on the 6 cm lever (~0.15 N m), less that same leg: ~0.1 N m.
  EXPECT_GT(standing, 1.5 * femur_current_a(in_air));

  // Limp, it lies down on its belly plate (its centre 0.024 m up).
  for (std::size_t i = 0; i < plant.joint_count(); ++i) plant.set_powered(i, false);
  for (int k = 0; k < 3000; ++k) plant.step();
  const int torso = mj_name2id(&plant.model(), mjOBJ_BODY, "torso");
  EXPECT_NEAR(plant.data().xpos[3 * torso + 2], 0.024, 0.003);
  EXPECT_EQ(plant.warning_count(), 0);
}

TEST(UserMjcf, ArmJointsAreMappedAndFeelGravityAndEachOther) {
  test::WarningGuard guard;
  MujocoPlant plant(user_model(models_dir() + "/arm-4dof.xml", {1, 2, 3, 4}));
  ASSERT_EQ(plant.joint_count(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(plant.joint_name(i), "lss_" + std::to_string(i + 1));

  // Hold everything with the forearm stretched out horizontally: the shoulder
  // carries more than the elbow, which carries more than the wrist.
  const double target[4] = {0.0, 1.5708, 0.0, 0.0};
  for (std::size_t i = 0; i < 4; ++i) plant.set_position_rad(i, target[i]);
  std::vector<servo::ControllerState> states(4);
  const double period_s = 0.001;
  auto tick = [&](const double* tgt) {
    for (std::size_t i = 0; i < 4; ++i) {
      plant.command(i, servo::control_step(hold_at(tgt[i]), plant.reading(i), test::motor_of(plant.servo_model(i)),
                                           period_s, states[i]));
    }
    plant.step();
  };
  for (int k = 0; k < 3000; ++k) tick(target);
  const double i_shoulder = std::abs(plant.reading(1).motor_current_a);
  const double i_elbow = std::abs(plant.reading(2).motor_current_a);
  const double i_wrist = std::abs(plant.reading(3).motor_current_a);
  const double i_base = std::abs(plant.reading(0).motor_current_a);
  EXPECT_GT(i_shoulder, i_elbow);
  EXPECT_GT(i_elbow, i_wrist);
  EXPECT_GT(i_wrist, 0.05);
  EXPECT_LT(i_base, 0.02) << "the yaw axis carries no gravity";

  // Upright, the shoulder's gravity load vanishes: coupling through the chain.
  const double upright[4] = {0.0, 0.0, 0.0, 0.0};
  for (int k = 0; k < 3000; ++k) tick(upright);
  EXPECT_LT(std::abs(plant.reading(1).motor_current_a), 0.3 * i_shoulder);
  // Swinging the base makes the others react (inertial coupling) without warnings.
  for (int k = 0; k < 1000; ++k) {
    const double t[4] = {1.0, 0.8, 0.8, 0.0};
    tick(t);
  }
  EXPECT_GT(plant.reading(0).position_rad, 0.5);
  EXPECT_EQ(plant.warning_count(), 0);
}

TEST(UserMjcf, ExplicitJointMap) {
  test::WarningGuard guard;
  PlantConfig c = user_model(models_dir() + "/arm-4dof.xml", {1, 2, 3});
  c.joints.push_back(pj(9, "lss_4"));
  MujocoPlant plant(c);
  EXPECT_EQ(plant.joint_name(3), "lss_4");
}

struct BadModel {
  const char* what;
  std::string xml;
  std::vector<PlantJoint> joints;
  std::string expect;
};

class UserMjcfBad : public ::testing::TestWithParam<BadModel> {};

const char* kTwoHinges = R"(<mujoco><worldbody>
  <body><joint name="lss_1" type="hinge"/><geom size="0.01" mass="0.1"/></body>
  <body><joint name="lss_2" type="hinge"/><geom size="0.01" mass="0.1"/></body>
</worldbody></mujoco>)";

TEST_P(UserMjcfBad, IsRefusedClearly) {
  const BadModel& b = GetParam();
  PlantConfig c;
  c.mjcf_text = b.xml;
  c.joints = b.joints;
  const std::string err = error_of(c);
  ASSERT_FALSE(err.empty()) << b.what;
  EXPECT_NE(err.find(b.expect), std::string::npos) << b.what << ": " << err;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, UserMjcfBad,
    ::testing::Values(
        BadModel{"malformed XML", "<mujoco><worldbody><body>", {pj(1)}, "MJCF"},
        BadModel{"not MJCF", "hello", {pj(1)}, "MJCF"},
        BadModel{"blank", "   \n", {pj(1)}, "MJCF"},
        BadModel{"missing joint", kTwoHinges, {pj(1), pj(2), pj(3)},
                 "no joint \"lss_3\" for servo 3"},
        BadModel{"joint without servo", kTwoHinges, {pj(1)}, "\"lss_2\" has no servo 2"},
        BadModel{"two servos on one joint", kTwoHinges,
                 {pj(1), pj(2), pj(5, "lss_1")},
                 "mapped to two servos"},
        BadModel{"duplicate servo ID", kTwoHinges, {pj(1), pj(1)}, "appears twice"},
        BadModel{"slide joint", R"(<mujoco><worldbody>
  <body><joint name="lss_1" type="slide"/><geom size="0.01" mass="0.1"/></body></worldbody></mujoco>)",
                 {pj(1)}, "not a hinge"},
        BadModel{"unmappable name", R"(<mujoco><worldbody>
  <body><joint name="lss_1" type="hinge"/><geom size="0.01" mass="0.1"/></body>
  <body><joint name="lss_elbow" type="hinge"/><geom size="0.01" mass="0.1"/></body></worldbody></mujoco>)",
                 {pj(1)}, "\"lss_elbow\" looks like a servo joint"},
        BadModel{"ID out of range", R"(<mujoco><worldbody>
  <body><joint name="lss_1" type="hinge"/><geom size="0.01" mass="0.1"/></body>
  <body><joint name="lss_254" type="hinge"/><geom size="0.01" mass="0.1"/></body></worldbody></mujoco>)",
                 {pj(1)}, "needs an ID 0..253"}));

TEST(UserMjcfFile, EmptyFileIsAClearError) {
  const std::string path = ::testing::TempDir() + "/lss_empty_model.xml";
  { std::ofstream(path) << ""; }
  const std::string err = error_of(user_model(path, {1}));
  EXPECT_NE(err.find(path), std::string::npos) << err;
}

TEST(UserMjcfFile, MissingFileIsAClearError) {
  const std::string err = error_of(user_model("/nonexistent/robot.xml", {1}));
  EXPECT_NE(err.find("/nonexistent/robot.xml"), std::string::npos) << err;
}

TEST(MujocoHandlers, FatalErrorsThrowInsteadOfExiting) {
  install_mujoco_warning_handler();
  EXPECT_THROW(mju_error("test of the handler"), MujocoFatalError);
  // MuJoCo's compiler keeps reporting its own errors as load errors.
  EXPECT_THROW(load_mjcf_text("<mujoco><size nstack=\"50\"/><worldbody><body><joint type=\"hinge\"/>"
                              "<geom size=\"0.1\" mass=\"1\"/></body><body><joint type=\"hinge\"/>"
                              "<geom size=\"0.1\" mass=\"1\"/></body></worldbody></mujoco>", "tiny stack"),
               PhysicsConfigError);
}

TEST(GeneratedMjcf, CompilesForEveryLoadKind) {
  test::WarningGuard guard;
  std::vector<PlantJoint> joints;
  joints.push_back(pj(0));
  joints.push_back(pj(7, "", "LSS-HT1", {.inertia_kg_m2 = 0.01, .gravity = false}));
  joints.push_back(pj(200, "", "LSS-HS1", {.mass_kg = 0.3, .arm_m = 0.12, .friction_nm = 0.05}));
  const std::string xml = generate_bus_mjcf(joints, ServoModelTable::builtin(), 1000);
  ModelPtr m = load_mjcf_text(xml, "generated");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->njnt, 3);
  EXPECT_EQ(bind_joints(*m, joints), (std::vector<int>{0, 1, 2}));
  // The load friction and the servo's own are both in the joint (the model as simulated).
  EXPECT_DOUBLE_EQ(m->dof_frictionloss[2], 0.05 + ServoModelTable::builtin().get("LSS-HS1").coulomb_friction_nm);
}

}  // namespace
}  // namespace lss::physics
