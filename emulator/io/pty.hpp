// The pty endpoint of a bus: a pseudo-terminal in raw mode whose slave side is
// reachable through a stable symlink (e.g. /tmp/ttyLSS0), so host software opens
// it like a USB serial adapter. It only moves bytes: input to a callback, output
// written without ever blocking (what the pty cannot take is dropped). Clients
// come and go (shared/DESIGN.md "The host line"): what one wrote before it
// closed goes on the wire, and the replies to it never reach the next client.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <spdlog/logger.h>

#include "emulator/io/asio.hpp"

namespace lss::io {

class HostLineGate;

/// Bytes a host wrote, with the baud its tty is set to at that moment.
using PtyInputFn = std::function<void(std::span<const std::uint8_t> bytes, std::uint32_t host_baud)>;

class PtyEndpoint {
 public:
  /// Creates the pty (raw mode, baud set to initial_baud) and the symlink at
  /// link_path (parent directories created; a stale link is replaced; any other
  /// existing file is an error). Throws std::runtime_error with a clear message.
  PtyEndpoint(asio::io_context& io, std::string link_path, std::uint32_t initial_baud,
              std::shared_ptr<spdlog::logger> log, PtyInputFn on_input);
  /// Closes the pty and removes the symlink.
  ~PtyEndpoint();
  PtyEndpoint(const PtyEndpoint&) = delete;
  PtyEndpoint& operator=(const PtyEndpoint&) = delete;

  /// Reads only while `gate` admits (host-line back-pressure); nullptr: always.
  /// The gate must outlive the endpoint. Set before start().
  void set_gate(HostLineGate* gate) { gate_ = gate; }
  /// Whether every reply to the host bytes handed on so far has left the wire.
  using AnsweredFn = std::function<bool()>;
  /// Asked when the last client has closed, once what it wrote was handed on
  /// (on_input): returns the test of "all of that answered" (Bus::host_mark,
  /// Bus::answered). Until it holds, output is dropped (replies to a client
  /// gone) and the next client's bytes wait in the tty, so replies to them
  /// come after and only they reach it; recheck() asks again. Unset: no wait
  /// (a reply due after the close may reach a client that opened meanwhile).
  /// Set before start().
  void set_mark_fn(std::function<AnsweredFn()> fn) { mark_fn_ = std::move(fn); }
  /// Told by the owner when the bus advanced or took bytes: the replies a
  /// closed client left due may all be out now (cheap when none are).
  void recheck();
  /// Longest wait for them: a backstop (replies held for a broadcast line
  /// that never ends), not a timing anybody should meet.
  static constexpr int kAnsweredCapMs = 1000;
  /// Starts reading host bytes (and watching clients come and go).
  void start();
  /// Writes to the host without blocking. Bytes are dropped when no client has
  /// the pty open (as a closed serial port loses them; a later client never
  /// reads stale replies), while replies to a client gone are still due (see
  /// set_mark_fn), or when the pty buffer is full.
  void send(std::span<const std::uint8_t> bytes);
  /// Stops reading, closes the pty and removes the symlink (idempotent).
  void close();

  const std::string& link_path() const { return link_path_; }
  /// The /dev/pts/N path the link points to.
  const std::string& slave_path() const { return slave_path_; }
  /// Baud currently set on the tty by the host (or initial_baud).
  std::uint32_t host_baud() const;
  /// Clients holding the slave open now (inotify), or -1 when that cannot be known.
  int clients_open() const;
  /// Bytes dropped: nobody had the pty open, or its buffer was full.
  std::uint64_t dropped_bytes() const { return dropped_bytes_; }
  /// Sessions so far: times the pty went from no client to one.
  std::uint64_t sessions() const { return sessions_; }
  /// The last client left and replies to what it wrote may still be due.
  bool awaiting_replies() const { return muted_; }

 private:
  void read_some();
  /// Reads what the tty holds while the gate admits (the first read without
  /// asking when the gate granted it); then waits for more (read_some) or
  /// parks until the gate resumes it.
  void read_now(bool granted = false);
  void watch_clients();
  /// Reads the queued open/close/modify events into pending_ (one non-blocking
  /// read when there are none, and no second one after a read that drained the queue).
  void read_client_events();
  /// Applies pending_ in order (never from send(): a close hands bytes on).
  void apply_client_events();
  /// Whether output now would reach a client of the current session, pending_ counted.
  bool output_reaches_a_client() const;
  /// The last client closed: what it wrote goes on (gate or not), then it counts.
  void end_session();
  /// Among the events after the close being applied: the session the last
  /// client still open belongs to, if it wrote (0: none, or it did not write).
  std::uint64_t last_session_wrote() const;
  void stop_awaiting();
  /// Hands on carry_ when it is the current session's and nothing is awaited.
  void feed_carry();

  std::string link_path_;
  std::string slave_path_;
  std::uint32_t initial_baud_;
  std::shared_ptr<spdlog::logger> log_;
  PtyInputFn on_input_;
  HostLineGate* gate_ = nullptr;
  std::shared_ptr<int> alive_ = std::make_shared<int>(0);  // a parked resume outliving us does nothing
  int master_fd_ = -1;
  int slave_fd_ = -1;  // our own, so a client's close never turns into EIO on the master
  asio::posix::stream_descriptor master_;
  // Two inotify instances on the slave. events_fd_ (open, close, modify) holds
  // the ordered record every decision reads, synchronously, before it acts;
  // the reactor never waits on it, so a host's write (a modify) wakes nothing.
  // doorbell_ (open, close only) is what the reactor waits on, so an open or a
  // close with no bytes after it is still seen at once.
  int events_fd_ = -1;
  asio::posix::stream_descriptor doorbell_;
  std::function<AnsweredFn()> mark_fn_;
  AnsweredFn answered_;            // while muted_: the replies to the last session are out
  asio::steady_timer answered_cap_;
  bool muted_ = false;             // the last client left, replies to it may be due: output dropped
  bool read_parked_ = false;       // reading waits for muted_ to end
  std::vector<std::uint32_t> pending_;  // inotify masks read, not applied yet
  std::size_t applied_ = 0;             // of pending_, while apply_client_events runs
  std::string carry_;  // a later client's bytes, read with the last one's (end_session)
  std::uint64_t carry_session_ = 0;  // the session they belong to
  std::uint64_t sessions_ = 0;
  int clients_open_ = 0;
  bool clients_known_ = false;  // inotify watch in place and no event lost
  bool dropping_ = false;
  bool closed_ = false;
  std::uint64_t dropped_bytes_ = 0;
  std::array<std::uint8_t, 4096> read_buf_{};
  alignas(8) std::array<char, 1024> inotify_buf_{};  // inotify_event records
};

}  // namespace lss::io
