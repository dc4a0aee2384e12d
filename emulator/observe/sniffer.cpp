// Sniffer: bus events → SniffRecords → subscribers; SniffFile writes them.
#include "emulator/observe/sniffer.hpp"

#include <algorithm>

#include "protocol/frame.hpp"

namespace lss::observe {

Sniffer::Sniffer(bus::Bus& bus, WallClock wall) : bus_(bus), wall_(std::move(wall)) {}

Sniffer::~Sniffer() {
  if (registered_) bus_.remove_observer(this);
}

std::uint64_t Sniffer::subscribe(Subscriber fn) {
  const std::uint64_t h = next_handle_++;
  subscribers_.push_back({h, std::move(fn), false});
  if (!registered_) {
    bus_.add_observer(this);
    registered_ = true;
  }
  return h;
}

void Sniffer::unsubscribe(std::uint64_t handle) {
  for (auto& e : subscribers_)
    if (e.handle == handle) e.removed = true;
  if (publishing_ == 0) sweep();
}

void Sniffer::sweep() {
  std::erase_if(subscribers_, [](const Entry& e) { return e.removed; });
  if (subscribers_.empty() && registered_) {
    bus_.remove_observer(this);
    registered_ = false;
  }
}

std::size_t Sniffer::subscriber_count() const {
  return static_cast<std::size_t>(
      std::count_if(subscribers_.begin(), subscribers_.end(), [](const Entry& e) { return !e.removed; }));
}

SniffRecord Sniffer::record(SniffKind kind, TimeUs t_us) const {
  SniffRecord r;
  r.kind = kind;
  r.t_us = t_us;
  r.wall_us = wall_ ? wall_(t_us) : 0;
  r.bus = bus_.config().name;
  return r;
}

void Sniffer::publish(const SniffRecord& r) {
  // Subscribers may subscribe or unsubscribe while called: a deque keeps the
  // entries in place, and removed ones are erased once no publish runs.
  ++publishing_;
  for (std::size_t i = 0; i < subscribers_.size(); ++i)
    if (!subscribers_[i].removed) subscribers_[i].fn(r);
  --publishing_;
  if (publishing_ == 0) sweep();
}

void Sniffer::on_frame(const bus::FrameEvent& e) {
  SniffRecord r = record(SniffKind::Host, e.at_us);
  r.id = e.frame.id;
  r.cmd = std::string(e.frame.spec->letters);
  if (e.frame.value) r.value = *e.frame.value;
  r.raw = std::string(e.raw);
  publish(r);
}

void Sniffer::on_reply(const bus::ReplyEvent& e) {
  for (const auto& f : e.faults) {
    SniffRecord fr = record(SniffKind::Fault, e.dropped ? e.query_end_us : e.start_us);
    fr.id = e.id;
    fr.fault = std::string(f.id);
    fr.fault_kind = std::string(bus::fault_kind_name(f.kind));
    fr.raw = std::string(e.text);
    publish(fr);
  }
  if (e.dropped) return;
  SniffRecord r = record(SniffKind::Servo, e.start_us);
  r.id = e.id;
  r.cmd = std::string(e.cmd);
  decode_reply_value(e.text, e.cmd, r.value, r.value_text);
  r.raw = std::string(e.wire);
  r.latency_us = e.start_us - e.query_end_us;
  if (e.broadcast_slot >= 0) r.broadcast_slot = e.broadcast_slot;
  publish(r);
}

void Sniffer::on_collision(const bus::CollisionEvent& e) {
  SniffRecord r = record(SniffKind::Collision, e.at_us);
  for (int id : {e.id_a, e.id_b}) {
    if (id < 0) r.noise = true;
    else r.ids.push_back(id);
  }
  publish(r);
}

void Sniffer::on_garbage(const bus::GarbageEvent& e) {
  SniffRecord r = record(SniffKind::Garbage, e.at_us);
  r.bytes = e.bytes;
  publish(r);
}

void Sniffer::on_power(const bus::PowerEvent& e) {
  SniffRecord r = record(SniffKind::Power, e.at_us);
  r.id = e.id;
  r.on = e.on;
  publish(r);
}

void Sniffer::on_boot(const bus::BootEvent& e) {
  SniffRecord r = record(SniffKind::Boot, e.at_us);
  r.id = e.id;
  r.rc = e.rc;
  publish(r);
}

void Sniffer::on_safe_mode(const bus::SafeModeEvent& e) {
  SniffRecord r = record(SniffKind::SafeMode, e.at_us);
  r.id = e.id;
  r.reason = e.reason;
  publish(r);
}

void Sniffer::on_fault(const bus::FaultEvent& e) {
  const SniffKind k = e.change == bus::FaultChange::Added     ? SniffKind::FaultAdded
                      : e.change == bus::FaultChange::Expired ? SniffKind::FaultExpired
                                                              : SniffKind::FaultRemoved;
  SniffRecord r = record(k, e.at_us);
  r.fault = e.fault.id;
  r.fault_kind = std::string(bus::fault_kind_name(e.fault.spec.kind));
  if (e.fault.spec.servo) r.id = *e.fault.spec.servo;
  publish(r);
}

// ---------------------------------------------------------------- SniffFile

SniffFile::SniffFile(Sniffer& sniffer, std::shared_ptr<AsyncLineWriter> writer, SniffFormat format)
    : sniffer_(sniffer), format_(format), writer_(std::move(writer)) {
  handle_ = sniffer_.subscribe([this](const SniffRecord& r) { write(r); });
}

SniffFile::~SniffFile() { sniffer_.unsubscribe(handle_); }

void SniffFile::write(const SniffRecord& r) {
  const auto line = [&](const SniffRecord& x) { return format_ == SniffFormat::Json ? to_json_line(x) : to_text_line(x); };
  // Lost lines, not counting the "dropped" notes that were lost themselves.
  const std::uint64_t lost = writer_->dropped() - lost_notes_;
  if (lost != reported_dropped_) {
    SniffRecord d = r;
    d.kind = SniffKind::Dropped;
    d.bytes = lost - reported_dropped_;
    if (writer_->push(line(d))) reported_dropped_ = lost;
    else ++lost_notes_;
  }
  writer_->push(line(r));
}

}  // namespace lss::observe
