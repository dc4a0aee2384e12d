// The sniffer of one bus: a BusObserver that turns every frame, reply and event
// into SniffRecords and hands them to its subscribers (a file, live HTTP
// listeners). It is registered on the bus only while it has a subscriber, so
// a bus nobody sniffs does no extra work. Everything runs on the bus's thread;
// subscribers must not block (SniffFile queues to a writer thread).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "emulator/bus/bus.hpp"
#include "emulator/observe/line_writer.hpp"
#include "emulator/observe/sniff_record.hpp"

namespace lss::observe {

/// Maps a virtual time of the bus to wall-clock µs since the Unix epoch.
using WallClock = std::function<std::int64_t(TimeUs t_us)>;

class Sniffer final : public bus::BusObserver {
 public:
  using Subscriber = std::function<void(const SniffRecord&)>;

  Sniffer(bus::Bus& bus, WallClock wall);
  ~Sniffer() override;
  Sniffer(const Sniffer&) = delete;
  Sniffer& operator=(const Sniffer&) = delete;

  /// Adds a subscriber (registers on the bus with the first); returns its handle.
  std::uint64_t subscribe(Subscriber fn);
  /// Removes one; the last one unregisters from the bus. Safe from inside a subscriber.
  void unsubscribe(std::uint64_t handle);
  std::size_t subscriber_count() const;

  bus::EventMask events() const override { return bus::kAllEvents & ~(bus::kByteEvents | bus::kPhysicsEvents); }
  void on_frame(const bus::FrameEvent& e) override;
  void on_reply(const bus::ReplyEvent& e) override;
  void on_collision(const bus::CollisionEvent& e) override;
  void on_garbage(const bus::GarbageEvent& e) override;
  void on_power(const bus::PowerEvent& e) override;
  void on_boot(const bus::BootEvent& e) override;
  void on_safe_mode(const bus::SafeModeEvent& e) override;
  void on_fault(const bus::FaultEvent& e) override;

 private:
  SniffRecord record(SniffKind kind, TimeUs t_us) const;
  void publish(const SniffRecord& r);

  bus::Bus& bus_;
  WallClock wall_;
  void sweep();

  struct Entry {
    std::uint64_t handle;
    Subscriber fn;
    bool removed;
  };
  std::deque<Entry> subscribers_;
  int publishing_ = 0;
  std::uint64_t next_handle_ = 1;
  bool registered_ = false;
};

/// Output format of a sniffer file.
enum class SniffFormat : std::uint8_t { Json, Text };

/// A sniffer subscriber that writes lines to a file (or stderr) through an
/// AsyncLineWriter (several buses may share one). Lines lost to a full queue
/// are counted and announced by a "dropped" line as soon as the writer has
/// room again.
class SniffFile {
 public:
  /// Subscribes to `sniffer`; writes through `writer`.
  SniffFile(Sniffer& sniffer, std::shared_ptr<AsyncLineWriter> writer, SniffFormat format);
  ~SniffFile();
  SniffFile(const SniffFile&) = delete;
  SniffFile& operator=(const SniffFile&) = delete;

  /// Blocks until every line so far is written.
  void flush() { writer_->flush(); }
  /// Lines lost to a full queue (the "dropped" notes included; all users of the writer).
  std::uint64_t dropped() const { return writer_->dropped(); }
  std::string error() const { return writer_->error(); }

 private:
  void write(const SniffRecord& r);

  Sniffer& sniffer_;
  SniffFormat format_;
  std::shared_ptr<AsyncLineWriter> writer_;
  std::uint64_t handle_ = 0;
  std::uint64_t reported_dropped_ = 0;
  std::uint64_t lost_notes_ = 0;
};

}  // namespace lss::observe
