// TCP endpoint: one acceptor, sessions with one async_write in flight and a
// bounded queue behind it (double buffer: bytes queued while a write is in
// flight go out together in the next write).
#include "emulator/io/tcp.hpp"

#include <stdexcept>
#include <vector>

namespace lss::io {

using asio::ip::tcp;

class TcpEndpoint::Session : public std::enable_shared_from_this<Session> {
 public:
  Session(TcpEndpoint& owner, tcp::socket socket) : owner_(owner), socket_(std::move(socket)) {
    boost::system::error_code ec;
    peer_ = socket_.remote_endpoint(ec);
    socket_.set_option(tcp::no_delay(true), ec);
    // A bounded kernel buffer too, so "not reading" is noticed after ~kSendBufferBytes + the queue.
    socket_.set_option(asio::socket_base::send_buffer_size(kSendBufferBytes), ec);
  }

  static constexpr int kSendBufferBytes = 64 * 1024;

  std::string peer() const {
    std::string h = peer_.address().to_string();
    if (peer_.address().is_v6()) h = "[" + h + "]";
    return h + ":" + std::to_string(peer_.port());
  }

  void start() { read(); }

  // False when the queue bound is exceeded (the caller drops this session).
  bool queue(std::span<const std::uint8_t> bytes) {
    if (pending_.size() + inflight_.size() + bytes.size() > owner_.max_queue_bytes_) return false;
    pending_.insert(pending_.end(), bytes.begin(), bytes.end());
    if (!writing_) write();
    return true;
  }

  void shutdown() {
    closed_ = true;
    boost::system::error_code ec;
    socket_.shutdown(tcp::socket::shutdown_both, ec);
    socket_.close(ec);
  }

 private:
  void read() {
    socket_.async_read_some(asio::buffer(buf_), [self = shared_from_this()](const boost::system::error_code& ec,
                                                                            std::size_t n) {
      if (self->closed_) return;
      if (ec) {
        if (ec != asio::error::operation_aborted) {
          self->owner_.log_->info("tcp {}: client {} gone ({})", self->owner_.local_address(), self->peer(),
                                  ec == asio::error::eof ? "closed" : ec.message());
          self->owner_.remove(self);
        }
        return;
      }
      self->owner_.on_input_(std::span<const std::uint8_t>(self->buf_.data(), n));
      if (!self->closed_) self->read();
    });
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
                        if (ec) {
                          if (ec != asio::error::operation_aborted) {
                            self->owner_.log_->info("tcp {}: client {} gone ({})", self->owner_.local_address(),
                                                    self->peer(), ec.message());
                            self->owner_.remove(self);
                          }
                          return;
                        }
                        if (!self->pending_.empty()) self->write();
                      });
  }

  TcpEndpoint& owner_;
  tcp::socket socket_;
  tcp::endpoint peer_;
  std::array<std::uint8_t, 4096> buf_{};
  std::vector<std::uint8_t> pending_;
  std::vector<std::uint8_t> inflight_;
  bool writing_ = false;
  bool closed_ = false;
};

TcpEndpoint::TcpEndpoint(asio::io_context& io, const tcp::endpoint& listen, std::shared_ptr<spdlog::logger> log,
                         TcpInputFn on_input, std::size_t max_queue_bytes)
    : io_(io), acceptor_(io), log_(std::move(log)), on_input_(std::move(on_input)), max_queue_bytes_(max_queue_bytes) {
  boost::system::error_code ec;
  acceptor_.open(listen.protocol(), ec);
  if (!ec) acceptor_.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor_.bind(listen, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    std::string h = listen.address().to_string();
    throw std::runtime_error("--tcp " + h + ":" + std::to_string(listen.port()) + ": cannot listen: " + ec.message());
  }
  local_ = acceptor_.local_endpoint();
}

TcpEndpoint::~TcpEndpoint() { close(); }

std::string TcpEndpoint::local_address() const {
  std::string h = local_.address().to_string();
  if (local_.address().is_v6()) h = "[" + h + "]";
  return h + ":" + std::to_string(local_.port());
}

void TcpEndpoint::start() { accept(); }

void TcpEndpoint::accept() {
  acceptor_.async_accept([this](const boost::system::error_code& ec, tcp::socket socket) {
    if (closed_) return;
    if (!ec) {
      auto s = std::make_shared<Session>(*this, std::move(socket));
      sessions_.insert(s);
      log_->info("tcp {}: client {} connected ({} connected)", local_address(), s->peer(), sessions_.size());
      s->start();
    } else if (ec != asio::error::operation_aborted) {
      log_->warn("tcp {}: accept failed: {}", local_address(), ec.message());
    }
    accept();
  });
}

void TcpEndpoint::send(std::span<const std::uint8_t> bytes) {
  if (closed_ || bytes.empty()) return;
  std::vector<std::shared_ptr<Session>> slow;
  for (const auto& s : sessions_)
    if (!s->queue(bytes)) slow.push_back(s);
  for (const auto& s : slow) {
    log_->warn("tcp {}: client {} is not reading (over {} bytes queued); disconnecting it", local_address(),
               s->peer(), max_queue_bytes_);
    remove(s);
  }
}

void TcpEndpoint::remove(const std::shared_ptr<Session>& s) {
  s->shutdown();
  sessions_.erase(s);
}

void TcpEndpoint::close() {
  if (closed_) return;
  closed_ = true;
  boost::system::error_code ec;
  acceptor_.close(ec);
  for (const auto& s : sessions_) s->shutdown();
  sessions_.clear();
}

}  // namespace lss::io
