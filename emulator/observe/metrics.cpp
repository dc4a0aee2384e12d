// Prometheus text: the bus's counter table (bus::kBusCounters), the fault and real-time
// families, and per-servo gauges from each servo's snapshot.
#include "emulator/observe/metrics.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <utility>

#include "emulator/servo/servo.hpp"

namespace lss::observe {
namespace {

std::string number(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  char buf[40];
  if (v == std::floor(v) && std::fabs(v) < 1e15) std::snprintf(buf, sizeof buf, "%.0f", v);
  else std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

struct ServoGauge {
  std::string_view name;
  std::string_view help;
  double (*value)(const servo::ServoReadout& s);
};

// One row per per-servo gauge.
constexpr std::array<ServoGauge, 7> kServoGauges = {{
    {"lss_servo_powered", "1 when the servo has power.", [](const servo::ServoReadout& s) { return s.powered ? 1.0 : 0.0; }},
    {"lss_servo_status", "Status as Q answers (0-10).", [](const servo::ServoReadout& s) { return double(s.status); }},
    {"lss_servo_safe_reason", "Safe-mode reason as Q1 answers (0 none, 1 current, 2 voltage, 3 temperature).",
     [](const servo::ServoReadout& s) { return double(s.safe_mode_reason); }},
    {"lss_servo_position_ddeg", "Position as QD answers, tenths of a degree.",
     [](const servo::ServoReadout& s) { return double(s.position_ddeg); }},
    {"lss_servo_current_ma", "Current as QC answers, mA.", [](const servo::ServoReadout& s) { return double(s.current_ma); }},
    {"lss_servo_voltage_mv", "Supply voltage at the servo as QV answers, mV.",
     [](const servo::ServoReadout& s) { return double(s.voltage_mv); }},
    {"lss_servo_temperature_dc", "Temperature as QT answers, tenths of a degree Celsius.",
     [](const servo::ServoReadout& s) { return double(s.temperature_dc); }},
}};

constexpr std::array<TimeUs, 12> kLatenessBounds = {10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 50000, 100000};

PromText::Labels bus_label(const bus::Bus& b) { return {{"bus", b.config().name}}; }

void real_time_families(PromText& p, std::span<const MetricsSource> buses) {
  const auto each = [&](auto&& f) {
    for (const auto& m : buses)
      if (m.real_time) f(*m.bus, *m.real_time);
  };
  p.family("lss_reply_byte_lateness_us", "histogram",
           "How long after its wire time each reply byte was handed to the endpoints, microseconds.");
  each([&](const bus::Bus& b, const RealTimeFigures& rt) {
    for (const auto& [le, count] : rt.late_buckets) {
      auto l = bus_label(b);
      l.emplace_back("le", number(static_cast<double>(le)));
      p.sample("lss_reply_byte_lateness_us_bucket", l, static_cast<double>(count));
    }
    auto l = bus_label(b);
    l.emplace_back("le", "+Inf");
    p.sample("lss_reply_byte_lateness_us_bucket", l, static_cast<double>(rt.late_count));
    p.sample("lss_reply_byte_lateness_us_sum", bus_label(b), rt.late_sum_us);
    p.sample("lss_reply_byte_lateness_us_count", bus_label(b), static_cast<double>(rt.late_count));
  });
  p.family("lss_driver_wakeups_total", "counter", "Wake-ups of the real-time driver.");
  each([&](const bus::Bus& b, const RealTimeFigures& rt) {
    p.sample("lss_driver_wakeups_total", bus_label(b), static_cast<double>(rt.wakeups));
  });
  p.family("lss_physics_resyncs_total", "counter",
           "Times physics fell too far behind real time and skipped ahead (late ticks given up).");
  each([&](const bus::Bus& b, const RealTimeFigures& rt) {
    p.sample("lss_physics_resyncs_total", bus_label(b), static_cast<double>(rt.resyncs));
  });
  p.family("lss_physics_lost_us_total", "counter", "Virtual time given up by re-syncs, microseconds.");
  each([&](const bus::Bus& b, const RealTimeFigures& rt) {
    p.sample("lss_physics_lost_us_total", bus_label(b), static_cast<double>(rt.lost_us));
  });
  p.family("lss_physics_late_ticks_total", "counter",
           "Physics periods run more than 1 ms after their wall-clock due time (of lss_bus_physics_ticks_total).");
  each([&](const bus::Bus& b, const RealTimeFigures& rt) {
    p.sample("lss_physics_late_ticks_total", bus_label(b), static_cast<double>(rt.late_ticks));
  });
  p.family("lss_physics_max_lag_us", "gauge", "Worst lag of physics behind real time at a wake-up, microseconds.");
  each([&](const bus::Bus& b, const RealTimeFigures& rt) {
    p.sample("lss_physics_max_lag_us", bus_label(b), static_cast<double>(rt.max_lag_us));
  });
}

}  // namespace

void PromText::family(std::string_view name, std::string_view type, std::string_view help) {
  out_ += "# HELP ";
  out_ += name;
  out_ += ' ';
  for (char c : help) {
    if (c == '\\') out_ += "\\\\";
    else if (c == '\n') out_ += "\\n";
    else out_ += c;
  }
  out_ += "\n# TYPE ";
  out_ += name;
  out_ += ' ';
  out_ += type;
  out_ += '\n';
}

void PromText::sample(std::string_view name, const Labels& labels, double value) {
  out_ += name;
  if (!labels.empty()) {
    out_ += '{';
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (i) out_ += ',';
      out_ += labels[i].first;
      out_ += "=\"";
      for (char c : labels[i].second) {
        if (c == '\\') out_ += "\\\\";
        else if (c == '"') out_ += "\\\"";
        else if (c == '\n') out_ += "\\n";
        else out_ += c;
      }
      out_ += '"';
    }
    out_ += '}';
  }
  out_ += ' ';
  out_ += number(value);
  out_ += '\n';
}

std::span<const TimeUs> lateness_bucket_bounds_us() { return kLatenessBounds; }

std::string format_metrics(std::span<const MetricsSource> buses) {
  PromText p;
  for (const auto& c : bus::kBusCounters) {
    const std::string name = "lss_bus_" + std::string(c.name) + "_total";
    p.family(name, "counter", c.help);
    for (const auto& m : buses) p.sample(name, bus_label(*m.bus), static_cast<double>(m.bus->counters().*c.field));
  }
  p.family("lss_bus_faults_active", "gauge", "Faults active on the bus.");
  for (const auto& m : buses) p.sample("lss_bus_faults_active", bus_label(*m.bus), static_cast<double>(m.bus->faults().size()));
  p.family("lss_bus_virtual_time_seconds", "gauge", "Virtual time the bus has been advanced to, seconds.");
  for (const auto& m : buses)
    p.sample("lss_bus_virtual_time_seconds", bus_label(*m.bus), static_cast<double>(m.bus->now_us()) / 1e6);
  real_time_families(p, buses);
  // Per servo: one snapshot each, then one family at a time (the format wants a family's samples together).
  std::vector<std::vector<servo::ServoReadout>> snaps;
  for (const auto& m : buses) {
    snaps.emplace_back();
    for (std::size_t s = 0; s < m.bus->servo_count(); ++s) snaps.back().push_back(std::as_const(*m.bus).servo(s).readout());
  }
  for (const auto& g : kServoGauges) {
    p.family(g.name, "gauge", g.help);
    for (std::size_t b = 0; b < buses.size(); ++b)
      for (const auto& s : snaps[b])
        p.sample(g.name, {{"bus", buses[b].bus->config().name}, {"id", std::to_string(s.id)}}, g.value(s));
  }
  return p.text();
}

}  // namespace lss::observe
