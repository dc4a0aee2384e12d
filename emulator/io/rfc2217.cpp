// RFC 2217 endpoint: one acceptor; per client a TelnetSession (the protocol, pure)
// and a write queue with one async_write in flight (bytes queued meanwhile go out
// together next). Telnet replies and bus bytes share the queue, in order.
#include "emulator/io/rfc2217.hpp"

#include <array>
#include <stdexcept>
#include <vector>

#include "emulator/io/rfc2217_telnet.hpp"

namespace lss::io {

using asio::ip::tcp;

class Rfc2217Endpoint::Session : public std::enable_shared_from_this<Session> {
 public:
  Session(Rfc2217Endpoint& owner, tcp::socket socket)
      : owner_(owner), socket_(std::move(socket)), telnet_(owner.initial_baud_) {
    boost::system::error_code ec;
    peer_ = socket_.remote_endpoint(ec);
    socket_.set_option(tcp::no_delay(true), ec);
    socket_.set_option(asio::socket_base::send_buffer_size(kSendBufferBytes), ec);
  }

  static constexpr int kSendBufferBytes = 64 * 1024;

  std::string peer() const {
    std::string h = peer_.address().to_string();
    if (peer_.address().is_v6()) h = "[" + h + "]";
    return h + ":" + std::to_string(peer_.port());
  }

  void start() {
    queue_raw(telnet_.greeting());
    read();
  }

  // False when the queue bound is exceeded (the caller drops this session).
  bool queue_bus_bytes(std::span<const std::uint8_t> bytes) {
    std::vector<std::uint8_t> escaped;
    rfc2217::TelnetSession::escape(bytes, escaped);
    return queue_raw(escaped);
  }

  void shutdown() {
    closed_ = true;
    boost::system::error_code ec;
    socket_.shutdown(tcp::socket::shutdown_both, ec);
    socket_.close(ec);
  }

 private:
  bool queue_raw(std::span<const std::uint8_t> bytes) {
    if (bytes.empty()) return true;
    if (pending_.size() + inflight_.size() + bytes.size() > owner_.max_queue_bytes_) return false;
    pending_.insert(pending_.end(), bytes.begin(), bytes.end());
    if (!writing_ && !telnet_.suspended()) write();
    return true;
  }

  void read() {
    socket_.async_read_some(asio::buffer(buf_), [self = shared_from_this()](const boost::system::error_code& ec,
                                                                            std::size_t n) {
      if (self->closed_) return;
      if (ec) {
        if (ec != asio::error::operation_aborted) {
          self->owner_.log_->info("rfc2217 {}: client {} gone ({})", self->owner_.local_address(), self->peer(),
                                  ec == asio::error::eof ? "closed" : ec.message());
          self->owner_.remove(self);
        }
        return;
      }
      self->handle(std::span<const std::uint8_t>(self->buf_.data(), n));
      if (!self->closed_) self->read();
    });
  }

  // Client bytes: the payload goes to the bus at the baud in force when it was written.
  void handle(std::span<const std::uint8_t> in) {
    while (!in.empty() && !closed_) {
      const std::uint32_t baud = telnet_.settings().baud;
      rfc2217::Output out;
      in = in.subspan(telnet_.feed(in, out));
      if (out.purge_to_client) pending_.clear();
      if (!queue_raw(out.reply)) {
        owner_.log_->warn("rfc2217 {}: client {} is not reading; disconnecting it", owner_.local_address(), peer());
        owner_.remove(shared_from_this());
        return;
      }
      if (!out.data.empty()) owner_.on_input_(out.data, baud);
      if (out.baud_changed)
        owner_.log_->info("rfc2217 {}: client {} set {} baud", owner_.local_address(), peer(),
                          telnet_.settings().baud);
    }
    if (!writing_ && !telnet_.suspended() && !pending_.empty()) write();  // after a FLOWCONTROL-RESUME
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
                            self->owner_.log_->info("rfc2217 {}: client {} gone ({})", self->owner_.local_address(),
                                                    self->peer(), ec.message());
                            self->owner_.remove(self);
                          }
                          return;
                        }
                        if (!self->pending_.empty() && !self->telnet_.suspended()) self->write();
                      });
  }

  Rfc2217Endpoint& owner_;
  tcp::socket socket_;
  tcp::endpoint peer_;
  rfc2217::TelnetSession telnet_;
  std::array<std::uint8_t, 4096> buf_{};
  std::vector<std::uint8_t> pending_;
  std::vector<std::uint8_t> inflight_;
  bool writing_ = false;
  bool closed_ = false;
};

Rfc2217Endpoint::Rfc2217Endpoint(asio::io_context& io, const tcp::endpoint& listen, std::uint32_t initial_baud,
                                 std::shared_ptr<spdlog::logger> log, Rfc2217InputFn on_input,
                                 std::size_t max_queue_bytes)
    : acceptor_(io),
      initial_baud_(initial_baud),
      log_(std::move(log)),
      on_input_(std::move(on_input)),
      max_queue_bytes_(max_queue_bytes) {
  boost::system::error_code ec;
  acceptor_.open(listen.protocol(), ec);
  if (!ec) acceptor_.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor_.bind(listen, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    std::string h = listen.address().to_string();
    if (listen.address().is_v6()) h = "[" + h + "]";
    throw std::runtime_error("--rfc2217 " + h + ":" + std::to_string(listen.port()) +
                             ": cannot listen: " + ec.message());
  }
  local_ = acceptor_.local_endpoint();
}

Rfc2217Endpoint::~Rfc2217Endpoint() { close(); }

std::string Rfc2217Endpoint::local_address() const {
  std::string h = local_.address().to_string();
  if (local_.address().is_v6()) h = "[" + h + "]";
  return h + ":" + std::to_string(local_.port());
}

void Rfc2217Endpoint::start() { accept(); }

void Rfc2217Endpoint::accept() {
  acceptor_.async_accept([this](const boost::system::error_code& ec, tcp::socket socket) {
    if (closed_) return;
    if (!ec) {
      auto s = std::make_shared<Session>(*this, std::move(socket));
      sessions_.insert(s);
      log_->info("rfc2217 {}: client {} connected ({} connected)", local_address(), s->peer(), sessions_.size());
      s->start();
    } else if (ec != asio::error::operation_aborted) {
      log_->warn("rfc2217 {}: accept failed: {}", local_address(), ec.message());
    }
    accept();
  });
}

void Rfc2217Endpoint::send(std::span<const std::uint8_t> bytes) {
  if (closed_ || bytes.empty()) return;
  std::vector<std::shared_ptr<Session>> slow;
  for (const auto& s : sessions_)
    if (!s->queue_bus_bytes(bytes)) slow.push_back(s);
  for (const auto& s : slow) {
    log_->warn("rfc2217 {}: client {} is not reading (over {} bytes queued); disconnecting it", local_address(),
               s->peer(), max_queue_bytes_);
    remove(s);
  }
}

void Rfc2217Endpoint::remove(const std::shared_ptr<Session>& s) {
  s->shutdown();
  sessions_.erase(s);
}

void Rfc2217Endpoint::close() {
  if (closed_) return;
  closed_ = true;
  boost::system::error_code ec;
  acceptor_.close(ec);
  for (const auto& s : sessions_) s->shutdown();
  sessions_.clear();
}

}  // namespace lss::io
