// AsyncLineWriter: lines from the bus's thread to a file descriptor through a
// bounded queue and a writer thread of its own. push() never blocks and never
// waits for the disk: when the queue is full the line is dropped and counted,
// so a slow disk or a stalled stderr pipe cannot delay a reply. Lines go to the
// kernel with write(2) as soon as the writer wakes (no user-space buffer), so a
// run that crashes keeps everything written before. A producer whose lines
// cost time to format (the trace) queues a compact snapshot instead
// (push_deferred): the writer thread formats it, in queue order. The bound is
// on bytes held: queued text, plus each snapshot's own size from its push
// until the writer has formatted and written it (so a stalled output holds at
// most the bound of snapshots, queued or taken by the writer).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace lss::observe {

/// Lines that are formatted on the writer's thread, not the producer's.
class DeferredLines {
 public:
  virtual ~DeferredLines() = default;
  /// Appends the lines queued under `token` (each ending in '\n') to `out`
  /// and gives the token's storage back. Called once per accepted token, on
  /// the writer's thread.
  virtual void format(std::uint64_t token, std::string& out) = 0;
};

class AsyncLineWriter {
 public:
  /// Default bound of the queue: lines waiting for the writer, in bytes.
  static constexpr std::size_t kDefaultMaxQueuedBytes = 8u << 20;

  /// Writes to `fd`; closes it at destruction when `owns_fd`. `name` appears in error texts.
  AsyncLineWriter(int fd, bool owns_fd, std::string name, std::size_t max_queued_bytes = kDefaultMaxQueuedBytes);
  /// Opens (creates or truncates) `path` for writing; "-" is stderr. Throws
  /// std::runtime_error "<path>: <reason>" when it cannot.
  static int open_output(const std::string& path);
  /// A writer of `path` ("-": stderr, not closed); throws as open_output.
  static std::shared_ptr<AsyncLineWriter> open(const std::string& path,
                                               std::size_t max_queued_bytes = kDefaultMaxQueuedBytes);
  /// Writes what is queued, stops the thread, closes the fd if owned.
  ~AsyncLineWriter();
  AsyncLineWriter(const AsyncLineWriter&) = delete;
  AsyncLineWriter& operator=(const AsyncLineWriter&) = delete;

  /// Queues `line` plus '\n'. False (and counted in dropped()) when the queue is full
  /// or the output failed. Never blocks on I/O.
  bool push(std::string_view line);
  /// Queues `lines` lines that `source` formats on the writer's thread (its
  /// format(token, ...) is called in queue order, after what was pushed before).
  /// `bytes` is the memory the token's snapshot holds: it counts against the
  /// bound until the writer has formatted and written it. False (counted in
  /// dropped(); format is then never called) when full or failed.
  /// Never blocks on I/O and does not allocate once the queue has held as many entries.
  bool push_deferred(std::shared_ptr<DeferredLines> source, std::uint64_t token, std::size_t lines,
                     std::size_t bytes);
  /// The writer's own memory for each deferred entry it holds (its queue's
  /// entry, twice: the queue and the batch being written keep their capacity),
  /// counted against the bound with the entry's `bytes`.
  static std::size_t deferred_entry_bytes();
  /// Counts one entry that the producer dropped before queueing it (its own bound).
  void count_dropped();
  std::size_t max_queued_bytes() const { return max_queued_bytes_; }
  /// Bytes held now: queued text and the snapshots not yet written (tests).
  std::size_t held_bytes() const;
  /// Blocks until every line queued so far has been handed to the kernel (tests, shutdown).
  void flush();

  std::uint64_t dropped() const;
  std::uint64_t written() const;  ///< lines handed to the kernel
  /// The first write error ("<name>: No space left on device"), empty when none.
  std::string error() const;

 private:
  /// A deferred entry, formatted where the queued text reaches `offset`.
  struct Deferred {
    std::size_t offset = 0;
    std::shared_ptr<DeferredLines> source;
    std::uint64_t token = 0;
    std::size_t bytes = 0;  ///< the snapshot's size, counted until it is written
  };

  void run();
  void write_all(std::string_view data);

  const int fd_;
  const bool owns_fd_;
  const std::string name_;
  const std::size_t max_queued_bytes_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;     ///< the writer: something queued, or stop
  std::condition_variable drained_;  ///< flush(): the writer caught up
  std::string queued_;               ///< under mutex_
  std::vector<Deferred> deferred_;   ///< under mutex_: in queue order
  std::size_t deferred_bytes_ = 0;   ///< under mutex_: snapshots pushed and not yet written (queued or taken)
  std::size_t queued_lines_ = 0;     ///< under mutex_
  std::uint64_t pushed_ = 0;         ///< under mutex_: lines accepted
  std::uint64_t done_ = 0;           ///< under mutex_: lines written (or lost to an error)
  std::uint64_t written_ = 0;        ///< under mutex_
  std::uint64_t dropped_ = 0;        ///< under mutex_
  std::string error_;                ///< under mutex_
  bool stop_ = false;                ///< under mutex_
  std::thread thread_;
};

}  // namespace lss::observe
