// The MuJoCo world of one bus: one hinge per servo, stepped at a fixed period,
// each driven by a DC motor through a gearbox (back-EMF as implicit damping,
// temperature-dependent winding resistance, duty limit, efficiency, friction,
// reflected inertia), a supply that sags under the bus's total current and a
// two-node thermal model per servo. See models/README.md for the equations.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "emulator/physics/mujoco_model.hpp"
#include "emulator/physics/plant.hpp"
#include "emulator/physics/servo_model.hpp"

namespace lss::physics {

/// What a generated servo turns: its horn plus a configurable load.
struct HornLoad {
  double inertia_kg_m2 = 0.0;  ///< extra inertia about the axis (a flywheel, a wheel)
  double mass_kg = 0.0;        ///< point mass on an arm ...
  double arm_m = 0.0;          ///< ... at this distance from the axis
  double friction_nm = 0.0;    ///< extra Coulomb friction of the load
  bool gravity = true;         ///< axis horizontal: the arm's mass feels gravity (0 rad = arm horizontal)
};

/// One servo slot of the plant, in bus slot order.
struct PlantJoint {
  std::uint8_t servo_id = 0;       ///< drives joint lss_<servo_id> unless joint_name is set
  std::string model = "LSS-ST1";   ///< a model of the data table
  HornLoad load;                   ///< generated model only
  std::string joint_name;          ///< user MJCF: explicit joint (empty: "lss_<servo_id>")
};

struct PlantConfig {
  TimeUs period_us = 1000;
  std::int32_t supply_mv = 12000;
  std::optional<double> supply_resistance_ohm;  ///< unset: the data table's [bus] value
  std::int32_t ambient_dc = 250;
  std::vector<PlantJoint> joints;
  std::string mjcf_path;  ///< a user's robot; empty (and no mjcf_text): generated model
  std::string mjcf_text;  ///< a user's robot given as text (tests); wins over mjcf_path
};

/// The MJCF of a bus without a user model: each servo turns a horn with its load,
/// its joint already holding the plant's edits (plant_edits.hpp, written exactly:
/// the shortest text that reads back as the same double) and marked so, i.e. the model as simulated.
std::string generate_bus_mjcf(const std::vector<PlantJoint>& joints, const ServoModelTable& table, TimeUs period_us);

/// Writes to `path` the model a plant of `config` simulates (--write-mjcf): the
/// generated MJCF, or a user's model with the plant's edits on its servo joints
/// and the marker, written by MuJoCo's own writer (mj_saveLastXML: values to 6
/// significant digits). Throws PhysicsConfigError on a bad model,
/// std::runtime_error when the file cannot be written. Not thread-safe (MuJoCo
/// keeps the last loaded XML globally).
void write_simulated_mjcf(const PlantConfig& config, const std::string& path,
                          const ServoModelTable& table = ServoModelTable::builtin());

/// Joint of each slot in `m` (index into m->jnt_*): "lss_<id>" or the explicit name.
/// Throws PhysicsConfigError on a missing joint, a joint that is not a hinge, two
/// slots on one joint, two slots with one servo ID, or an lss_* joint no slot drives.
std::vector<int> bind_joints(const mjModel& m, const std::vector<PlantJoint>& joints);

/// The MuJoCo plant. Not thread-safe; one thread steps it.
class MujocoPlant final : public Plant {
 public:
  /// Builds the world; throws PhysicsConfigError on any bad model, MJCF or binding.
  explicit MujocoPlant(const PlantConfig& config, const ServoModelTable& table = ServoModelTable::builtin());
  ~MujocoPlant() override;
  MujocoPlant(const MujocoPlant&) = delete;
  MujocoPlant& operator=(const MujocoPlant&) = delete;

  std::size_t joint_count() const override;
  TimeUs period_us() const override { return period_us_; }
  void command(std::size_t joint, const DriveCommand& cmd) override;
  /// Throws MujocoFatalError if MuJoCo fails fatally (the world is unusable then).
  void step() override;
  const JointReading& reading(std::size_t joint) const override;
  void set_powered(std::size_t joint, bool powered) override;
  void set_supply_mv(std::int32_t supply_mv) override;
  void set_ambient_dc(std::int32_t ambient_dc) override;
  void set_external_torque_mnm(std::size_t joint, double torque_mnm) override;
  void set_blocked(std::size_t joint, bool blocked) override;
  void set_extra_heat_w(std::size_t joint, double watts) override;
  const WorldGeometry* world() const override { return &world_; }
  void body_poses(BodyPoses& out) const override;

  /// The servo model of a slot.
  const ServoModel& servo_model(std::size_t joint) const;
  /// Motor torque at the output during the last step (after back-EMF), N·m.
  double motor_torque_nm(std::size_t joint) const;
  /// Places a joint (and zeroes its velocity), e.g. to start a test at an angle.
  void set_position_rad(std::size_t joint, double position_rad);
  /// Sets both thermal nodes (tests start hot or cold).
  void set_temperatures_c(std::size_t joint, double winding_c, double case_c);
  void set_supply_resistance_ohm(double ohm);
  /// Name of the MuJoCo joint a slot drives.
  std::string joint_name(std::size_t joint) const;
  /// Warnings in this world's mjData (all kinds) since construction.
  int warning_count() const { return data_warning_count(*d_); }
  /// Virtual time of the world, seconds.
  double time_s() const { return d_->time; }

  const mjModel& model() const { return *m_; }
  const mjData& data() const { return *d_; }

 private:
  struct ModelConstants;
  struct Command;
  struct Slot;
  struct alignas(64) Sensors { JointReading r; };  ///< one cache line a servo
  ModelPtr m_;
  DataPtr d_;
  TimeUs period_us_ = 1000;
  double supply_v_ = 12.0;
  double supply_resistance_ohm_ = 0.0;
  double ambient_c_ = 25.0;
  double last_bus_current_a_ = 0.0;
  // Per servo, in slot order, split by use so that a period streams through
  // small arrays: what the bus writes (commands_), what step() keeps (slots_),
  // what the bus reads (readings_, which also hold the thermal nodes, the
  // applied duty and the volts). The per-model constants are one row per model.
  std::vector<ModelConstants> constants_;
  std::vector<Command> commands_;
  std::vector<Slot> slots_;
  std::vector<Sensors> readings_;
  std::vector<double> motor_torque_nm_;
  std::vector<int> joints_;  ///< MuJoCo joint of each slot
  WorldGeometry world_;
};

/// The bodies and geoms of a compiled model (a mesh as its bounding box).
WorldGeometry describe_world(const mjModel& m);
/// Every body's pose in `d` (d.xpos, d.xquat: as of its last mj_step/mj_forward).
void read_body_poses(const mjModel& m, const mjData& d, BodyPoses& out);

}  // namespace lss::physics
