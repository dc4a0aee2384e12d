// RFC 2217 endpoint: a TcpListener whose per-client filter is a TelnetSession (the
// protocol, pure). Telnet replies and bus bytes share the client's queue, in order.
#include "emulator/io/rfc2217.hpp"

#include <utility>
#include <vector>

#include "emulator/io/rfc2217_telnet.hpp"

namespace lss::io {

class Rfc2217Endpoint::TelnetFilter : public ClientFilter {
 public:
  explicit TelnetFilter(Rfc2217Endpoint& owner) : owner_(owner), telnet_(owner.initial_baud_) {}

  std::vector<std::uint8_t> greeting() override { return telnet_.greeting(); }

  void encode(std::span<const std::uint8_t> bus, std::vector<std::uint8_t>& wire) override {
    rfc2217::TelnetSession::escape(bus, wire);
  }

  bool suspended() const override { return telnet_.suspended(); }

  // Client bytes: the payload goes to the bus at the baud in force when it was written.
  void feed(std::span<const std::uint8_t> in, ClientLink& link) override {
    while (!in.empty() && link.open()) {
      const std::uint32_t baud = telnet_.settings().baud;
      rfc2217::Output out;
      in = in.subspan(telnet_.feed(in, out));
      if (out.purge_to_client) link.discard_pending();
      if (!link.queue(out.reply)) return;
      if (!out.data.empty()) owner_.on_input_(out.data, baud);
      if (out.baud_changed)
        owner_.log().info("{} {}: client {} set {} baud", owner_.label(), owner_.local_address(), link.peer(),
                          telnet_.settings().baud);
    }
  }

 private:
  Rfc2217Endpoint& owner_;
  rfc2217::TelnetSession telnet_;
};

Rfc2217Endpoint::Rfc2217Endpoint(asio::io_context& io, const asio::ip::tcp::endpoint& listen,
                                 std::uint32_t initial_baud, std::shared_ptr<spdlog::logger> log,
                                 Rfc2217InputFn on_input, std::size_t max_queue_bytes)
    : TcpListener(io, listen, std::move(log), "rfc2217", "--rfc2217",
                  [this] { return std::make_unique<TelnetFilter>(*this); }, max_queue_bytes),
      initial_baud_(initial_baud),
      on_input_(std::move(on_input)) {}

}  // namespace lss::io
