// Private to emulator/servo: the state of one servo's firmware (Servo::Impl)
// and its firmware constants. The methods are defined by concern:
//   servo.cpp          public API, power/boot, frame dispatch, snapshot
//   servo_session.cpp  EEPROM and session (parameter rows, CSR/CFD/CRC)
//   servo_motion.cpp   coordinates, moves, wheel, halt, actions, the control period
//   servo_status.cpp   status (Q), LED blinking, stuck/blocked, safe mode
//   servo_queries.cpp  the hand-written queries
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>

#include "emulator/servo/controller.hpp"
#include "emulator/servo/model_table.hpp"
#include "emulator/servo/motion_profile.hpp"
#include "emulator/servo/parameter_binding.hpp"
#include "emulator/servo/protection.hpp"
#include "emulator/servo/servo.hpp"

namespace lss::servo {

inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;
inline constexpr double kDegSPerRpm = 6.0;            // 360 °/min⁻¹ / 60 s
inline constexpr double kAccelUnitDegS2 = 10.0;       // AA/AD "increments of 10 °/s²"
inline constexpr std::int32_t kPulseCentre_us = 1500;
inline constexpr std::int32_t kPulseSpan_us = 2000;   // 500..2500 spans the angular range
inline constexpr std::int32_t kPulseMin_us = 500;
inline constexpr std::int32_t kPulseMax_us = 2500;
inline constexpr double kNoRampAccelDegS2 = 1e6;    // AA0/AD0: no ramp; the motor limits it
inline constexpr TimeUs kQidBaseDelay_us = 200;       // QID<n>: 200 µs + id × n µs (firmware 370)

inline std::int32_t round_i32(double x) {
  if (!std::isfinite(x)) return 0;
  const double r = std::round(x);
  if (r >= 2147483647.0) return 2147483647;
  if (r <= -2147483648.0) return -2147483647 - 1;
  return static_cast<std::int32_t>(r);
}


/// Where a query's reply goes: the replying ID, the query's letters, the earliest start.
struct QueryReply {
  const ReplyFn& reply;
  std::uint8_t id;
  std::string_view letters;
  TimeUs ready_us;
  void send(std::int32_t v) const { reply(protocol::format_reply(id, letters, v), ready_us); }
  void send_text(std::string_view t) const { reply(protocol::format_reply(id, letters, t), ready_us); }
  void send_empty() const { reply(protocol::format_reply(id, letters), ready_us); }
};

/// What the motor is doing.
enum class MotionMode : std::uint8_t { Limp, Position, FullSpeed, Wheel, RawDuty };
/// A DEFAULT or UPDATE waiting for CONFIRM.
enum class Pending : std::uint8_t { None, Default, Update };

// The members are ordered by how often the physics period touches them, and
// the object is cache-line aligned, so that a servo's period reads and writes
// few lines (251 servos a period, with mj_step evicting them in between):
//   line 0-1  the session (the period reads rows 7..21: bytes 28..88)
//   line 1    the mode flags and last_now_us, behind the session
//   line 2    the controller state and the protection accumulators
//   line 3    the sensors
//   line 4    what a moving or holding servo reads as well
// A limp servo's period touches lines 1-3, a holding one's lines 0-4 and the
// profile's header. Everything after that is read by frames, queries and boot.
struct alignas(64) Servo::Impl {
  // ------------------------------------------------- hot: every period
  Session session;
  PowerState state = PowerState::Off;
  MotionMode motion = MotionMode::Limp;  // positions are in the session frame (degrees; factory direction, multi-turn)
  SafeReason safe = SafeReason::None;
  bool have_sensors = false;
  bool stuck = false;                    // status 8 (update_stuck)
  bool blocked = false;                  // status 9
  bool pulse_move = false;               // last move was P (status 7 uses the angular range)
  Pending pending = Pending::None;
  TimeUs last_now_us = 0;
  ControllerState ctrl;
  Protection protection;
  physics::JointReading sensors;         // as the firmware reads them (encoder offset fault applied)

  // ------------------------------ hot while the motor is driven (not limp)
  const ModelSpec& spec;
  double turn_base_deg = 0.0;            // session frame = believed factory angle − turn_base_deg
  double hold_deg = 0.0;                 // FullSpeed target / Position target
  TimeUs profile_start_us = 0;
  TimeUs off_track_since_us = kNever;
  std::int32_t encoder_offset_ddeg = 0;
  std::int32_t raw_duty = 0;             // RDM: signed tenths of a percent, user direction
  std::optional<std::int32_t> halt_current_ma;  // CH of the running move
  std::optional<std::int32_t> limp_current_ma;  // CL of the running move
  MotionProfile profile;
  VelocityRamp ramp;
  TimeUs ramp_start_us = 0;
  double ramp_start_deg = 0.0;

  // -------------------------------------- cold: frames, queries, boot
  std::optional<double> target_deg;      // QDT (session frame)
  std::optional<std::uint8_t> alias;
  std::int32_t rc_mode_in_force = 0;  ///< the CRC value read at the last boot (0 serial, 1 RC position, 2 RC wheel)
  TimeUs boot_end_us = kNever;
  ServoIdentity identity;
  ServoTiming timing;
  EepromStore& store;
  ServoEventFn event_hook;  ///< Servo::set_event_hook; empty: nobody listens
  EepromImage eeprom;

  Impl(ServoIdentity id, ServoTiming t, EepromStore& s)
      : protection(model_spec(id.model).protection), spec(model_spec(id.model)), identity(std::move(id)),
        timing(t), store(s) {}  // EEPROM and session: Servo's constructor loads them

  // ---------------------------------------------------------------- EEPROM

  /// The factory image of this servo: the model's values, the identity's ID and baud.
  FactoryValues factory() const;

  /// Loads the stored image; absent keys get factory values, invalid values are
  /// corrected (a damaged value never crashes the firmware).
  void load_eeprom();

  void write_eeprom(std::size_t row, std::int32_t v);

  std::int32_t ee(std::size_t row) const;

  void session_from_eeprom() { session = lss::servo::session_from_eeprom(eeprom); }

  // ----------------------------------------------------------- coordinates

  double believed_deg() const { return sensors.position_rad * kDegPerRad + encoder_offset_ddeg / 10.0; }
  /// Present position in the session frame (degrees).
  double pos_deg() const { return believed_deg() - turn_base_deg; }
  double vel_deg_s() const { return sensors.velocity_rad_s * kDegPerRad; }
  /// Session frame (deg) → user frame (ddeg): origin, then gyre.
  double to_user_ddeg(double session_deg) const;
  double from_user_ddeg(double user_ddeg) const;
  double user_velocity_ddeg_s(double session_deg_s) const { return session[param::kGyre] * session_deg_s * 10.0; }

  /// The virtual position starts as the absolute angle: the user angle reduced to [−180°, 180°).
  void reduce_turns();

  // ---------------------------------------------------------------- power

  void begin_boot(TimeUs now_us);

  void start_session(TimeUs now_us);

  // --------------------------------------------------------------- motion

  struct MoveOptions {
    std::optional<double> max_speed_deg_s;  // SD/S modifier
    double min_duration_s = 0.0;            // T modifier
    bool force_profile = false;             // T/S/SD given: EM1 for this move
    std::optional<std::int32_t> ch_ma, cl_ma;
  };

  void clear_stuck();

  void go_limp();

  double physical_max_deg_s() const { return spec.physical_max_speed_ddeg_s / 10.0; }

  double session_max_speed_deg_s() const;

  /// The reference the controller follows now: where the profile is (session frame).
  void reference(TimeUs now_us, double& p_deg, double& v_deg_s) const;

  /// Start state of a new plan: the reference when the joint follows it, else the sensors.
  void start_state(TimeUs now_us, double& p_deg, double& v_deg_s) const;

  void move_to(TimeUs now_us, double target_session_deg, const MoveOptions& opt);

  void wheel(TimeUs now_us, double user_ddeg_s, const MoveOptions& opt);

  /// H: stop at once and hold where the joint is now (the reference while tracking it).
  void halt(TimeUs now_us);
  /// RDM: open loop at this signed duty (tenths of a percent) until the next motion command.
  void raw_duty_move(std::int32_t duty_permille);
  /// AA/AD in °/s² (0: no ramp).
  double accel_deg_s2(std::size_t row) const;
  /// A user-frame target held inside [LN, LP] when the limits are enabled.
  double limit_user_ddeg(double user_ddeg) const;
  /// Limits enabled and the horn outside [LN, LP] (beyond the settle tolerance or the CHD band).
  bool outside_limits() const;
  /// Wheel/RDM stop at a limit they run into; a hold point outside the limits moves back in.
  void enforce_limits(TimeUs now_us);
  /// The control law's input for this period, and the reference it follows (session frame).
  ControlInput control_input(TimeUs now_us, double& p_ref, double& v_ref) const;
  /// Protection and the CH/CL modifiers, once per period.
  void protect(TimeUs now_us, double period_s);

  void enter_safe_mode(SafeReason r);

  // --------------------------------------------------------------- status

  ProfilePhase phase(TimeUs now_us) const;

  bool outside_pulse_range() const;

  std::int32_t status(TimeUs now_us) const;

  bool led_blinking(TimeUs now_us) const;

  // ------------------------------------------------------------- queries

  std::int32_t position_ddeg() const { return round_i32(to_user_ddeg(pos_deg())); }

  /// QP: position as an RC pulse; outside 500..2500 → the negative end point.
  std::int32_t pulse_of_position() const;

  /// Target travel speed (QSD3/QSR3), session frame magnitude in °/s.
  double travel_speed_deg_s(TimeUs now_us) const;

  void answer(const protocol::Frame& f, TimeUs now_us, const ReplyFn& reply);
  /// Position, speed and status queries; false when f is none of them.
  bool answer_motion(const protocol::Frame& f, TimeUs now_us, const QueryReply& q) const;
  /// Identity, sensor and stored-value queries.
  void answer_other(const protocol::Frame& f, TimeUs now_us, const QueryReply& q) const;

  // ------------------------------------------------------------- actions

  MoveOptions move_options(const protocol::Frame& f, bool pulse) const;

  void act(const protocol::Frame& f, TimeUs now_us);

  // --------------------------------------------------------- configuration

  /// The hand-written configuration commands (the plain ones are parameter rows).
  void configure(const protocol::Frame& f);

  /// Set (action), store (config) or read (query) one parameter row: the value
  /// is already within the row's range (the parser applied its rule).
  void parameter_command(const protocol::Frame& f, TimeUs now_us, const ReplyFn& reply);

  std::uint8_t session_id() const { return static_cast<std::uint8_t>(session[param::kId]); }

  // ---------------------------------------------------------------- frames

  void on_frame(const protocol::Frame& f, TimeUs now_us, const ReplyFn& reply);

  // --------------------------------------------------------------- control

  physics::DriveCommand limp_command() const;

  physics::DriveCommand control(const physics::JointReading& raw, TimeUs now_us, double period_s);
  /// control()'s period of a driven (not limp) servo. Its own function so that
  /// its one command is built in the caller's return slot: a copy of the
  /// padded DriveCommand through the stack stalled on store forwarding.
  physics::DriveCommand drive(TimeUs now_us, double period_s);

  /// Stuck (8) / blocked (9): the joint stays off its reference for a while
  /// (position modes: position error; wheel mode: speed error); at full duty and
  /// not moving = blocked.
  void update_stuck(TimeUs now_us, double p_ref_deg, double v_ref_deg_s);

  // -------------------------------------------------------------- snapshot

  ServoReadout readout() const;
  ServoSnapshot snapshot() const;
};

}  // namespace lss::servo
