// The servo's binding of the parameter table (protocol/parameter_table.hpp): the
// session as one value per row, the factory image, the EEPROM fix-up, the
// session rebuilt from EEPROM and the control API's session map — each one walk
// over the rows, so adding a stored parameter adds no code here.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>

#include "emulator/servo/eeprom.hpp"
#include "protocol/parameter_table.hpp"

namespace lss::servo {

/// Row indices of the parameters that behaviour reads by name (compile-time
/// checked against the table's keys).
namespace param {
inline constexpr std::size_t kId = protocol::param_index("id");
inline constexpr std::size_t kBaud = protocol::param_index("baud");
inline constexpr std::size_t kOrigin = protocol::param_index("origin_ddeg");
inline constexpr std::size_t kAngularRange = protocol::param_index("angular_range_ddeg");
inline constexpr std::size_t kMaxSpeed = protocol::param_index("max_speed_ddeg_s");
inline constexpr std::size_t kLed = protocol::param_index("led");
inline constexpr std::size_t kGyre = protocol::param_index("gyre");
inline constexpr std::size_t kAngularStiffness = protocol::param_index("angular_stiffness");
inline constexpr std::size_t kHoldingStiffness = protocol::param_index("holding_stiffness");
inline constexpr std::size_t kAcceleration = protocol::param_index("acceleration");
inline constexpr std::size_t kDeceleration = protocol::param_index("deceleration");
inline constexpr std::size_t kMotionControl = protocol::param_index("motion_control");
inline constexpr std::size_t kBlink = protocol::param_index("blink");
inline constexpr std::size_t kMaxMotorDuty = protocol::param_index("max_motor_duty");
inline constexpr std::size_t kLimitsEnabled = protocol::param_index("limits_enabled");
inline constexpr std::size_t kLimitPositive = protocol::param_index("limit_positive_ddeg");
inline constexpr std::size_t kLimitNegative = protocol::param_index("limit_negative_ddeg");
inline constexpr std::size_t kHoldingDeadband = protocol::param_index("holding_deadband_ddeg");
inline constexpr std::size_t kTorqueMax = protocol::param_index("torque_max_permille");
inline constexpr std::size_t kCurrentSoftLimit = protocol::param_index("current_soft_limit_ms");
inline constexpr std::size_t kRcMode = protocol::param_index("rc_mode");
inline constexpr std::size_t kFirstPosition = protocol::param_index("first_position_ddeg");
inline constexpr std::size_t kBroadcastSlotCount = protocol::param_index("broadcast_slot_count");
inline constexpr std::size_t kBroadcastSlot = protocol::param_index("broadcast_slot");
}  // namespace param

/// The key of a row, as the EEPROM image spells it (made once per row, so a
/// lookup with it builds no string).
const std::string& key_of(std::size_t row);

/// The session's configuration values, one per parameter row (rows without a
/// session value keep 0): what actions change, what RESET restores.
struct Session {
  std::array<std::int32_t, protocol::kParamCount> values{};
  std::int32_t operator[](std::size_t row) const { return values[row]; }
  std::int32_t& operator[](std::size_t row) { return values[row]; }
};

/// Factory values per row (the model's defaults; identity rows are set by the servo).
using FactoryValues = std::array<std::int32_t, protocol::kParamCount>;

/// The factory EEPROM image: every row with a factory value.
EepromImage factory_image(const FactoryValues& factory);

/// Absent keys get factory values; a stored value the row does not accept is
/// replaced by the factory value, or clamped into range for a row without one
/// (first position). Unknown keys are kept.
EepromImage fix_up_eeprom(const EepromImage& stored, const FactoryValues& factory);

/// THE place a session is built from EEPROM (power-on, RESET, DEFAULT);
/// session-only rows (not stored) get their table default.
Session session_from_eeprom(const EepromImage& image);

/// Sets the session-only rows (not stored) back to their defaults (power-off).
void clear_session_only(Session& session);

/// The session values by key, for the control API (rows with a session value).
std::map<std::string, std::int32_t> session_map(const Session& session);

}  // namespace lss::servo
