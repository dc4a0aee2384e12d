// GET /metrics and GET /v1/sniff: routes the server hands whole connections
// to. Everything runs on the daemon's one io thread (the bus's too), so a
// sniffer line goes from the bus to a listener's buffer without locking; each
// listener is a StreamConnection: one write in flight and a bounded backlog.
#include "emulator/control/observe_routes.hpp"

#include <list>
#include <string>
#include <vector>

#include "emulator/control/actions.hpp"
#include "emulator/control/query.hpp"
#include "emulator/control/raw_http.hpp"
#include "emulator/control/stream_connection.hpp"
#include "emulator/daemon/app.hpp"
#include "emulator/observe/metrics.hpp"
#include "emulator/observe/sniff_record.hpp"

namespace lss::control {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

/// One GET /v1/sniff connection.
class SniffListener : public std::enable_shared_from_this<SniffListener> {
 public:
  SniffListener(tcp::socket socket, bool chunked, std::size_t max_pending, std::weak_ptr<ObserveRoutes::Impl> owner)
      : socket_(std::move(socket)), chunked_(chunked), max_pending_(max_pending), owner_(std::move(owner)) {}

  void start(std::vector<observe::Sniffer*> sniffers);
  /// A sniffer line: queued, or the listener is dropped when too far behind.
  void push(const observe::SniffRecord& r);
  void drop(const char* why);

 private:
  tcp::socket socket_;  ///< until start() hands it to conn_
  const bool chunked_;
  const std::size_t max_pending_;
  std::weak_ptr<ObserveRoutes::Impl> owner_;
  std::vector<std::pair<observe::Sniffer*, std::uint64_t>> subscriptions_;
  std::shared_ptr<StreamConnection> conn_;
  bool closed_ = false;
};

struct ObserveRoutes::Impl : std::enable_shared_from_this<ObserveRoutes::Impl> {
  daemon::App& app;
  SniffStreamLimits limits;
  std::list<std::shared_ptr<SniffListener>> listeners;

  Impl(daemon::App& a, SniffStreamLimits l) : app(a), limits(l) {}

  std::string metrics() {
    std::vector<observe::RealTimeFigures> rts(app.bus_count());
    std::vector<observe::MetricsSource> sources;
    for (std::size_t i = 0; i < app.bus_count(); ++i) {
      app.sync_now_us(i);  // the counters and gauges of now
      const daemon::DriverStats& st = app.driver_stats(i);
      observe::RealTimeFigures& rt = rts[i];
      static_cast<observe::RealTimeCounters&>(rt) = st;  // the driver's counters, whole
      for (TimeUs le : observe::lateness_bucket_bounds_us())
        rt.late_buckets.emplace_back(le, st.reply_byte_late.count_below_us(le));
      rt.late_count = st.reply_byte_late.count();
      rt.late_sum_us = st.reply_byte_late.sum_us();
      sources.push_back({&app.bus(i), &rt});
    }
    return observe::format_metrics(sources);
  }

  void sniff(tcp::socket socket, std::string_view target, unsigned version) {
    const std::string wanted = query_value(target, "bus");
    std::vector<observe::Sniffer*> sniffers;
    for (std::size_t i = 0; i < app.bus_count(); ++i)
      if (wanted.empty() || app.bus_options(i).name == wanted) sniffers.push_back(&app.sniffer(i));
    if (sniffers.empty()) {
      answer_and_close(std::move(socket), http_response(404, "Not Found", "application/json",
                                                        dump(Json{{"error", "no bus named " + wanted}}) + "\n"));
      return;
    }
    if (listeners.size() >= limits.max_listeners) {
      answer_and_close(std::move(socket),
                       http_response(503, "Service Unavailable", "application/json",
                                     dump(Json{{"error", std::to_string(listeners.size()) + " sniffer streams open"}}) +
                                         "\n"));
      return;
    }
    auto l = std::make_shared<SniffListener>(std::move(socket), version >= 11, limits.max_pending_bytes,
                                             weak_from_this());
    listeners.push_back(l);
    l->start(std::move(sniffers));
  }

  void forget(const SniffListener* l) {
    listeners.remove_if([&](const std::shared_ptr<SniffListener>& x) { return x.get() == l; });
  }
};

void SniffListener::start(std::vector<observe::Sniffer*> sniffers) {
  std::weak_ptr<SniffListener> weak = weak_from_this();
  conn_ = std::make_shared<StreamConnection>(std::move(socket_), max_pending_, [weak](const char* why) {
    if (auto self = weak.lock()) self->drop(why);
  });
  conn_->send(std::string("HTTP/1.1 200 OK\r\nServer: lss-emu\r\nContent-Type: application/x-ndjson\r\n") +
              "Cache-Control: no-store\r\n" + (chunked_ ? "Transfer-Encoding: chunked\r\n" : "Connection: close\r\n") +
              "\r\n");
  for (observe::Sniffer* s : sniffers) {
    auto self = shared_from_this();
    subscriptions_.emplace_back(s, s->subscribe([self](const observe::SniffRecord& r) { self->push(r); }));
  }
  conn_->start();
}

void SniffListener::push(const observe::SniffRecord& r) {
  if (closed_) return;
  std::string line = observe::to_json_line(r);
  line += '\n';
  if (chunked_) {
    char size[16];
    std::snprintf(size, sizeof size, "%zx\r\n", line.size());
    line.insert(0, size);
    line += "\r\n";
  }
  conn_->send(line);  // past the bound the connection drops this listener (drop() runs)
}

void SniffListener::drop(const char* why) {
  if (closed_) return;
  closed_ = true;
  for (auto& [sniffer, handle] : subscriptions_) sniffer->unsubscribe(handle);
  subscriptions_.clear();
  if (conn_) conn_->close();
  boost::system::error_code ignored;
  socket_.close(ignored);  // stopped before start()
  control_logger()->info("sniff stream closed: {}", why);
  if (auto owner = owner_.lock()) owner->forget(this);  // may release the last reference: nothing after this
}

ObserveRoutes::ObserveRoutes(daemon::App& app, ControlServer& server, SniffStreamLimits limits)
    : impl_(std::make_shared<Impl>(app, limits)) {
  std::weak_ptr<Impl> w = impl_;
  server.add_route("GET", "/metrics", [w](tcp::socket socket, std::string_view, unsigned) {
    if (auto impl = w.lock())
      answer_and_close(std::move(socket), http_response(200, "OK", observe::kPrometheusContentType, impl->metrics()));
  });
  server.add_route("GET", "/v1/sniff", [w](tcp::socket socket, std::string_view target, unsigned version) {
    if (auto impl = w.lock()) impl->sniff(std::move(socket), target, version);
  });
}

ObserveRoutes::~ObserveRoutes() { stop(); }

void ObserveRoutes::stop() {
  auto listeners = impl_->listeners;  // drop() edits the list
  for (auto& l : listeners) l->drop("the daemon is shutting down");
}

}  // namespace lss::control
