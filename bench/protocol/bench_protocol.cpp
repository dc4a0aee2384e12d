// Frames parsed + looked up per second on a realistic mix of host traffic:
// status/position queries with modifiers, moves with modifiers, config writes,
// group lines, sloppy spacing and a little garbage.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <span>
#include <string>

#include "protocol/parser.hpp"

namespace {

const std::string& traffic() {
  static const std::string t = [] {
    const char* lines[] = {
        "#1QD\r", "#2QD0\r", "#3Q\r", "#4QC\r", "#5QV\r", "#0QT\r", "#1QDT\r", "#2QSD2\r",
        "#1D1800T500\r", "#2D-450SD90\r", "#3MD100SD45CH400\r", "#4P1500S750\r", "#5WD900CH300\r",
        "#0QD#1QD#2QD#3QD#4QD#5QD\r", "#1QD0QC0QV0QT0\r", "#254QID150\r", "#1 D123 SD200\r\n",
        "#3LED3\r", "#5CSR20\r", "#2EMTrue\r", "#6QMS\r", "#7QFD\r", "#1H\r", "#2L\r", "x\r#8Q1\r"};
    std::string s;
    for (int i = 0; i < 40; ++i)
      for (const char* l : lines) s += l;
    return s;
  }();
  return t;
}

void BM_ParseMix(benchmark::State& state) {
  const std::string& t = traffic();
  const std::span bytes(reinterpret_cast<const std::uint8_t*>(t.data()), t.size());
  lss::protocol::Parser parser;
  std::uint64_t frames = 0;
  std::int64_t sink = 0;
  for (auto _ : state) {
    parser.feed(bytes, [&](const lss::protocol::Frame& f) {
      ++frames;
      sink += static_cast<std::int64_t>(f.cmd()) + f.value.value_or(0);
    });
    benchmark::DoNotOptimize(sink);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(frames));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(t.size()));
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ParseMix);

void BM_ParseByteByByte(benchmark::State& state) {
  const std::string& t = traffic();
  lss::protocol::Parser parser;
  std::uint64_t frames = 0;
  for (auto _ : state) {
    for (char c : t)
      if (auto f = parser.push(static_cast<std::uint8_t>(c))) {
        ++frames;
        benchmark::DoNotOptimize(f->spec);
      }
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ParseByteByByte);

}  // namespace

BENCHMARK_MAIN();
