// LatenessHistogram: exact percentiles below 1 ms, upper bucket edges above,
// the exact maximum beyond 1 s, early events counted as on time.
#include "emulator/daemon/lateness.hpp"

#include <gtest/gtest.h>

namespace lss::daemon {
namespace {

TEST(LatenessHistogram, EmptyIsZero) {
  LatenessHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.percentile_us(0.5), 0);
  EXPECT_EQ(h.max_us(), 0);
}

TEST(LatenessHistogram, ExactBelowOneMillisecond) {
  LatenessHistogram h;
  for (TimeUs l = 1; l <= 100; ++l) h.add(l);  // 1..100 us
  EXPECT_EQ(h.count(), 100u);
  EXPECT_EQ(h.percentile_us(0.0), 1);
  EXPECT_EQ(h.percentile_us(0.5), 50);
  EXPECT_EQ(h.percentile_us(0.9), 90);
  EXPECT_EQ(h.percentile_us(0.99), 99);
  EXPECT_EQ(h.percentile_us(1.0), 100);
  EXPECT_EQ(h.max_us(), 100);
}

TEST(LatenessHistogram, CountsWeighAndEarlyIsOnTime) {
  LatenessHistogram h;
  h.add(-40, 9);  // early: 0
  h.add(700, 1);
  h.add(12, 0);   // nothing
  EXPECT_EQ(h.count(), 10u);
  EXPECT_EQ(h.percentile_us(0.5), 0);
  EXPECT_EQ(h.percentile_us(0.89), 0);
  EXPECT_EQ(h.percentile_us(1.0), 700);
}

TEST(LatenessHistogram, MillisecondBucketsNeverUnderstate) {
  LatenessHistogram h;
  h.add(10, 98);
  h.add(1'234, 1);    // the 1000..1999 us bucket
  h.add(250'500, 1);  // the 250000..250999 us bucket
  EXPECT_EQ(h.percentile_us(0.99), 1'999);
  EXPECT_GE(h.percentile_us(0.99), 1'234);
  EXPECT_EQ(h.percentile_us(0.98), 10);
  EXPECT_EQ(h.percentile_us(1.0), 250'500);  // capped by the exact maximum
}

TEST(LatenessHistogram, BeyondOneSecondReportsTheExactMaximum) {
  LatenessHistogram h;
  h.add(5, 1);
  h.add(3'500'000, 1);
  EXPECT_EQ(h.percentile_us(1.0), 3'500'000);
  EXPECT_EQ(h.max_us(), 3'500'000);
  EXPECT_EQ(h.percentile_us(0.0), 5);
}

}  // namespace
}  // namespace lss::daemon
