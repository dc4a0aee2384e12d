// Fuzz target: the text front ends. The first byte picks one: a control API
// request (method, route and an arbitrary JSON body) against a real bus, a
// scenario file, or a config file. Checked: the API never answers 500 (an
// internal error), always answers a JSON body, and keeps serving a plain
// request afterwards; bad scenario and config files are refused with their
// own error type and a one-line message, never another exception.
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "emulator/bus/bus.hpp"
#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/control/actions.hpp"
#include "emulator/control/api.hpp"
#include "emulator/control/bus_target.hpp"
#include "emulator/control/scenario.hpp"
#include "emulator/setup/options.hpp"
#include "emulator/servo/eeprom.hpp"
#include "fuzz/fuzz_check.hpp"

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

namespace {

using namespace lss;

constexpr std::string_view kMethods[] = {"GET", "POST", "PUT", "DELETE", "PATCH"};
constexpr std::string_view kRoutes[] = {
    "/v1/health",          "/v1/bus",          "/v1/buses",          "/v1/buses/bus0/faults",
    "/v1/servos",          "/v1/servos/1",     "/v1/servos/1/power", "/v1/servos/2/mode",
    "/v1/environment",     "/v1/faults",       "/v1/faults/f1",      "/v1/buses/bus0/servos/1/power",
};

void one_line(std::string_view what) {
  LSS_FUZZ_CHECK(!what.empty());
  LSS_FUZZ_CHECK(what.find('\n') == std::string_view::npos);
}

struct World {
  servo::MemoryEepromStore store;
  std::unique_ptr<bus::Bus> bus;
  std::unique_ptr<control::BusTarget> target;
  std::unique_ptr<control::Api> api;
  TimeUs now = 0;
  World() {
    bus::BusConfig cfg;
    cfg.timing = bus::Timing::Fast;
    cfg.boot_delay_us = 0;
    for (std::uint8_t id : {1, 2, 3}) cfg.servos.push_back({id, "LSS-ST1", 0});
    bus = std::make_unique<bus::Bus>(cfg, std::make_unique<bus::KinematicPlant>(3), store, 0);
    target = std::make_unique<control::BusTarget>(*bus, [this] { return now; });
    api = std::make_unique<control::Api>(std::vector<control::ControlTarget*>{target.get()});
  }
};

void check_response(const control::ApiResponse& r) {
  LSS_FUZZ_CHECK(r.status >= 200 && r.status < 500);
  LSS_FUZZ_CHECK(!control::dump(r.body).empty());
}

void api_requests(std::string_view text) {
  static World w;  // one bus for the whole run: state builds up as it would in a daemon
  std::size_t pos = 0;
  while (pos + 2 <= text.size()) {
    const auto sel = static_cast<std::uint8_t>(text[pos]);
    const auto len = static_cast<std::uint8_t>(text[pos + 1]);
    pos += 2;
    std::string_view body = text.substr(pos, len);
    pos += body.size();
    std::string route(kRoutes[sel % std::size(kRoutes)]);
    if (sel & 0x80) route += "/" + std::string(body.substr(0, body.size() / 4));
    w.now += 1000;
    w.bus->advance_to(w.now);
    check_response(w.api->handle(kMethods[(sel >> 4) % std::size(kMethods)], route, body));
  }
  w.now += 1000;
  const auto health = w.api->handle("GET", "/v1/health", "");
  LSS_FUZZ_CHECK(health.status == 200);
  if (w.bus->faults().size() > 64) w.bus->clear_faults(w.now);  // bounded memory across inputs
}

void scenario_file(std::string_view text) {
  const control::ScenarioBusInfo buses[] = {{"bus0", {1, 2, 3}}, {"arm", {0, 5}}};
  try {
    const auto s = control::Scenario::parse(text, "fuzz.toml", buses);
    for (const auto& e : s.events()) LSS_FUZZ_CHECK(e.bus < std::size(buses));
  } catch (const control::ScenarioError& e) {
    one_line(e.what());
  }
}

void config_file(std::string_view text) {
  daemon::Options opts;
  opts.state_dir = "/nonexistent/lss-fuzz";
  try {
    daemon::load_config_text(text, "fuzz.toml", opts);
    daemon::finalize(opts);
    LSS_FUZZ_CHECK(!opts.buses.empty());
    for (const auto& b : opts.buses) LSS_FUZZ_CHECK(!b.ids.empty() && b.servos.size() == b.ids.size());
  } catch (const daemon::ConfigError& e) {
    one_line(e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] {  // the API logs every change it makes: not here
    control::set_control_logger(std::make_shared<spdlog::logger>("control", std::make_shared<spdlog::sinks::null_sink_mt>()));
    return true;
  }();
  (void)quiet;
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 3) {
    case 0:
      api_requests(text);
      break;
    case 1:
      scenario_file(text);
      break;
    default:
      config_file(text);
      break;
  }
  return 0;
}
