// The state trace of one bus (docs/observability.md "Trace"): at a fixed rate
// in virtual time, one CSV row per servo with what its sensors and firmware
// say. Sampled at the end of a physics period (the bus's PhysicsEvent), so a
// trace is a pure function of the run: the same run gives the same file.
// The bus's thread only copies the numbers (a TraceRow per servo, into
// storage reused from sample to sample); the writer's thread formats them.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "emulator/bus/bus.hpp"
#include "emulator/observe/line_writer.hpp"

namespace lss::observe {

/// One servo at one sample; the CSV columns, in order (kTraceColumns).
struct TraceRow {
  TimeUs t_us = 0;
  std::string_view bus;
  std::int32_t id = 0;                     ///< session ID
  std::int32_t status = 0;                 ///< as Q (0–10)
  std::int32_t position_ddeg = 0;          ///< as QD
  std::optional<std::int32_t> target_ddeg; ///< as QDT; empty cell without a target
  std::int32_t velocity_ddeg_s = 0;        ///< as QWD
  double duty_pct = 0.0;                   ///< signed duty applied to the motor, % (one decimal)
  std::int32_t current_ma = 0;             ///< as QC
  std::int32_t voltage_mv = 0;             ///< as QV
  std::int32_t winding_dc = 0;             ///< winding temperature, 0.1 °C
  std::int32_t case_dc = 0;                ///< case temperature (QT), 0.1 °C
  std::int32_t safe_reason = 0;            ///< as Q1 (0–3)
};

/// The column names, in CSV order (the header line joins them with ',').
std::span<const std::string_view> trace_columns();
/// "t_us,bus,id,..." without a newline.
std::string trace_csv_header();
/// One row, without a newline.
std::string to_csv_row(const TraceRow& row);
/// Servo `slot` of `bus` now (its state as of the last physics period). Call it
/// between periods (from a PhysicsEvent): the plant's readings are then final.
TraceRow sample_servo(bus::Bus& bus, std::size_t slot, TimeUs t_us);

class TraceSnapshots;

/// Samples a bus at `rate_hz` and writes the CSV through an AsyncLineWriter.
/// Registers itself on the bus; the first sample is taken at the first physics
/// period after construction, then every 1/rate_hz s from it (on the period
/// that reaches it: rates above the physics rate sample every period).
class TraceRecorder final : public bus::BusObserver {
 public:
  /// Writes through `writer` (several buses may share one; the header is the
  /// opener's job: trace_csv_header()). Throws std::invalid_argument for rate_hz ≤ 0.
  TraceRecorder(bus::Bus& bus, std::shared_ptr<AsyncLineWriter> writer, double rate_hz);
  ~TraceRecorder() override;
  TraceRecorder(const TraceRecorder&) = delete;
  TraceRecorder& operator=(const TraceRecorder&) = delete;

  bus::EventMask events() const override { return bus::kPhysicsEvents; }
  void on_physics(const bus::PhysicsEvent& e) override;

  void flush() { writer_->flush(); }
  /// Samples (all servos' rows of one time) lost to a full queue (all users of the writer):
  /// a sample is dropped when the writer's byte bound is reached, as its lines would be.
  std::uint64_t dropped() const { return writer_->dropped(); }
  std::string error() const { return writer_->error(); }
  std::uint64_t samples() const { return samples_; }

 private:
  bus::Bus& bus_;
  std::shared_ptr<AsyncLineWriter> writer_;
  TimeUs period_us_;
  TimeUs next_us_;
  std::uint64_t samples_ = 0;
  std::shared_ptr<TraceSnapshots> snapshots_;  ///< shared with the writer until formatted
};

}  // namespace lss::observe
