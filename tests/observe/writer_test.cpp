// AsyncLineWriter: lines reach the fd in order without waiting for the
// destructor (a crashed run keeps them); a reader that stops reading makes
// push() drop and count lines, never block.
#include "emulator/observe/line_writer.hpp"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "tests/observe/full_pipe.hpp"

using lss::observe::AsyncLineWriter;

namespace {

std::string temp_path(const std::string& stem) {
  std::random_device rd;
  return (std::filesystem::temp_directory_path() / (stem + "-" + std::to_string(::getpid()) + "-" + std::to_string(rd())))
      .string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST(AsyncLineWriter, LinesAreInTheFileOnceFlushedWhileTheWriterLives) {
  const std::string path = temp_path("lss-writer");
  {
    AsyncLineWriter w(AsyncLineWriter::open_output(path), true, path);
    EXPECT_TRUE(w.push("a,b"));
    EXPECT_TRUE(w.push("c,d"));
    w.flush();
    EXPECT_EQ(slurp(path), "a,b\nc,d\n") << "on disk before the writer is destroyed";
    EXPECT_EQ(w.written(), 2u);
    EXPECT_EQ(w.dropped(), 0u);
  }
  std::filesystem::remove(path);
}

TEST(AsyncLineWriter, AnUnwritablePathIsReportedWithThePath) {
  try {
    AsyncLineWriter::open_output("/nonexistent-dir/x.csv");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent-dir/x.csv: No such file or directory");
  }
}

TEST(AsyncLineWriter, AStalledReaderDropsAndCountsInsteadOfBlocking) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  std::uint64_t accepted = 0, refused = 0;
  {
    AsyncLineWriter w(fds[1], true, "pipe", 4096);
    const std::string line(99, 'x');
    // Far more than the pipe (64 KiB) and the queue (4 KiB) hold: nobody reads yet.
    for (int i = 0; i < 20'000; ++i) (w.push(std::to_string(i % 10) + line) ? accepted : refused)++;
    EXPECT_GT(refused, 0u);
    EXPECT_EQ(w.dropped(), refused);
    // Now read everything accepted: each line whole, in the order pushed.
    std::string got;
    char buf[65536];
    std::uint64_t lines = 0;
    while (lines < accepted) {
      const ssize_t n = ::read(fds[0], buf, sizeof buf);
      ASSERT_GT(n, 0);
      got.append(buf, static_cast<std::size_t>(n));
      lines = static_cast<std::uint64_t>(std::count(got.begin(), got.end(), '\n'));
    }
    w.flush();
    EXPECT_EQ(w.written(), accepted);
    std::istringstream in(got);
    std::string l;
    while (std::getline(in, l)) EXPECT_EQ(l.size(), 100u);
  }
  ::close(fds[0]);
}

namespace {

/// Formats "d<token>" and notes the thread it ran on.
struct RecordingSource final : lss::observe::DeferredLines {
  std::vector<std::thread::id> threads;
  void format(std::uint64_t token, std::string& out) override {
    threads.push_back(std::this_thread::get_id());
    out += "d" + std::to_string(token) + "\n";
  }
};

}  // namespace

TEST(AsyncLineWriter, DeferredLinesAreFormattedOnTheWriterThreadInQueueOrder) {
  const std::string path = temp_path("lss-writer-deferred");
  auto source = std::make_shared<RecordingSource>();
  {
    // Room for 64 bytes of entries, each also costing the writer its own entry.
    const std::size_t entry = AsyncLineWriter::deferred_entry_bytes();
    AsyncLineWriter w(AsyncLineWriter::open_output(path), true, path, 64 + 3 * entry);
    EXPECT_TRUE(w.push("a"));
    EXPECT_TRUE(w.push_deferred(source, 1, 1, 3));
    EXPECT_TRUE(w.push("b"));
    EXPECT_TRUE(w.push_deferred(source, 2, 1, 3));
    EXPECT_TRUE(w.push_deferred(source, 3, 1, 3));
    w.flush();
    EXPECT_EQ(slurp(path), "a\nd1\nb\nd2\nd3\n");
    EXPECT_EQ(w.written(), 5u);
    ASSERT_EQ(source->threads.size(), 3u);
    for (auto id : source->threads) EXPECT_NE(id, std::this_thread::get_id());
    EXPECT_EQ(w.held_bytes(), 0u) << "written entries hold nothing";
    // The entry's size counts against the bound: 70 bytes and the entry do not fit in 64 + 3 entries'.
    EXPECT_FALSE(w.push_deferred(source, 4, 1, 70 + 2 * entry + 1));
    EXPECT_EQ(w.dropped(), 1u);
    w.flush();
    EXPECT_EQ(source->threads.size(), 3u) << "a refused entry is never formatted";
  }
  std::filesystem::remove(path);
}

TEST(AsyncLineWriter, ADeferredEntryHoldsItsBytesUntilWrittenEvenOnceTheWriterTookIt) {
  int fds[2];
  // Fill the pipe so the writer's first write blocks: it has then taken the entry and cannot write it.
  const std::size_t filled = lss::observe::testing::open_full_pipe(fds);
  ASSERT_GT(filled, 0u);
  auto source = std::make_shared<RecordingSource>();
  const std::size_t entry = AsyncLineWriter::deferred_entry_bytes();
  {
    AsyncLineWriter w(fds[1], true, "pipe", 1000 + entry);
    ASSERT_TRUE(w.push_deferred(source, 1, 1, 1000));
    // Taken by the writer or not, the entry is not written: its bytes are held, nothing else fits.
    EXPECT_EQ(w.held_bytes(), 1000 + entry);
    EXPECT_FALSE(w.push_deferred(source, 2, 1, 1));
    EXPECT_FALSE(w.push("x"));
    EXPECT_EQ(w.dropped(), 2u);
    std::string got;
    char buf[65536];
    while (got.size() < filled + 3) {
      const ssize_t n = ::read(fds[0], buf, sizeof buf);
      ASSERT_GT(n, 0);
      got.append(buf, static_cast<std::size_t>(n));
    }
    w.flush();
    EXPECT_EQ(got.substr(filled), "d1\n");
    EXPECT_EQ(w.held_bytes(), 0u);
    EXPECT_TRUE(w.push_deferred(source, 3, 1, 1000));
  }
  ::close(fds[0]);
}
