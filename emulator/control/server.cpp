// Beast HTTP server of the control API (see server.hpp). One session per
// connection: read one request (bounded), answer it from Api::handle, repeat
// while keep-alive. Errors on a connection close that connection only.
#include "emulator/control/server.hpp"

#include "emulator/io/asio.hpp"

#include <list>
#include <stdexcept>

#include <boost/asio/ip/address.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/http/span_body.hpp>

#include "emulator/control/actions.hpp"
#include "emulator/control/auth.hpp"

namespace lss::control {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

class Session;

struct ControlServer::Impl : std::enable_shared_from_this<ControlServer::Impl> {
  Impl(asio::io_context& io_, Api& api_, ServerOptions options_) : io(io_), api(api_), options(std::move(options_)), acceptor(io_) {}

  asio::io_context& io;
  Api& api;
  ServerOptions options;
  tcp::acceptor acceptor;
  bool stopped = false;
  std::list<std::weak_ptr<Session>> sessions;
  struct Route {
    std::string method, path;
    RouteHandler handler;
  };
  std::vector<Route> routes;

  const RouteHandler* route(std::string_view method, std::string_view target) const {
    const std::string_view path = target.substr(0, target.find('?'));
    for (const auto& r : routes)
      if (r.method == method && r.path == path) return &r.handler;
    return nullptr;
  }

  void accept();
  void prune() {
    sessions.remove_if([](const std::weak_ptr<Session>& w) { return w.expired(); });
  }
};

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket socket, std::shared_ptr<ControlServer::Impl> server)
      : stream_(std::move(socket)), server_(std::move(server)), buffer_(server_->options.max_body_bytes + kHeaderLimit) {}

  void start() { read(); }
  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
    stream_.close();
  }

 private:
  static constexpr std::uint32_t kHeaderLimit = 8 * 1024;

  void read() {
    parser_.emplace();
    parser_->header_limit(kHeaderLimit);
    parser_->body_limit(server_->options.max_body_bytes);
    stream_.expires_after(std::chrono::milliseconds(server_->options.request_timeout_ms));
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec == http::error::end_of_stream || ec == asio::error::operation_aborted || ec == beast::error::timeout ||
        ec == asio::error::connection_reset || ec == asio::error::eof) {
      close();
      return;
    }
    if (ec == http::error::body_limit) {
      respond(413, Json{{"error", "request body larger than " + std::to_string(server_->options.max_body_bytes) + " bytes"}}, {}, 11, false);
      return;
    }
    if (ec == http::error::header_limit) {
      respond(431, Json{{"error", "request header larger than " + std::to_string(kHeaderLimit) + " bytes"}}, {}, 11, false);
      return;
    }
    if (ec) {
      respond(400, Json{{"error", "malformed HTTP request: " + ec.message()}}, {}, 11, false);
      return;
    }
    const auto& req = parser_->get();
    if (serve_static(req)) return;
    const std::string& token = server_->options.token;
    const auto authorization = req[http::field::authorization];
    if (!token.empty() && !bearer_authorized(std::string_view(authorization.data(), authorization.size()), token)) {
      respond(401, Json{{"error", "this control API needs a token: Authorization: Bearer <token>"}}, {}, req.version(),
              req.keep_alive(), true);
      return;
    }
    const std::string_view target(req.target().data(), req.target().size());
    const std::string_view method(req.method_string().data(), req.method_string().size());
    if (const RouteHandler* route = server_->route(method, target)) {
      const unsigned version = req.version();
      stream_.expires_never();
      (*route)(stream_.release_socket(), target, version);
      return;  // the connection is the route's now; this session ends
    }
    ApiResponse r = server_->api.handle(std::string_view(req.method_string().data(), req.method_string().size()),
                                        std::string_view(req.target().data(), req.target().size()), req.body());
    respond(r.status, r.body, r.allow, req.version(), req.keep_alive());
  }

  /// GET of "/" or "/ui/...": the embedded file (no token: assets carry no data), or 404.
  template <class Request>
  bool serve_static(const Request& req) {
    const auto& lookup = server_->options.static_files;
    const std::string_view target(req.target().data(), req.target().size());
    const std::string_view path = target.substr(0, target.find_first_of("?#"));
    if (!lookup || !is_static_path(path)) return false;
    if (req.method() != http::verb::get) {
      respond(405, Json{{"error", "method not allowed (allowed: GET)"}}, "GET", req.version(), req.keep_alive());
      return true;
    }
    const std::optional<StaticFile> file = lookup(path);
    if (!file) {
      respond(404, Json{{"error", "no such file: " + escape_for_log(path)}}, {}, req.version(), req.keep_alive());
      return true;
    }
    file_res_ = {};
    file_res_.version(req.version());
    file_res_.result(http::status::ok);
    file_res_.set(http::field::server, "lss-emu");
    file_res_.set(http::field::content_type, std::string(file->content_type));
    file_res_.set(http::field::cache_control, "no-cache");
    file_res_.keep_alive(req.keep_alive() && !server_->stopped);
    file_res_.body() = http::span_body<const char>::value_type(file->body.data(), file->body.size());
    file_res_.prepare_payload();
    write_then_read(file_res_);
    return true;
  }

  void respond(unsigned status, const Json& body, const std::string& allow, unsigned version, bool keep_alive,
               bool challenge = false) {
    res_ = {};
    res_.version(version);
    res_.result(static_cast<http::status>(status));
    res_.set(http::field::server, "lss-emu");
    res_.set(http::field::content_type, "application/json");
    if (!allow.empty()) res_.set(http::field::allow, allow);
    if (challenge) res_.set(http::field::www_authenticate, "Bearer");
    res_.keep_alive(keep_alive && !server_->stopped);
    res_.body() = dump(body) + "\n";
    res_.prepare_payload();
    write_then_read(res_);
  }

  /// Writes a prepared response (a member: it lives until the write ends), then
  /// reads the next request on a kept-alive connection or closes it.
  template <class Response>
  void write_then_read(Response& res) {
    stream_.expires_after(std::chrono::milliseconds(server_->options.request_timeout_ms));
    http::async_write(stream_, res, [self = shared_from_this(), &res](beast::error_code ec, std::size_t) {
      if (ec || !res.keep_alive()) {
        self->close();
        return;
      }
      self->read();
    });
  }

  beast::tcp_stream stream_;
  std::shared_ptr<ControlServer::Impl> server_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  http::response<http::string_body> res_;
  http::response<http::span_body<const char>> file_res_;  ///< a static file: points into the embedded bytes
};

void ControlServer::Impl::accept() {
  acceptor.async_accept([self = shared_from_this()](beast::error_code ec, tcp::socket socket) {
    if (self->stopped || ec == asio::error::operation_aborted) return;
    if (!ec) {
      self->prune();
      if (self->sessions.size() >= self->options.max_connections) {
        control_logger()->warn("control: {} connections open, refusing another", self->sessions.size());
        beast::error_code ignored;
        socket.close(ignored);
      } else {
        auto session = std::make_shared<Session>(std::move(socket), self);
        self->sessions.push_back(session);
        session->start();
      }
    } else {
      control_logger()->debug("control: accept failed: {}", ec.message());
    }
    self->accept();
  });
}

ControlServer::ControlServer(asio::io_context& io, Api& api, ServerOptions options)
    : impl_(std::make_shared<Impl>(io, api, std::move(options))) {
  std::string host = impl_->options.host == "localhost" ? "127.0.0.1" : impl_->options.host;
  beast::error_code ec;
  auto address = asio::ip::make_address(host, ec);
  if (ec) throw std::invalid_argument("control: bad listen address '" + escape_for_log(impl_->options.host) + "' (give an IP address)");
  if (!address.is_loopback() && !impl_->options.allow_remote)
    throw std::invalid_argument("control: refusing to listen on non-loopback address " + address.to_string() +
                                " without --allow-remote");
  tcp::endpoint ep(address, impl_->options.port);
  auto& a = impl_->acceptor;
  a.open(ep.protocol(), ec);
  if (!ec) a.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) a.bind(ep, ec);
  if (!ec) a.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("control: cannot listen on " + host + ":" + std::to_string(impl_->options.port) + ": " + ec.message());
}

ControlServer::~ControlServer() { stop(); }

void ControlServer::add_route(std::string method, std::string path, RouteHandler handler) {
  impl_->routes.push_back({std::move(method), std::move(path), std::move(handler)});
}

void ControlServer::start() { impl_->accept(); }

void ControlServer::stop() {
  if (impl_->stopped) return;
  impl_->stopped = true;
  beast::error_code ec;
  impl_->acceptor.close(ec);
  for (auto& w : impl_->sessions)
    if (auto s = w.lock()) s->close();
  impl_->sessions.clear();
}

tcp::endpoint ControlServer::endpoint() const {
  beast::error_code ec;
  return impl_->acceptor.local_endpoint(ec);
}

std::string ControlServer::url() const {
  auto ep = endpoint();
  std::string host = ep.address().to_string();
  if (ep.address().is_v6()) host = "[" + host + "]";
  return "http://" + host + ":" + std::to_string(ep.port());
}

}  // namespace lss::control
