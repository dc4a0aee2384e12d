// Servo firmware: motion — coordinate frames, moves (D/MD/P), wheel, halt,
// the action commands, and the once-per-period control step.
#include "emulator/servo/servo_impl.hpp"

#include <algorithm>

namespace lss::servo {

using protocol::Cmd;
using protocol::Frame;
using protocol::Kind;
using protocol::Mod;

double Servo::Impl::to_user_ddeg(double session_deg) const {
  return session[param::kGyre] * (session_deg * 10.0 - session[param::kOrigin]);
}

double Servo::Impl::from_user_ddeg(double user_ddeg) const {
  return (session[param::kOrigin] + session[param::kGyre] * user_ddeg) / 10.0;
}

void Servo::Impl::reduce_turns() {
  turn_base_deg = 0.0;
  const double user_deg = to_user_ddeg(pos_deg()) / 10.0;
  const double turns = std::floor((user_deg + 180.0) / 360.0);
  turn_base_deg = std::isfinite(turns) ? session[param::kGyre] * turns * 360.0 : 0.0;
}

void Servo::Impl::clear_stuck() {
  off_track_since_us = kNever;
  stuck = blocked = false;
}

void Servo::Impl::go_limp() {
  motion = MotionMode::Limp;
  halt_current_ma.reset();
  limp_current_ma.reset();
  clear_stuck();
}

double Servo::Impl::session_max_speed_deg_s() const {
  const double phys = physical_max_deg_s();
  if (session[param::kMaxSpeed] <= 0) return phys;  // SD0: no session limit below the physical one
  return std::min(phys, session[param::kMaxSpeed] / 10.0);
}

void Servo::Impl::reference(TimeUs now_us, double& p_deg, double& v_deg_s) const {
  switch (motion) {
    case MotionMode::Position: {
      const ProfileSample s = profile.sample((now_us - profile_start_us) * 1e-6);
      p_deg = s.position_deg;
      v_deg_s = s.velocity_deg_s;
      return;
    }
    case MotionMode::Wheel: {
      const ProfileSample s = ramp.sample((now_us - ramp_start_us) * 1e-6);
      p_deg = ramp_start_deg + s.position_deg;
      v_deg_s = s.velocity_deg_s;
      return;
    }
    case MotionMode::FullSpeed:
    case MotionMode::RawDuty:
    case MotionMode::Limp:
      break;
  }
  p_deg = pos_deg();
  v_deg_s = vel_deg_s();
}

void Servo::Impl::start_state(TimeUs now_us, double& p_deg, double& v_deg_s) const {
  reference(now_us, p_deg, v_deg_s);
  if (std::fabs(p_deg - pos_deg()) > kStatusThresholds.stuck_error_deg) {
    p_deg = pos_deg();
    v_deg_s = vel_deg_s();
  }
}

void Servo::Impl::move_to(TimeUs now_us, double target_session_deg, const MoveOptions& opt) {
  if (!std::isfinite(target_session_deg)) return;
  double p0 = 0.0, v0 = 0.0;
  start_state(now_us, p0, v0);
  clear_stuck();
  halt_current_ma = opt.ch_ma;
  limp_current_ma = opt.cl_ma;
  target_deg = target_session_deg;
  hold_deg = target_session_deg;
  const bool profiled = session[param::kMotionControl] != 0 || opt.force_profile;
  if (!profiled) {
    motion = MotionMode::FullSpeed;
    return;
  }
  ProfileLimits lim;
  lim.max_speed_deg_s = session_max_speed_deg_s();
  if (opt.max_speed_deg_s && *opt.max_speed_deg_s > 0)
    lim.max_speed_deg_s = std::min(physical_max_deg_s(), *opt.max_speed_deg_s);
  lim.accel_deg_s2 = accel_deg_s2(param::kAcceleration);
  lim.decel_deg_s2 = accel_deg_s2(param::kDeceleration);
  profile = MotionProfile::plan(p0, v0, target_session_deg, lim, opt.min_duration_s);
  profile_start_us = now_us;
  motion = MotionMode::Position;
}

void Servo::Impl::wheel(TimeUs now_us, double user_ddeg_s, const MoveOptions& opt) {
  double p0 = 0.0, v0 = 0.0;
  start_state(now_us, p0, v0);
  clear_stuck();
  const double phys = physical_max_deg_s();
  const double v1 = std::clamp(session[param::kGyre] * user_ddeg_s / 10.0, -phys, phys);
  halt_current_ma = opt.ch_ma;
  limp_current_ma = opt.cl_ma;
  target_deg.reset();  // no target in wheel mode (QDT empty)
  ramp = VelocityRamp::plan(v0, v1, accel_deg_s2(param::kAcceleration), accel_deg_s2(param::kDeceleration));
  ramp_start_us = now_us;
  ramp_start_deg = p0;
  motion = MotionMode::Wheel;
}

void Servo::Impl::halt(TimeUs now_us) {
  double v_unused = 0.0;
  start_state(now_us, hold_deg, v_unused);
  clear_stuck();
  halt_current_ma.reset();
  limp_current_ma.reset();
  target_deg = hold_deg;
  profile = MotionProfile::plan(hold_deg, 0.0, hold_deg, ProfileLimits{});
  profile_start_us = now_us;
  motion = MotionMode::Position;
}

Servo::Impl::MoveOptions Servo::Impl::move_options(const Frame& f, bool pulse) const {
  MoveOptions o;
  if (auto t = f.modifier(Mod::T)) {
    o.min_duration_s = std::max(0, *t) * 1e-3;
    o.force_profile = true;
  }
  if (pulse) {
    if (auto s = f.modifier(Mod::S); s && *s > 0) {
      o.max_speed_deg_s = *s * static_cast<double>(session[param::kAngularRange]) / 10.0 / kPulseSpan_us;
      o.force_profile = true;
    }
  } else if (auto sd = f.modifier(Mod::SD); sd && *sd > 0) {
    o.max_speed_deg_s = static_cast<double>(*sd);  // the page: the SD modifier is in °/s
    o.force_profile = true;
  }
  if (auto ch = f.modifier(Mod::CH)) o.ch_ma = *ch;
  if (auto cl = f.modifier(Mod::CL)) o.cl_ma = *cl;
  return o;
}

void Servo::Impl::act(const Frame& f, TimeUs now_us) {
  const bool have = f.value.has_value();
  const std::int32_t v = f.value.value_or(0);
  const bool motor_ok = safe == SafeReason::None;  // safe mode: no torque, no motion commands
  switch (f.cmd()) {
    case Cmd::Limp:
      go_limp();
      target_deg.reset();
      return;
    case Cmd::Halt:
      if (motor_ok) halt(now_us);
      return;
    case Cmd::MoveDeg:
      if (motor_ok && have) {
        pulse_move = false;
        move_to(now_us, from_user_ddeg(limit_user_ddeg(v)), move_options(f, false));
      }
      return;
    case Cmd::MoveRel:
      if (motor_ok && have) {
        pulse_move = false;
        double here_deg = 0.0, v_unused = 0.0;
        start_state(now_us, here_deg, v_unused);  // the present position (reference while tracking)
        const double base_user = to_user_ddeg(here_deg);
        move_to(now_us, from_user_ddeg(limit_user_ddeg(base_user + v)), move_options(f, false));
      }
      return;
    case Cmd::MovePulse:
      if (motor_ok && have) {
        const std::int32_t pulse = std::clamp(v, kPulseMin_us, kPulseMax_us);
        const double user = static_cast<double>(pulse - kPulseCentre_us) * session[param::kAngularRange] / kPulseSpan_us;
        pulse_move = true;
        move_to(now_us, from_user_ddeg(limit_user_ddeg(user)), move_options(f, true));
      }
      return;
    case Cmd::WheelDeg:
      if (motor_ok && have) wheel(now_us, v, move_options(f, false));
      return;
    case Cmd::WheelRpm:
      if (motor_ok && have) wheel(now_us, static_cast<double>(v) * kDegSPerRpm * 10.0, move_options(f, false));
      return;
    case Cmd::RawDutyMove:
      if (motor_ok && have) raw_duty_move(v);
      return;
    case Cmd::MaxSpeedRpm:
      if (have) session[param::kMaxSpeed] = round_i32(v * kDegSPerRpm * 10.0);
      return;
    case Cmd::Reset:
      begin_boot(now_us);
      return;
    case Cmd::Default:
      pending = Pending::Default;
      return;
    case Cmd::Update:
      pending = Pending::Update;
      return;
    case Cmd::Confirm:
      return;  // handled before dispatch; without a pending DEFAULT/UPDATE it does nothing
    default:
      return;
  }
}

physics::DriveCommand Servo::Impl::limp_command() const {
  physics::DriveCommand c;
  c.ref_position_rad = sensors.position_rad;
  return c;
}

physics::DriveCommand Servo::Impl::control(const physics::JointReading& raw, TimeUs now_us, double period_s) {
  last_now_us = now_us;
  if (state == PowerState::Off) {  // no power, no sensing: the readings stay as power_off() left them
    physics::DriveCommand off;
    off.ref_position_rad = raw.position_rad;
    return off;
  }
  sensors = raw;
  have_sensors = true;
  if (state != PowerState::Serial) return limp_command();
  protect(now_us, period_s);
  enforce_limits(now_us);
  if (motion == MotionMode::Limp) {
    // A limp servo (after boot, L, safe mode: most servos of an idle bus)
    // drives nothing: no reference to compute and nothing to be stuck on
    // (go_limp, the only way into Limp, cleared the stuck state, and only
    // update_stuck, below, sets it). The controller still sees the period,
    // so it resets as for any limp one.
    limp_step(ctrl);
    return limp_command();
  }
  return drive(now_us, period_s);
}

physics::DriveCommand Servo::Impl::drive(TimeUs now_us, double period_s) {
  double p_ref = 0.0, v_ref = 0.0;
  const ControlInput in = control_input(now_us, p_ref, v_ref);
  physics::JointReading believed = sensors;
  const double offset_rad = encoder_offset_ddeg / 10.0 * kRadPerDeg;
  believed.position_rad += offset_rad;
  physics::DriveCommand cmd = control_step(in, believed, spec.motor, period_s, ctrl);
  cmd.ref_position_rad -= offset_rad;  // the plant's frame: true angle
  if (motion == MotionMode::Limp || motion == MotionMode::RawDuty) cmd.ref_position_rad = sensors.position_rad;
  // Wheel mode: the ramp is an exact reference too (the kinematic plant follows it;
  // MuJoCo ignores the flag and follows the duty of the speed loop).
  if (motion == MotionMode::Wheel && cmd.bridge_enabled) cmd.hold_reference = true;

  update_stuck(now_us, p_ref, v_ref);
  return cmd;
}

void Servo::Impl::protect(TimeUs now_us, double period_s) {
  const SafeReason r =
      protection.update(sensors, period_s, static_cast<std::int64_t>(session[param::kCurrentSoftLimit]) * 1000);
  if (safe == SafeReason::None && r != SafeReason::None) enter_safe_mode(r);

  // CH / CL: end the move when the current reaches the modifier's value.
  if (motion == MotionMode::Limp || (!limp_current_ma && !halt_current_ma)) return;
  const double i_ma = std::fabs(sensors.motor_current_a) * 1000.0;
  const bool moving = phase(now_us) != ProfilePhase::Done || motion == MotionMode::Wheel;
  if (moving) {
    if (limp_current_ma && i_ma >= *limp_current_ma) {
      go_limp();
    } else if (halt_current_ma && i_ma >= *halt_current_ma) {
      halt(now_us);
    }
  }
}

ControlInput Servo::Impl::control_input(TimeUs now_us, double& p_ref, double& v_ref) const {
  ControlInput in;
  in.angular_stiffness = session[param::kAngularStiffness];
  in.holding_stiffness = session[param::kHoldingStiffness];
  in.max_motor_duty = session[param::kMaxMotorDuty];
  in.holding_deadband_rad = session[param::kHoldingDeadband] / 10.0 * kRadPerDeg;
  // CGM: torque maximum in per mille of the stall torque = the same share of the stall current.
  if (session[param::kTorqueMax] < 1000) in.current_limit_a = session[param::kTorqueMax] / 1000.0 * spec.stall_current_a;
  reference(now_us, p_ref, v_ref);
  switch (motion) {
    case MotionMode::Limp:
      in.mode = DriveMode::Limp;
      break;
    case MotionMode::Position:
      in.mode = DriveMode::Position;
      in.moving = phase(now_us) != ProfilePhase::Done;
      break;
    case MotionMode::FullSpeed:
      in.mode = DriveMode::FullSpeed;
      p_ref = hold_deg;
      v_ref = 0.0;
      break;
    case MotionMode::Wheel:
      in.mode = DriveMode::Wheel;
      in.wheel_velocity_rad_s = v_ref * kRadPerDeg;
      break;
    case MotionMode::RawDuty:
      in.mode = DriveMode::OpenLoop;
      in.open_loop_duty = session[param::kGyre] * raw_duty / 1000.0;
      break;
  }
  in.ref_position_rad = (p_ref + turn_base_deg) * kRadPerDeg;
  in.ref_velocity_rad_s = v_ref * kRadPerDeg;
  in.target_position_rad = ((motion == MotionMode::Wheel ? p_ref : hold_deg) + turn_base_deg) * kRadPerDeg;
  return in;
}

void Servo::Impl::raw_duty_move(std::int32_t duty_permille) {
  clear_stuck();
  halt_current_ma.reset();
  limp_current_ma.reset();
  target_deg.reset();  // open loop: no target (QDT empty)
  raw_duty = duty_permille;
  motion = MotionMode::RawDuty;
}

double Servo::Impl::accel_deg_s2(std::size_t row) const {
  return session[row] > 0 ? session[row] * kAccelUnitDegS2 : kNoRampAccelDegS2;
}

double Servo::Impl::limit_user_ddeg(double user_ddeg) const {
  if (session[param::kLimitsEnabled] == 0) return user_ddeg;
  return std::clamp(user_ddeg, static_cast<double>(session[param::kLimitNegative]),
                    static_cast<double>(session[param::kLimitPositive]));
}

bool Servo::Impl::outside_limits() const {
  if (session[param::kLimitsEnabled] == 0) return false;
  const double u = to_user_ddeg(pos_deg());
  // beyond the settle tolerance, or the holding deadband (a horn resting in the band is held)
  const double tol = std::max(kStatusThresholds.settle_error_deg * 10.0, static_cast<double>(session[param::kHoldingDeadband]));
  return u < session[param::kLimitNegative] - tol || u > session[param::kLimitPositive] + tol;
}

void Servo::Impl::enforce_limits(TimeUs now_us) {
  if (session[param::kLimitsEnabled] == 0 || safe != SafeReason::None) return;
  const double u = to_user_ddeg(pos_deg());
  switch (motion) {
    case MotionMode::Wheel:
    case MotionMode::RawDuty: {
      const double v = motion == MotionMode::Wheel ? user_velocity_ddeg_s(ramp.target_velocity_deg_s())
                                                   : static_cast<double>(raw_duty);
      if ((u >= session[param::kLimitPositive] && v > 0) || (u <= session[param::kLimitNegative] && v < 0))
        move_to(now_us, from_user_ddeg(limit_user_ddeg(u)), MoveOptions{});
      return;
    }
    case MotionMode::Position:
    case MotionMode::FullSpeed: {
      const double target_user = to_user_ddeg(hold_deg);
      if (phase(now_us) == ProfilePhase::Done && limit_user_ddeg(target_user) != target_user)
        move_to(now_us, from_user_ddeg(limit_user_ddeg(target_user)), MoveOptions{});
      return;
    }
    case MotionMode::Limp:
      return;
  }
}

}  // namespace lss::servo
