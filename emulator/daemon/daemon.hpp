// The daemon: builds every bus (store, plant, servos), its endpoints and its
// real-time driver from the Options, prints READY, runs the io_context until
// SIGINT/SIGTERM, then shuts down cleanly.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "emulator/daemon/app.hpp"
#include "emulator/setup/options.hpp"

namespace lss::daemon {

/// Start-up failed for a reason the user can fix (endpoint, state dir, model): exit 2.
class StartupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Knobs of a run that are not user options (benchmarks and tests).
struct RunHooks {
  /// Called once READY has been printed (the io_context is about to run).
  std::function<void(App&)> on_ready;
};

/// Writes the model the first bus simulates to options.write_mjcf: its generated
/// MJCF, or its --mjcf model merged with the plant's per-joint edits
/// (physics::write_simulated_mjcf). Throws StartupError (one line naming the
/// file) on a bad model or when the file cannot be written.
void write_model_mjcf(const Options& options);

/// Builds everything, prints READY, runs until a signal; returns the exit status.
/// Throws StartupError (message: one line) when something cannot be set up.
int run_daemon(const Options& options, const RunHooks& hooks = {});

}  // namespace lss::daemon
