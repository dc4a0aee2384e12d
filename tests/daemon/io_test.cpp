// Unit tests of the io adapters on real file descriptors (no sleeping: the
// io_context is polled until the kernel has delivered what was written).
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <functional>
#include <tuple>
#include <fstream>
#include <string>
#include <vector>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include "emulator/io/host_gate.hpp"
#include "emulator/io/host_port.hpp"
#include "emulator/io/pty.hpp"
#include "emulator/io/pty_baud.hpp"
#include "emulator/io/tcp.hpp"

namespace lss::io {
namespace {
namespace fs = std::filesystem;

std::shared_ptr<spdlog::logger> quiet() {
  return std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
}

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("lss-io-test-" + std::to_string(::getpid()) + "-" + std::to_string(n_++));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  fs::path operator/(const std::string& s) const { return path_ / s; }

 private:
  fs::path path_;
  static inline int n_ = 0;
};

// Waits (poll(2), bounded) until fd is readable; false on timeout.
bool readable(int fd, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) == 1;
}

TEST(Pty, LinkCreatedInNewParentAndRemovedOnClose) {
  TempDir dir;
  asio::io_context io;
  auto link = (dir / "a/b/tty").string();
  {
    PtyEndpoint pty(io, link, 115200, quiet(), [](auto, auto) {});
    ASSERT_TRUE(fs::is_symlink(link));
    EXPECT_EQ(fs::read_symlink(link).string(), pty.slave_path());
    EXPECT_EQ(pty.slave_path().rfind("/dev/pts/", 0), 0u);
    EXPECT_EQ(pty.host_baud(), 115200u);
  }
  EXPECT_FALSE(fs::exists(fs::symlink_status(link)));
}

TEST(Pty, RefusesARegularFileAndReplacesAStaleLink) {
  TempDir dir;
  asio::io_context io;
  auto file = (dir / "tty").string();
  std::ofstream(file) << "keep";
  try {
    PtyEndpoint pty(io, file, 115200, quiet(), [](auto, auto) {});
    FAIL() << "a regular file was replaced";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a symlink"), std::string::npos) << e.what();
  }
  std::ifstream in(file);
  std::string text;
  in >> text;
  EXPECT_EQ(text, "keep");

  auto link = (dir / "stale").string();
  fs::create_symlink("/dev/pts/nonexistent", link);
  PtyEndpoint pty(io, link, 115200, quiet(), [](auto, auto) {});
  EXPECT_EQ(fs::read_symlink(link).string(), pty.slave_path());
}

TEST(Pty, HostBytesWithTheirBaudAndRepliesBackRawNoEcho) {
  TempDir dir;
  asio::io_context io;
  std::string got;
  std::uint32_t baud = 0;
  PtyEndpoint pty(io, (dir / "tty").string(), 115200, quiet(), [&](std::span<const std::uint8_t> b, std::uint32_t hb) {
    got.append(b.begin(), b.end());
    baud = hb;
  });
  pty.start();
  int client = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(client, 0);
  ASSERT_TRUE(set_tty_baud(client, 250000));
  ASSERT_EQ(::write(client, "#1QD\r\n", 6), 6);
  for (int i = 0; i < 200 && got.size() < 6; ++i) io.run_one_for(std::chrono::milliseconds(10));
  EXPECT_EQ(got, "#1QD\r\n");  // no CR/LF mapping
  EXPECT_EQ(baud, 250000u);
  EXPECT_FALSE(readable(client, 0)) << "the pty echoed input";

  const std::string reply = "*1QD-15\r";
  pty.send(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(reply.data()), reply.size()));
  ASSERT_TRUE(readable(client, 1000));
  char buf[64] = {};
  ssize_t n = ::read(client, buf, sizeof buf);
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(n, 0))), reply);

  // A client's close is not an error for the daemon; a new client works.
  ::close(client);
  client = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(client, 0);
  got.clear();
  ASSERT_EQ(::write(client, "#2Q\r", 4), 4);
  for (int i = 0; i < 200 && got.size() < 4; ++i) io.run_one_for(std::chrono::milliseconds(10));
  EXPECT_EQ(got, "#2Q\r");
  ::close(client);
}

TEST(Pty, EveryWriteArrivesWhetherItFillsTheReadBufferOrNot) {
  // The endpoint stops reading after a short read (the tty is empty then): what the
  // host writes afterwards must still wake it, and a write larger than one read
  // must arrive whole.
  TempDir dir;
  asio::io_context io;
  std::string got;
  PtyEndpoint pty(io, (dir / "tty").string(), 115200, quiet(),
                  [&](std::span<const std::uint8_t> b, std::uint32_t) { got.append(b.begin(), b.end()); });
  pty.start();
  int client = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(client, 0);
  std::string want;
  for (int round = 0; round < 20; ++round) {
    const std::string q = "#" + std::to_string(round) + "QD\r";
    ASSERT_EQ(::write(client, q.data(), q.size()), static_cast<ssize_t>(q.size()));
    want += q;
    for (int i = 0; i < 200 && got.size() < want.size(); ++i) io.run_one_for(std::chrono::milliseconds(10));
    ASSERT_EQ(got, want) << "round " << round;
  }
  std::string big(3000, 'x');  // with the pending rounds: more than one read of the tty's buffer
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>('a' + i % 26);
  std::size_t sent = 0;
  while (sent < big.size()) {
    const ssize_t n = ::write(client, big.data() + sent, big.size() - sent);
    if (n > 0) sent += static_cast<std::size_t>(n);
    io.poll();
  }
  want += big;
  for (int i = 0; i < 400 && got.size() < want.size(); ++i) io.run_one_for(std::chrono::milliseconds(10));
  EXPECT_EQ(got.size(), want.size());
  EXPECT_EQ(got, want);
  ::close(client);
}

TEST(Pty, RepliesNobodyCouldReadAreNotSeenByALaterClient) {
  TempDir dir;
  asio::io_context io;
  PtyEndpoint pty(io, (dir / "tty").string(), 115200, quiet(), [](auto, auto) {});
  pty.start();
  EXPECT_EQ(pty.clients_open(), 0);
  const std::string stale = "*0QD1\r";
  pty.send(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(stale.data()), stale.size()));
  int client = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(client, 0);
  EXPECT_FALSE(readable(client, 0)) << "a stale reply was waiting for the new client";
  // Sent right after the open (before the daemon's loop saw the open event): delivered.
  const std::string fresh = "*0QD2\r";
  pty.send(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(fresh.data()), fresh.size()));
  EXPECT_EQ(pty.clients_open(), 1);
  ASSERT_TRUE(readable(client, 1000));
  char buf[16] = {};
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(::read(client, buf, sizeof buf), 0))), fresh);
  ::close(client);
  for (int i = 0; i < 100 && pty.clients_open() != 0; ++i) io.run_one_for(std::chrono::milliseconds(10));
  EXPECT_EQ(pty.clients_open(), 0);
}

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Issue 14: the open count was refreshed only when it was 0, so a reply due
// after a client had closed (its close not yet seen) went into the tty.
TEST(Pty, AReplyDueAfterTheClientClosedIsDroppedEvenBeforeTheLoopSawTheClose) {
  TempDir dir;
  asio::io_context io;
  PtyEndpoint pty(io, (dir / "tty").string(), 115200, quiet(), [](auto, auto) {});
  pty.start();
  int a = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(a, 0);
  pty.send(bytes_of("*0QID0\r"));  // a is open: written
  EXPECT_EQ(pty.clients_open(), 1);
  ::close(a);
  pty.send(bytes_of("*0QD5\r"));  // due after a left: nobody can read it
  EXPECT_EQ(pty.clients_open(), 0);
  int b = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(b, 0);
  EXPECT_FALSE(readable(b, 0)) << "the new client reads replies meant for the one that left";
  ::close(b);
}

// What a client left unread when it closed is not there for the next one.
TEST(Pty, RepliesTheLastClientLeftUnreadAreDiscardedWhenItCloses) {
  TempDir dir;
  asio::io_context io;
  PtyEndpoint pty(io, (dir / "tty").string(), 115200, quiet(), [](auto, auto) {});
  pty.start();
  int a = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(a, 0);
  pty.send(bytes_of("*0QID0\r"));
  ASSERT_TRUE(readable(a, 1000));
  ::close(a);  // without reading it
  int b = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(b, 0);
  // The loop sees a's close (count 0: discard) then b's open, in that order.
  for (int i = 0; i < 100 && readable(b, 0); ++i) io.run_one_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(readable(b, 0)) << "the new client reads what the last one left unread";
  EXPECT_EQ(pty.clients_open(), 1);
  pty.send(bytes_of("*0QD5\r"));
  ASSERT_TRUE(readable(b, 1000));
  char buf[16] = {};
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(::read(b, buf, sizeof buf), 0))), "*0QD5\r");
  ::close(b);
}

// Issue 24: a daemon running late finds a client's bytes, its close and the
// next client's open all queued. The bytes are heard before the close counts,
// their reply goes nowhere, and the next client reads only its own.
TEST(Pty, BytesAClientWroteBeforeClosingAreHeardBeforeItsCloseCounts) {
  TempDir dir;
  asio::io_context io;
  std::string heard;
  PtyEndpoint* self = nullptr;
  PtyEndpoint pty(io, (dir / "tty").string(), 115200, quiet(), [&](std::span<const std::uint8_t> b, std::uint32_t) {
    heard.append(b.begin(), b.end());
    if (heard.ends_with("#3QD\r")) self->send(bytes_of("*3QD0\r"));  // answered at once (fast timing)
    if (heard.ends_with("#2QID\r")) self->send(bytes_of("*2QID2\r"));
  });
  self = &pty;
  pty.start();
  int a = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(a, 0);
  ASSERT_EQ(::write(a, "#3QD\r", 5), 5);
  ::close(a);
  int b = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);  // before the loop ran at all
  ASSERT_GE(b, 0);
  for (int i = 0; i < 200 && heard.empty(); ++i) io.run_one_for(std::chrono::milliseconds(10));
  for (int i = 0; i < 20; ++i) io.poll();
  EXPECT_EQ(heard, "#3QD\r");
  EXPECT_FALSE(readable(b, 0)) << "the new client reads the reply to the one that left";
  ASSERT_EQ(::write(b, "#2QID\r", 6), 6);
  for (int i = 0; i < 200 && !readable(b, 0); ++i) io.run_one_for(std::chrono::milliseconds(10));
  char buf[64] = {};
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(::read(b, buf, sizeof buf), 0))), "*2QID2\r");
  EXPECT_EQ(pty.sessions(), 2u);
  ::close(b);
}

// The kernel merges the two clients' bytes when the next one wrote before any
// was read: its last line is its own (answered, to it), the rest the last one's.
TEST(Pty, TheNextClientsLineReadWithTheLastClientsBytesIsAnsweredToIt) {
  TempDir dir;
  asio::io_context io;
  std::vector<std::string> reads;
  PtyEndpoint* self = nullptr;
  PtyEndpoint pty(io, (dir / "tty").string(), 115200, quiet(), [&](std::span<const std::uint8_t> b, std::uint32_t) {
    reads.emplace_back(b.begin(), b.end());
    if (reads.back().ends_with("#3QD\r")) self->send(bytes_of("*3QD0\r"));
    if (reads.back().ends_with("#2QID\r")) self->send(bytes_of("*2QID2\r"));
  });
  self = &pty;
  pty.start();
  int a = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(a, 0);
  ASSERT_EQ(::write(a, "#1QD\r#3QD\r", 10), 10);
  ::close(a);
  int b = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(b, 0);
  ASSERT_EQ(::write(b, "#2QID\r", 6), 6);  // all before the loop ran
  for (int i = 0; i < 200 && !readable(b, 0); ++i) io.run_one_for(std::chrono::milliseconds(10));
  ASSERT_EQ(reads.size(), 2u);
  EXPECT_EQ(reads[0], "#1QD\r#3QD\r");  // the last client's, heard first
  EXPECT_EQ(reads[1], "#2QID\r");
  char buf[64] = {};
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(::read(b, buf, sizeof buf), 0))), "*2QID2\r");
  ::close(b);
}

// Under real timing the replies to what the last client wrote are still due
// when its close is seen: they are dropped, and the next client's bytes wait
// in the tty until they are all out (then its own replies are the only ones).
TEST(Pty, RepliesStillDueWhenTheLastClientClosedAreDroppedAndTheNextClientWaitsForThem) {
  TempDir dir;
  asio::io_context io;
  std::string heard;
  bool answered = true;
  PtyEndpoint pty(io, (dir / "tty").string(), 115200, quiet(), [&](std::span<const std::uint8_t> b, std::uint32_t) {
    heard.append(b.begin(), b.end());
    answered = false;  // replies to them are due
  });
  int marks = 0;
  pty.set_mark_fn([&] {
    ++marks;
    return [&] { return answered; };
  });
  pty.start();
  int a = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(a, 0);
  ASSERT_EQ(::write(a, "#3QD\r", 5), 5);
  ::close(a);
  int b = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(b, 0);
  for (int i = 0; i < 200 && heard.empty(); ++i) io.run_one_for(std::chrono::milliseconds(10));
  EXPECT_EQ(heard, "#3QD\r");
  EXPECT_EQ(marks, 1);
  EXPECT_TRUE(pty.awaiting_replies());
  ASSERT_EQ(::write(b, "#2QID\r", 6), 6);
  for (int i = 0; i < 20; ++i) io.poll();
  EXPECT_EQ(heard, "#3QD\r") << "the next client's bytes went on the wire while the last one's were answered";
  pty.send(bytes_of("*3QD0\r"));  // the reply to the client that left, due now
  EXPECT_FALSE(readable(b, 0)) << "the new client reads the reply to the one that left";
  answered = true;
  pty.recheck();
  EXPECT_FALSE(pty.awaiting_replies());
  for (int i = 0; i < 200 && heard.size() < 11; ++i) io.run_one_for(std::chrono::milliseconds(10));
  EXPECT_EQ(heard, "#3QD\r#2QID\r");
  pty.send(bytes_of("*2QID2\r"));
  ASSERT_TRUE(readable(b, 1000));
  char buf[64] = {};
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(::read(b, buf, sizeof buf), 0))), "*2QID2\r");
  ::close(b);
}

TEST(Pty, NobodyReadingNeverBlocks) {
  TempDir dir;
  asio::io_context io;
  PtyEndpoint pty(io, (dir / "tty").string(), 115200, quiet(), [](auto, auto) {});
  int client = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY);  // open, but never reads
  ASSERT_GE(client, 0);
  std::vector<std::uint8_t> chunk(4096, 'x');
  for (int i = 0; i < 256; ++i) pty.send(chunk);  // 1 MiB: far more than a pty buffer
  EXPECT_GT(pty.dropped_bytes(), 0u);
  EXPECT_LT(pty.dropped_bytes(), 256u * 4096u);
  ::close(client);
}

// --- host-line back-pressure (shared/DESIGN.md "The host line") ---

TEST(HostLineGate, HoldsAtTheBoundAndResumesTheParkedInTurnAtHalf) {
  HostLineGate gate(100);
  std::vector<int> resumed;
  EXPECT_TRUE(gate.admit([&] { resumed.push_back(0); }));
  gate.update(99);
  EXPECT_FALSE(gate.held());
  EXPECT_TRUE(gate.admit([&] { resumed.push_back(0); }));
  gate.update(100);
  EXPECT_TRUE(gate.held());
  EXPECT_EQ(gate.holds(), 1u);
  EXPECT_FALSE(gate.admit([&] { resumed.push_back(1); }));
  EXPECT_FALSE(gate.admit([&] { resumed.push_back(2); }));
  EXPECT_FALSE(gate.admit([&] { resumed.push_back(3); }));
  EXPECT_EQ(gate.parked(), 3u);
  gate.update(51);  // draining, not yet at half: still held
  EXPECT_TRUE(gate.held());
  EXPECT_TRUE(resumed.empty());
  gate.update(50);
  EXPECT_FALSE(gate.held());
  EXPECT_EQ(resumed, (std::vector<int>{1, 2, 3})) << "first parked, first resumed";
  EXPECT_EQ(gate.parked(), 0u);
  gate.update(0);
  EXPECT_EQ(resumed.size(), 3u) << "a resume runs once";
  gate.update(150);
  EXPECT_EQ(gate.holds(), 2u);
}

TEST(HostLineGate, ParkedEndpointsReadInTurnsOneGrantedReadEach) {
  // Two endpoints each with more to read than the bound, every read as large
  // as the bound (as a 4 KiB read against the 4 KiB default): after the first
  // hold they alternate, one read each per drain of the line.
  HostLineGate gate(100);
  std::size_t in_flight = 0;
  std::string order;
  std::function<void(char, bool)> read_loop = [&](char who, bool granted) {
    while (order.size() < 12 && (granted || gate.admit([&, who] { read_loop(who, true); }))) {
      granted = false;
      order += who;
      in_flight += 100;
      gate.update(in_flight);
    }
  };
  read_loop('a', false);
  read_loop('b', false);
  for (int round = 0; round < 20 && order.size() < 12; ++round) {
    in_flight = 0;
    gate.update(in_flight);
  }
  EXPECT_EQ(order, "aababababab" "a") << order;
}

// A host writing far more than the line holds: the endpoint stops reading once
// the gate holds (the host's write() then fails with EAGAIN: the kernel is
// full), reads again when the line drains, and every byte arrives in order.
TEST(Pty, StopsReadingWhileTheHostLineIsFullAndLosesNothing) {
  TempDir dir;
  asio::io_context io;
  HostLineGate gate(4096);
  std::string got;
  std::size_t in_flight = 0;
  PtyEndpoint pty(io, (dir / "tty").string(), 115200, quiet(), [&](std::span<const std::uint8_t> b, std::uint32_t) {
    got.append(b.begin(), b.end());
    in_flight += b.size();
    gate.update(in_flight);
  });
  pty.set_gate(&gate);
  pty.start();
  int client = ::open((dir / "tty").c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(client, 0);
  std::string want(1 << 20, 0);
  for (std::size_t i = 0; i < want.size(); ++i) want[i] = static_cast<char>('a' + (i * 7 + i / 4096) % 26);
  std::size_t sent = 0;
  int full = 0;  // times the kernel refused more (the host's write() would block)
  for (int spins = 0; spins < 100000 && got.size() < want.size(); ++spins) {
    if (sent < want.size()) {
      const ssize_t n = ::write(client, want.data() + sent, std::min<std::size_t>(want.size() - sent, 65536));
      if (n > 0) sent += static_cast<std::size_t>(n);
    }
    io.poll();
    if (gate.held()) {
      EXPECT_LT(in_flight, 4096u + 4096u) << "read past the bound by more than one read";
      const std::size_t before = got.size();
      // Held: the host keeps writing until the kernel is full; nothing is read.
      while (sent < want.size()) {
        const ssize_t n = ::write(client, want.data() + sent, std::min<std::size_t>(want.size() - sent, 65536));
        if (n <= 0) {
          if (errno == EAGAIN) ++full;
          break;
        }
        sent += static_cast<std::size_t>(n);
        io.poll();
      }
      io.poll();
      EXPECT_EQ(got.size(), before) << "read while the line was full";
      in_flight = 0;  // the line drained
      gate.update(in_flight);
    }
    if (!readable(client, 0) && sent == want.size()) io.run_one_for(std::chrono::milliseconds(1));
  }
  EXPECT_GT(gate.holds(), 100u);
  EXPECT_GT(full, 0) << "the kernel never filled: the endpoint read ahead of the line";
  ASSERT_EQ(got.size(), want.size());
  EXPECT_TRUE(got == want) << "bytes lost or out of order";
  ::close(client);
}

int connect_to(const asio::ip::tcp::endpoint& ep, int rcvbuf = 0) {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (rcvbuf) ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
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

// Issue 24: a client that connects while replies to queries written before it
// are still due gets none of them; from the moment they are out, every byte.
TEST(Tcp, AClientConnectingWhileEarlierRepliesAreDueGetsNoneOfThem) {
  asio::io_context io;
  TcpEndpoint tcp(io, {asio::ip::make_address("127.0.0.1"), 0}, quiet(), [](std::span<const std::uint8_t>) {});
  bool answered = false;
  int marks = 0;
  tcp.set_mark_fn([&] {
    ++marks;
    return [&] { return answered; };
  });
  tcp.start();
  int a = connect_to(tcp.local_endpoint());
  ASSERT_GE(a, 0);
  for (int i = 0; i < 200 && tcp.client_count() < 1; ++i) io.run_one_for(std::chrono::milliseconds(10));
  ASSERT_EQ(tcp.client_count(), 1u);
  EXPECT_EQ(marks, 1);
  tcp.send(bytes_of("*3QD0\r"));  // the reply to a query written before it connected
  io.poll();
  EXPECT_FALSE(readable(a, 50)) << "a new client read a reply to a query written before it came";
  answered = true;
  tcp.recheck();
  tcp.send(bytes_of("*2QID2\r"));
  io.poll();
  ASSERT_TRUE(readable(a, 1000));
  char buf[16] = {};
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(::read(a, buf, sizeof buf), 0))), "*2QID2\r");
  ::close(a);
}

TEST(Tcp, EveryClientSeesEveryReplyAndASlowOneIsDropped) {
  asio::io_context io;
  std::string heard;
  TcpEndpoint tcp(io, {asio::ip::make_address("127.0.0.1"), 0}, quiet(),
                  [&](std::span<const std::uint8_t> b) { heard.append(b.begin(), b.end()); }, 16 * 1024);
  tcp.start();
  ASSERT_NE(tcp.local_endpoint().port(), 0);
  int a = connect_to(tcp.local_endpoint());
  int b = connect_to(tcp.local_endpoint(), 4096);
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  for (int i = 0; i < 200 && tcp.client_count() < 2; ++i) io.run_one_for(std::chrono::milliseconds(10));
  ASSERT_EQ(tcp.client_count(), 2u);

  ASSERT_EQ(::write(a, "#3QD\r", 5), 5);
  for (int i = 0; i < 200 && heard.size() < 5; ++i) io.run_one_for(std::chrono::milliseconds(10));
  EXPECT_EQ(heard, "#3QD\r");

  const std::string reply = "*3QD0\r";
  tcp.send(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(reply.data()), reply.size()));
  io.poll();
  for (int fd : {a, b}) {
    ASSERT_TRUE(readable(fd, 1000));
    char buf[16] = {};
    EXPECT_EQ(::read(fd, buf, sizeof buf), static_cast<ssize_t>(reply.size()));
    EXPECT_EQ(std::string(buf), reply);
  }

  // b stops reading; a keeps reading. b is dropped once its queue passes the bound; a stays.
  std::vector<std::uint8_t> chunk(1024, 'y');
  char sink[65536];
  for (int i = 0; i < 8192 && tcp.client_count() == 2; ++i) {
    tcp.send(chunk);
    io.poll();
    while (readable(a, 0) && ::read(a, sink, sizeof sink) > 0) {
    }
  }
  EXPECT_EQ(tcp.client_count(), 1u) << "a client that never reads was kept";
  tcp.send(chunk);
  io.poll();
  EXPECT_TRUE(readable(a, 1000));
  ::close(a);
  ::close(b);
}

// Two TCP clients each writing more than the line holds: while the gate holds
// neither is read; they are read in turns (neither waits for the other to
// finish), and each one's bytes arrive whole and in order.
TEST(Tcp, ClientsAreReadInTurnsWhileTheHostLineIsFullAndKeepTheirOrder) {
  asio::io_context io;
  HostLineGate gate(4096);
  std::string heard;
  std::size_t in_flight = 0;
  TcpEndpoint tcp(io, {asio::ip::make_address("127.0.0.1"), 0}, quiet(), [&](std::span<const std::uint8_t> b) {
    heard.append(b.begin(), b.end());
    in_flight += b.size();
    gate.update(in_flight);
  });
  tcp.set_gate(&gate);
  tcp.start();
  int a = connect_to(tcp.local_endpoint());
  int b = connect_to(tcp.local_endpoint());
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  for (int i = 0; i < 200 && tcp.client_count() < 2; ++i) io.run_one_for(std::chrono::milliseconds(10));
  ASSERT_EQ(tcp.client_count(), 2u);
  ::fcntl(a, F_SETFL, O_NONBLOCK);
  ::fcntl(b, F_SETFL, O_NONBLOCK);
  const std::size_t each = 256 * 1024;
  // Each byte names its client (A-M or n-z) and, through the pattern, its place.
  std::string wa(each, 0), wb(each, 0);
  for (std::size_t i = 0; i < each; ++i) {
    wa[i] = static_cast<char>('A' + (i + i / 997) % 13);
    wb[i] = static_cast<char>('n' + (i + i / 997) % 13);
  }
  std::size_t sa = 0, sb = 0;
  for (int spins = 0; spins < 200000 && heard.size() < 2 * each; ++spins) {
    for (auto [fd, w, sent] : {std::tuple{a, &wa, &sa}, std::tuple{b, &wb, &sb}}) {
      if (*sent >= w->size()) continue;
      const ssize_t n = ::write(fd, w->data() + *sent, w->size() - *sent);
      if (n > 0) *sent += static_cast<std::size_t>(n);
    }
    const std::size_t before = heard.size();
    io.poll();
    if (gate.held()) {
      const std::size_t at = heard.size();
      io.poll();
      EXPECT_EQ(heard.size(), at) << "read while the line was full";
      in_flight = 0;
      gate.update(in_flight);
    } else if (heard.size() == before) {
      io.run_one_for(std::chrono::milliseconds(1));
    }
  }
  ASSERT_EQ(heard.size(), 2 * each);
  std::string from_a, from_b;
  std::size_t a_done_at = 0, b_done_at = 0;
  for (std::size_t i = 0; i < heard.size(); ++i) {
    const bool is_a = heard[i] < 'a';
    (is_a ? from_a : from_b) += heard[i];
    (is_a ? a_done_at : b_done_at) = i;
  }
  EXPECT_TRUE(from_a == wa) << "client a's bytes lost or reordered";
  EXPECT_TRUE(from_b == wb) << "client b's bytes lost or reordered";
  // Taking turns: neither finished before the other was three quarters through.
  EXPECT_GT(std::min(a_done_at, b_done_at), heard.size() * 3 / 4) << "a " << a_done_at << ", b " << b_done_at;
  ::close(a);
  ::close(b);
}

// The one HOST:PORT parser (--tcp, --control, ctl --control).
TEST(HostPort, Forms) {
  auto hp = parse_host_port("127.0.0.1:0");
  EXPECT_EQ(hp.host, "127.0.0.1");
  EXPECT_EQ(hp.port, 0);
  EXPECT_EQ(parse_host_port("[::1]:80").host, "::1");
  EXPECT_EQ(parse_host_port(" localhost:65535 ").port, 65535);
  for (const char* bad : {"127.0.0.1", ":80", "[]:80", "127.0.0.1:", "127.0.0.1:99999", "127.0.0.1:8x", "h:-1"})
    EXPECT_THROW(parse_host_port(bad), HostPortError) << bad;
}

TEST(HostPort, ListenAddressIsAnIpLiteral) {
  auto a = parse_listen_address("localhost:9");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_TRUE(a.loopback);
  EXPECT_TRUE(parse_listen_address("[::1]:9").loopback);
  EXPECT_FALSE(parse_listen_address("0.0.0.0:9").loopback);
  EXPECT_THROW(parse_listen_address("example.org:1"), HostPortError);
}

}  // namespace
}  // namespace lss::io
