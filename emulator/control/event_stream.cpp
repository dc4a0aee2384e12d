// The Server-Sent Events stream of the dashboard (see event_stream.hpp). A
// client's events go to its StreamConnection (one write in flight, a bounded
// backlog). State and world events come from per-client timers at fixed
// deadlines (no drift); sniff records are batched for sniff_batch.
#include "emulator/control/event_stream.hpp"

#include <charconv>
#include <list>
#include <optional>
#include <string>

#include <boost/asio/steady_timer.hpp>

#include "emulator/control/actions.hpp"
#include "emulator/control/json.hpp"
#include "emulator/control/query.hpp"
#include "emulator/control/raw_http.hpp"
#include "emulator/control/stream_connection.hpp"
#include "emulator/control/world_json.hpp"
#include "emulator/observe/sniff_record.hpp"
#include "emulator/observe/sniffer.hpp"

namespace lss::control {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

/// What a client asked for in its query string.
struct StreamRequest {
  unsigned state_hz = 10;
  unsigned world_hz = 0;
  bool sniff = false;
};

/// Parses the query of GET /v1/events; returns the 400 message, or "" when fine.
std::string parse_request(std::string_view target, unsigned max_hz, bool can_sniff, StreamRequest& out) {
  std::string_view rest = query_of(target);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    rest = amp == std::string_view::npos ? std::string_view() : rest.substr(amp + 1);
    if (pair.empty()) continue;
    const auto eq = pair.find('=');
    const std::string_view key = pair.substr(0, eq);
    const std::string_view value = eq == std::string_view::npos ? std::string_view() : pair.substr(eq + 1);
    unsigned v = 0;
    const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    const bool number = !value.empty() && ec == std::errc() && end == value.data() + value.size();
    if (key == "state_hz" || key == "world_hz") {
      if (!number || v > max_hz)
        return "query '" + std::string(key) + "': must be an integer 0.." + std::to_string(max_hz) + " (0: off), not '" +
               escape_for_log(value) + "'";
      (key == "state_hz" ? out.state_hz : out.world_hz) = v;
    } else if (key == "sniff") {
      if (!number || v > 1) return "query 'sniff': must be 0 or 1, not '" + escape_for_log(value) + "'";
      if (v == 1 && !can_sniff) return "query 'sniff': this bus has no sniffer";
      out.sniff = v == 1;
    } else {
      return "unknown query parameter '" + escape_for_log(key) + "' (expected state_hz, world_hz, sniff)";
    }
  }
  return {};
}

Clock::duration period_of(unsigned hz) { return std::chrono::duration_cast<Clock::duration>(std::chrono::seconds(1)) / hz; }

}  // namespace

/// One GET /v1/events connection.
class EventClient : public std::enable_shared_from_this<EventClient> {
 public:
  EventClient(tcp::socket socket, StreamBus bus, StreamRequest req, const EventStreamLimits& limits,
              std::weak_ptr<EventStreams::Impl> owner)
      : socket_(std::move(socket)),
        bus_(bus),
        req_(req),
        limits_(limits),
        owner_(std::move(owner)),
        state_timer_(socket_.get_executor()),
        world_timer_(socket_.get_executor()),
        sniff_timer_(socket_.get_executor()),
        keepalive_timer_(socket_.get_executor()) {}

  void start();
  void drop(const char* why);
  bool dropped_slow() const { return dropped_slow_; }

 private:
  void append(std::string_view event, const std::string& data);
  void tick_state();
  void tick_world();
  void on_sniff(const observe::SniffRecord& r);
  void flush_sniff();
  void arm_keepalive();

  tcp::socket socket_;  ///< until start() hands it to conn_
  const StreamBus bus_;
  const StreamRequest req_;
  const EventStreamLimits limits_;
  std::weak_ptr<EventStreams::Impl> owner_;
  asio::steady_timer state_timer_, world_timer_, sniff_timer_, keepalive_timer_;
  Clock::time_point next_state_, next_world_;
  std::optional<std::uint64_t> subscription_;
  std::string sniff_batch_;  ///< JSON objects, comma-separated, not yet sent
  bool sniff_armed_ = false;
  std::shared_ptr<StreamConnection> conn_;
  bool closed_ = false;
  bool dropped_slow_ = false;
  bool wrote_since_keepalive_ = false;
  std::uint64_t next_id_ = 1;
};

struct EventStreams::Impl : std::enable_shared_from_this<EventStreams::Impl> {
  asio::io_context& io;
  std::vector<StreamBus> buses;
  EventStreamLimits limits;
  std::list<std::shared_ptr<EventClient>> clients;
  std::size_t dropped_slow = 0;

  Impl(asio::io_context& io_, std::vector<StreamBus> b, EventStreamLimits l) : io(io_), buses(std::move(b)), limits(l) {}

  void open(tcp::socket socket, std::size_t bus_index, std::string_view target) {
    const StreamBus& bus = buses.at(bus_index);
    StreamRequest req;
    const std::string problem = parse_request(target, limits.max_hz, bus.sniffer != nullptr, req);
    if (!problem.empty()) {
      answer_and_close(std::move(socket),
                       http_response(400, "Bad Request", "application/json", dump(Json{{"error", problem}}) + "\n"));
      return;
    }
    if (clients.size() >= limits.max_clients) {
      answer_and_close(std::move(socket),
                       http_response(503, "Service Unavailable", "application/json",
                                     dump(Json{{"error", std::to_string(clients.size()) + " event streams open"}}) + "\n"));
      return;
    }
    auto c = std::make_shared<EventClient>(std::move(socket), bus, req, limits, weak_from_this());
    clients.push_back(c);
    c->start();
  }

  void forget(const EventClient* c) {
    if (c->dropped_slow()) ++dropped_slow;
    clients.remove_if([&](const std::shared_ptr<EventClient>& x) { return x.get() == c; });
  }
};

void EventClient::start() {
  std::weak_ptr<EventClient> weak = weak_from_this();
  conn_ = std::make_shared<StreamConnection>(std::move(socket_), limits_.max_pending_bytes, [weak](const char* why) {
    if (auto self = weak.lock()) {
      if (std::string_view(why) == kReadTooSlowly) self->dropped_slow_ = true;
      self->drop(why);
    }
  });
  conn_->send(
      "HTTP/1.1 200 OK\r\nServer: lss-emu\r\nContent-Type: text/event-stream\r\nCache-Control: no-cache\r\n"
      "Connection: close\r\n\r\n");
  // The state first, at once: a page that reconnects is current without waiting a period.
  const auto now = Clock::now();
  next_state_ = now;
  next_world_ = now;
  if (req_.state_hz > 0) tick_state();
  if (req_.world_hz > 0) tick_world();
  if (closed_) return;  // dropped already (a limit smaller than one event)
  if (req_.sniff && bus_.sniffer != nullptr) {
    auto self = shared_from_this();
    subscription_ = bus_.sniffer->subscribe([self](const observe::SniffRecord& r) { self->on_sniff(r); });
  }
  conn_->start();
  arm_keepalive();
}

void EventClient::append(std::string_view event, const std::string& data) {
  if (closed_) return;
  std::string text;
  text.reserve(data.size() + event.size() + 40);
  text += "id: ";
  text += std::to_string(next_id_++);
  text += "\nevent: ";
  text += event;
  text += "\ndata: ";
  text += data;
  text += "\n\n";
  wrote_since_keepalive_ = true;
  conn_->send(text);  // past the bound the connection drops this client (drop() runs)
}

void EventClient::tick_state() {
  if (closed_) return;
  ControlTarget& bus = *bus_.target;
  const TimeUs now = bus.sync_now_us();
  Json servos = Json::array();
  for (const auto& s : bus.servos_brief()) servos.push_back(to_json(s, true));
  Json faults = Json::array();
  for (const auto& f : bus.faults()) faults.push_back(to_json(f, now));
  append("state", dump(Json{{"t_us", now},
                            {"servos", std::move(servos)},
                            {"faults", std::move(faults)},
                            {"environment", to_json(bus.environment())},
                            {"bus", bus_json(bus)}}));
  if (closed_) return;
  next_state_ += period_of(req_.state_hz);
  if (next_state_ < Clock::now()) next_state_ = Clock::now();  // fell behind (a busy daemon): no burst to catch up
  state_timer_.expires_at(next_state_);
  state_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    if (!ec) self->tick_state();
  });
}

void EventClient::tick_world() {
  if (closed_) return;
  // No sync: the poses of the last step the bus ran (its driver keeps it within a period of now),
  // so reading them waits for no step the read itself would start.
  const ControlTarget& bus = *bus_.target;
  append("world", dump(bus.world() == nullptr ? Json{{"t_us", 0}, {"poses", Json::array()}} : to_json(bus.body_poses())));
  if (closed_) return;
  next_world_ += period_of(req_.world_hz);
  if (next_world_ < Clock::now()) next_world_ = Clock::now();
  world_timer_.expires_at(next_world_);
  world_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    if (!ec) self->tick_world();
  });
}

void EventClient::on_sniff(const observe::SniffRecord& r) {
  if (closed_) return;
  if (!sniff_batch_.empty()) sniff_batch_ += ',';
  sniff_batch_ += observe::to_json_line(r);
  if (sniff_batch_.size() + conn_->backlog() > conn_->max_backlog()) {
    dropped_slow_ = true;
    drop(kReadTooSlowly);
    return;
  }
  if (sniff_armed_) return;
  sniff_armed_ = true;
  sniff_timer_.expires_after(limits_.sniff_batch);
  sniff_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    self->sniff_armed_ = false;
    if (!ec) self->flush_sniff();
  });
}

void EventClient::flush_sniff() {
  if (closed_ || sniff_batch_.empty()) return;
  std::string data;
  data.reserve(sniff_batch_.size() + 2);
  data += '[';
  data += sniff_batch_;
  data += ']';
  sniff_batch_.clear();
  append("sniff", data);
}

void EventClient::arm_keepalive() {
  keepalive_timer_.expires_after(limits_.keepalive);
  keepalive_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    if (ec || self->closed_) return;
    if (!self->wrote_since_keepalive_ && !self->conn_->send(": keepalive\n\n")) return;  // dropped
    self->wrote_since_keepalive_ = false;
    self->arm_keepalive();
  });
}

void EventClient::drop(const char* why) {
  if (closed_) return;
  closed_ = true;
  if (subscription_ && bus_.sniffer != nullptr) bus_.sniffer->unsubscribe(*subscription_);
  subscription_.reset();
  for (auto* t : {&state_timer_, &world_timer_, &sniff_timer_, &keepalive_timer_}) t->cancel();
  if (conn_) conn_->close();
  boost::system::error_code ignored;
  socket_.close(ignored);  // stopped before start()
  sniff_batch_.clear();
  sniff_batch_.shrink_to_fit();
  control_logger()->info("[{}] event stream closed: {}", bus_.target->name(), why);
  if (auto owner = owner_.lock()) owner->forget(this);  // may release the last reference: nothing after this
}

EventStreams::EventStreams(asio::io_context& io, std::vector<StreamBus> buses, EventStreamLimits limits)
    : impl_(std::make_shared<Impl>(io, std::move(buses), limits)) {}

EventStreams::~EventStreams() { stop(); }

void EventStreams::add_routes(ControlServer& server) {
  std::weak_ptr<Impl> w = impl_;
  for (std::size_t i = 0; i < impl_->buses.size(); ++i) {
    auto handler = [w, i](tcp::socket socket, std::string_view target, unsigned) {
      if (auto impl = w.lock()) impl->open(std::move(socket), i, target);
    };
    if (i == 0) server.add_route("GET", "/v1/events", handler);
    server.add_route("GET", "/v1/buses/" + impl_->buses[i].target->name() + "/events", handler);
  }
}

void EventStreams::stop() {
  auto clients = impl_->clients;  // drop() edits the list
  for (auto& c : clients) c->drop("the daemon is shutting down");
}

std::size_t EventStreams::client_count() const { return impl_->clients.size(); }
std::size_t EventStreams::dropped_slow() const { return impl_->dropped_slow; }

}  // namespace lss::control
