// Wiring of the daemon: per bus an EEPROM store in <state-dir>/<bus>, a plant
// (MuJoCo or kinematic), the Bus, a BusDriver and the pty/TCP endpoints; one
// io_context; READY on stdout; signals; clean shutdown.
#include "emulator/daemon/daemon.hpp"

#include <sys/prctl.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <ctime>
#include <fstream>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "emulator/setup/bus_setup.hpp"
#include "emulator/daemon/driver.hpp"
#include "emulator/daemon/event_log.hpp"
#include "emulator/daemon/logging.hpp"
#include "emulator/daemon/write_behind_store.hpp"
#include "emulator/io/host_gate.hpp"
#include "emulator/io/pty.hpp"
#include "emulator/io/rfc2217.hpp"
#include "emulator/io/tcp.hpp"
#include "emulator/observe/record_options.hpp"
#include "emulator/observe/recorder.hpp"
#include "emulator/observe/sniffer.hpp"
#include "emulator/observe/trace.hpp"
#include "emulator/physics/servo_model.hpp"
#include "emulator/servo/eeprom_store.hpp"
#include "emulator/servo/servo.hpp"

namespace lss::daemon {
namespace {

using Clock = std::chrono::steady_clock;

/// A store that gives configured initial values to servos it has never seen
/// (the config file's per-servo `eeprom` table) and persists through `inner`.
class InitialValuesStore final : public servo::EepromStore {
 public:
  InitialValuesStore(servo::EepromStore& inner, std::map<std::uint32_t, servo::EepromImage> initial)
      : inner_(inner), initial_(std::move(initial)) {}
  std::optional<servo::EepromImage> load(std::uint32_t serial) override {
    if (auto img = inner_.load(serial)) return img;
    auto it = initial_.find(serial);
    if (it == initial_.end()) return std::nullopt;
    return it->second;
  }
  void save(std::uint32_t serial, const servo::EepromImage& image) override { inner_.save(serial, image); }

 private:
  servo::EepromStore& inner_;
  std::map<std::uint32_t, servo::EepromImage> initial_;
};

/// How often the servos' bauds are compared with the host's while it stays at
/// one baud (at once when it changes). Comparing all 251 on every read cost 3 %
/// of a busy daemon's CPU; a servo that changed its baud is reported this late.
constexpr TimeUs kBaudCheckEveryUs = 500'000;

/// One bus and everything around it.
struct BusRuntime {
  BusOptions options;
  std::unique_ptr<servo::FileEepromStore> file_store;
  std::unique_ptr<WriteBehindStore> writer;  ///< file_store's writes, off the I/O thread
  std::unique_ptr<InitialValuesStore> store;
  std::unique_ptr<bus::Bus> bus;
  std::unique_ptr<BusDriver> driver;
  /// Host-line back-pressure of the endpoints below (declared first: it outlives them).
  io::HostLineGate gate;
  std::unique_ptr<io::PtyEndpoint> pty;
  std::unique_ptr<io::TcpEndpoint> tcp;
  std::unique_ptr<io::Rfc2217Endpoint> rfc2217;
  std::unique_ptr<EventLog> event_log;  ///< boots, safe mode: logged as the bus announces them
  std::unique_ptr<observe::Sniffer> sniffer;       ///< registered on the bus only while someone listens
  std::unique_ptr<observe::SniffFile> sniff_file;  ///< --sniff
  std::unique_ptr<observe::TraceRecorder> trace;   ///< --trace
  std::set<std::pair<std::uint32_t, std::uint32_t>> baud_warned;  // (host, servo)
  std::uint32_t baud_checked = 0;                                 // the host baud check_baud last looked at
  TimeUs baud_checked_us = -kBaudCheckEveryUs;                     // and when (bus time)
  observe::RecordedBus recorded;  ///< --record: the EEPROMs (and MJCF) the bus started from
};

/// Replies to queries written before a client came (the pty: after the last
/// one left) may all have left the wire: that client reads (and gets bytes) on.
void recheck_clients(BusRuntime& rt) {
  if (rt.pty) rt.pty->recheck();
  if (rt.tcp) rt.tcp->recheck();
  if (rt.rfc2217) rt.rfc2217->recheck();
}

/// The test of "every query written so far has had its replies sent" (Bus::host_mark, Bus::answered).
std::function<bool()> answered_from_now(BusRuntime* rt) {
  const std::int64_t mark = rt->bus->host_mark();
  return [rt, mark] { return rt->bus->answered(mark); };
}

/// Bytes an endpoint of the bus read: onto the host line, then the gate learns
/// how full the line is (past its bound the endpoints stop reading).
void host_input(BusRuntime& rt, std::span<const std::uint8_t> bytes, std::uint32_t baud) {
  rt.driver->host_input(bytes, baud);
  rt.gate.update(rt.bus->host_bytes_in_flight());
  recheck_clients(rt);  // fast timing answers at once
}

/// Now, as ISO-8601 UTC to the second.
std::string wall_now_iso() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class Daemon final : public App {
 public:
  explicit Daemon(const Options& options) : options_(options), signals_(io_) {
    log_ = subsystem_logger("daemon");
    start_ = Clock::now();
    // Every input is checked (files read, models compiled) before anything is created: a
    // mistake exits with its one line and leaves no pty link and no log line behind.
    if (!options_.control.empty() || !options_.scenario.empty()) wrap_startup([&] { control::check_inputs(options_); });
    for (std::size_t i = 0; i < options_.buses.size(); ++i) build_bus(i);
    if (!options_.record.empty()) start_recording();
    for (auto& rt : buses_) build_endpoints(*rt);
  }

  // --- App ---
  io::asio::io_context& io() override { return io_; }
  const Options& options() const override { return options_; }
  std::size_t bus_count() const override { return buses_.size(); }
  bus::Bus& bus(std::size_t index) override { return *buses_.at(index)->bus; }
  const BusOptions& bus_options(std::size_t index) const override { return buses_.at(index)->options; }
  TimeUs sync_now_us(std::size_t index) override { return buses_.at(index)->driver->sync(); }
  void bus_changed(std::size_t index) override { buses_.at(index)->driver->reschedule(); }
  const DriverStats& driver_stats(std::size_t index) const override { return buses_.at(index)->driver->stats(); }
  observe::Sniffer& sniffer(std::size_t index) override { return *buses_.at(index)->sniffer; }
  void host_write(std::size_t index, std::span<const std::uint8_t> bytes) override {
    BusRuntime& b = *buses_.at(index);
    host_input(b, bytes, b.options.baud);
  }
  void set_ready_field(const std::string& key, const std::string& value) override { ready_extra_[key] = value; }
  void on_shutdown(std::function<void()> fn) override { shutdown_hooks_.push_back(std::move(fn)); }
  std::shared_ptr<spdlog::logger> logger(const std::string& name) override { return subsystem_logger(name); }

  int run(const RunHooks& hooks) {
    // Virtual time 0 is now: building the buses (MuJoCo compiles) does not eat into the boot delay.
    start_ = Clock::now();
    for (auto& b : buses_) {
      if (b->pty) b->pty->start();
      if (b->tcp) b->tcp->start();
      if (b->rfc2217) b->rfc2217->start();
      b->driver->start(start_);
    }
    attach_extensions();
    signals_.add(SIGINT);
    signals_.add(SIGTERM);
    signals_.add(SIGHUP);
    signals_.async_wait([this](const boost::system::error_code& ec, int sig) {
      if (ec) return;
      log_->info("signal {} received: shutting down", sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "SIGHUP");
      shutdown();
    });
    print_ready();
    print_hint();
    if (hooks.on_ready) hooks.on_ready(*this);
    io_.run();
    log_->info("stopped");
    return 0;
  }

 private:
  void build_bus(std::size_t index) {
    auto rt = std::make_unique<BusRuntime>();
    rt->options = options_.buses[index];
    const BusOptions& bo = rt->options;
    open_state_dir(*rt);
    const bus::BusConfig bc = bus_config(options_, bo);
    build_eeprom_stores(*rt, bc);
    build_bus_and_driver(*rt, bc);
    buses_.push_back(std::move(rt));
  }

  /// The bus's pty, TCP and RFC 2217 endpoints, once every bus was built without error.
  void build_endpoints(BusRuntime& rt) {
    const BusOptions& bo = rt.options;
    if (!bo.pty.empty()) build_pty(rt);
    if (!bo.tcp.empty()) build_tcp(rt);
    if (!bo.rfc2217.empty()) build_rfc2217(rt);
    subsystem_logger("bus")->info("bus {}: {} x {} (IDs {}), {} baud, timing {}, physics {}, state {}", bo.name,
                                  bo.servos.size(), bo.model, ids_text(bo.ids), bo.baud,
                                  options_.timing == bus::Timing::Fast ? "fast" : "real",
                                  options_.physics == PhysicsKind::Mujoco ? "mujoco" : "kinematic",
                                  (std::filesystem::path(options_.state_dir) / bo.name).string());
  }

  /// Runs `fn`; an exception becomes a StartupError with its message (exit status 2).
  template <class F>
  static void wrap_startup(F&& fn) {
    try {
      fn();
    } catch (const StartupError&) {
      throw;
    } catch (const std::exception& e) {
      throw StartupError(e.what());
    }
  }

  /// The bus's EEPROM directory, <state-dir>/<bus name>/ (servo-<serial>.json files); returns its path.
  std::filesystem::path open_state_dir(BusRuntime& rt) {
    std::filesystem::path dir = std::filesystem::path(options_.state_dir) / rt.options.name;
    try {
      rt.file_store = std::make_unique<servo::FileEepromStore>(dir);
    } catch (const std::exception& e) {
      auto it = options_.origin.find("state_dir");
      const std::string where = it != options_.origin.end() ? it->second.where + " = " + it->second.shown
                                                            : "state_dir = " + options_.state_dir;
      throw StartupError(where + ": bus " + rt.options.name + ": " + e.what());
    }
    return dir;
  }

  /// The write-behind store over the files, and the configured initial EEPROM values over it.
  void build_eeprom_stores(BusRuntime& rt, const bus::BusConfig& bc) {
    const BusOptions& bo = rt.options;
    std::map<std::uint32_t, servo::EepromImage> initial;
    for (std::size_t slot = 0; slot < bo.servos.size(); ++slot)
      if (!bo.servos[slot].eeprom.empty()) initial[bc.servos[slot].serial] = bo.servos[slot].eeprom;
    auto eeprom_log = subsystem_logger("servo");
    rt.writer = std::make_unique<WriteBehindStore>(*rt.file_store, [eeprom_log](std::uint32_t serial,
                                                                                const std::string& what) {
      eeprom_log->error("EEPROM of serial {} not saved: {} (kept in memory; tried again at its next write and at "
                        "shutdown)",
                        serial, what);
    });
    rt.store = std::make_unique<InitialValuesStore>(*rt.writer, std::move(initial));
  }

  /// The plant, the bus and its servos, its event log, its driver and observers (and what --record keeps of it).
  void build_bus_and_driver(BusRuntime& rt, const bus::BusConfig& bc) {
    const BusOptions& bo = rt.options;
    std::unique_ptr<physics::Plant> plant;
    try {
      plant = make_plant(options_, bo);
    } catch (const std::exception& e) {
      std::string what = e.what();  // MuJoCo's messages span lines: the error is one
      std::replace(what.begin(), what.end(), '\n', ' ');
      auto it = bo.origin.find("mjcf");
      const std::string where = bo.mjcf.empty() ? "physics"
                                : it != bo.origin.end() ? it->second.where + " = " + it->second.shown
                                                        : "bus " + bo.name + " mjcf = " + bo.mjcf;
      throw StartupError(where + ": " + what);
    }
    if (!options_.record.empty()) {
      rt.recorded.name = bo.name;
      for (const auto& sc : bc.servos) rt.recorded.eeproms.push_back({sc.serial, rt.store->load(sc.serial)});
      if (!bo.mjcf.empty()) rt.recorded.mjcf_text = read_text_file(bo.mjcf);
    }
    rt.bus = make_bus(options_, bo, std::move(plant), *rt.store);
    rt.event_log = std::make_unique<EventLog>(*rt.bus, subsystem_logger("servo"));

    rt.driver = std::make_unique<BusDriver>(io_, *rt.bus, start_, subsystem_logger("physics"));
    BusRuntime* raw = &rt;
    rt.driver->set_after_advance([raw](TimeUs) {
      raw->event_log->flush();
      raw->gate.update(raw->bus->host_bytes_in_flight());  // the line drained: parked endpoints resume
      recheck_clients(*raw);  // replies a new client must not read may all be out
    });
    attach_observers(rt);
  }

  /// The --pty endpoint of the bus, wired to its driver.
  void build_pty(BusRuntime& rt) {
    const BusOptions& bo = rt.options;
    BusRuntime* raw = &rt;
    try {
      rt.pty = std::make_unique<io::PtyEndpoint>(
          io_, bo.pty, bo.baud, subsystem_logger("pty"),
          [this, raw](std::span<const std::uint8_t> bytes, std::uint32_t baud) {
            check_baud(*raw, baud);
            host_input(*raw, bytes, baud);
          });
    } catch (const std::exception& e) {
      throw StartupError(e.what());
    }
    rt.pty->set_gate(&rt.gate);
    rt.pty->set_mark_fn([raw] { return answered_from_now(raw); });
    rt.driver->add_output([raw](std::span<const std::uint8_t> b) { raw->pty->send(b); });
    subsystem_logger("pty")->info("bus {}: pty {} -> {} ({} baud)", bo.name, bo.pty, rt.pty->slave_path(), bo.baud);
  }

  /// The --tcp endpoint of the bus (raw bytes), wired to its driver.
  void build_tcp(BusRuntime& rt) {
    const BusOptions& bo = rt.options;
    BusRuntime* raw = &rt;
    auto a = parse_listen_address(bo.tcp, "tcp", options_.allow_remote);
    io::asio::ip::tcp::endpoint ep(io::asio::ip::make_address(a.host), a.port);
    try {
      rt.tcp = std::make_unique<io::TcpEndpoint>(io_, ep, subsystem_logger("tcp"),
                                                 [raw](std::span<const std::uint8_t> bytes) {
                                                   host_input(*raw, bytes, raw->options.baud);
                                                 });
    } catch (const std::exception& e) {
      throw StartupError(e.what());
    }
    rt.tcp->set_gate(&rt.gate);
    rt.tcp->set_mark_fn([raw] { return answered_from_now(raw); });
    rt.driver->add_output([raw](std::span<const std::uint8_t> b) { raw->tcp->send(b); });
    subsystem_logger("tcp")->info("bus {}: listening on {} (raw bytes, {} baud)", bo.name, rt.tcp->local_address(),
                                  bo.baud);
  }

  /// The sniffer of the bus, its --sniff file and its --trace, each file opened once (buses may share one).
  void attach_observers(BusRuntime& rt) {
    const BusOptions& bo = rt.options;
    const BusDriver* driver = rt.driver.get();
    rt.sniffer = std::make_unique<observe::Sniffer>(*rt.bus, [driver](TimeUs t_us) {
      // Wall clock of a virtual time: now, minus how long ago that virtual time was.
      const auto wall = std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::system_clock::now().time_since_epoch()).count();
      return static_cast<std::int64_t>(wall) - (driver->clock_now_us() - t_us);
    });
    if (!bo.sniff.empty()) {
      auto writer = output(bo, "sniff", bo.sniff);
      rt.sniff_file = std::make_unique<observe::SniffFile>(
          *rt.sniffer, writer, options_.sniff_format == "text" ? observe::SniffFormat::Text : observe::SniffFormat::Json);
    }
    if (!bo.trace.empty()) rt.trace = std::make_unique<observe::TraceRecorder>(*rt.bus, output(bo, "trace", bo.trace), bo.trace_rate_hz);
  }

  /// The writer of `path` for option `key` of bus `bo`, opened on first use. A
  /// file that cannot be created, or one path given to both --sniff and
  /// --trace, is a StartupError naming the option.
  std::shared_ptr<observe::AsyncLineWriter> output(const BusOptions& bo, const std::string& key, const std::string& path) {
    auto it = bo.origin.find(key);
    const std::string where = it != bo.origin.end() ? it->second.where : "bus " + bo.name + " " + key;
    auto& slot = outputs_[path];
    if (slot.writer) {
      if (slot.key != key && path != "-")
        throw StartupError(where + " = " + path + ": also the " + slot.key + " file (give each its own)");
      return slot.writer;
    }
    try {
      slot.writer = observe::AsyncLineWriter::open(path);
    } catch (const std::exception& e) {
      outputs_.erase(path);
      throw StartupError(where + " = " + e.what());
    }
    slot.key = key;
    if (key == "trace") slot.writer->push(observe::trace_csv_header());
    return slot.writer;
  }

  // The RFC 2217 endpoint: a client's bytes are heard at the baud it set, as the pty's termios baud.
  void build_rfc2217(BusRuntime& rt) {
    BusRuntime* raw = &rt;
    auto a = parse_listen_address(rt.options.rfc2217, "rfc2217", options_.allow_remote);
    io::asio::ip::tcp::endpoint ep(io::asio::ip::make_address(a.host), a.port);
    try {
      rt.rfc2217 = std::make_unique<io::Rfc2217Endpoint>(
          io_, ep, rt.options.baud, subsystem_logger("rfc2217"),
          [this, raw](std::span<const std::uint8_t> bytes, std::uint32_t baud) {
            check_baud(*raw, baud);
            host_input(*raw, bytes, baud);
          });
    } catch (const std::exception& e) {
      throw StartupError(e.what());
    }
    rt.rfc2217->set_gate(&rt.gate);
    rt.rfc2217->set_mark_fn([raw] { return answered_from_now(raw); });
    rt.driver->add_output([raw](std::span<const std::uint8_t> b) { raw->rfc2217->send(b); });
    subsystem_logger("rfc2217")->info("bus {}: {} (Telnet COM-PORT-OPTION; the client's baud applies)",
                                      rt.options.name, rt.rfc2217->url());
  }

  void start_recording() {
    try {
      recorder_ = std::make_unique<observe::Recorder>(options_.record);
    } catch (const std::exception& e) {
      throw StartupError(e.what());
    }
    for (auto& b : buses_) recorder_->add_bus(*b->bus, std::move(b->recorded));
    recorder_->start(observe::options_to_json(options_), options_.seed, wall_now_iso());
    log_->info("recording every host byte and control action to {} (replay it: lss-emu replay {})", options_.record,
               options_.record);
  }

  void finish_recording() {
    if (!recorder_) return;
    const std::string error = recorder_->finish();
    if (!error.empty()) {
      log_->error("{} (the record is incomplete)", error);
      return;
    }
    for (std::size_t i = 0; i < buses_.size(); ++i)
      log_->info("bus {}: recorded {} servo->host bytes (crc32 {}) in {}", buses_[i]->options.name,
                 recorder_->out_bytes(i), observe::hex8(recorder_->out_crc32(i)), options_.record);
  }

  void check_baud(BusRuntime& rt, std::uint32_t host_baud) {
    const bus::Bus& bus = *rt.bus;  // read only: the servos' timers stay as they are
    if (host_baud == rt.baud_checked && bus.now_us() - rt.baud_checked_us < kBaudCheckEveryUs) return;
    rt.baud_checked = host_baud;
    rt.baud_checked_us = bus.now_us();
    for (std::size_t slot = 0; slot < bus.servo_count(); ++slot) {
      const auto& s = bus.servo(slot);
      std::uint32_t sb = s.session_baud();
      if (sb == host_baud || s.power_state() == servo::PowerState::Off) continue;
      if (rt.baud_warned.insert({host_baud, sb}).second)
        subsystem_logger("bus")->warn(
            "bus {}: the host's tty is at {} baud but servo ID {} (and any other at {}) listens at {} baud: they "
            "hear garbage and stay silent",
            rt.options.name, host_baud, s.session_id(), sb, sb);
    }
  }

  void attach_extensions() {
    if (options_.control.empty() && options_.scenario.empty()) return;
    try {
      control::attach(*this);
    } catch (const std::exception& e) {
      throw StartupError(e.what());
    }
  }

  void print_ready() {
    nlohmann::ordered_json j;
    const BusRuntime& first = *buses_.front();
    if (first.pty) j["pty"] = first.pty->link_path();
    if (first.tcp) j["tcp"] = first.tcp->local_address();
    if (first.rfc2217) j["rfc2217"] = first.rfc2217->url();
    for (const auto& [k, v] : ready_extra_) j[k] = v;
    if (buses_.size() > 1) {
      nlohmann::ordered_json arr = nlohmann::ordered_json::array();
      for (const auto& b : buses_) {
        nlohmann::ordered_json e;
        e["name"] = b->options.name;
        if (b->pty) e["pty"] = b->pty->link_path();
        if (b->tcp) e["tcp"] = b->tcp->local_address();
        if (b->rfc2217) e["rfc2217"] = b->rfc2217->url();
        arr.push_back(e);
      }
      j["buses"] = arr;
    }
    std::string line = "READY " + j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    // nlohmann prints {"a":1}; the contract shows {"a": 1} — both are JSON, keep the documented spacing.
    std::string spaced;
    bool in_str = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      char c = line[i];
      spaced += c;
      if (c == '"' && (i == 0 || line[i - 1] != '\\')) in_str = !in_str;
      if (!in_str && (c == ':' || c == ',') && i > 5) spaced += ' ';
    }
    std::fwrite(spaced.data(), 1, spaced.size(), stdout);
    std::fputc('\n', stdout);
    std::fflush(stdout);
    if (auto it = ready_extra_.find("dashboard"); it != ready_extra_.end()) log_->info("dashboard: {}", it->second);
  }

  void print_hint() {
    const BusRuntime& b = *buses_.front();
    std::uint8_t id = b.options.servos.front().id;
    double boot = options_.boot_delay_s;
    if (b.pty) {
      log_->info("ready: talk to it with pyserial (servos answer {:.2f} s after start):", boot);
      log_->info("  /usr/bin/python3 -c \"import serial,time; s=serial.Serial('{}', {}, timeout=0.1); time.sleep({:.2f}); "
                 "s.write(b'#{}QD\\r'); print(s.read_until(b'\\r'))\"",
                 b.pty->link_path(), b.options.baud, boot, id);
      log_->info("  or: picocom -b {} --echo --imap crcrlf {}   (type #{}QD and Enter; quit with Ctrl-A Ctrl-X)", b.options.baud,
                 b.pty->link_path(), id);
    } else if (b.tcp) {
      log_->info("ready: talk to it with pyserial: serial.serial_for_url('socket://{}', timeout=0.1)",
                 b.tcp->local_address());
    } else if (b.rfc2217) {
      log_->info("ready: talk to it with pyserial: serial.serial_for_url('{}', baudrate={}, timeout=0.1)",
                 b.rfc2217->url(), b.options.baud);
    }
    log_->info("Ctrl-C stops it (EEPROMs are kept in {})", options_.state_dir);
  }

  void shutdown() {
    if (stopping_) return;
    stopping_ = true;
    for (auto& fn : shutdown_hooks_) fn();
    // Every bus stops at once, each with what is due sent: closing a pty takes
    // the kernel 5-20 ms here, and a bus still running behind the closes of
    // the others' would fall behind real time for nothing.
    for (auto& b : buses_) {
      b->driver->sync();
      b->driver->stop();
    }
    for (auto& b : buses_) {
      if (b->tcp) b->tcp->close();
      if (b->rfc2217) b->rfc2217->close();
      if (b->pty) b->pty->close();
      const DriverStats& st = b->driver->stats();
      const LatenessHistogram& late = st.reply_byte_late;
      if (late.count() > 0 || st.resyncs > 0)
        log_->info("bus {}: {} reply byte(s) written, each after its wire time by median {} us, p99 {} us, max {} us; "
                   "{} re-sync(s)",
                   b->options.name, late.count(), late.percentile_us(0.5), late.percentile_us(0.99), late.max_us(),
                   st.resyncs);
    }
    finish_recording();
    for (auto& b : buses_) {
      b->trace.reset();
      b->sniff_file.reset();
    }
    for (auto& [path, out] : outputs_) {
      out.writer->flush();
      if (!out.writer->error().empty()) log_->error("{}: {}", out.key, out.writer->error());
      if (out.writer->dropped() > 0)
        log_->warn("{} {}: {} {} dropped (the writer could not keep up)", out.key, path, out.writer->dropped(),
                   out.key == "trace" ? "sample(s)" : "line(s)");
    }
    // EEPROM images still on their way to disk are written now (each atomically).
    for (auto& b : buses_) {
      if (std::size_t left = b->writer->flush(); left > 0)
        log_->error("bus {}: {} servo EEPROM(s) could not be written at shutdown (see the errors above)",
                    b->options.name, left);
    }
    signals_.cancel();
    io_.stop();
  }

  Options options_;
  io::asio::io_context io_{1};
  io::asio::signal_set signals_;
  std::shared_ptr<spdlog::logger> log_;
  Clock::time_point start_;
  struct Output {
    std::string key;  ///< "sniff" or "trace"
    std::shared_ptr<observe::AsyncLineWriter> writer;
  };
  std::map<std::string, Output> outputs_;  ///< by path: --sniff/--trace files (declared first: outlive the buses)
  std::vector<std::unique_ptr<BusRuntime>> buses_;
  std::unique_ptr<observe::Recorder> recorder_;  ///< --record; declared after buses_: removes its taps first
  std::map<std::string, std::string> ready_extra_;
  std::vector<std::function<void()>> shutdown_hooks_;
  bool stopping_ = false;
};

}  // namespace

void write_model_mjcf(const Options& options) {
  const std::string where = "--write-mjcf = " + options.write_mjcf;
  try {
    physics::write_simulated_mjcf(plant_config(options.buses.front()), options.write_mjcf);
  } catch (const std::exception& e) {
    throw StartupError(where + ": " + e.what());
  }
}

int run_daemon(const Options& options, const RunHooks& hooks) {
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);  // wake-ups within µs, not the default 50 µs slack
  std::signal(SIGPIPE, SIG_IGN);
  Daemon d(options);
  return d.run(hooks);
}

}  // namespace lss::daemon
