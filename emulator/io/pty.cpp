// pty endpoint: openpty, raw termios, stable symlink, non-blocking writes, client
// open/close seen through inotify on the slave device: replies are dropped while
// nobody has it open, and what the last client left unread is discarded.
#include "emulator/io/pty.hpp"

#include <fcntl.h>
#include <pty.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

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
      inotify_(io) {
  char name[256] = {};
  if (::openpty(&master_fd_, &slave_fd_, name, nullptr, nullptr) != 0) throw sys_error("openpty");
  slave_path_ = name;
  // Watch opens and closes of the slave before anyone can know its name through the link.
  int ino = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  if (ino >= 0) {
    if (::inotify_add_watch(ino, slave_path_.c_str(), IN_OPEN | IN_CLOSE) >= 0) {
      inotify_.assign(ino);
      clients_known_ = true;
    } else {
      ::close(ino);
    }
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
  if (inotify_.is_open()) watch_clients();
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

void PtyEndpoint::handle_client_events(const char* buf, std::size_t n) {
  std::size_t off = 0;
  while (off + sizeof(inotify_event) <= n) {
    const auto* ev = reinterpret_cast<const inotify_event*>(buf + off);
    if (ev->mask & IN_Q_OVERFLOW) {
      clients_known_ = false;  // counts are lost: never drop for "nobody open" again
      log_->warn("pty {}: lost track of clients (inotify overflow); output always written now", link_path_);
    }
    if (ev->mask & IN_OPEN) {
      ++clients_open_;
      log_->info("pty {}: client opened it ({} open)", link_path_, clients_open_);
    }
    if (ev->mask & (IN_CLOSE_WRITE | IN_CLOSE_NOWRITE)) {
      if (clients_open_ > 0) --clients_open_;
      log_->info("pty {}: client closed it ({} open)", link_path_, clients_open_);
      // Replies the last client did not read stay in the tty (we hold the slave
      // open): discard them, as a closed serial port does, before anyone else reads.
      if (clients_open_ == 0 && slave_fd_ >= 0) ::tcflush(slave_fd_, TCIFLUSH);
    }
    off += sizeof(inotify_event) + ev->len;
  }
}

void PtyEndpoint::drain_client_events() {
  if (!inotify_.is_open()) return;
  for (;;) {
    ssize_t n = ::read(inotify_.native_handle(), inotify_buf_.data(), inotify_buf_.size());
    if (n > 0) {
      handle_client_events(inotify_buf_.data(), static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    return;
  }
}

void PtyEndpoint::watch_clients() {
  inotify_.async_wait(asio::posix::stream_descriptor::wait_read, [this](const boost::system::error_code& ec) {
    if (ec || closed_) return;
    drain_client_events();
    watch_clients();
  });
}

void PtyEndpoint::send(std::span<const std::uint8_t> bytes) {
  if (closed_ || bytes.empty()) return;
  // Read the open/close events queued until now (one non-blocking read when there
  // are none): a client's open() queues its event before it can write a query,
  // and its close() before anyone else can open, so the count is exact here. A
  // count left from the event handler's last run would be stale: replies to a
  // client already gone would wait in the tty for the next one.
  drain_client_events();
  if (clients_known_ && clients_open_ == 0) {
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
  inotify_.cancel(ec);
  inotify_.close(ec);
  if (slave_fd_ >= 0) ::close(slave_fd_);
  slave_fd_ = -1;
  // Remove the link only if it still points at our pty (another daemon may own it now).
  std::error_code fec;
  if (fs::is_symlink(fs::symlink_status(link_path_, fec)) && fs::read_symlink(link_path_, fec) == slave_path_)
    fs::remove(link_path_, fec);
}

}  // namespace lss::io
