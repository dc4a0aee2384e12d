// The replayer (see record_replay.hpp).
#include "emulator/observe/record_replay.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "emulator/setup/bus_setup.hpp"
#include "emulator/observe/record_options.hpp"

namespace lss::observe {

namespace {

/// Virtual time advanced per step of the pacing loop (the output does not
/// depend on it: the bus runs the same events whatever its advance steps).
constexpr TimeUs kSliceUs = 10'000;

std::span<const std::uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::string show_byte(std::uint8_t b) {
  return bytes_json(std::span<const std::uint8_t>(&b, 1));
}

}  // namespace

struct Replayer::Run {
  std::size_t index = 0;
  std::string name;
  servo::MemoryEepromStore store;
  std::unique_ptr<bus::Bus> bus;
  std::vector<const RecordEvent*> inputs;   ///< this bus's inputs, in order
  std::size_t next_input = 0;
  std::vector<const RecordEvent*> outputs;  ///< this bus's recorded output runs
  std::size_t out_run = 0;                  ///< the run being compared
  std::size_t out_pos = 0;                  ///< byte within it
  std::uint64_t out_bytes = 0;
  std::uint32_t out_crc = 0;
  TimeUs end_us = 0;
};

Replayer::Replayer(const Record& record) : record_(record) {
  daemon::Options opts;
  try {
    opts = options_from_json(record.header.options);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("the record's options: ") + e.what());
  }
  if (opts.buses.size() != record.header.buses.size())
    throw std::runtime_error("the record's options name " + std::to_string(opts.buses.size()) + " bus(es), its header " +
                             std::to_string(record.header.buses.size()));
  for (std::size_t i = 0; i < opts.buses.size(); ++i) {
    const daemon::BusOptions& bo = opts.buses[i];
    const RecordedBus& rb = record.header.buses[i];
    auto run = std::make_unique<Run>();
    run->index = i;
    run->name = bo.name;
    run->end_us = record.ends.at(i).end_us;
    if (rb.eeproms.size() != bo.servos.size())
      throw std::runtime_error("bus " + bo.name + ": the header has " + std::to_string(rb.eeproms.size()) +
                               " EEPROMs for " + std::to_string(bo.servos.size()) + " servos");
    for (const auto& e : rb.eeproms)
      if (e.image) run->store.save(e.serial, *e.image);
    try {
      run->bus = daemon::make_bus(opts, bo, daemon::make_plant(opts, bo, rb.mjcf_text), run->store);
    } catch (const std::exception& e) {
      throw std::runtime_error("bus " + bo.name + ": " + e.what());
    }
    Run* raw = run.get();
    run->bus->set_output_sink([this, raw](std::span<const std::uint8_t> bytes, TimeUs at_us) {
      raw->out_bytes += bytes.size();
      raw->out_crc = crc32(bytes, raw->out_crc);
      compare_output(*raw, bytes, at_us);
      if (on_output_) on_output_(raw->index, bytes, at_us);
    });
    runs_.push_back(std::move(run));
  }
  for (const auto& e : record.events) (e.output ? runs_[e.bus]->outputs : runs_[e.bus]->inputs).push_back(&e);
}

Replayer::~Replayer() = default;

bus::Bus& Replayer::bus(std::size_t index) { return *runs_.at(index)->bus; }
std::uint64_t Replayer::out_bytes(std::size_t index) const { return runs_.at(index)->out_bytes; }
std::uint32_t Replayer::out_crc32(std::size_t index) const { return runs_.at(index)->out_crc; }

void Replayer::diverged(const Run& run, const std::string& what, std::optional<std::uint64_t> byte_index) {
  if (!divergence_) divergence_ = Divergence{run.index, byte_index.value_or(run.out_bytes), "bus " + run.name + ": " + what};
}

void Replayer::compare_output(Run& run, std::span<const std::uint8_t> bytes, TimeUs at_us) {
  const std::uint64_t first = run.out_bytes - bytes.size();
  for (std::size_t k = 0; k < bytes.size(); ++k) {
    if (run.out_run >= run.outputs.size()) {
      diverged(run, "byte " + std::to_string(first + k) + ": replayed " + show_byte(bytes[k]) + " at " +
                        std::to_string(at_us) + " us, the record's output had ended", first + k);
      return;
    }
    const RecordEvent& want = *run.outputs[run.out_run];
    const auto expect = static_cast<std::uint8_t>(want.bytes[run.out_pos]);
    if (expect != bytes[k] || want.t_us != at_us) {
      diverged(run, "byte " + std::to_string(first + k) + ": replayed " + show_byte(bytes[k]) + " at " +
                        std::to_string(at_us) + " us, recorded " + show_byte(expect) + " at " +
                        std::to_string(want.t_us) + " us", first + k);
      run.out_run = run.outputs.size();  // compare no further: everything after is shifted
      return;
    }
    if (++run.out_pos >= want.bytes.size()) {
      ++run.out_run;
      run.out_pos = 0;
    }
  }
}

void Replayer::apply(Run& run, const RecordEvent& e) {
  bus::Bus& b = *run.bus;
  const TimeUs t = e.t_us;
  using K = bus::InputKind;
  try {
    switch (e.kind) {
      case K::HostWrite: b.host_write(as_bytes(e.bytes), t, e.baud); break;
      case K::Power: b.power(e.slot, e.power, t); break;
      case K::SupplyMv: b.set_supply_mv(e.value, t); break;
      case K::AmbientDc: b.set_ambient_dc(e.value, t); break;
      case K::ExternalTorque: b.set_external_torque_mnm(e.slot, e.torque_mnm, t); break;
      case K::AddFault: {
        const bus::ActiveFault f = b.add_fault(e.fault, t);
        if (f.id != e.fault_id) diverged(run, "the fault added at " + std::to_string(t) + " us is " + f.id +
                                                   ", recorded " + e.fault_id);
        break;
      }
      case K::RemoveFault: b.remove_fault(e.fault_id, t); break;
      case K::ClearFaults: b.clear_faults(t); break;
      case K::StoredRcMode: b.set_stored_rc_mode(e.slot, e.value, t); break;
    }
  } catch (const std::exception& ex) {
    diverged(run, "the input at " + std::to_string(t) + " us was refused: " + ex.what());
  }
}

void Replayer::run(const ReplayPace& pace) {
  TimeUs end = 0;
  for (const auto& r : runs_) end = std::max(end, r->end_us);
  const auto wall0 = std::chrono::steady_clock::now();
  for (TimeUs t = 0;;) {
    const TimeUs step = std::min(t + kSliceUs, end);
    for (auto& r : runs_) {
      while (r->next_input < r->inputs.size() && r->inputs[r->next_input]->t_us <= step)
        apply(*r, *r->inputs[r->next_input++]);
      r->bus->advance_to(std::min(step, r->end_us));
    }
    if (!pace.as_fast_as_possible && pace.speed > 0)
      std::this_thread::sleep_until(wall0 + std::chrono::microseconds(static_cast<TimeUs>(step / pace.speed)));
    if (step >= end) break;
    t = step;
  }
  for (auto& r : runs_) {
    const RecordedEnd& want = record_.ends.at(r->index);
    if (r->out_bytes != want.out_bytes || r->out_crc != want.out_crc32)
      diverged(*r, std::to_string(r->out_bytes) + " bytes (crc32 " + hex8(r->out_crc) + ") replayed, " +
                       std::to_string(want.out_bytes) + " bytes (crc32 " + hex8(want.out_crc32) + ") recorded");
  }
}

}  // namespace lss::observe
