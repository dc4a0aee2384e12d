// Scenario files (--scenario FILE, TOML): a timeline of control actions (add or
// remove a fault, change the environment, power a servo) validated entirely at
// load, then applied against virtual time. Scenario is pure: the daemon asks
// next_due_us() and calls apply_due(now, buses); ScenarioTimer is the thin
// Asio glue that does that on the daemon's io_context.
#pragma once

#include <utility>  // before Asio (see emulator/io/asio.hpp)

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "emulator/bus/faults.hpp"
#include "emulator/control/target.hpp"

namespace lss::control {

/// A scenario file the user got wrong: one line naming the file, the entry and the field.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What the scenario may refer to, known before the daemon starts.
struct ScenarioBusInfo {
  std::string name;                 ///< bus name ("bus0")
  std::vector<std::uint8_t> ids;    ///< factory IDs of its servos
  std::uint32_t baud = 0;           ///< bus baud (noise's bytes_per_s is at most baud/10)
};

/// One timeline entry.
struct ScenarioEvent {
  enum class Action : std::uint8_t { AddFault, RemoveFault, ClearFaults, Environment, Power };
  std::size_t index = 0;            ///< 1-based position in the file (for messages)
  std::size_t line = 0;             ///< line in the file, 0 if unknown
  TimeUs at_us = 0;                 ///< offset from the scenario's start
  Action action = Action::AddFault;
  std::size_t bus = 0;              ///< index into the buses the scenario was loaded for
  bus::FaultSpec fault;             ///< AddFault
  std::string name;                 ///< AddFault: label for a later remove_fault; RemoveFault: the label
  EnvironmentChange environment;    ///< Environment
  std::uint8_t servo = 0;           ///< Power: servo ID
  PowerAction power = PowerAction::Cycle;  ///< Power
};

class Scenario {
 public:
  /// Parses and validates TOML text; `origin` names it in messages. The first
  /// bus is the default of entries without `bus`. Throws ScenarioError.
  static Scenario parse(std::string_view text, std::string_view origin, std::span<const ScenarioBusInfo> buses);
  /// Reads and parses a file. Throws ScenarioError (also when it cannot be read).
  static Scenario load_file(const std::string& path, std::span<const ScenarioBusInfo> buses);

  /// Sets virtual time zero of the timeline (default 0: the daemon's start).
  void start_at(TimeUs start_us) { start_us_ = start_us; }
  /// The virtual time of the next pending entry, or kNever when all have run.
  TimeUs next_due_us() const;
  /// Applies every entry due at or before now_us, in order, to buses[event.bus].
  /// An entry that fails at run time (the servo's ID changed, the engine refused)
  /// is logged and skipped. Returns how many entries ran.
  std::size_t apply_due(TimeUs now_us, std::span<ControlTarget* const> buses);
  /// Single-bus convenience.
  std::size_t apply_due(TimeUs now_us, ControlTarget& bus);

  const std::vector<ScenarioEvent>& events() const { return events_; }
  std::size_t pending() const { return events_.size() - next_; }
  const std::string& origin() const { return origin_; }

 private:
  std::string origin_;
  std::vector<ScenarioEvent> events_;  ///< sorted by at_us, file order among equals
  std::size_t next_ = 0;
  TimeUs start_us_ = 0;
  std::map<std::string, std::pair<std::size_t, std::string>> fault_ids_;  ///< label → (bus, fault id)
};

/// Runs a Scenario on an io_context: sleeps until the next entry is due by the
/// daemon's clock (`now_us`: the same virtual time the buses run on), brings
/// the buses up to date (sync_now_us) and applies what is due.
class ScenarioTimer {
 public:
  ScenarioTimer(boost::asio::io_context& io, Scenario& scenario, std::vector<ControlTarget*> buses,
                std::function<TimeUs()> now_us);
  ~ScenarioTimer();
  ScenarioTimer(const ScenarioTimer&) = delete;
  ScenarioTimer& operator=(const ScenarioTimer&) = delete;

  /// Arms the timer for the first entry.
  void start();
  void stop();

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace lss::control
