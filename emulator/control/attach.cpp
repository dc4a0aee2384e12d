// The control plane's attach point in the daemon (declared in
// emulator/daemon/app.hpp): binds the HTTP server at --control, loads and
// schedules --scenario, adds "control" and "dashboard" to the READY line,
// stops at shutdown.
#include "emulator/daemon/app.hpp"

#include <map>
#include <memory>
#include <stdexcept>
#include <vector>

#include "emulator/control/actions.hpp"
#include "emulator/control/api.hpp"
#include "emulator/control/assets.hpp"
#include "emulator/control/auth.hpp"
#include "emulator/control/bus_target.hpp"
#include "emulator/control/event_stream.hpp"
#include "emulator/control/observe_routes.hpp"
#include "emulator/control/scenario.hpp"
#include "emulator/control/server.hpp"
#include "emulator/io/host_port.hpp"

namespace lss::control {

namespace {

/// Logs a fault's expiry when the bus announces it (the bus ends it at its exact virtual time).
class ExpiryLog final : public bus::BusObserver {
 public:
  ExpiryLog(bus::Bus& bus, std::string name) : bus_(bus), name_(std::move(name)) { bus_.add_observer(this); }
  ~ExpiryLog() override { bus_.remove_observer(this); }
  ExpiryLog(const ExpiryLog&) = delete;
  ExpiryLog& operator=(const ExpiryLog&) = delete;
  bus::EventMask events() const override { return bus::kFaultEvents; }
  void on_fault(const bus::FaultEvent& e) override {
    if (e.change == bus::FaultChange::Expired)
      control_logger()->info("[{}] fault {} expired at {} us (its duration ended)", name_, e.fault.id, e.at_us);
  }

 private:
  bus::Bus& bus_;
  std::string name_;
};

/// Everything attach creates; kept alive by the shutdown hook until the App goes.
struct Attached {
  std::vector<std::unique_ptr<BusTarget>> targets;
  std::vector<ControlTarget*> target_ptrs;
  std::unique_ptr<Api> api;
  std::unique_ptr<ControlServer> server;
  std::unique_ptr<ObserveRoutes> observe_routes;  ///< GET /metrics, GET /v1/sniff
  std::unique_ptr<EventStreams> events;           ///< GET /v1/events (the dashboard's stream)
  std::unique_ptr<Scenario> scenario;
  std::unique_ptr<ScenarioTimer> timer;
  std::vector<std::unique_ptr<ExpiryLog>> expiry_logs;  ///< per bus
};

}  // namespace

namespace {
std::vector<ScenarioBusInfo> bus_infos(const daemon::Options& opts) {
  std::vector<ScenarioBusInfo> infos;
  for (const auto& b : opts.buses) infos.push_back({b.name, b.ids, b.baud});
  return infos;
}
}  // namespace

void check_inputs(const daemon::Options& opts) {
  if (!opts.scenario.empty()) Scenario::load_file(opts.scenario, bus_infos(opts));
  if (!opts.control.empty() && !opts.control_token_file.empty()) read_token_file(opts.control_token_file);
}

void attach(daemon::App& app) {
  set_control_logger(app.logger("control"));
  auto c = std::make_shared<Attached>();
  for (std::size_t i = 0; i < app.bus_count(); ++i) {
    c->targets.push_back(std::make_unique<BusTarget>(
        app.bus(i), [&app, i] { return app.sync_now_us(i); }, [&app, i] { app.bus_changed(i); }));
    c->targets.back()->set_real_time_source([&app, i] {
      const daemon::DriverStats& st = app.driver_stats(i);
      const daemon::LatenessHistogram& late = st.reply_byte_late;
      RealTimeReport r;
      static_cast<observe::RealTimeCounters&>(r) = st;  // the driver's counters, whole
      r.reply_bytes = late.count();
      r.reply_byte_late_p50_us = late.percentile_us(0.50);
      r.reply_byte_late_p90_us = late.percentile_us(0.90);
      r.reply_byte_late_p99_us = late.percentile_us(0.99);
      r.reply_byte_late_max_us = late.max_us();
      return r;
    });
    c->targets.back()->set_host_input([&app, i](std::span<const std::uint8_t> bytes) { app.host_write(i, bytes); });
    c->target_ptrs.push_back(c->targets.back().get());
  }
  const daemon::Options& opts = app.options();

  if (!opts.scenario.empty()) {
    c->scenario = std::make_unique<Scenario>(Scenario::load_file(opts.scenario, bus_infos(opts)));
    control_logger()->info("scenario {}: {} event(s) loaded", opts.scenario, c->scenario->events().size());
    c->timer = std::make_unique<ScenarioTimer>(app.io(), *c->scenario, c->target_ptrs, [&app] { return app.sync_now_us(0); });
  }

  if (!opts.control.empty()) {
    auto [host, port] = io::parse_host_port(opts.control);  // checked by daemon::finalize
    ServerOptions so;
    so.host = host;
    so.port = port;
    so.allow_remote = opts.allow_remote;
    if (!opts.control_token_file.empty()) so.token = read_token_file(opts.control_token_file);
    so.static_files = find_static;  // the dashboard: GET / and /ui/...
    c->api = std::make_unique<Api>(c->target_ptrs);
    c->server = std::make_unique<ControlServer>(app.io(), *c->api, so);
    c->observe_routes = std::make_unique<ObserveRoutes>(app, *c->server);
    std::vector<StreamBus> stream_buses;
    for (std::size_t i = 0; i < app.bus_count(); ++i) stream_buses.push_back({c->target_ptrs[i], &app.sniffer(i)});
    c->events = std::make_unique<EventStreams>(app.io(), std::move(stream_buses));
    c->events->add_routes(*c->server);
    c->server->start();
    app.set_ready_field("control", c->server->url());
    app.set_ready_field("dashboard", c->server->url() + "/");
    control_logger()->info("control API listening on {}", c->server->url());
  }
  if (c->timer) c->timer->start();
  for (std::size_t i = 0; i < app.bus_count(); ++i)
    c->expiry_logs.push_back(std::make_unique<ExpiryLog>(app.bus(i), c->targets[i]->name()));

  app.on_shutdown([c] {
    c->expiry_logs.clear();
    if (c->observe_routes) c->observe_routes->stop();
    if (c->events) c->events->stop();
    if (c->timer) c->timer->stop();
    if (c->server) c->server->stop();
  });
}

}  // namespace lss::control
