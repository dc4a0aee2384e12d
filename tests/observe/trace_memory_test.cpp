// The trace's backlog under a stalled output, measured on the heap: every
// allocation of this test program is counted (operator new / delete below,
// malloc_usable_size), and a 251-servo bus sampled at 1000 Hz into a pipe
// nobody reads holds at most the writer's byte bound of snapshots, dropping
// (and counting) whole samples beyond it. Virtual time; the writer thread
// blocks in write(2) on the full pipe, nothing sleeps.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>
#include <string>
#include <thread>

#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/observe/trace.hpp"
#include "emulator/servo/eeprom_store.hpp"
#include "tests/observe/full_pipe.hpp"

namespace {

std::atomic<std::int64_t> g_live{0};  // bytes allocated through operator new and not freed
std::atomic<std::int64_t> g_peak{0};  // the most g_live has been since reset_peak()

void* counted_alloc(std::size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (!p) throw std::bad_alloc();
  const std::int64_t live = g_live.fetch_add(static_cast<std::int64_t>(malloc_usable_size(p))) +
                            static_cast<std::int64_t>(malloc_usable_size(p));
  for (std::int64_t peak = g_peak.load(); live > peak && !g_peak.compare_exchange_weak(peak, live);) {
  }
  return p;
}

void counted_free(void* p) {
  if (!p) return;
  g_live.fetch_sub(static_cast<std::int64_t>(malloc_usable_size(p)));
  std::free(p);
}

std::int64_t reset_peak() {
  const std::int64_t now = g_live.load();
  g_peak.store(now);
  return now;
}

}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void operator delete(void* p) noexcept { counted_free(p); }
void operator delete[](void* p) noexcept { counted_free(p); }
void operator delete(void* p, std::size_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_free(p); }

using namespace lss;
using namespace lss::observe;

TEST(TraceMemory, AStalledOutputHoldsAtMostTheWritersBoundOfSnapshots) {
  int fds[2];
  // Fill the pipe so the writer's first write blocks: nothing drains until we read.
  const std::size_t filled = lss::observe::testing::open_full_pipe(fds);
  ASSERT_GT(filled, 0u);

  constexpr std::size_t kServos = 251;
  constexpr std::size_t kBound = 1u << 20;  // the writer's bound (the daemon's is 8 MiB: the same code)
  bus::BusConfig cfg;
  for (std::size_t id = 0; id < kServos; ++id) cfg.servos.push_back({static_cast<std::uint8_t>(id), "LSS-ST1", 0});
  servo::MemoryEepromStore store;
  bus::Bus b(cfg, std::make_unique<bus::KinematicPlant>(kServos), store, 0);
  b.advance_to(100'000);  // booted, steady: the bus's own allocations are behind us

  std::string got;
  std::thread reader;
  std::uint64_t samples = 0, dropped = 0, held = 0;
  std::int64_t grew = 0;
  {
    auto writer = std::make_shared<AsyncLineWriter>(fds[1], true, "pipe", kBound);
    TraceRecorder trace(b, writer, 1000.0);
    const std::int64_t base = reset_peak();
    b.advance_to(2'100'000);  // 2000 samples of 251 rows (~11 MB of CSV, ~20 MB of snapshots): far beyond the bound
    grew = g_peak.load() - base;
    held = writer->held_bytes();
    samples = trace.samples();
    dropped = trace.dropped();
    reader = std::thread([&] {
      char buf[65536];
      for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) got.append(buf, static_cast<std::size_t>(n));
    });
    trace.flush();
    EXPECT_EQ(writer->written(), kServos * (samples - dropped));
    EXPECT_EQ(writer->held_bytes(), 0u);
  }
  reader.join();
  ::close(fds[0]);
  std::printf("stalled trace: %llu samples, %llu dropped, heap grew %lld bytes at most (bound %zu), held %llu\n",
              static_cast<unsigned long long>(samples), static_cast<unsigned long long>(dropped),
              static_cast<long long>(grew), kBound, static_cast<unsigned long long>(held));
  EXPECT_EQ(samples, 2000u);
  EXPECT_GT(dropped, samples / 2) << "the bound stops the backlog: most samples are dropped and counted";
  EXPECT_LE(held, kBound);
  EXPECT_LE(grew, static_cast<std::int64_t>(kBound)) << "the backlog's heap exceeds the writer's bound";
  EXPECT_GT(grew, static_cast<std::int64_t>(kBound / 2)) << "the backlog fills most of the bound (the measure sees it)";
  // Everything accepted arrives whole: 251 rows a sample.
  const std::string rows = got.substr(filled);
  EXPECT_EQ(static_cast<std::uint64_t>(std::count(rows.begin(), rows.end(), '\n')), kServos * (samples - dropped));
}
