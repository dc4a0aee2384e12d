// Servo firmware: status (Q 0-10), LED blinking, stuck/blocked detection and
// safe-mode entry.
#include "emulator/servo/servo_impl.hpp"

#include <algorithm>

namespace lss::servo {

using protocol::Cmd;
using protocol::Frame;
using protocol::Kind;
using protocol::Mod;

void Servo::Impl::enter_safe_mode(SafeReason r) {
  safe = r;
  go_limp();
  target_deg.reset();
  if (event_hook) event_hook({ServoEvent::Kind::SafeModeEntered, last_now_us, static_cast<std::int32_t>(r)});
}

ProfilePhase Servo::Impl::phase(TimeUs now_us) const {
  switch (motion) {
    case MotionMode::Position:
      return profile.sample((now_us - profile_start_us) * 1e-6).phase;
    case MotionMode::Wheel:
      return ramp.sample((now_us - ramp_start_us) * 1e-6).phase;
    case MotionMode::FullSpeed:
      return std::fabs(hold_deg - pos_deg()) > kStatusThresholds.settle_error_deg ? ProfilePhase::Traveling
                                                                                  : ProfilePhase::Done;
    case MotionMode::RawDuty:  // open loop: travelling while it turns
      return std::fabs(vel_deg_s()) > kStatusThresholds.free_speed_deg_s ? ProfilePhase::Traveling
                                                                         : ProfilePhase::Done;
    case MotionMode::Limp:
      break;
  }
  return ProfilePhase::Done;
}

bool Servo::Impl::outside_pulse_range() const {
  const std::int32_t p = pulse_of_position();
  return p < 0;
}

std::int32_t Servo::Impl::status(TimeUs now_us) const {
  if (state != PowerState::Serial) return 0;
  if (safe != SafeReason::None) return 10;
  if (motion == MotionMode::Limp)
    return std::fabs(vel_deg_s()) > kStatusThresholds.free_speed_deg_s ? 2 : 1;
  if (outside_limits()) return 7;  // held (or pushed) outside [LN, LP]: being driven back
  if (blocked) return 9;
  if (stuck) return 8;
  switch (phase(now_us)) {
    case ProfilePhase::Accelerating: return 3;
    case ProfilePhase::Traveling: return 4;
    case ProfilePhase::Decelerating: return 5;
    case ProfilePhase::Done: break;
  }
  if (pulse_move && motion == MotionMode::Position && outside_pulse_range()) return 7;
  return 6;
}

bool Servo::Impl::led_blinking(TimeUs now_us) const {
  if (state != PowerState::Serial) return false;
  if (safe != SafeReason::None) return true;  // the page: the LED flashes red in safe mode
  switch (status(now_us)) {
    case 1: return session[param::kBlink] & 1;
    case 6: return session[param::kBlink] & 2;
    case 3: return session[param::kBlink] & 4;
    case 5: return session[param::kBlink] & 8;
    case 2: return session[param::kBlink] & 16;
    case 4: return session[param::kBlink] & 32;
    default: return false;
  }
}

void Servo::Impl::update_stuck(TimeUs now_us, double p_ref_deg, double v_ref_deg_s) {
  const StatusThresholds& th = kStatusThresholds;
  bool off = false;
  switch (motion) {
    case MotionMode::Position:
      off = std::fabs(p_ref_deg - pos_deg()) > th.stuck_error_deg;
      break;
    case MotionMode::FullSpeed:
      off = std::fabs(p_ref_deg - pos_deg()) > th.stuck_error_deg && std::fabs(vel_deg_s()) < th.free_speed_deg_s;
      break;
    case MotionMode::Wheel:
      off = std::fabs(v_ref_deg_s - vel_deg_s()) > std::max(th.free_speed_deg_s, 0.5 * std::fabs(v_ref_deg_s));
      break;
    case MotionMode::RawDuty:  // open loop: no reference to be off
    case MotionMode::Limp:
      break;
  }
  if (!off) {
    clear_stuck();
    return;
  }
  if (off_track_since_us == kNever) off_track_since_us = now_us;
  if (now_us - off_track_since_us >= kStatusThresholds.stuck_time_us) {
    const double cap = std::clamp(spec.motor.duty_limit, 0.0, 1.0) * std::clamp(session[param::kMaxMotorDuty], 0, 1023) / 1023.0;
    // Blocked: at full duty and not moving (stalled). Stuck: off track otherwise
    // (e.g. moving, but slower than the profile asks).
    const bool full_duty = cap > 0.0 && std::fabs(sensors.duty_applied) >= kStatusThresholds.blocked_duty_fraction * cap;
    blocked = full_duty && std::fabs(vel_deg_s()) < kStatusThresholds.free_speed_deg_s;
    stuck = !blocked;
  }
}

}  // namespace lss::servo
