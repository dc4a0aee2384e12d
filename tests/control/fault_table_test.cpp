// Walks the fault-kind table (bus/faults.hpp) and the environment's ranges
// (bus/limits.hpp): for every kind and every parameter, the engine (Bus),
// the JSON API (POST /v1/faults over a real Bus) and the scenario loader
// accept both limits and refuse just beyond each, naming the field. No
// per-kind code: a new row is tested by being a row. Virtual time, no sleep.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "emulator/bus/bus.hpp"
#include "emulator/bus/faults.hpp"
#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/control/api.hpp"
#include "emulator/control/bus_target.hpp"
#include "emulator/control/scenario.hpp"
#include "emulator/servo/eeprom.hpp"

namespace lss::control {
namespace {

constexpr std::uint32_t kBaud = 115200;
// The servos on the bus: both ends of the ID range, and a default target.
constexpr std::uint8_t kTarget = 1;
constexpr std::uint8_t kOtherId = 2;

/// A field set to a value: the JSON body / TOML entry / FaultSpec of one probe.
struct Probe {
  const bus::FaultKindInfo* kind;
  const bus::FaultParam* param;
  double value;
  std::string label() const { return std::string(kind->name) + "." + std::string(param->name) + "=" + std::to_string(value); }
};

/// The kind's valid base: required parameters at their minimum, a target where one is allowed.
Json base_body(const bus::FaultKindInfo& k) {
  Json j = {{"kind", k.name}};
  if (k.servo != bus::FaultServo::Forbidden) j["servo"] = kTarget;
  for (const auto& p : k.params)
    if (p.required) j[std::string(p.name)] = p.name == "as" ? Json(kOtherId) : Json(p.min);
  return j;
}

Json number(const bus::FaultParam& p, double v) { return p.integer ? Json(static_cast<std::int64_t>(std::llround(v))) : Json(v); }

Json body_of(const Probe& pr) {
  Json j = base_body(*pr.kind);
  j[std::string(pr.param->name)] = number(*pr.param, pr.value);
  return j;
}

std::string toml_of(const Json& body) {
  std::string t = "[[event]]\nat_s = 1\naction = \"fault\"\n";
  for (auto it = body.begin(); it != body.end(); ++it) {
    t += it.key() + " = ";
    if (it->is_string()) t += "\"" + it->get<std::string>() + "\"";
    else if (it->is_number_integer()) t += std::to_string(it->get<std::int64_t>());
    else {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.6f", it->get<double>());
      t += buf;
    }
    t += "\n";
  }
  return t;
}

/// The engine's spec of a probe; false when the field's C++ type cannot hold the value.
bool spec_of(const Probe& pr, bus::FaultSpec& s) {
  s = {};
  s.kind = pr.kind->kind;
  if (pr.kind->servo != bus::FaultServo::Forbidden) s.servo = kTarget;
  for (const auto& p : pr.kind->params) {
    if (p.default_value) p.set(s, *p.default_value);
    if (p.required) p.set(s, p.name == "as" ? kOtherId : p.min);
  }
  const std::string_view name = pr.param->name;
  const bool id_field = name == "servo" || name == "as";
  if (id_field && (pr.value < 0 || pr.value > 255)) return false;  // a uint8_t cannot say it
  if (name == "servo") s.servo = static_cast<std::uint8_t>(pr.value);
  else if (name == "probability") s.probability = pr.value;
  else if (name == "duration_ms") s.duration_us = static_cast<TimeUs>(std::llround(pr.value * 1000));
  else pr.param->set(s, pr.value);
  return true;
}

struct FaultTable : ::testing::Test {
  servo::MemoryEepromStore store;
  std::unique_ptr<bus::Bus> bus;
  std::unique_ptr<BusTarget> target;
  std::unique_ptr<Api> api;
  std::vector<ScenarioBusInfo> infos;

  void SetUp() override {
    bus::BusConfig cfg;
    cfg.baud = kBaud;
    cfg.timing = bus::Timing::Fast;
    cfg.boot_delay_us = 0;
    cfg.servos = {{0, "LSS-ST1", 0}, {kTarget, "LSS-ST1", 0}, {kOtherId, "LSS-ST1", 0}, {bus::kMaxServoId, "LSS-ST1", 0}};
    bus = std::make_unique<bus::Bus>(cfg, std::make_unique<bus::KinematicPlant>(cfg.servos.size()), store, 0);
    target = std::make_unique<BusTarget>(*bus);
    api = std::make_unique<Api>(std::vector<ControlTarget*>{target.get()});
    infos = {{"bus0", {0, kTarget, kOtherId, bus::kMaxServoId}, kBaud}};
  }

  /// Every (kind, parameter) pair the table defines, with the step "just beyond" a limit.
  template <typename F>
  void for_each_param(F f) {
    for (const auto& k : bus::fault_kinds()) {
      for (const auto& p : k.params) f(k, p);
      for (const auto& p : bus::common_fault_params()) {
        if (p.name == "servo" && k.servo == bus::FaultServo::Forbidden) continue;  // no target at all
        if (p.name == "probability" && !k.per_event) continue;                     // steady: exactly 1
        f(k, p);
      }
    }
  }

  void expect_accepted(const Probe& pr) {
    bus::FaultSpec s;
    if (spec_of(pr, s)) {
      EXPECT_NO_THROW(bus->add_fault(s, bus->now_us())) << "engine: " << pr.label();
    }
    auto r = api->handle("POST", "/v1/faults", dump(body_of(pr)));
    EXPECT_EQ(r.status, 201u) << "api: " << pr.label() << " " << r.body;
    EXPECT_NO_THROW(Scenario::parse(toml_of(body_of(pr)), "s.toml", infos)) << "scenario: " << pr.label();
    bus->clear_faults(bus->now_us());
  }

  void expect_refused(const Probe& pr) {
    const std::string field(pr.param->name);
    bus::FaultSpec s;
    if (spec_of(pr, s)) {
      try {
        bus->add_fault(s, bus->now_us());
        ADD_FAILURE() << "engine accepted " << pr.label();
      } catch (const bus::FieldError& e) {
        EXPECT_EQ(e.field(), field) << pr.label() << ": " << e.what();
      }
    }
    auto r = api->handle("POST", "/v1/faults", dump(body_of(pr)));
    EXPECT_EQ(r.status, 400u) << "api: " << pr.label();
    EXPECT_EQ(r.body.value("error", "").rfind("field '" + field + "': must be between", 0), 0u) << pr.label() << " " << r.body;
    try {
      Scenario::parse(toml_of(body_of(pr)), "s.toml", infos);
      ADD_FAILURE() << "scenario accepted " << pr.label();
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find("field '" + field + "': must be between"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(bus->faults().empty()) << pr.label();
  }
};

TEST_F(FaultTable, EveryParameterOfEveryKindAtAndJustBeyondItsLimits) {
  int walked = 0;
  for_each_param([&](const bus::FaultKindInfo& k, const bus::FaultParam& p) {
    const bus::FaultLimits lim = bus::fault_param_limits(p, kBaud);
    const double step = p.integer ? 1.0 : 0.001;
    const double lo = lim.min, hi = lim.max;
    expect_accepted({&k, &p, lo});
    expect_accepted({&k, &p, hi});
    expect_refused({&k, &p, lo - step});
    expect_refused({&k, &p, hi + step});
    ++walked;
  });
  EXPECT_GE(walked, static_cast<int>(bus::fault_kinds().size()));  // at least duration_ms of every kind
}

TEST_F(FaultTable, NoiseIsBoundByTheBusBaud) {
  const auto& noise = *bus::find_fault_kind("noise");
  const auto& p = noise.params[0];
  EXPECT_EQ(bus::fault_param_limits(p, 9600).max, 960);
  EXPECT_EQ(bus::fault_param_limits(p, 921600).max, 92160);
  EXPECT_EQ(bus::fault_param_range_text(p), "1..baud/10");
}

TEST_F(FaultTable, EnvironmentRangesInTheApiAndScenarios) {
  for (const bus::IntRange* r : {&bus::kSupplyMvRange, &bus::kAmbientDcRange}) {
    const std::string field(r->name);
    for (std::int64_t v : {std::int64_t(r->min), std::int64_t(r->max)}) {
      Json body = {{field, v}};
      EXPECT_EQ(api->handle("PUT", "/v1/environment", dump(body)).status, 200u) << field << "=" << v;
      EXPECT_NO_THROW(Scenario::parse("[[event]]\nat_s = 1\naction = \"environment\"\n" + field + " = " + std::to_string(v) + "\n",
                                      "s.toml", infos));
    }
    for (std::int64_t v : {std::int64_t(r->min) - 1, std::int64_t(r->max) + 1}) {
      Json body = {{field, v}};
      auto res = api->handle("PUT", "/v1/environment", dump(body));
      EXPECT_EQ(res.status, 400u) << field << "=" << v;
      EXPECT_EQ(res.body.value("error", ""), "field '" + field + "': must be between " + std::to_string(r->min) + " and " +
                                                 std::to_string(r->max));
      try {
        Scenario::parse("[[event]]\nat_s = 1\naction = \"environment\"\n" + field + " = " + std::to_string(v) + "\n", "s.toml",
                        infos);
        ADD_FAILURE() << "scenario accepted " << field << "=" << v;
      } catch (const ScenarioError& e) {
        EXPECT_NE(std::string(e.what()).find("field '" + field + "': must be between"), std::string::npos) << e.what();
      }
    }
  }
}

}  // namespace
}  // namespace lss::control
