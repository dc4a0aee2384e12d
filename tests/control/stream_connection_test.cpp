// StreamConnection: what /v1/events and /v1/sniff share. Text arrives whole
// and in order; a client that stops reading is dropped once the daemon would
// hold more than the bound for it, never waited for; a client that leaves is
// noticed; close() ends the stream without calling back. Loopback sockets, one
// io_context run on this thread until the awaited thing happened.
#include "emulator/control/stream_connection.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/read.hpp>

namespace lss::control {
namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

struct StreamConnectionTest : ::testing::Test {
  asio::io_context io;
  tcp::socket client{io};
  std::shared_ptr<StreamConnection> conn;
  std::string why;  // on_drop's reason ("" while not called)
  int drops = 0;

  void open(std::size_t max_backlog) {
    tcp::acceptor acceptor(io, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
    client.connect(acceptor.local_endpoint());
    tcp::socket server(io);
    acceptor.accept(server);
    conn = std::make_shared<StreamConnection>(std::move(server), max_backlog, [this](const char* w) {
      why = w;
      ++drops;
    });
    conn->start();
  }

  /// Runs the io_context until `done` (at most 10 s of waiting for sockets).
  template <class Pred>
  bool run_until(Pred done) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!done() && std::chrono::steady_clock::now() < deadline) io.run_one_for(std::chrono::milliseconds(50));
    return done();
  }
};

TEST_F(StreamConnectionTest, TextArrivesWholeAndInOrder) {
  open(1 << 20);
  std::string expected;
  for (int i = 0; i < 200; ++i) {
    const std::string line = "line " + std::to_string(i) + "\n";
    ASSERT_TRUE(conn->send(line));
    expected += line;
  }
  ASSERT_TRUE(run_until([&] { return conn->backlog() == 0; }));
  std::string got(expected.size(), '\0');
  asio::read(client, asio::buffer(got));
  EXPECT_EQ(got, expected);
  EXPECT_EQ(drops, 0);
}

TEST_F(StreamConnectionTest, AClientThatStopsReadingIsDroppedAtTheBoundNeverWaitedFor) {
  const std::size_t bound = 256 * 1024;
  open(bound);
  const std::string chunk(16 * 1024, 'x');
  std::size_t accepted = 0;
  for (int i = 0; i < 10'000 && !conn->closed(); ++i) {
    if (conn->send(chunk)) accepted += chunk.size();
    EXPECT_LE(conn->backlog(), bound);
    io.poll();  // the writes the kernel takes complete; nobody reads the other end
  }
  ASSERT_TRUE(conn->closed()) << "never dropped after " << accepted << " bytes";
  EXPECT_EQ(drops, 1);
  EXPECT_EQ(why, kReadTooSlowly);
  EXPECT_FALSE(conn->send("more"));
  EXPECT_EQ(drops, 1);
}

TEST_F(StreamConnectionTest, AClientThatLeavesIsNoticed) {
  open(1 << 20);
  client.close();
  ASSERT_TRUE(run_until([&] { return drops == 1; }));
  EXPECT_EQ(why, "it went away");
  EXPECT_TRUE(conn->closed());
}

TEST_F(StreamConnectionTest, CloseEndsTheStreamWithoutCallingBack) {
  open(1 << 20);
  ASSERT_TRUE(conn->send("last words\n"));
  ASSERT_TRUE(run_until([&] { return conn->backlog() == 0; }));
  conn->close();
  io.poll();
  std::string got;
  boost::system::error_code ec;
  asio::read(client, asio::dynamic_buffer(got), ec);  // until the server's end closes
  EXPECT_EQ(ec, asio::error::eof);
  EXPECT_EQ(got, "last words\n");
  EXPECT_EQ(drops, 0);
  EXPECT_FALSE(conn->send("after"));
}

}  // namespace
}  // namespace lss::control
