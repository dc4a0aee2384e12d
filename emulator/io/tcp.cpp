// Raw TCP endpoint: the identity filter on a TcpListener.
#include "emulator/io/tcp.hpp"

#include <utility>

namespace lss::io {

namespace {

// Client bytes are bus bytes, bus bytes are wire bytes (ClientFilter's default encode).
class RawFilter : public ClientFilter {
 public:
  explicit RawFilter(std::shared_ptr<const TcpInputFn> on_input) : on_input_(std::move(on_input)) {}
  void feed(std::span<const std::uint8_t> wire, ClientLink&) override { (*on_input_)(wire); }

 private:
  std::shared_ptr<const TcpInputFn> on_input_;
};

}  // namespace

TcpEndpoint::TcpEndpoint(asio::io_context& io, const asio::ip::tcp::endpoint& listen,
                         std::shared_ptr<spdlog::logger> log, TcpInputFn on_input, std::size_t max_queue_bytes)
    : TcpListener(io, listen, std::move(log), "tcp", "--tcp",
                  [fn = std::make_shared<const TcpInputFn>(std::move(on_input))] {
                    return std::make_unique<RawFilter>(fn);
                  },
                  max_queue_bytes) {}

}  // namespace lss::io
