// pty endpoint: openpty, raw termios, stable symlink, non-blocking writes, client
// open/close seen through inotify on the slave device (an ordered record read
// before every decision, and a doorbell that rings on opens and closes only, so
// a host's writes wake nothing more than the bytes do): replies are dropped while
// nobody has it open, and what the last client left unread is discarded. When
// the last client closes, what it wrote is handed on before its close counts
// (a daemon running late finds the close and the next open queued together),
// and until every reply to it has left the wire output is dropped and the next
// client's bytes wait in the tty: it reads only replies to what it wrote.
#include "emulator/io/pty.hpp"

#include <fcntl.h>
#include <pty.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "emulator/io/host_gate.hpp"
#include "emulator/io/pty_baud.hpp"

namespace lss::io {
namespace fs = std::filesystem;

namespace {

std::runtime_error sys_error(const std::string& what) {
  return std::runtime_error(what + ": " + std::strerror(errno));
}

// Makes link_path point at target: creates parents, replaces a symlink, refuses anything else.
void install_link(const std::string& link_path, const std::string& target) {
  fs::path link(link_path);
  std::error_code ec;
  if (link.has_parent_path()) {
    fs::create_directories(link.parent_path(), ec);
    if (ec) throw std::runtime_error("cannot create directory " + link.parent_path().string() + ": " + ec.message());
  }
  auto st = fs::symlink_status(link, ec);
  if (!ec && fs::exists(st)) {
    if (!fs::is_symlink(st))
      throw std::runtime_error("--pty " + link_path + ": a file that is not a symlink exists there; refusing to replace it");
  }
  // Atomic replacement of a stale link: make a temporary link, rename it over.
  fs::path tmp = link;
  tmp += ".lss-emu-" + std::to_string(::getpid());
  fs::remove(tmp, ec);
  fs::create_symlink(target, tmp, ec);
  if (ec) throw std::runtime_error("--pty " + link_path + ": cannot create symlink: " + ec.message());
  fs::rename(tmp, link, ec);
  if (ec) {
    fs::remove(tmp);
    throw std::runtime_error("--pty " + link_path + ": cannot install symlink: " + ec.message());
  }
}

}  // namespace

PtyEndpoint::PtyEndpoint(asio::io_context& io, std::string link_path, std::uint32_t initial_baud,
                         std::shared_ptr<spdlog::logger> log, PtyInputFn on_input)
    : link_path_(std::move(link_path)),
      initial_baud_(initial_baud),
      log_(std::move(log)),
      on_input_(std::move(on_input)),
      master_(io),
      doorbell_(io),
      answered_cap_(io) {
  char name[256] = {};
  if (::openpty(&master_fd_, &slave_fd_, name, nullptr, nullptr) != 0) throw sys_error("openpty");
  slave_path_ = name;
  // Watch opens and closes of the slave before anyone can know its name through the link.
  int bell = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  int events = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  if (bell >= 0 && events >= 0 && ::inotify_add_watch(bell, slave_path_.c_str(), IN_OPEN | IN_CLOSE) >= 0 &&
      ::inotify_add_watch(events, slave_path_.c_str(), IN_OPEN | IN_CLOSE | IN_MODIFY) >= 0) {
    doorbell_.assign(bell);
    events_fd_ = events;
    clients_known_ = true;
  } else {
    log_->warn("pty {}: cannot watch its clients (inotify: {}; two instances a pty, fs.inotify.max_user_instances "
               "per user): replies are written with nobody there to read them, and a client may read replies "
               "to the one before it",
               link_path_, std::strerror(errno));
    if (bell >= 0) ::close(bell);
    if (events >= 0) ::close(events);
  }
  ::fcntl(master_fd_, F_SETFD, FD_CLOEXEC);
  ::fcntl(slave_fd_, F_SETFD, FD_CLOEXEC);

  // Raw mode from the start: no echo, no CR/LF mapping, 8N1, reads return what is there.
  struct termios tio {};
  if (::tcgetattr(slave_fd_, &tio) != 0) throw sys_error("tcgetattr on " + slave_path_);
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  if (::tcsetattr(slave_fd_, TCSANOW, &tio) != 0) throw sys_error("tcsetattr on " + slave_path_);
  // The tty starts at the bus baud, so a host that never sets one (cat, echo) is heard.
  if (!set_tty_baud(slave_fd_, initial_baud_)) throw sys_error("setting baud on " + slave_path_);

  int flags = ::fcntl(master_fd_, F_GETFL);
  ::fcntl(master_fd_, F_SETFL, flags | O_NONBLOCK);
  master_.assign(master_fd_);

  install_link(link_path_, slave_path_);

}

PtyEndpoint::~PtyEndpoint() { close(); }

void PtyEndpoint::start() {
  read_some();
  if (doorbell_.is_open()) watch_clients();
}

std::uint32_t PtyEndpoint::host_baud() const {
  if (slave_fd_ < 0) return initial_baud_;
  return tty_baud(slave_fd_).value_or(initial_baud_);
}

void PtyEndpoint::read_some() {
  master_.async_wait(asio::posix::stream_descriptor::wait_read, [this](const boost::system::error_code& ec) {
    if (ec || closed_) return;
    read_now();
  });
}

void PtyEndpoint::read_now(bool granted) {
  // Opens and closes queued before these bytes count first: the bytes of a
  // client that wrote and closed go on as its own (end_session), never as the
  // next client's.
  read_client_events();
  apply_client_events();
  if (closed_) return;
  if (muted_) {
    read_parked_ = true;  // the next client's bytes wait until the last one's are answered
    return;
  }
  feed_carry();  // its bytes read with the last client's go first
  if (closed_) return;
  for (;; granted = false) {
    // The host line is full: leave the rest in the tty (the host's write() blocks
    // once it is full too) and read again when the line has drained.
    if (gate_ && !granted && !gate_->admit([this, alive = std::weak_ptr<int>(alive_)] {
          if (alive.expired() || closed_) return;
          // The tty's readiness was seen (edge-triggered) before we parked: read, do not wait.
          asio::post(master_.get_executor(), [this, alive] {
            if (!alive.expired() && !closed_) read_now(true);
          });
        }))
      return;
    ssize_t n = ::read(master_fd_, read_buf_.data(), read_buf_.size());
    if (n > 0) {
      on_input_(std::span<const std::uint8_t>(read_buf_.data(), static_cast<std::size_t>(n)), host_baud());
      if (closed_) return;
      // A short read took all the tty held: bytes after it wake the reactor again (it waits
      // edge-triggered and runs on this thread, so the wait below is queued before it next
      // looks), and a read to see EAGAIN would be one more system call per query.
      if (static_cast<std::size_t>(n) < read_buf_.size()) break;
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      // EIO cannot happen while we hold the slave open; anything else is worth a line.
      log_->warn("pty {}: read error: {}", link_path_, std::strerror(errno));
    }
    break;
  }
  read_some();
}

void PtyEndpoint::read_client_events() {
  if (events_fd_ < 0) return;
  for (;;) {
    ssize_t n = ::read(events_fd_, inotify_buf_.data(), inotify_buf_.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    std::size_t off = 0;
    while (off + sizeof(inotify_event) <= static_cast<std::size_t>(n)) {
      const auto* ev = reinterpret_cast<const inotify_event*>(inotify_buf_.data() + off);
      pending_.push_back(ev->mask);
      off += sizeof(inotify_event) + ev->len;
    }
    // A read returns every queued event that fits: room left for the largest
    // one means the queue was empty (a read to see EAGAIN would be one more
    // system call per query).
    if (static_cast<std::size_t>(n) + sizeof(inotify_event) + NAME_MAX + 1 <= inotify_buf_.size()) return;
  }
}

void PtyEndpoint::apply_client_events() {
  // Index, not iterator: a close hands bytes on, whose replies (send) may read more events.
  for (applied_ = 0; applied_ < pending_.size() && !closed_; ++applied_) {
    const std::uint32_t mask = pending_[applied_];
    if (mask & IN_Q_OVERFLOW) {
      clients_known_ = false;  // counts are lost: never drop for "nobody open" again
      log_->warn("pty {}: lost track of clients (inotify overflow); output always written now", link_path_);
      stop_awaiting();
    }
    if (mask & IN_OPEN) {
      if (++clients_open_ == 1) ++sessions_;
      log_->info("pty {}: client opened it ({} open)", link_path_, clients_open_);
    }
    if (mask & (IN_CLOSE_WRITE | IN_CLOSE_NOWRITE)) {
      if (clients_open_ == 1 && clients_known_) {
        end_session();
      } else if (clients_open_ > 0) {
        --clients_open_;
      }
      log_->info("pty {}: client closed it ({} open)", link_path_, clients_open_);
    }
  }
  pending_.clear();
  applied_ = 0;
  // A client's bytes read early (end_session) wait for no readiness of the tty.
  if (!carry_.empty() && carry_session_ == sessions_ && !muted_)
    asio::post(master_.get_executor(), [this, alive = std::weak_ptr<int>(alive_)] {
      if (!alive.expired() && !closed_) feed_carry();
    });
}

void PtyEndpoint::feed_carry() {
  if (carry_.empty() || carry_session_ != sessions_ || muted_) return;
  const std::string early = std::exchange(carry_, {});
  on_input_(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(early.data()), early.size()),
            host_baud());
}

namespace {

/// Where the last line of `bytes` starts (the line ends at the end, with or
/// without its CR/LF): after the line end before it, or 0.
std::size_t start_of_last_line(const std::string& bytes) {
  std::size_t k = bytes.size();
  while (k > 0 && (bytes[k - 1] == '\r' || bytes[k - 1] == '\n')) --k;
  if (k == 0) return 0;
  const std::size_t pos = bytes.find_last_of("\r\n", k - 1);
  return pos == std::string::npos ? 0 : pos + 1;
}

}  // namespace

std::uint64_t PtyEndpoint::last_session_wrote() const {
  // pending_[applied_] is the close being applied. After it, in order: the
  // sessions that open (and close) later; only the last one still open can be
  // answered, and only if it wrote (a modify after its open).
  int open = 0;
  std::uint64_t later = 0;
  bool wrote = false;
  for (std::size_t k = applied_ + 1; k < pending_.size(); ++k) {
    const std::uint32_t mask = pending_[k];
    if (mask & IN_Q_OVERFLOW) return 0;
    if (mask & IN_OPEN) {
      if (open++ == 0) {
        ++later;
        wrote = false;
      }
    }
    if ((mask & IN_MODIFY) && open > 0) wrote = true;
    if ((mask & (IN_CLOSE_WRITE | IN_CLOSE_NOWRITE)) && open > 0) --open;
  }
  return open > 0 && wrote ? sessions_ + later : 0;
}

void PtyEndpoint::end_session() {
  // The client has closed: nothing sent from now on reaches it, and the next
  // client must not read replies to what it wrote. Its bytes still in the tty
  // go on the wire now (the gate is not asked: it wrote them while it was
  // there), before the close counts and before any open queued after it.
  // (A read finding the tty empty first waits for the kernel's own queue.)
  muted_ = true;
  answered_ = {};  // an earlier client's wait is over: feeding these bytes must not end this one's (recheck)
  std::string bytes;
  if (carry_session_ == sessions_) bytes = std::exchange(carry_, {});  // its own, read early
  for (;;) {
    ssize_t n = ::read(master_fd_, read_buf_.data(), read_buf_.size());
    if (n > 0) {
      bytes.append(reinterpret_cast<const char*>(read_buf_.data()), static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;
  }
  // The next client opened and wrote before these bytes were read: the kernel
  // has merged the streams (and those of any client between, all gone). Its
  // last line (it wrote last) is kept for it; whatever it wrote before that is
  // taken as the last client's (a reply lost, never one read by the wrong client).
  // The events after reading the tty: every byte read was written before them
  // (a write's event follows its bytes), and the drain may have read bytes of
  // clients that came and went while it ran (each read that finds the tty
  // empty waits for the kernel's queue first).
  read_client_events();
  const std::uint64_t next = last_session_wrote();
  const std::size_t own = next ? start_of_last_line(bytes) : bytes.size();
  if (own < bytes.size()) {
    carry_.assign(bytes, own);
    carry_session_ = next;
  }
  if (own > 0) {
    on_input_(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes.data()), own), host_baud());
    if (closed_) return;
  }
  clients_open_ = 0;
  // Replies already written and not read stay in the tty (we hold the slave
  // open): discard them, as a closed serial port does, before anyone else reads.
  if (slave_fd_ >= 0) ::tcflush(slave_fd_, TCIFLUSH);
  answered_ = mark_fn_ ? mark_fn_() : AnsweredFn{};
  if (!answered_ || answered_()) {
    stop_awaiting();
    return;
  }
  answered_cap_.expires_after(std::chrono::milliseconds(kAnsweredCapMs));
  answered_cap_.async_wait([this, alive = std::weak_ptr<int>(alive_)](const boost::system::error_code& ec) {
    if (ec || alive.expired() || closed_ || !muted_) return;
    log_->warn("pty {}: replies to the client that left still due after {} ms; reading the next one's bytes",
               link_path_, kAnsweredCapMs);
    stop_awaiting();
  });
}

void PtyEndpoint::recheck() {
  if (muted_ && answered_ && answered_()) stop_awaiting();
}

void PtyEndpoint::stop_awaiting() {
  if (!muted_) return;
  muted_ = false;
  answered_ = {};
  boost::system::error_code ec;
  answered_cap_.cancel(ec);
  if (!read_parked_) {
    if (!carry_.empty())
      asio::post(master_.get_executor(), [this, alive = std::weak_ptr<int>(alive_)] {
        if (!alive.expired() && !closed_) feed_carry();
      });
    return;
  }
  read_parked_ = false;
  asio::post(master_.get_executor(), [this, alive = std::weak_ptr<int>(alive_)] {
    if (!alive.expired() && !closed_) read_now();
  });
}

void PtyEndpoint::watch_clients() {
  doorbell_.async_wait(asio::posix::stream_descriptor::wait_read, [this](const boost::system::error_code& ec) {
    if (ec || closed_) return;
    // Only that it rang counts: what happened, in order, is in events_fd_.
    for (;;) {
      ssize_t n = ::read(doorbell_.native_handle(), inotify_buf_.data(), inotify_buf_.size());
      if (n > 0 || (n < 0 && errno == EINTR)) continue;
      break;
    }
    read_client_events();
    apply_client_events();
    if (closed_) return;
    watch_clients();
    // The kernel queues an event to each instance in turn: the one that rang
    // may have been first, so the record is read once more after this.
    asio::post(master_.get_executor(), [this, alive = std::weak_ptr<int>(alive_)] {
      if (alive.expired() || closed_) return;
      read_client_events();
      apply_client_events();
    });
  });
}

int PtyEndpoint::clients_open() const {
  if (!clients_known_) return -1;
  int open = clients_open_;  // and the events read, not applied yet (send() reads them)
  for (std::size_t k = applied_; k < pending_.size(); ++k) {
    if (pending_[k] & IN_Q_OVERFLOW) return -1;
    if (pending_[k] & IN_OPEN) ++open;
    if ((pending_[k] & (IN_CLOSE_WRITE | IN_CLOSE_NOWRITE)) && open > 0) --open;
  }
  return open;
}

bool PtyEndpoint::output_reaches_a_client() const {
  if (!clients_known_) return true;
  if (muted_) return false;
  // Events read and not applied yet, in order: output now answers bytes read
  // before them, so a close among them that ends the session makes it a reply
  // to a client gone, whatever opens after.
  int open = clients_open_;
  for (std::size_t k = applied_; k < pending_.size(); ++k) {
    const std::uint32_t mask = pending_[k];
    if (mask & IN_Q_OVERFLOW) return true;
    if (mask & IN_OPEN) ++open;
    if (mask & (IN_CLOSE_WRITE | IN_CLOSE_NOWRITE)) {
      if (open == 1) return false;
      if (open > 0) --open;
    }
  }
  return open > 0;
}

void PtyEndpoint::send(std::span<const std::uint8_t> bytes) {
  if (closed_ || bytes.empty()) return;
  // Read the open/close events queued until now (one non-blocking read when there
  // are none): a client's open() queues its event before it can write a query,
  // and its close() before anyone else can open, so the count is exact here. A
  // count left from the event handler's last run would be stale: replies to a
  // client already gone would wait in the tty for the next one. They are applied
  // later, outside this call (a close hands bytes on to the bus, which is
  // sending now).
  const std::size_t before = pending_.size();
  read_client_events();
  if (before == 0 && !pending_.empty())  // (during apply_client_events, that loop takes them)
    asio::post(master_.get_executor(), [this, alive = std::weak_ptr<int>(alive_)] {
      if (alive.expired() || closed_) return;
      apply_client_events();
    });
  if (!output_reaches_a_client()) {
    // A close not applied yet ended the session: what it left unread goes now,
    // before anyone opening after it reads (end_session flushes again).
    if (!muted_ && pending_.size() > applied_ && slave_fd_ >= 0) ::tcflush(slave_fd_, TCIFLUSH);
    dropped_bytes_ += bytes.size();
    return;
  }
  std::size_t done = 0;
  while (done < bytes.size()) {
    ssize_t n = ::write(master_fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;  // EAGAIN (buffer full: nobody reading) or an error: drop the rest
  }
  if (done < bytes.size()) {
    dropped_bytes_ += bytes.size() - done;
    if (!dropping_) {
      log_->debug("pty {}: buffer full (nobody reading?), dropping output", link_path_);
      dropping_ = true;
    }
  } else {
    dropping_ = false;
  }
}

void PtyEndpoint::close() {
  if (closed_) return;
  closed_ = true;
  boost::system::error_code ec;
  master_.cancel(ec);
  master_.close(ec);  // closes master_fd_
  master_fd_ = -1;
  doorbell_.cancel(ec);
  doorbell_.close(ec);
  if (events_fd_ >= 0) ::close(events_fd_);
  events_fd_ = -1;
  answered_cap_.cancel(ec);
  if (slave_fd_ >= 0) ::close(slave_fd_);
  slave_fd_ = -1;
  // Remove the link only if it still points at our pty (another daemon may own it now).
  std::error_code fec;
  if (fs::is_symlink(fs::symlink_status(link_path_, fec)) && fs::read_symlink(link_path_, fec) == slave_path_)
    fs::remove(link_path_, fec);
}

}  // namespace lss::io
