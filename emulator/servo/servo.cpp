// The LSS firmware state machine (see servo.hpp): power states, boot silence,
// session vs EEPROM, every command of the protocol table, the motion profile,
// status, protection (safe mode). No clock: every entry point takes now_us.
#include "emulator/servo/servo.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "emulator/servo/controller.hpp"
#include "emulator/servo/model_table.hpp"
#include "emulator/servo/motion_profile.hpp"
#include "emulator/servo/parameters.hpp"
#include "emulator/servo/protection.hpp"
#include "protocol/bauds.hpp"

namespace lss::servo {
namespace {

using protocol::Cmd;
using protocol::Frame;
using protocol::Kind;
using protocol::Mod;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr double kDegSPerRpm = 6.0;            // 360 °/min⁻¹ / 60 s
constexpr double kAccelUnitDegS2 = 10.0;       // AA/AD "increments of 10 °/s²"
constexpr std::int32_t kPulseCentre_us = 1500;
constexpr std::int32_t kPulseSpan_us = 2000;   // 500..2500 spans the angular range
constexpr std::int32_t kPulseMin_us = 500;
constexpr std::int32_t kPulseMax_us = 2500;
constexpr TimeUs kQidBaseDelay_us = 200;       // QID<n>: 200 µs + id × n µs (firmware 370)

std::int32_t round_i32(double x) {
  if (!std::isfinite(x)) return 0;
  const double r = std::round(x);
  if (r >= 2147483647.0) return 2147483647;
  if (r <= -2147483648.0) return -2147483647 - 1;
  return static_cast<std::int32_t>(r);
}

enum class MotionMode : std::uint8_t { Limp, Position, FullSpeed, Wheel };
enum class Pending : std::uint8_t { None, Default, Update };

}  // namespace

struct Servo::Impl {
  ServoIdentity identity;
  ServoTiming timing;
  EepromStore& store;
  const ModelSpec& spec;

  PowerState state = PowerState::Off;
  std::int32_t rc_mode_in_force = 0;  ///< the CRC value read at the last boot (0 serial, 1 RC position, 2 RC wheel)
  TimeUs boot_end_us = kNever;
  TimeUs last_now_us = 0;
  EepromImage eeprom;
  Session session;
  Pending pending = Pending::None;

  // Sensors as the firmware reads them (encoder offset fault applied).
  physics::JointReading sensors;
  bool have_sensors = false;
  std::optional<std::uint8_t> alias;
  std::int32_t encoder_offset_ddeg = 0;
  double turn_base_deg = 0.0;  // session frame = believed factory angle − turn_base_deg

  // Motion, in the session frame (degrees; factory direction, multi-turn).
  MotionMode motion = MotionMode::Limp;
  MotionProfile profile;
  TimeUs profile_start_us = 0;
  VelocityRamp ramp;
  TimeUs ramp_start_us = 0;
  double ramp_start_deg = 0.0;
  double hold_deg = 0.0;                 // FullSpeed target / Position target
  std::optional<double> target_deg;      // QDT (session frame)
  std::optional<std::int32_t> halt_current_ma;  // CH of the running move
  std::optional<std::int32_t> limp_current_ma;  // CL of the running move
  bool pulse_move = false;               // last move was P (status 7 uses the angular range)

  // Protection and status detection.
  Protection protection;
  SafeReason safe = SafeReason::None;
  TimeUs off_track_since_us = kNever;
  bool stuck = false;
  bool blocked = false;
  ControllerState ctrl;

  Impl(ServoIdentity id, ServoTiming t, EepromStore& s)
      : identity(std::move(id)), timing(t), store(s), spec(model_spec(identity.model)),
        protection(spec.protection) {
    eeprom = factory_image(factory());
    session_from_eeprom();
  }

  // ---------------------------------------------------------------- EEPROM

  /// The factory image of this servo: the model's values, the identity's ID and baud.
  FactoryValues factory() const {
    FactoryValues f = spec.factory;
    f[param::kId] = identity.factory_id;
    f[param::kBaud] = static_cast<std::int32_t>(identity.factory_baud);
    return f;
  }

  /// Loads the stored image; absent keys get factory values, invalid values are
  /// corrected (a damaged value never crashes the firmware).
  void load_eeprom() {
    eeprom = fix_up_eeprom(store.load(identity.serial).value_or(EepromImage{}), factory());
  }

  void write_eeprom(std::size_t row, std::int32_t v) {
    eeprom[key_of(row)] = v;
    store.save(identity.serial, eeprom);
  }

  std::int32_t ee(std::size_t row) const {
    auto it = eeprom.find(key_of(row));
    return it == eeprom.end() ? 0 : it->second;
  }

  void session_from_eeprom() { session = lss::servo::session_from_eeprom(eeprom); }

  // ----------------------------------------------------------- coordinates

  double believed_deg() const { return sensors.position_rad * kDegPerRad + encoder_offset_ddeg / 10.0; }
  /// Present position in the session frame (degrees).
  double pos_deg() const { return believed_deg() - turn_base_deg; }
  double vel_deg_s() const { return sensors.velocity_rad_s * kDegPerRad; }
  /// Session frame (deg) → user frame (ddeg): origin, then gyre.
  double to_user_ddeg(double session_deg) const {
    return session[param::kGyre] * (session_deg * 10.0 - session[param::kOrigin]);
  }
  double from_user_ddeg(double user_ddeg) const {
    return (session[param::kOrigin] + session[param::kGyre] * user_ddeg) / 10.0;
  }
  double user_velocity_ddeg_s(double session_deg_s) const { return session[param::kGyre] * session_deg_s * 10.0; }

  /// The virtual position starts as the absolute angle: the user angle reduced to [−180°, 180°).
  void reduce_turns() {
    turn_base_deg = 0.0;
    const double user_deg = to_user_ddeg(pos_deg()) / 10.0;
    const double turns = std::floor((user_deg + 180.0) / 360.0);
    turn_base_deg = std::isfinite(turns) ? session[param::kGyre] * turns * 360.0 : 0.0;
  }

  // ---------------------------------------------------------------- power

  void begin_boot(TimeUs now_us) {
    state = PowerState::Booting;
    boot_end_us = now_us + std::max<TimeUs>(0, timing.boot_delay_us);
    pending = Pending::None;
    go_limp();
    target_deg.reset();
  }

  void start_session(TimeUs now_us) {
    boot_end_us = kNever;
    load_eeprom();
    session_from_eeprom();
    safe = SafeReason::None;
    protection.reset();
    clear_stuck();
    ctrl = ControllerState{};
    reduce_turns();
    go_limp();
    target_deg.reset();
    const std::int32_t rc = ee(param::kRcMode);
    rc_mode_in_force = (rc == 1 || rc == 2) ? rc : 0;
    state = rc_mode_in_force != 0 ? PowerState::Rc : PowerState::Serial;
    if (state == PowerState::Serial) {
      if (auto it = eeprom.find(key_of(param::kFirstPosition)); it != eeprom.end())
        move_to(now_us, from_user_ddeg(it->second), MoveOptions{});
    }
  }

  // --------------------------------------------------------------- motion

  struct MoveOptions {
    std::optional<double> max_speed_deg_s;  // SD/S modifier
    double min_duration_s = 0.0;            // T modifier
    bool force_profile = false;             // T/S/SD given: EM1 for this move
    std::optional<std::int32_t> ch_ma, cl_ma;
  };

  void clear_stuck() {
    off_track_since_us = kNever;
    stuck = blocked = false;
  }

  void go_limp() {
    motion = MotionMode::Limp;
    halt_current_ma.reset();
    limp_current_ma.reset();
    clear_stuck();
  }

  double physical_max_deg_s() const { return spec.physical_max_speed_ddeg_s / 10.0; }

  double session_max_speed_deg_s() const {
    const double phys = physical_max_deg_s();
    if (session[param::kMaxSpeed] <= 0) return phys;  // SD0: no session limit below the physical one
    return std::min(phys, session[param::kMaxSpeed] / 10.0);
  }

  /// The reference the controller follows now: where the profile is (session frame).
  void reference(TimeUs now_us, double& p_deg, double& v_deg_s) const {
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
      case MotionMode::Limp:
        break;
    }
    p_deg = pos_deg();
    v_deg_s = vel_deg_s();
  }

  /// Start state of a new plan: the reference when the joint follows it, else the sensors.
  void start_state(TimeUs now_us, double& p_deg, double& v_deg_s) const {
    reference(now_us, p_deg, v_deg_s);
    if (std::fabs(p_deg - pos_deg()) > kStatusThresholds.stuck_error_deg) {
      p_deg = pos_deg();
      v_deg_s = vel_deg_s();
    }
  }

  void move_to(TimeUs now_us, double target_session_deg, const MoveOptions& opt) {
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
    lim.accel_deg_s2 = session[param::kAcceleration] * kAccelUnitDegS2;
    lim.decel_deg_s2 = session[param::kDeceleration] * kAccelUnitDegS2;
    profile = MotionProfile::plan(p0, v0, target_session_deg, lim, opt.min_duration_s);
    profile_start_us = now_us;
    motion = MotionMode::Position;
  }

  void wheel(TimeUs now_us, double user_ddeg_s, const MoveOptions& opt) {
    double p0 = 0.0, v0 = 0.0;
    start_state(now_us, p0, v0);
    clear_stuck();
    const double phys = physical_max_deg_s();
    const double v1 = std::clamp(session[param::kGyre] * user_ddeg_s / 10.0, -phys, phys);
    halt_current_ma = opt.ch_ma;
    limp_current_ma = opt.cl_ma;
    target_deg.reset();  // no target in wheel mode (QDT empty)
    ramp = VelocityRamp::plan(v0, v1, session[param::kAcceleration] * kAccelUnitDegS2,
                              session[param::kDeceleration] * kAccelUnitDegS2);
    ramp_start_us = now_us;
    ramp_start_deg = p0;
    motion = MotionMode::Wheel;
  }

  /// H: stop at once and hold where the joint is now (the reference while tracking it).
  void halt(TimeUs now_us) {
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

  void enter_safe_mode(SafeReason r) {
    safe = r;
    go_limp();
    target_deg.reset();
  }

  // --------------------------------------------------------------- status

  ProfilePhase phase(TimeUs now_us) const {
    switch (motion) {
      case MotionMode::Position:
        return profile.sample((now_us - profile_start_us) * 1e-6).phase;
      case MotionMode::Wheel:
        return ramp.sample((now_us - ramp_start_us) * 1e-6).phase;
      case MotionMode::FullSpeed:
        return std::fabs(hold_deg - pos_deg()) > kStatusThresholds.settle_error_deg ? ProfilePhase::Traveling
                                                                                    : ProfilePhase::Done;
      case MotionMode::Limp:
        break;
    }
    return ProfilePhase::Done;
  }

  bool outside_pulse_range() const {
    const std::int32_t p = pulse_of_position();
    return p < 0;
  }

  std::int32_t status(TimeUs now_us) const {
    if (state != PowerState::Serial) return 0;
    if (safe != SafeReason::None) return 10;
    if (motion == MotionMode::Limp)
      return std::fabs(vel_deg_s()) > kStatusThresholds.free_speed_deg_s ? 2 : 1;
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

  bool led_blinking(TimeUs now_us) const {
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

  // ------------------------------------------------------------- queries

  std::int32_t position_ddeg() const { return round_i32(to_user_ddeg(pos_deg())); }

  /// QP: position as an RC pulse; outside 500..2500 → the negative end point.
  std::int32_t pulse_of_position() const {
    const double ar = std::max(1, session[param::kAngularRange]);
    const double pulse = kPulseCentre_us + to_user_ddeg(pos_deg()) * kPulseSpan_us / ar;
    if (!std::isfinite(pulse)) return -kPulseMax_us;
    if (pulse < kPulseMin_us - 0.5) return -kPulseMin_us;
    if (pulse > kPulseMax_us + 0.5) return -kPulseMax_us;
    return std::clamp(round_i32(pulse), kPulseMin_us, kPulseMax_us);
  }

  /// Target travel speed (QSD3/QSR3), session frame magnitude in °/s.
  double travel_speed_deg_s(TimeUs now_us) const {
    switch (motion) {
      case MotionMode::Position:
        return phase(now_us) == ProfilePhase::Done ? 0.0 : profile.cruise_speed_deg_s();
      case MotionMode::Wheel:
        return std::fabs(ramp.target_velocity_deg_s());
      case MotionMode::FullSpeed:
        return phase(now_us) == ProfilePhase::Done ? 0.0 : physical_max_deg_s();
      case MotionMode::Limp:
        break;
    }
    return 0.0;
  }

  void answer(const Frame& f, TimeUs now_us, const ReplyFn& reply) {
    const std::string_view letters = f.spec->reply.empty() ? f.spec->letters : f.spec->reply;
    const std::int32_t variant = f.value.value_or(0);
    const std::uint8_t id = session_id();
    const TimeUs ready = now_us + timing.reply_latency_us;
    auto send = [&](std::int32_t v) { reply(protocol::format_reply(id, letters, v), ready); };
    auto send_text = [&](std::string_view t) { reply(protocol::format_reply(id, letters, t), ready); };

    switch (f.cmd()) {
      case Cmd::QStatus:
        send(variant == 1 ? static_cast<std::int32_t>(safe) : status(now_us));
        return;
      case Cmd::QPosDeg:
        if (variant == 3) {
          if (target_deg) send(round_i32(to_user_ddeg(*target_deg)));
          else reply(protocol::format_reply(id, letters), ready);
          return;
        }
        send(position_ddeg());
        return;
      case Cmd::QTarget:
        if (target_deg) send(round_i32(to_user_ddeg(*target_deg)));
        else reply(protocol::format_reply(id, letters), ready);
        return;
      case Cmd::QPosPulse:
        send(pulse_of_position());
        return;
      case Cmd::QWheelDeg:
      case Cmd::QWheelRpm: {
        double ddeg_s = user_velocity_ddeg_s(vel_deg_s());
        if (variant == 3 && motion == MotionMode::Wheel)
          ddeg_s = user_velocity_ddeg_s(ramp.target_velocity_deg_s());
        send(f.cmd() == Cmd::QWheelDeg ? round_i32(ddeg_s) : round_i32(ddeg_s / 10.0 / kDegSPerRpm));
        return;
      }
      case Cmd::QSpeedPulse: {
        const double ar = std::max(1, session[param::kAngularRange]);
        send(round_i32(user_velocity_ddeg_s(vel_deg_s()) * kPulseSpan_us / ar));
        return;
      }
      case Cmd::QMaxSpeedDeg:
      case Cmd::QMaxSpeedRpm: {
        double ddeg_s = session[param::kMaxSpeed];
        if (variant == 1) ddeg_s = ee(param::kMaxSpeed);
        else if (variant == 2) ddeg_s = user_velocity_ddeg_s(vel_deg_s());
        else if (variant == 3) ddeg_s = travel_speed_deg_s(now_us) * 10.0;
        send(f.cmd() == Cmd::QMaxSpeedDeg ? round_i32(ddeg_s) : round_i32(ddeg_s / 10.0 / kDegSPerRpm));
        return;
      }
      case Cmd::QId:
        if (f.value) {  // QID<n>: delayed reply so a broadcast scan does not collide
          const TimeUs delay = kQidBaseDelay_us + static_cast<TimeUs>(id) * std::max<std::int32_t>(0, *f.value);
          reply(protocol::format_reply(id, letters, static_cast<std::int32_t>(id)), now_us + delay);
        } else {
          send(id);
        }
        return;
      case Cmd::QBaud: send(ee(param::kBaud)); return;  // reports a CB value before the RESET
      case Cmd::QFirstPos:
        if (auto it = eeprom.find(key_of(param::kFirstPosition)); it != eeprom.end()) send(it->second);
        else send_text("DIS");
        return;
      case Cmd::QModel: send_text(identity.model); return;
      case Cmd::QSerial: send(static_cast<std::int32_t>(identity.serial)); return;
      case Cmd::QFirmware:
        send(variant >= 1 && variant <= 3 ? spec.firmware_detail[variant - 1] : spec.firmware_version);
        return;
      case Cmd::QVoltage: send(round_i32(sensors.bus_voltage_v * 1000.0)); return;
      case Cmd::QTemperature: send(round_i32(sensors.case_temp_c * 10.0)); return;
      case Cmd::QCurrent: send(round_i32(std::fabs(sensors.supply_current_a) * 1000.0)); return;
      case Cmd::QVT: send(spec.protection.voltage_min_mv); return;  // assumption: the low-voltage threshold
      default:
        return;
    }
  }

  // ------------------------------------------------------------- actions

  MoveOptions move_options(const Frame& f, bool pulse) const {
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

  void act(const Frame& f, TimeUs now_us) {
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
          move_to(now_us, from_user_ddeg(v), move_options(f, false));
        }
        return;
      case Cmd::MoveRel:
        if (motor_ok && have) {
          pulse_move = false;
          double here_deg = 0.0, v_unused = 0.0;
          start_state(now_us, here_deg, v_unused);  // the present position (reference while tracking)
          const double base_user = to_user_ddeg(here_deg);
          move_to(now_us, from_user_ddeg(base_user + v), move_options(f, false));
        }
        return;
      case Cmd::MovePulse:
        if (motor_ok && have) {
          const std::int32_t pulse = std::clamp(v, kPulseMin_us, kPulseMax_us);
          const double user = static_cast<double>(pulse - kPulseCentre_us) * session[param::kAngularRange] / kPulseSpan_us;
          pulse_move = true;
          move_to(now_us, from_user_ddeg(user), move_options(f, true));
        }
        return;
      case Cmd::WheelDeg:
        if (motor_ok && have) wheel(now_us, v, move_options(f, false));
        return;
      case Cmd::WheelRpm:
        if (motor_ok && have) wheel(now_us, static_cast<double>(v) * kDegSPerRpm * 10.0, move_options(f, false));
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

  // --------------------------------------------------------- configuration

  /// The hand-written configuration commands (the plain ones are parameter rows).
  void configure(const Frame& f) {
    const bool have = f.value.has_value();
    const std::int32_t v = f.value.value_or(0);
    switch (f.cmd()) {
      case Cmd::CMaxSpeedRpm:
        if (have) {
          write_eeprom(param::kMaxSpeed, round_i32(v * kDegSPerRpm * 10.0));
          session[param::kMaxSpeed] = ee(param::kMaxSpeed);
        }
        return;
      case Cmd::CFirstPos:
        if (have) {
          write_eeprom(param::kFirstPosition, v);
        } else {
          eeprom.erase(key_of(param::kFirstPosition));
          store.save(identity.serial, eeprom);
        }
        return;
      case Cmd::CRcMode: write_eeprom(param::kRcMode, (have && (v == 1 || v == 2)) ? v : 0); return;
      default:
        return;
    }
  }

  /// Set (action), store (config) or read (query) one parameter row: the value
  /// is already within the row's range (the parser applied its rule).
  void parameter_command(const Frame& f, TimeUs now_us, const ReplyFn& reply) {
    const auto row = static_cast<std::size_t>(f.spec->param);
    const protocol::ParamSpec& p = protocol::kParams[row];
    if (f.spec->kind == Kind::Query) {
      const bool stored = f.value.value_or(0) == 1 || !p.session;
      reply(protocol::format_reply(session_id(), f.spec->reply, stored ? ee(row) : session[row]),
            now_us + timing.reply_latency_us);
      return;
    }
    std::optional<std::int32_t> v = f.value;
    if (!v && f.spec->kind == Kind::Config && p.config_value == protocol::ValueUse::Optional) v = session[row];
    if (!v || !protocol::param_value_ok(p, *v)) return;
    if (f.spec->kind == Kind::Config) write_eeprom(row, *v);
    if (f.spec->kind == Kind::Action || f.spec->changes_session) session[row] = *v;
  }

  std::uint8_t session_id() const { return static_cast<std::uint8_t>(session[param::kId]); }

  // ---------------------------------------------------------------- frames

  void on_frame(const Frame& f, TimeUs now_us, const ReplyFn& reply) {
    last_now_us = now_us;
    if (state != PowerState::Serial || f.spec == nullptr) return;
    if (f.cmd() == Cmd::Confirm) {
      const Pending p = pending;
      pending = Pending::None;
      if (p == Pending::Default) {
        eeprom = factory_image(factory());
        store.save(identity.serial, eeprom);
        begin_boot(now_us);
      } else if (p == Pending::Update) {
        state = PowerState::FirmwareUpdate;  // bootloader: silent until power-cycled
        boot_end_us = kNever;
        go_limp();
        target_deg.reset();
      }
      return;
    }
    pending = Pending::None;  // any other command cancels a pending DEFAULT/UPDATE
    if (f.cmd() == Cmd::Parameter) {
      parameter_command(f, now_us, reply);
      return;
    }
    switch (f.spec->kind) {
      case Kind::Query: answer(f, now_us, reply); return;
      case Kind::Action: act(f, now_us); return;
      case Kind::Config: configure(f); return;
      case Kind::Modifier: return;
    }
  }

  // --------------------------------------------------------------- control

  physics::DriveCommand limp_command() const {
    physics::DriveCommand c;
    c.ref_position_rad = sensors.position_rad;
    return c;
  }

  physics::DriveCommand control(const physics::JointReading& raw, TimeUs now_us, double period_s) {
    last_now_us = now_us;
    sensors = raw;
    have_sensors = true;
    if (state != PowerState::Serial) return limp_command();

    if (safe == SafeReason::None) {
      const SafeReason r = protection.update(sensors, period_s);
      if (r != SafeReason::None) enter_safe_mode(r);
    } else {
      protection.update(sensors, period_s);
    }

    // CH / CL: end the move when the current reaches the modifier's value.
    const double i_ma = std::fabs(sensors.motor_current_a) * 1000.0;
    const bool moving = phase(now_us) != ProfilePhase::Done || motion == MotionMode::Wheel;
    if (motion != MotionMode::Limp && moving) {
      if (limp_current_ma && i_ma >= *limp_current_ma) {
        go_limp();
      } else if (halt_current_ma && i_ma >= *halt_current_ma) {
        halt(now_us);
      }
    }

    ControlInput in;
    in.angular_stiffness = session[param::kAngularStiffness];
    in.holding_stiffness = session[param::kHoldingStiffness];
    in.max_motor_duty = session[param::kMaxMotorDuty];
    double p_ref = 0.0, v_ref = 0.0;
    reference(now_us, p_ref, v_ref);
    const double to_rad = kRadPerDeg;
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
        in.wheel_velocity_rad_s = v_ref * to_rad;
        break;
    }
    in.ref_position_rad = (p_ref + turn_base_deg) * to_rad;
    in.ref_velocity_rad_s = v_ref * to_rad;
    in.target_position_rad = ((motion == MotionMode::Wheel ? p_ref : hold_deg) + turn_base_deg) * to_rad;

    physics::JointReading believed = sensors;
    const double offset_rad = encoder_offset_ddeg / 10.0 * to_rad;
    believed.position_rad += offset_rad;
    physics::DriveCommand cmd = control_step(in, believed, spec.motor, period_s, ctrl);
    cmd.ref_position_rad -= offset_rad;  // the plant's frame: true angle
    if (motion == MotionMode::Limp) cmd.ref_position_rad = sensors.position_rad;
    // Wheel mode: the ramp is an exact reference too (the kinematic plant follows it;
    // MuJoCo ignores the flag and follows the duty of the speed loop).
    if (motion == MotionMode::Wheel && cmd.bridge_enabled) cmd.hold_reference = true;

    update_stuck(now_us, p_ref, v_ref);
    return cmd;
  }

  /// Stuck (8) / blocked (9): the joint stays off its reference for a while
  /// (position modes: position error; wheel mode: speed error); at full duty and
  /// not moving = blocked.
  void update_stuck(TimeUs now_us, double p_ref_deg, double v_ref_deg_s) {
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

  // -------------------------------------------------------------- snapshot

  ServoSnapshot snapshot() const {
    ServoSnapshot s;
    s.id = session_id();
    s.model = identity.model;
    s.serial = identity.serial;
    s.powered = state != PowerState::Off;
    s.power_state = state;
    s.rc_mode = state == PowerState::Rc ? rc_mode_in_force : 0;
    s.status = status(last_now_us);
    s.safe_mode_reason = static_cast<std::int32_t>(safe);
    s.position_ddeg = position_ddeg();
    if (target_deg) s.target_ddeg = round_i32(to_user_ddeg(*target_deg));
    s.velocity_ddeg_s = round_i32(user_velocity_ddeg_s(vel_deg_s()));
    s.current_ma = round_i32(std::fabs(sensors.supply_current_a) * 1000.0);
    s.voltage_mv = round_i32(sensors.bus_voltage_v * 1000.0);
    s.temperature_dc = round_i32(sensors.case_temp_c * 10.0);
    s.led = session[param::kLed];
    s.led_blinking = led_blinking(last_now_us);
    s.session = session_map(session);
    s.eeprom = std::map<std::string, std::int32_t>(eeprom.begin(), eeprom.end());
    return s;
  }
};

// ------------------------------------------------------------------ Servo

Servo::Servo(ServoIdentity identity, ServoTiming timing, EepromStore& store)
    : impl_(std::make_shared<Impl>(std::move(identity), timing, store)) {
  impl_->load_eeprom();
  impl_->session_from_eeprom();
}

void Servo::power_on(TimeUs now_us) {
  impl_->last_now_us = now_us;
  if (impl_->state != PowerState::Off) return;
  impl_->begin_boot(now_us);
}

void Servo::power_off(TimeUs now_us) {
  Impl& m = *impl_;
  m.last_now_us = now_us;
  m.state = PowerState::Off;
  m.boot_end_us = kNever;
  m.pending = Pending::None;
  m.safe = SafeReason::None;
  m.go_limp();
  m.target_deg.reset();
}

PowerState Servo::power_state() const { return impl_->state; }

bool Servo::addressed_by(std::uint8_t frame_id) const {
  const Impl& m = *impl_;
  return frame_id == m.session_id() || frame_id == protocol::kBroadcastId || (m.alias && *m.alias == frame_id);
}

void Servo::on_frame(const protocol::Frame& frame, TimeUs now_us, const ReplyFn& reply) {
  if (!addressed_by(frame.id)) return;
  impl_->on_frame(frame, now_us, reply);
}

void Servo::tick(TimeUs now_us) {
  Impl& m = *impl_;
  m.last_now_us = now_us;
  if (m.state == PowerState::Booting && now_us >= m.boot_end_us) m.start_session(now_us);
}

TimeUs Servo::next_deadline_us() const {
  return impl_->state == PowerState::Booting ? impl_->boot_end_us : kNever;
}

physics::DriveCommand Servo::control(const physics::JointReading& sensors, TimeUs now_us, double period_s) {
  return impl_->control(sensors, now_us, period_s);
}

std::uint8_t Servo::session_id() const { return impl_->session_id(); }
std::uint32_t Servo::session_baud() const { return static_cast<std::uint32_t>(impl_->session[param::kBaud]); }
const ServoIdentity& Servo::identity() const { return impl_->identity; }

void Servo::set_alias_id(std::optional<std::uint8_t> alias) { impl_->alias = alias; }
void Servo::set_encoder_offset_ddeg(std::int32_t offset_ddeg) { impl_->encoder_offset_ddeg = offset_ddeg; }

ServoSnapshot Servo::snapshot() const { return impl_->snapshot(); }

void Servo::set_stored_rc_mode(std::int32_t rc_mode) {
  impl_->write_eeprom(param::kRcMode, (rc_mode == 1 || rc_mode == 2) ? rc_mode : 0);
}

const EepromImage& Servo::eeprom() const { return impl_->eeprom; }

}  // namespace lss::servo
