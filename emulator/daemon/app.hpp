// The running daemon as other parts see it: the one io_context, the buses and
// the options. The control API (emulator/control) attaches through this
// interface; it never reaches into the daemon's wiring.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>

#include <spdlog/logger.h>

#include "emulator/bus/bus.hpp"
#include "emulator/daemon/driver.hpp"
#include "emulator/setup/options.hpp"
#include "emulator/io/asio.hpp"
#include "emulator/observe/sniffer.hpp"
#include "emulator/time.hpp"

namespace lss::daemon {

/// The running daemon. Everything happens on the thread running io(); no locking.
class App {
 public:
  virtual ~App() = default;

  /// The one io_context (one thread) that drives every bus and endpoint.
  virtual io::asio::io_context& io() = 0;
  /// The options the daemon runs with (after the file, the CLI and validation).
  virtual const Options& options() const = 0;

  /// Buses in configuration order.
  virtual std::size_t bus_count() const = 0;
  virtual bus::Bus& bus(std::size_t index) = 0;
  virtual const BusOptions& bus_options(std::size_t index) const = 0;

  /// Advances bus `index` to the daemon's clock and returns that virtual time.
  /// Call it before changing the bus from outside (faults, power, environment)
  /// and pass the result as now_us.
  virtual TimeUs sync_now_us(std::size_t index) = 0;
  /// Tells the real-time driver that the bus was changed from outside, so it
  /// reschedules its next wake-up (call after every change).
  virtual void bus_changed(std::size_t index) = 0;
  /// How the real-time driver of bus `index` keeps time (wake-ups, re-syncs,
  /// how late reply bytes left).
  virtual const DriverStats& driver_stats(std::size_t index) const = 0;

  /// Bytes onto bus `index`'s host line as a host would write them, at the
  /// bus's configured baud (POST /v1/console): the sniffer shows them as the
  /// host's and the replies go to every endpoint.
  virtual void host_write(std::size_t index, std::span<const std::uint8_t> bytes) = 0;

  /// The sniffer of bus `index` (subscribe to hear every frame and event; GET /v1/sniff).
  virtual observe::Sniffer& sniffer(std::size_t index) = 0;

  /// Adds a field to the READY line, e.g. ("control", "http://127.0.0.1:4242").
  /// Only during attach (before READY is printed).
  virtual void set_ready_field(const std::string& key, const std::string& value) = 0;
  /// Runs at shutdown (SIGINT/SIGTERM), before the endpoints close and EEPROMs
  /// are flushed: stop servers, cancel timers.
  virtual void on_shutdown(std::function<void()> fn) = 0;

  /// The named logger of a subsystem ("daemon", "bus", "pty", "tcp", "physics",
  /// "servo", "control"); created on first use with the daemon's sink and level.
  virtual std::shared_ptr<spdlog::logger> logger(const std::string& name) = 0;
};

}  // namespace lss::daemon

namespace lss::control {

/// Attach point of the control API and the scenario runner, implemented by
/// emulator/control in `attach.cpp` (the daemon links it when that file exists).
/// Called once after every bus and endpoint exists and before READY, when
/// options().control or options().scenario is set. It binds the server, calls
/// set_ready_field("control", url) and registers its shutdown. Throws
/// std::exception with a one-line message (bad address, unreadable scenario):
/// the daemon prints it and exits with status 2.
void attach(daemon::App& app);

/// Reads what attach will need from files (--scenario, --control-token-file) and
/// checks it against the configured buses, creating nothing. The daemon calls it
/// before it builds a bus or an endpoint, so a bad file is reported before
/// anything exists. Throws std::exception with a one-line message.
void check_inputs(const daemon::Options& options);

}  // namespace lss::control
