// WriteBehindStore: persists EEPROM images on a writer thread.
//
// A servo's EEPROM write through FileEepromStore is an atomic file replace
// with two fsyncs: milliseconds on a slow disk. Done on the I/O thread it would
// hold every reply due meanwhile (measured: replies after a CLED came 0.6 ms
// later than after a session LED). Here save() records the image and returns;
// the writer thread hands the newest image of each servo to the inner store.
//
// What the firmware sees does not change: load() returns the newest image
// saved (written or not), so a RESET right after a configuration command
// boots with it. What changes is durability: an image reaches the disk
// milliseconds after the command, as on a real servo, and flush() (the
// daemon's SIGINT/SIGTERM shutdown, and the destructor) waits until every
// saved image is on disk. Several saves of one servo before the writer gets
// to it are written once, with the newest image (each save is a whole image).
//
// A failed write (disk full, state directory gone) never stops the daemon: it
// is reported through `on_error` (on the writer thread) and retried at the
// servo's next save and at flush().
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "emulator/servo/eeprom.hpp"

namespace lss::daemon {

class WriteBehindStore final : public servo::EepromStore {
 public:
  /// Called on the writer thread when the inner store throws; `what` is its message.
  using ErrorFn = std::function<void(std::uint32_t serial, const std::string& what)>;

  /// `inner` must outlive this store; only the writer thread (and load(), under
  /// a lock) touches it once this store exists.
  WriteBehindStore(servo::EepromStore& inner, ErrorFn on_error);
  /// Waits for the images pending (refused ones are not retried: call flush()), then stops the writer.
  ~WriteBehindStore() override;
  WriteBehindStore(const WriteBehindStore&) = delete;
  WriteBehindStore& operator=(const WriteBehindStore&) = delete;

  /// The newest image saved, else the inner store's.
  std::optional<servo::EepromImage> load(std::uint32_t serial) override;
  /// Records the image and returns; the writer persists it.
  void save(std::uint32_t serial, const servo::EepromImage& image) override;

  /// Blocks until every image saved so far has been written (or has failed;
  /// failed ones stay pending and are tried once more here). Returns how many
  /// servos' newest images are not on disk.
  std::size_t flush();

  /// Images written by the inner store so far.
  std::uint64_t writes() const;
  /// Writes the inner store refused so far.
  std::uint64_t failures() const;

 private:
  void run();
  /// Writes one image with the inner store; false when it threw.
  bool write_one(std::uint32_t serial, const servo::EepromImage& image);

  servo::EepromStore& inner_;
  ErrorFn on_error_;
  std::mutex inner_mutex_;  ///< the inner store is used by one thread at a time

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::uint32_t, servo::EepromImage> newest_;   ///< every image saved since start
  std::map<std::uint32_t, servo::EepromImage> pending_;  ///< saved, not yet handed to the writer
  std::map<std::uint32_t, servo::EepromImage> failed_;   ///< written and refused; retried
  bool writing_ = false;  ///< the writer holds images taken from pending_
  bool stop_ = false;
  std::uint64_t writes_ = 0;
  std::uint64_t failures_ = 0;
  std::thread writer_;
};

}  // namespace lss::daemon
