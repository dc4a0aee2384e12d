// The names of a servo's EEPROM values (EepromImage keys): what servo.cpp
// reads and writes, and what a config file's initial `eeprom` table may set.
#pragma once

#include <array>
#include <string_view>

namespace lss::servo::key {

inline constexpr const char* kId = "id";
inline constexpr const char* kBaud = "baud";
inline constexpr const char* kOrigin = "origin_ddeg";
inline constexpr const char* kAngularRange = "angular_range_ddeg";
inline constexpr const char* kMaxSpeed = "max_speed_ddeg_s";
inline constexpr const char* kLed = "led";
inline constexpr const char* kGyre = "gyre";
inline constexpr const char* kAngularStiffness = "angular_stiffness";
inline constexpr const char* kHoldingStiffness = "holding_stiffness";
inline constexpr const char* kAcceleration = "acceleration";
inline constexpr const char* kDeceleration = "deceleration";
inline constexpr const char* kMotionControl = "motion_control";
inline constexpr const char* kBlink = "blink";
inline constexpr const char* kFilterPositionCount = "filter_position_count";
inline constexpr const char* kMaxMotorDuty = "max_motor_duty";
inline constexpr const char* kIpe = "ipe";
inline constexpr const char* kRcMode = "rc_mode";
inline constexpr const char* kFirstPosition = "first_position_ddeg";  ///< absent = no first position (DIS)

/// Every key, in the order the docs list them.
inline constexpr std::array<std::string_view, 18> kAll = {
    kId,         kBaud,          kOrigin, kAngularRange,        kMaxSpeed,    kLed,
    kGyre,       kAngularStiffness, kHoldingStiffness, kAcceleration, kDeceleration, kMotionControl,
    kBlink,      kFilterPositionCount, kMaxMotorDuty, kIpe,     kRcMode,      kFirstPosition};

}  // namespace lss::servo::key
