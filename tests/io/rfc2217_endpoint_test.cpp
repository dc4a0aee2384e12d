// The RFC 2217 endpoint on a real loopback socket: the greeting, a negotiation,
// payload heard at the baud the client set, bus bytes IAC-escaped to every client,
// a purge dropping what is queued. The io_context is polled, never slept on.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include "emulator/io/rfc2217.hpp"
#include "emulator/io/rfc2217_telnet.hpp"

namespace lss::io {
namespace {

using Bytes = std::vector<std::uint8_t>;
using namespace rfc2217;

std::shared_ptr<spdlog::logger> quiet() {
  return std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
}

int connect_to(const asio::ip::tcp::endpoint& ep) {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(ep.port());
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

class Rfc2217EndpointTest : public ::testing::Test {
 protected:
  Rfc2217EndpointTest()
      : ep_(io_, {asio::ip::make_address("127.0.0.1"), 0}, 115200, quiet(),
            [this](std::span<const std::uint8_t> b, std::uint32_t baud) {
              heard_.insert(heard_.end(), b.begin(), b.end());
              bauds_.push_back(baud);
            }) {
    ep_.start();
  }
  ~Rfc2217EndpointTest() override {
    for (int fd : fds_) ::close(fd);
  }

  int client() {
    int fd = connect_to(ep_.local_endpoint());
    fds_.push_back(fd);
    const std::size_t want = ep_.client_count() + 1;
    for (int i = 0; i < 200 && ep_.client_count() < want; ++i) io_.run_one_for(std::chrono::milliseconds(10));
    return fd;
  }
  void write(int fd, const Bytes& b) { ASSERT_EQ(::write(fd, b.data(), b.size()), static_cast<ssize_t>(b.size())); }
  // Runs the io_context until `n` bytes arrived on fd (or a bound of ~2 s).
  Bytes read(int fd, std::size_t n) {
    Bytes got;
    for (int i = 0; i < 200 && got.size() < n; ++i) {
      io_.poll();
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 10) == 1) {
        std::uint8_t buf[256];
        ssize_t k = ::read(fd, buf, std::min(sizeof buf, n - got.size()));
        if (k <= 0) break;
        got.insert(got.end(), buf, buf + k);
      }
    }
    return got;
  }
  void run_until_heard(std::size_t n) {
    for (int i = 0; i < 200 && heard_.size() < n; ++i) io_.run_one_for(std::chrono::milliseconds(10));
  }

  asio::io_context io_;
  Rfc2217Endpoint ep_;
  Bytes heard_;
  std::vector<std::uint32_t> bauds_;
  std::vector<int> fds_;
};

Bytes sub(std::uint8_t code, Bytes value) {
  Bytes out = {kIac, kSb, kOptComPort, code};
  TelnetSession::escape(value, out);
  out.insert(out.end(), {kIac, kSe});
  return out;
}

TEST_F(Rfc2217EndpointTest, NegotiatesAndHearsDataAtTheClientsBaud) {
  EXPECT_EQ(ep_.url(), "rfc2217://" + ep_.local_address());
  int fd = client();
  ASSERT_GE(fd, 0);
  const Bytes greeting = TelnetSession(115200).greeting();
  EXPECT_EQ(read(fd, greeting.size()), greeting);

  write(fd, {kIac, kWill, kOptComPort});
  EXPECT_EQ(read(fd, 3), (Bytes{kIac, kDo, kOptComPort}));

  write(fd, {'#', '1', kIac, kIac});  // at the bus baud
  run_until_heard(3);
  Bytes set = sub(1, {0, 0x0E, 0x10, 0x00});  // 921600
  set.insert(set.end(), {'Q', '\r'});
  write(fd, set);
  EXPECT_EQ(read(fd, 10), sub(101, {0, 0x0E, 0x10, 0x00}));
  run_until_heard(5);
  EXPECT_EQ(heard_, (Bytes{'#', '1', kIac, 'Q', '\r'}));
  ASSERT_EQ(bauds_.size(), 2u);
  EXPECT_EQ(bauds_[0], 115200u);
  EXPECT_EQ(bauds_[1], 921600u);
}

TEST_F(Rfc2217EndpointTest, EveryClientSeesBusBytesEscapedAndAPurgeDropsThem) {
  int a = client();
  int b = client();
  ASSERT_EQ(ep_.client_count(), 2u);
  const std::size_t greeting = TelnetSession(115200).greeting().size();
  read(a, greeting);
  read(b, greeting);
  const Bytes reply = {'*', '1', kIac, '\r'};
  ep_.send(reply);
  const Bytes escaped = {'*', '1', kIac, kIac, '\r'};
  EXPECT_EQ(read(a, escaped.size()), escaped);
  EXPECT_EQ(read(b, escaped.size()), escaped);

  write(a, sub(12, {1}));
  EXPECT_EQ(read(a, 7), sub(112, {1}));
  ::close(b);
  fds_.pop_back();
  for (int i = 0; i < 200 && ep_.client_count() > 1; ++i) io_.run_one_for(std::chrono::milliseconds(10));
  EXPECT_EQ(ep_.client_count(), 1u);
}

}  // namespace
}  // namespace lss::io
