// KinematicPlant: joints that sit on the firmware's reference (see the header).
#include "emulator/bus/kinematic_plant.hpp"

#include <stdexcept>

namespace lss::bus {

KinematicPlant::KinematicPlant(std::size_t joints, KinematicPlantParams params)
    : params_(params), joints_(joints) {
  if (params_.period_us <= 0) throw std::invalid_argument("period_us must be positive");
  for (auto& j : joints_) refresh_sensors(j);
}

std::size_t KinematicPlant::joint_count() const { return joints_.size(); }
TimeUs KinematicPlant::period_us() const { return params_.period_us; }

void KinematicPlant::command(std::size_t joint, const physics::DriveCommand& cmd) { joints_.at(joint).cmd = cmd; }

void KinematicPlant::step() {
  const double period_s = static_cast<double>(params_.period_us) * 1e-6;
  for (auto& j : joints_) {
    auto& r = j.reading;
    const bool driven = j.powered && j.cmd.bridge_enabled;
    if (driven && !j.blocked && j.cmd.hold_reference) {
      r.position_rad = j.cmd.ref_position_rad;
      r.velocity_rad_s = j.cmd.ref_velocity_rad_s;
    } else if (driven && !j.blocked) {
      // Without hold_reference the duty sets a speed proportionally to a
      // nominal no-load speed; transcripts always use hold_reference.
      r.velocity_rad_s = j.cmd.duty * params_.no_load_speed_rad_s;
      r.position_rad += r.velocity_rad_s * period_s;
    } else {
      r.velocity_rad_s = 0.0;
    }
    r.duty_applied = driven ? j.cmd.duty : 0.0;
    refresh_sensors(j);
  }
}

void KinematicPlant::refresh_sensors(Joint& j) const {
  auto& r = j.reading;
  const bool driven = j.powered && j.cmd.bridge_enabled;
  if (!j.powered) {
    r.motor_current_a = 0.0;
    r.supply_current_a = 0.0;
    r.bus_voltage_v = static_cast<double>(params_.supply_mv) * 1e-3;
  } else {
    const double motor_a =
        driven ? (j.blocked ? params_.blocked_motor_current_a : params_.driven_motor_current_a) : 0.0;
    r.motor_current_a = motor_a;
    r.supply_current_a = params_.idle_current_a + motor_a;
    r.bus_voltage_v = static_cast<double>(params_.supply_mv) * 1e-3;
  }
  r.winding_temp_c = static_cast<double>(params_.ambient_dc) * 0.1;
  r.case_temp_c = r.winding_temp_c;
}

const physics::JointReading& KinematicPlant::reading(std::size_t joint) const { return joints_.at(joint).reading; }

void KinematicPlant::set_powered(std::size_t joint, bool powered) {
  auto& j = joints_.at(joint);
  j.powered = powered;
  if (!powered) j.cmd = physics::DriveCommand{};
  refresh_sensors(j);
}

void KinematicPlant::set_supply_mv(std::int32_t supply_mv) {
  params_.supply_mv = supply_mv;
  for (auto& j : joints_) refresh_sensors(j);
}

void KinematicPlant::set_ambient_dc(std::int32_t ambient_dc) {
  params_.ambient_dc = ambient_dc;
  for (auto& j : joints_) refresh_sensors(j);
}

void KinematicPlant::set_external_torque_mnm(std::size_t joint, double torque_mnm) { joints_.at(joint).torque_mnm = torque_mnm; }
void KinematicPlant::set_blocked(std::size_t joint, bool blocked) {
  joints_.at(joint).blocked = blocked;
  refresh_sensors(joints_.at(joint));
}
void KinematicPlant::set_extra_heat_w(std::size_t joint, double watts) { joints_.at(joint).heat_w = watts; }

void KinematicPlant::set_position_rad(std::size_t joint, double position_rad) {
  joints_.at(joint).reading.position_rad = position_rad;
}
double KinematicPlant::external_torque_mnm(std::size_t joint) const { return joints_.at(joint).torque_mnm; }
double KinematicPlant::extra_heat_w(std::size_t joint) const { return joints_.at(joint).heat_w; }
bool KinematicPlant::blocked(std::size_t joint) const { return joints_.at(joint).blocked; }
bool KinematicPlant::powered(std::size_t joint) const { return joints_.at(joint).powered; }

}  // namespace lss::bus
