// The firmware's motion-profile generator: trapezoid or triangle velocity
// profiles from a max speed and acceleration/deceleration limits, starting from
// any position and velocity (so a new target mid-move replans smoothly), timed
// moves that never finish early, and a velocity ramp for wheel mode.
// Pure: no clock, no state beyond the plan; time is an argument in seconds from
// the start of the plan. Units: degrees, degrees per second, degrees per second².
#pragma once

#include <array>
#include <cstdint>

namespace lss::servo {

/// Which part of a profile a sample belongs to (maps to Q statuses 3, 4, 5, 6).
enum class ProfilePhase : std::uint8_t { Accelerating, Traveling, Decelerating, Done };

/// Limits of one move. Non-positive or non-finite values are raised to a tiny minimum.
struct ProfileLimits {
  double max_speed_deg_s = 360.0;
  double accel_deg_s2 = 1000.0;
  double decel_deg_s2 = 1000.0;
};

/// The reference at one instant.
struct ProfileSample {
  double position_deg = 0.0;
  double velocity_deg_s = 0.0;
  ProfilePhase phase = ProfilePhase::Done;
};

/// A planned point-to-point move: a few constant-acceleration segments.
class MotionProfile {
 public:
  /// An empty plan that reports Done at position 0.
  MotionProfile() = default;

  /// Plans from (start_deg, start_velocity_deg_s) to target_deg within `limits`.
  /// With min_duration_s > 0 (the T modifier) the cruise speed is lowered so the
  /// move lasts at least that long; when the limits make it longer, it is longer.
  static MotionProfile plan(double start_deg, double start_velocity_deg_s, double target_deg,
                            const ProfileLimits& limits, double min_duration_s = 0.0);

  /// The reference t_s seconds after the start of the plan (clamped to [0, end]).
  ProfileSample sample(double t_s) const;

  /// Time from the start to the end of the move.
  double duration_s() const { return duration_s_; }
  double target_deg() const { return target_deg_; }
  /// Highest |velocity| the plan reaches.
  double peak_speed_deg_s() const;
  /// Cruise speed chosen by the planner (target travel speed, QSD3).
  double cruise_speed_deg_s() const { return cruise_speed_deg_s_; }

 private:
  struct Segment {
    double t0_s = 0.0;        // start time from the start of the plan
    double duration_s = 0.0;
    double p0_deg = 0.0;
    double v0_deg_s = 0.0;
    double accel_deg_s2 = 0.0;
  };
  static constexpr std::size_t kMaxSegments = 8;

  void push(double duration_s, double accel_deg_s2);
  void build(double p_deg, double v_deg_s, double target_deg, double cruise_deg_s, double accel,
             double decel, int depth);

  // What sample() reads at every period first (a finished profile reads only
  // these), so that a holding servo touches one line of its profile.
  std::size_t count_ = 0;
  double duration_s_ = 0.0;
  double target_deg_ = 0.0;
  double start_deg_ = 0.0;
  double start_velocity_deg_s_ = 0.0;
  double cruise_speed_deg_s_ = 0.0;
  // position/velocity at the end of the last pushed segment while building
  double end_p_deg_ = 0.0;
  double end_v_deg_s_ = 0.0;
  std::array<Segment, kMaxSegments> segments_{};
};

/// Wheel mode: velocity ramps from the current speed to a target speed at the
/// acceleration limit (speed magnitude rising) or deceleration limit (falling).
class VelocityRamp {
 public:
  VelocityRamp() = default;
  static VelocityRamp plan(double start_velocity_deg_s, double target_velocity_deg_s, double accel_deg_s2,
                           double decel_deg_s2);
  /// Velocity, phase and the displacement since the start of the ramp.
  ProfileSample sample(double t_s) const;
  double target_velocity_deg_s() const { return v1_; }
  double duration_s() const;

 private:
  // Up to two pieces: decelerate through zero (sign change), then accelerate.
  double v0_ = 0.0, v1_ = 0.0;
  double t_split_s_ = 0.0;  // end of the first piece
  double rate1_ = 0.0;      // signed acceleration of the first piece
  double t_end_s_ = 0.0;
  double rate2_ = 0.0;      // signed acceleration of the second piece
  double v_split_ = 0.0;
};

}  // namespace lss::servo
