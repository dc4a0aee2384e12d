// Test rig for the servo firmware: one Servo, a memory EEPROM, frames built by
// the real protocol parser, and a trivial kinematic sensor loop (the joint follows
// the reference when the bridge holds it, else coasts at the wheel reference or
// stays put). Everything runs in virtual time; nothing sleeps.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "emulator/servo/servo.hpp"
#include "protocol/parser.hpp"

namespace lss::servo::test {

inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;
inline constexpr TimeUs kPeriodUs = 1000;
inline constexpr TimeUs kBootUs = 1'250'000;

struct Sent {
  std::string text;  // without the trailing \r
  TimeUs ready_us;
};

class Rig {
 public:
  explicit Rig(std::string model = "LSS-ST1", std::uint32_t serial = 1001, std::uint8_t factory_id = 0)
      : servo_(make_identity(std::move(model), serial, factory_id), ServoTiming{}, store_) {
    reading_.bus_voltage_v = 11.1;
    reading_.case_temp_c = 30.0;
    reading_.winding_temp_c = 30.0;
    reading_.supply_current_a = 0.05;
  }

  static ServoIdentity make_identity(std::string model, std::uint32_t serial, std::uint8_t factory_id) {
    ServoIdentity id;
    id.model = std::move(model);
    id.serial = serial;
    id.factory_id = factory_id;
    return id;
  }

  /// Power on at now and run past the boot delay.
  void boot() {
    servo_.power_on(now_);
    run_for(kBootUs + 2 * kPeriodUs);
  }

  /// Parses `text` (a '\r' is appended) and hands every frame to the servo at now.
  void send(const std::string& text) {
    const std::string line = text + "\r";
    for (char c : line) {
      if (auto f = parser_.push(static_cast<std::uint8_t>(c))) {
        servo_.on_frame(*f, now_, [this](const protocol::Reply& r, TimeUs ready) {
          std::string s(r.view());
          if (!s.empty() && s.back() == '\r') s.pop_back();
          replies_.push_back({s, ready});
        });
      }
    }
  }

  /// Sends a query and returns its single reply ("" and a test failure if none or several).
  std::string query(const std::string& text) {
    replies_.clear();
    send(text);
    if (replies_.size() != 1) {
      ADD_FAILURE() << text << " → " << replies_.size() << " replies";
      return {};
    }
    return replies_.front().text;
  }

  /// Sends and expects silence.
  bool silent(const std::string& text) {
    replies_.clear();
    send(text);
    return replies_.empty();
  }

  /// One physics period: timers, control, then the kinematic joint.
  void step() {
    now_ += kPeriodUs;
    servo_.tick(now_);
    last_cmd_ = servo_.control(reading_, now_, kPeriodUs * 1e-6);
    if (locked_) {
      reading_.velocity_rad_s = 0.0;
      reading_.duty_applied = last_cmd_.bridge_enabled ? locked_duty_ : 0.0;
      return;
    }
    const double old = reading_.position_rad;
    if (speed_cap_rad_s_ > 0.0 && last_cmd_.bridge_enabled) {  // a motor too weak for the profile
      const double step_rad = speed_cap_rad_s_ * kPeriodUs * 1e-6;
      const double want = last_cmd_.ref_position_rad - old;
      const double moved = std::fabs(want) > step_rad ? std::copysign(step_rad, want) : want;
      reading_.position_rad = old + moved;
      reading_.velocity_rad_s = moved / (kPeriodUs * 1e-6);
      reading_.duty_applied = std::fabs(want) > step_rad ? std::copysign(0.97, want) : last_cmd_.duty;
      return;
    }
    if (last_cmd_.bridge_enabled && last_cmd_.hold_reference) {
      reading_.position_rad = last_cmd_.ref_position_rad;
      reading_.velocity_rad_s = last_cmd_.ref_velocity_rad_s;
    } else if (last_cmd_.bridge_enabled) {
      reading_.velocity_rad_s = last_cmd_.ref_velocity_rad_s;
      reading_.position_rad = old + reading_.velocity_rad_s * kPeriodUs * 1e-6;
    } else {
      reading_.velocity_rad_s = free_velocity_rad_s_;
      reading_.position_rad = old + free_velocity_rad_s_ * kPeriodUs * 1e-6;
    }
    reading_.duty_applied = last_cmd_.duty;
  }

  void run_for(TimeUs us) {
    const TimeUs end = now_ + us;
    while (now_ < end) step();
  }

  /// Runs until the servo reports holding (6), at most max_us.
  void settle(TimeUs max_us = 20'000'000) {
    const TimeUs end = now_ + max_us;
    while (now_ < end && servo_.snapshot().status != 6) step();
  }

  double position_deg() const { return reading_.position_rad / kRadPerDeg; }

  Servo& servo() { return servo_; }
  MemoryEepromStore& store() { return store_; }
  physics::JointReading& reading() { return reading_; }
  const physics::DriveCommand& last_command() const { return last_cmd_; }
  std::vector<Sent>& replies() { return replies_; }
  TimeUs now() const { return now_; }
  void set_now(TimeUs t) { now_ = t; }
  /// A limp horn turned by hand at this speed.
  void set_free_velocity_deg_s(double v) { free_velocity_rad_s_ = v * kRadPerDeg; }
  /// The joint turns at most this fast, at full duty when the reference runs away (0: no cap).
  void set_speed_cap_deg_s(double v) { speed_cap_rad_s_ = v * kRadPerDeg; }
  /// Joint locked: it does not move; the plant reports this duty while driven.
  void lock(bool on, double duty = 0.97) {
    locked_ = on;
    locked_duty_ = duty;
  }

 private:
  MemoryEepromStore store_;
  Servo servo_;
  protocol::Parser parser_;
  physics::JointReading reading_;
  physics::DriveCommand last_cmd_;
  std::vector<Sent> replies_;
  TimeUs now_ = 0;
  double free_velocity_rad_s_ = 0.0;
  double speed_cap_rad_s_ = 0.0;
  bool locked_ = false;
  double locked_duty_ = 0.97;
};

/// "*0QD900" → 900 (the number after the letters); a test failure if it is not one.
inline long reply_value(const std::string& reply, const std::string& prefix) {
  if (reply.rfind(prefix, 0) != 0) {
    ADD_FAILURE() << "reply '" << reply << "' does not start with '" << prefix << "'";
    return -999999;
  }
  return std::stol(reply.substr(prefix.size()));
}

}  // namespace lss::servo::test
