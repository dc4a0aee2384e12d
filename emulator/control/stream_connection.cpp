// StreamConnection (see stream_connection.hpp). Everything runs on the
// daemon's io thread; each async operation holds the connection alive.
#include "emulator/control/stream_connection.hpp"

#include <utility>

#include <boost/asio/write.hpp>

namespace lss::control {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

StreamConnection::StreamConnection(tcp::socket socket, std::size_t max_backlog_bytes, DropFn on_drop)
    : socket_(std::move(socket)), max_backlog_(max_backlog_bytes), on_drop_(std::move(on_drop)) {}

void StreamConnection::start() { watch(); }

bool StreamConnection::send(std::string_view text) {
  if (closed_) return false;
  if (backlog() + text.size() > max_backlog_) {
    drop(kReadTooSlowly);
    return false;
  }
  pending_ += text;
  kick();
  return true;
}

void StreamConnection::kick() {
  if (in_flight_ || closed_ || pending_.empty()) return;
  writing_.swap(pending_);
  pending_.clear();
  in_flight_ = true;
  asio::async_write(socket_, asio::buffer(writing_),
                    [self = shared_from_this()](const boost::system::error_code& ec, std::size_t) {
                      self->in_flight_ = false;
                      self->writing_.clear();
                      if (ec) {
                        self->drop("it went away");
                        return;
                      }
                      self->kick();
                    });
}

void StreamConnection::watch() {
  socket_.async_read_some(asio::buffer(read_buf_), [self = shared_from_this()](const boost::system::error_code& ec,
                                                                               std::size_t) {
    if (ec) self->drop("it went away");
    else self->watch();
  });
}

void StreamConnection::drop(const char* why) {
  if (closed_) return;
  DropFn on_drop = std::move(on_drop_);
  close();
  if (on_drop) on_drop(why);
}

void StreamConnection::close() {
  if (closed_) return;
  closed_ = true;
  on_drop_ = nullptr;
  boost::system::error_code ignored;
  socket_.shutdown(tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
  pending_.clear();
  pending_.shrink_to_fit();
}

}  // namespace lss::control
