// Servo firmware: the hand-written queries (positions, speeds, identity,
// sensors, QID delay); plain parameter queries are parameter rows.
#include "emulator/servo/servo_impl.hpp"

#include <algorithm>

namespace lss::servo {

using protocol::Cmd;
using protocol::Frame;
using protocol::Kind;
using protocol::Mod;

std::int32_t Servo::Impl::pulse_of_position() const {
  const double ar = std::max(1, session[param::kAngularRange]);
  const double pulse = kPulseCentre_us + to_user_ddeg(pos_deg()) * kPulseSpan_us / ar;
  if (!std::isfinite(pulse)) return -kPulseMax_us;
  if (pulse < kPulseMin_us - 0.5) return -kPulseMin_us;
  if (pulse > kPulseMax_us + 0.5) return -kPulseMax_us;
  return std::clamp(round_i32(pulse), kPulseMin_us, kPulseMax_us);
}

double Servo::Impl::travel_speed_deg_s(TimeUs now_us) const {
  switch (motion) {
    case MotionMode::Position:
      return phase(now_us) == ProfilePhase::Done ? 0.0 : profile.cruise_speed_deg_s();
    case MotionMode::Wheel:
      return std::fabs(ramp.target_velocity_deg_s());
    case MotionMode::FullSpeed:
      return phase(now_us) == ProfilePhase::Done ? 0.0 : physical_max_deg_s();
    case MotionMode::RawDuty:
    case MotionMode::Limp:
      break;
  }
  return 0.0;
}

void Servo::Impl::answer(const Frame& f, TimeUs now_us, const ReplyFn& reply) {
  const QueryReply q{reply, session_id(), f.spec->reply, now_us + timing.reply_latency_us};
  if (!answer_motion(f, now_us, q)) answer_other(f, now_us, q);
}

bool Servo::Impl::answer_motion(const Frame& f, TimeUs now_us, const QueryReply& q) const {
  const std::int32_t variant = f.value.value_or(0);
  switch (f.cmd()) {
    case Cmd::QStatus:
      q.send(variant == 1 ? static_cast<std::int32_t>(safe) : status(now_us));
      return true;
    case Cmd::QPosDeg:
      if (variant != 3) {
        q.send(position_ddeg());
        return true;
      }
      [[fallthrough]];  // QD3: the target, as QDT
    case Cmd::QTarget:
      if (target_deg) q.send(round_i32(to_user_ddeg(*target_deg)));
      else q.send_empty();
      return true;
    case Cmd::QPosPulse:
      q.send(pulse_of_position());
      return true;
    case Cmd::QWheelDeg:
    case Cmd::QWheelRpm: {
      double ddeg_s = user_velocity_ddeg_s(vel_deg_s());
      if (variant == 3 && motion == MotionMode::Wheel)
        ddeg_s = user_velocity_ddeg_s(ramp.target_velocity_deg_s());
      q.send(f.cmd() == Cmd::QWheelDeg ? round_i32(ddeg_s) : round_i32(ddeg_s / 10.0 / kDegSPerRpm));
      return true;
    }
    case Cmd::QSpeedPulse: {
      const double ar = std::max(1, session[param::kAngularRange]);
      q.send(round_i32(user_velocity_ddeg_s(vel_deg_s()) * kPulseSpan_us / ar));
      return true;
    }
    case Cmd::QMaxSpeedDeg:
    case Cmd::QMaxSpeedRpm: {
      double ddeg_s = session[param::kMaxSpeed];
      if (variant == 1) ddeg_s = ee(param::kMaxSpeed);
      else if (variant == 2) ddeg_s = user_velocity_ddeg_s(vel_deg_s());
      else if (variant == 3) ddeg_s = travel_speed_deg_s(now_us) * 10.0;
      q.send(f.cmd() == Cmd::QMaxSpeedDeg ? round_i32(ddeg_s) : round_i32(ddeg_s / 10.0 / kDegSPerRpm));
      return true;
    }
    default:
      return false;
  }
}

void Servo::Impl::answer_other(const Frame& f, TimeUs now_us, const QueryReply& q) const {
  const std::int32_t variant = f.value.value_or(0);
  switch (f.cmd()) {
    case Cmd::QId:
      if (f.value) {  // QID<n>: delayed reply so a broadcast scan does not collide
        const TimeUs delay = kQidBaseDelay_us + static_cast<TimeUs>(q.id) * std::max<std::int32_t>(0, *f.value);
        q.reply(protocol::format_reply(q.id, q.letters, static_cast<std::int32_t>(q.id)), now_us + delay);
      } else {
        q.send(q.id);
      }
      return;
    case Cmd::QBaud: q.send(ee(param::kBaud)); return;  // reports a CB value before the RESET
    case Cmd::QFirstPos:
      if (auto it = eeprom.find(key_of(param::kFirstPosition)); it != eeprom.end()) q.send(it->second);
      else q.send_text("DIS");
      return;
    case Cmd::QModel: q.send_text(identity.model); return;
    case Cmd::QSerial: q.send(static_cast<std::int32_t>(identity.serial)); return;
    case Cmd::QFirmware:
      if (variant == 3) q.send_text(spec.firmware_dotted);
      else q.send(variant == 1 || variant == 2 ? spec.firmware_detail[variant - 1] : spec.firmware_version);
      return;
    case Cmd::QModelCode: q.send(spec.model_code); return;
    case Cmd::QCommandReply: q.send(0); return;  // actions are never acknowledged
    case Cmd::QMotorDuty: q.send(round_i32(session[param::kGyre] * sensors.duty_applied * 1000.0)); return;
    case Cmd::QVoltage: q.send(round_i32(sensors.bus_voltage_v * 1000.0)); return;
    case Cmd::QTemperature: q.send(round_i32(sensors.case_temp_c * 10.0)); return;
    case Cmd::QCurrent: q.send(round_i32(std::fabs(sensors.supply_current_a) * 1000.0)); return;
    case Cmd::QVT: q.send(spec.protection.voltage_min_mv); return;  // assumption: the low-voltage threshold
    default:
      return;
  }
}

}  // namespace lss::servo
