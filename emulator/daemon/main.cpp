// lss-emu: the daemon's entry point. Parses options (exit 2 on a bad one),
// prints the version for --version, the options table for --list-options,
// prints the command table for --list-commands (the fault-kind table for
// --list-faults), writes the generated MJCF for --write-mjcf, hands `lss-emu ctl ...`
// to the control client, `lss-emu replay ...` to the replayer, `lss-emu sniff FILE`
// to the sniffer's printer, and otherwise runs the daemon until SIGINT/SIGTERM.
#include <cstring>
#include <iostream>

#include "emulator/control/ctl.hpp"
#include "emulator/bus/faults.hpp"
#include "emulator/daemon/daemon.hpp"
#include "emulator/daemon/logging.hpp"
#include "emulator/setup/options.hpp"
#include "emulator/observe/record_replay.hpp"
#include "emulator/observe/sniff_cli.hpp"
#include "emulator/version.hpp"
#include "protocol/command.hpp"
#include "protocol/markdown.hpp"


int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "ctl") == 0) {
    return lss::control::run_ctl(argc, argv);
  }
  if (argc > 1 && std::strcmp(argv[1], "replay") == 0) return lss::observe::run_replay_command(argc, argv);
  if (argc > 1 && std::strcmp(argv[1], "sniff") == 0) return lss::observe::run_sniff_cli(argc, argv, std::cout, std::cerr);
  auto cl = lss::daemon::parse_command_line(argc, argv);
  if (cl.exit_code) return *cl.exit_code;
  if (cl.options.print_version) {
    std::cout << "lss-emu " << lss::kVersion << "\n";
    return 0;
  }
  if (cl.options.list_options) {
    std::cout << lss::daemon::options_markdown();
    return 0;
  }
  if (cl.options.list_commands) {
    std::cout << lss::protocol::command_table_markdown();
    std::cout.flush();
    return 0;
  }
  if (cl.options.list_faults) {
    std::cout << lss::bus::fault_kinds_markdown();
    std::cout.flush();
    return 0;
  }
  if (auto problem = lss::protocol::self_check(); !problem.empty()) {
    std::cerr << "lss-emu: internal error: command table: " << problem << "\n";
    return 1;
  }
  lss::daemon::setup_logging(cl.options.log_level);
  try {
    if (!cl.options.write_mjcf.empty()) {
      lss::daemon::write_model_mjcf(cl.options);
      return 0;
    }
    return lss::daemon::run_daemon(cl.options);
  } catch (const lss::daemon::StartupError& e) {
    std::cerr << "lss-emu: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "lss-emu: error: " << e.what() << "\n";
    return 1;
  }
}
