// TCP listener: one acceptor; per client a session with its filter, one
// async_write in flight and a bounded queue behind it (double buffer: bytes queued
// while a write is in flight go out together in the next write). Filter replies and
// bus bytes share the queue, in order.
#include "emulator/io/tcp_listener.hpp"

#include <array>
#include <stdexcept>

#include "emulator/io/host_gate.hpp"

namespace lss::io {

using asio::ip::tcp;

namespace {

std::string host_port(const tcp::endpoint& ep) {
  std::string h = ep.address().to_string();
  if (ep.address().is_v6()) h = "[" + h + "]";
  return h + ":" + std::to_string(ep.port());
}

}  // namespace

class TcpListener::Session : public std::enable_shared_from_this<Session>, public ClientLink {
 public:
  Session(TcpListener& owner, tcp::socket socket, std::unique_ptr<ClientFilter> filter)
      : owner_(owner), socket_(std::move(socket)), filter_(std::move(filter)) {
    boost::system::error_code ec;
    peer_ = socket_.remote_endpoint(ec);
    socket_.set_option(tcp::no_delay(true), ec);
    // A bounded kernel buffer too, so "not reading" is noticed after ~kSendBufferBytes + the queue.
    socket_.set_option(asio::socket_base::send_buffer_size(kSendBufferBytes), ec);
  }

  static constexpr int kSendBufferBytes = 64 * 1024;
  /// The receive buffer (set on the acceptor, so every client's window starts
  /// bounded): while the host line holds a client back, the kernel holds no
  /// more of its bytes than this, and its send() blocks about when a UART's would.
  static constexpr int kReceiveBufferBytes = 16 * 1024;

  std::string peer() const override { return host_port(peer_); }
  bool open() const override { return !closed_; }
  void discard_pending() override { pending_.clear(); }

  void start() {
    queue(filter_->greeting());
    read();
  }

  // False when the queue bound is exceeded (the caller drops this session).
  bool queue_bus_bytes(std::span<const std::uint8_t> bytes) {
    scratch_.clear();
    filter_->encode(bytes, scratch_);
    return queue(scratch_);
  }

  bool queue(std::span<const std::uint8_t> wire) override {
    if (wire.empty()) return true;
    if (pending_.size() + inflight_.size() + wire.size() > owner_.max_queue_bytes_) {
      overflowed_ = true;
      return false;
    }
    pending_.insert(pending_.end(), wire.begin(), wire.end());
    if (!writing_ && !filter_->suspended()) write();
    return true;
  }

  void shutdown() {
    closed_ = true;
    boost::system::error_code ec;
    socket_.shutdown(tcp::socket::shutdown_both, ec);
    socket_.close(ec);
  }

 private:
  void gone(const boost::system::error_code& ec) {
    if (ec == asio::error::operation_aborted) return;
    owner_.log_->info("{} {}: client {} gone ({})", owner_.label_, owner_.local_address(), peer(),
                      ec == asio::error::eof ? "closed" : ec.message());
    owner_.remove(shared_from_this());
  }

  void read(bool granted = false) {
    // The host line is full: stop reading (the kernel's buffers fill, then the
    // client's send() blocks) until it has drained; parked clients take turns.
    if (owner_.gate_ && !granted && !owner_.gate_->admit([self = shared_from_this()] {
          if (!self->closed_) self->read(true);
        }))
      return;
    socket_.async_read_some(asio::buffer(buf_), [self = shared_from_this()](const boost::system::error_code& ec,
                                                                            std::size_t n) {
      if (self->closed_) return;
      if (ec) return self->gone(ec);
      self->handle(std::span<const std::uint8_t>(self->buf_.data(), n));
      if (!self->closed_) self->read();
    });
  }

  void handle(std::span<const std::uint8_t> wire) {
    filter_->feed(wire, *this);
    if (closed_) return;
    if (overflowed_) {
      owner_.log_->warn("{} {}: client {} is not reading; disconnecting it", owner_.label_, owner_.local_address(),
                        peer());
      owner_.remove(shared_from_this());
      return;
    }
    if (!writing_ && !filter_->suspended() && !pending_.empty()) write();  // e.g. after a FLOWCONTROL-RESUME
  }

  void write() {
    inflight_.swap(pending_);
    pending_.clear();
    writing_ = true;
    asio::async_write(socket_, asio::buffer(inflight_),
                      [self = shared_from_this()](const boost::system::error_code& ec, std::size_t) {
                        self->writing_ = false;
                        self->inflight_.clear();
                        if (self->closed_) return;
                        if (ec) return self->gone(ec);
                        if (!self->pending_.empty() && !self->filter_->suspended()) self->write();
                      });
  }

  TcpListener& owner_;
  tcp::socket socket_;
  tcp::endpoint peer_;
  std::unique_ptr<ClientFilter> filter_;
  std::array<std::uint8_t, 4096> buf_{};
  std::vector<std::uint8_t> scratch_;
  std::vector<std::uint8_t> pending_;
  std::vector<std::uint8_t> inflight_;
  bool writing_ = false;
  bool closed_ = false;
  bool overflowed_ = false;
};

TcpListener::TcpListener(asio::io_context& io, const tcp::endpoint& listen, std::shared_ptr<spdlog::logger> log,
                         std::string label, const std::string& option, ClientFilterFactory make_filter,
                         std::size_t max_queue_bytes)
    : acceptor_(io),
      log_(std::move(log)),
      label_(std::move(label)),
      make_filter_(std::move(make_filter)),
      max_queue_bytes_(max_queue_bytes) {
  boost::system::error_code ec;
  acceptor_.open(listen.protocol(), ec);
  if (!ec) acceptor_.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor_.set_option(asio::socket_base::receive_buffer_size(Session::kReceiveBufferBytes), ec);
  if (!ec) acceptor_.bind(listen, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error(option + " " + host_port(listen) + ": cannot listen: " + ec.message());
  local_ = acceptor_.local_endpoint();
}

TcpListener::~TcpListener() { close(); }

std::string TcpListener::local_address() const { return host_port(local_); }

void TcpListener::start() { accept(); }

void TcpListener::accept() {
  acceptor_.async_accept([this](const boost::system::error_code& ec, tcp::socket socket) {
    if (closed_) return;
    if (!ec) {
      auto s = std::make_shared<Session>(*this, std::move(socket), make_filter_());
      sessions_.insert(s);
      if (mark_fn_) {
        auto answered = mark_fn_();
        if (!answered()) joining_.emplace(s.get(), std::move(answered));
      }
      log_->info("{} {}: client {} connected ({} connected)", label_, local_address(), s->peer(), sessions_.size());
      s->start();
    } else if (ec != asio::error::operation_aborted) {
      log_->warn("{} {}: accept failed: {}", label_, local_address(), ec.message());
    }
    accept();
  });
}

void TcpListener::send(std::span<const std::uint8_t> bytes) {
  if (closed_ || bytes.empty()) return;
  std::vector<std::shared_ptr<Session>> slow;
  for (const auto& s : sessions_)
    if (!joining_.contains(s.get()) && !s->queue_bus_bytes(bytes)) slow.push_back(s);
  for (const auto& s : slow) {
    log_->warn("{} {}: client {} is not reading (over {} bytes queued); disconnecting it", label_, local_address(),
               s->peer(), max_queue_bytes_);
    remove(s);
  }
}

void TcpListener::recheck() {
  // After the bus's output of this advance was sent: a reply that just ended
  // was not the joining client's to read; what comes next is.
  std::erase_if(joining_, [](const auto& j) { return j.second(); });
}

void TcpListener::remove(const std::shared_ptr<Session>& s) {
  joining_.erase(s.get());
  s->shutdown();
  sessions_.erase(s);
}

void TcpListener::close() {
  if (closed_) return;
  closed_ = true;
  boost::system::error_code ec;
  acceptor_.close(ec);
  for (const auto& s : sessions_) s->shutdown();
  sessions_.clear();
  joining_.clear();
}

}  // namespace lss::io
