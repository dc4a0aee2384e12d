// Trace: the column table, CSV formatting and the sampling observer (which
// snapshots on the bus's thread and formats on the writer's).
#include "emulator/observe/trace.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <deque>
#include <mutex>
#include <vector>
#include <stdexcept>
#include <utility>

#include "emulator/servo/servo.hpp"

namespace lss::observe {
namespace {

void put(std::string& out, std::int64_t v) {
  std::array<char, 24> buf;
  auto [p, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), p);
}

/// Tenths, signed, e.g. -37.5 (what duty_pct needs without printf's locale).
void put_tenths(std::string& out, double v) {
  const auto t = static_cast<std::int64_t>(std::llround(v * 10.0));
  if (t < 0) out += '-';
  const std::int64_t a = t < 0 ? -t : t;
  put(out, a / 10);
  out += '.';
  put(out, a % 10);
}

struct Column {
  std::string_view name;
  void (*write)(std::string& out, const TraceRow& r);
};

// One row per column: the header and every row come from this table.
constexpr std::array<Column, 13> kColumns = {{
    {"t_us", [](std::string& o, const TraceRow& r) { put(o, r.t_us); }},
    {"bus", [](std::string& o, const TraceRow& r) { o += r.bus; }},
    {"id", [](std::string& o, const TraceRow& r) { put(o, r.id); }},
    {"status", [](std::string& o, const TraceRow& r) { put(o, r.status); }},
    {"position_ddeg", [](std::string& o, const TraceRow& r) { put(o, r.position_ddeg); }},
    {"target_ddeg", [](std::string& o, const TraceRow& r) { if (r.target_ddeg) put(o, *r.target_ddeg); }},
    {"velocity_ddeg_s", [](std::string& o, const TraceRow& r) { put(o, r.velocity_ddeg_s); }},
    {"duty_pct", [](std::string& o, const TraceRow& r) { put_tenths(o, r.duty_pct); }},
    {"current_ma", [](std::string& o, const TraceRow& r) { put(o, r.current_ma); }},
    {"voltage_mv", [](std::string& o, const TraceRow& r) { put(o, r.voltage_mv); }},
    {"winding_dc", [](std::string& o, const TraceRow& r) { put(o, r.winding_dc); }},
    {"case_dc", [](std::string& o, const TraceRow& r) { put(o, r.case_dc); }},
    {"safe_reason", [](std::string& o, const TraceRow& r) { put(o, r.safe_reason); }},
}};

constexpr std::array<std::string_view, kColumns.size()> column_names() {
  std::array<std::string_view, kColumns.size()> names{};
  for (std::size_t i = 0; i < kColumns.size(); ++i) names[i] = kColumns[i].name;
  return names;
}
constexpr auto kColumnNames = column_names();

void append_row(std::string& out, const TraceRow& row) {
  for (std::size_t i = 0; i < kColumns.size(); ++i) {
    if (i) out += ',';
    kColumns[i].write(out, row);
  }
}

}  // namespace

std::span<const std::string_view> trace_columns() { return kColumnNames; }

std::string trace_csv_header() {
  std::string s;
  for (auto name : kColumnNames) {
    if (!s.empty()) s += ',';
    s += name;
  }
  return s;
}

std::string to_csv_row(const TraceRow& row) {
  std::string s;
  append_row(s, row);
  return s;
}

TraceRow sample_servo(bus::Bus& bus, std::size_t slot, TimeUs t_us) {
  const servo::Servo& s = std::as_const(bus).servo(slot);  // reading: the servos' timers stay as they are
  const servo::ServoReadout snap = s.readout();
  const physics::JointReading& in = bus.plant().reading(slot);
  TraceRow r;
  r.t_us = t_us;
  r.bus = bus.config().name;
  r.id = snap.id;
  r.status = snap.status;
  r.position_ddeg = snap.position_ddeg;
  r.target_ddeg = snap.target_ddeg;
  r.velocity_ddeg_s = snap.velocity_ddeg_s;
  r.duty_pct = snap.powered ? in.duty_applied * 100.0 : 0.0;
  r.current_ma = snap.current_ma;
  r.voltage_mv = snap.voltage_mv;
  r.winding_dc = static_cast<std::int32_t>(std::lround(in.winding_temp_c * 10.0));
  r.case_dc = snap.temperature_dc;
  r.safe_reason = snap.safe_mode_reason;
  return r;
}

/// Snapshots of samples waiting for the writer: slots of one TraceRow per
/// servo, allocated when the backlog first needs them and reused after (the
/// steady state allocates nothing). The bus's thread fills a free slot; the
/// writer's thread formats it and gives it back. Each slot counts its own size
/// (slot_bytes()) against the writer's byte bound while it waits, and there are
/// never more slots than the bound holds beside the writer's text of the one
/// sample it is writing: the backlog of a stalled output is at most the bound.
class TraceSnapshots final : public DeferredLines {
 public:
  /// The longest CSV row for a bus of this name: every integer cell at its widest.
  static std::size_t max_row_text(std::string_view bus_name) {
    constexpr std::size_t kInt64 = 20, kInt32 = 11, kDuty = 8;  // "-100.0" and room
    return kInt64 + bus_name.size() + 10 * kInt32 + kDuty + kColumns.size();  // + commas and '\n'
  }

  TraceSnapshots(std::string bus_name, std::size_t servos, std::size_t max_queued_bytes)
      : bus_name_(std::move(bus_name)),
        servos_(servos),
        // The slot's row array with its allocation's header, the slot's vector in
        // the deque, and its entry in the free list.
        slot_bytes_(servos * sizeof(TraceRow) + 2 * sizeof(std::size_t) + sizeof(std::vector<TraceRow>) +
                    sizeof(std::size_t)),
        // The writer formats one sample at a time into a buffer that keeps its
        // capacity (at most twice the longest sample's text): room for it is left.
        max_slots_(std::max<std::size_t>(
            1, (max_queued_bytes - std::min(max_queued_bytes, 2 * servos * max_row_text(bus_name_))) /
                   (slot_bytes_ + AsyncLineWriter::deferred_entry_bytes()))) {}

  /// The memory one sample's snapshot holds.
  std::size_t slot_bytes() const { return slot_bytes_; }

  /// A free slot (its index), or false when max_slots_ samples are waiting.
  bool acquire(std::size_t& slot) {
    std::lock_guard lock(mutex_);
    if (free_.empty()) {
      if (slots_.size() >= max_slots_) return false;
      slots_.emplace_back(servos_);
      free_.reserve(max_slots_);  // counted: each slot's bytes include its entry
      slot = slots_.size() - 1;
      return true;
    }
    slot = free_.back();
    free_.pop_back();
    return true;
  }
  /// Gives a slot back unformatted (its push was refused).
  void release(std::size_t slot) {
    std::lock_guard lock(mutex_);
    free_.push_back(slot);
  }
  /// The rows of `slot`; only its holder touches them (deque: stable under growth).
  std::vector<TraceRow>& rows(std::size_t slot) {
    std::lock_guard lock(mutex_);
    return slots_[slot];
  }

  void format(std::uint64_t token, std::string& out) override {
    const std::size_t slot = static_cast<std::size_t>(token);
    std::vector<TraceRow>& r = rows(slot);
    for (TraceRow& row : r) {
      row.bus = bus_name_;
      append_row(out, row);
      out += '\n';
    }
    std::lock_guard lock(mutex_);
    free_.push_back(slot);
  }

 private:
  const std::string bus_name_;  // the rows' bus cell: outlives the bus if the writer does
  const std::size_t servos_;
  const std::size_t slot_bytes_;
  const std::size_t max_slots_;
  mutable std::mutex mutex_;
  std::deque<std::vector<TraceRow>> slots_;  ///< under mutex_ (the structure; a slot's rows belong to its holder)
  std::vector<std::size_t> free_;            ///< under mutex_
};

TraceRecorder::TraceRecorder(bus::Bus& bus, std::shared_ptr<AsyncLineWriter> writer, double rate_hz)
    : bus_(bus),
      writer_(std::move(writer)),
      period_us_(rate_hz > 0 ? std::max<TimeUs>(1, std::llround(1e6 / rate_hz)) : 0),
      next_us_(bus.now_us()) {
  if (!(rate_hz > 0)) throw std::invalid_argument("trace rate must be positive");
  snapshots_ = std::make_shared<TraceSnapshots>(bus.config().name, bus.servo_count(), writer_->max_queued_bytes());
  bus_.add_observer(this);
}

TraceRecorder::~TraceRecorder() { bus_.remove_observer(this); }

void TraceRecorder::on_physics(const bus::PhysicsEvent& e) {
  if (samples_ == 0) next_us_ = e.at_us;  // the first period sets the grid
  if (e.at_us < next_us_) return;
  // The next sample is due one period after this one's due time (no drift);
  // after a gap (every servo off: no periods) one period after this sample.
  next_us_ += period_us_;
  if (next_us_ <= e.at_us) next_us_ = e.at_us + period_us_;
  ++samples_;
  std::size_t slot = 0;
  if (!snapshots_->acquire(slot)) {
    writer_->count_dropped();
    return;
  }
  std::vector<TraceRow>& rows = snapshots_->rows(slot);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    rows[i] = sample_servo(bus_, i, e.at_us);
    rows[i].bus = {};  // set by the writer's thread from the snapshots' own copy of the name
  }
  if (!writer_->push_deferred(snapshots_, slot, rows.size(), snapshots_->slot_bytes())) snapshots_->release(slot);
}

}  // namespace lss::observe
