// Unit tests of the pure motion-profile generator: trapezoid and triangle shape
// (peak speed and acceleration match the limits), T moves never early and
// stretched by the speed limit, replanning from a moving state, wheel ramps.
#include <gtest/gtest.h>

#include <cmath>

#include "emulator/servo/motion_profile.hpp"

namespace lss::servo {
namespace {

struct Shape {
  double peak_v = 0.0;
  double max_accel = 0.0;  // largest |dv/dt| while speeding up
  double max_decel = 0.0;  // largest |dv/dt| while slowing down
  double max_jump = 0.0;   // largest position step per sample (continuity)
};

Shape measure(const MotionProfile& p, double dt = 1e-4) {
  Shape s;
  ProfileSample prev = p.sample(0.0);
  for (double t = dt; t <= p.duration_s() + 2 * dt; t += dt) {
    const ProfileSample cur = p.sample(t);
    s.peak_v = std::max(s.peak_v, std::fabs(cur.velocity_deg_s));
    const double a = (cur.velocity_deg_s - prev.velocity_deg_s) / dt;
    if (std::fabs(cur.velocity_deg_s) > std::fabs(prev.velocity_deg_s)) s.max_accel = std::max(s.max_accel, std::fabs(a));
    else s.max_decel = std::max(s.max_decel, std::fabs(a));
    s.max_jump = std::max(s.max_jump, std::fabs(cur.position_deg - prev.position_deg));
    prev = cur;
  }
  return s;
}

TEST(MotionProfile, TrapezoidReachesMaxSpeedAndRespectsAcceleration) {
  const ProfileLimits lim{180.0, 500.0, 250.0};
  const MotionProfile p = MotionProfile::plan(0.0, 0.0, 360.0, lim);
  const Shape s = measure(p);
  EXPECT_NEAR(s.peak_v, 180.0, 1e-6);
  EXPECT_NEAR(s.max_accel, 500.0, 1.0);
  EXPECT_NEAR(s.max_decel, 250.0, 1.0);
  // duration = D/v + v/(2a) + v/(2d)
  EXPECT_NEAR(p.duration_s(), 360.0 / 180.0 + 180.0 / 1000.0 + 180.0 / 500.0, 1e-9);
  EXPECT_EQ(p.sample(p.duration_s()).position_deg, 360.0);
  EXPECT_EQ(p.sample(p.duration_s()).phase, ProfilePhase::Done);
  EXPECT_EQ(p.sample(0.1).phase, ProfilePhase::Accelerating);
  EXPECT_EQ(p.sample(1.0).phase, ProfilePhase::Traveling);
  EXPECT_EQ(p.sample(p.duration_s() - 0.1).phase, ProfilePhase::Decelerating);
}

TEST(MotionProfile, ShortMoveIsATriangleBelowMaxSpeed) {
  const ProfileLimits lim{360.0, 1000.0, 1000.0};
  const MotionProfile p = MotionProfile::plan(0.0, 0.0, 90.0, lim);
  const Shape s = measure(p);
  EXPECT_NEAR(s.peak_v, std::sqrt(90.0 * 1000.0), 1e-6);  // v² = a·D for a = d
  EXPECT_LT(s.peak_v, 360.0);
  EXPECT_NEAR(p.duration_s(), 2.0 * std::sqrt(90.0 / 1000.0), 1e-9);
  EXPECT_LT(p.duration_s(), 1.2);  // the firmware test suite's 90° in under 1.2 s
}

TEST(MotionProfile, NegativeDirection) {
  const MotionProfile p = MotionProfile::plan(100.0, 0.0, -260.0, ProfileLimits{180.0, 500.0, 500.0});
  EXPECT_NEAR(measure(p).peak_v, 180.0, 1e-6);
  EXPECT_LT(p.sample(0.5).velocity_deg_s, 0.0);
  EXPECT_EQ(p.sample(100.0).position_deg, -260.0);
}

TEST(MotionProfile, TimedMoveLastsExactlyTAndNeverLess) {
  const ProfileLimits lim{360.0, 1000.0, 1000.0};
  for (double t_s : {0.7, 1.0, 2.5, 10.0}) {
    const MotionProfile p = MotionProfile::plan(0.0, 0.0, 90.0, lim, t_s);
    EXPECT_GE(p.duration_s(), t_s) << t_s;
    EXPECT_NEAR(p.duration_s(), t_s, 1e-6) << t_s;
    EXPECT_LT(p.sample(t_s - 1e-3).phase, ProfilePhase::Done) << "finished early for T=" << t_s;
    EXPECT_LE(measure(p).peak_v, 360.0 + 1e-9);
  }
}

TEST(MotionProfile, TimedMoveIsStretchedWhenTheSpeedLimitForbidsIt) {
  const ProfileLimits lim{60.0, 1000.0, 1000.0};
  const MotionProfile fastest = MotionProfile::plan(0.0, 0.0, 180.0, lim);
  const MotionProfile timed = MotionProfile::plan(0.0, 0.0, 180.0, lim, 1.0);  // would need 180 °/s
  EXPECT_GT(fastest.duration_s(), 3.0);
  EXPECT_DOUBLE_EQ(timed.duration_s(), fastest.duration_s());
  EXPECT_NEAR(measure(timed).peak_v, 60.0, 1e-6);
}

TEST(MotionProfile, ReplanMidMoveIsContinuousInPositionAndVelocity) {
  const ProfileLimits lim{180.0, 400.0, 400.0};
  const MotionProfile first = MotionProfile::plan(0.0, 0.0, 360.0, lim);
  const ProfileSample at = first.sample(1.0);  // cruising at +180 °/s
  ASSERT_NEAR(at.velocity_deg_s, 180.0, 1e-6);
  // New target behind: the plan brakes at the deceleration limit, then comes back.
  const MotionProfile second = MotionProfile::plan(at.position_deg, at.velocity_deg_s, 0.0, lim);
  const ProfileSample s0 = second.sample(0.0);
  EXPECT_NEAR(s0.position_deg, at.position_deg, 1e-9);
  EXPECT_NEAR(s0.velocity_deg_s, at.velocity_deg_s, 1e-9);
  const Shape s = measure(second);
  EXPECT_LE(s.max_decel, 400.0 + 1.0);
  EXPECT_LE(s.max_accel, 400.0 + 1.0);
  EXPECT_LT(s.max_jump, 0.1);
  EXPECT_EQ(second.sample(1e6).position_deg, 0.0);
  EXPECT_EQ(second.sample(0.1).phase, ProfilePhase::Decelerating);
}

TEST(MotionProfile, ReplanWhenTooFastToStopOvershootsThenReturns) {
  const ProfileLimits lim{300.0, 1000.0, 100.0};
  // At 300 °/s with 100 °/s² braking it takes 450° to stop; the target is 10° ahead.
  const MotionProfile p = MotionProfile::plan(0.0, 300.0, 10.0, lim);
  double max_pos = 0.0;
  for (double t = 0; t < p.duration_s(); t += 1e-3) max_pos = std::max(max_pos, p.sample(t).position_deg);
  EXPECT_NEAR(max_pos, 450.0, 0.5);
  EXPECT_EQ(p.sample(p.duration_s()).position_deg, 10.0);
}

TEST(MotionProfile, ReplanToASlowerCruiseSlowsDownAtTheDecelerationLimit) {
  const ProfileLimits slow{50.0, 1000.0, 200.0};
  const MotionProfile p = MotionProfile::plan(0.0, 300.0, 1000.0, slow);
  EXPECT_NEAR(p.sample(0.5).velocity_deg_s, 200.0, 1e-6);
  EXPECT_NEAR(p.sample(2.0).velocity_deg_s, 50.0, 1e-6);
  EXPECT_EQ(p.sample(1e6).position_deg, 1000.0);
}

TEST(MotionProfile, DegenerateInputsNeverProduceNaN) {
  const MotionProfile p = MotionProfile::plan(0.0, 0.0, 10.0, ProfileLimits{0.0, -1.0, NAN}, NAN);
  const ProfileSample s = p.sample(0.5);
  EXPECT_TRUE(std::isfinite(s.position_deg));
  const MotionProfile zero = MotionProfile::plan(5.0, 0.0, 5.0, ProfileLimits{});
  EXPECT_EQ(zero.duration_s(), 0.0);
  EXPECT_EQ(zero.sample(0.0).phase, ProfilePhase::Done);
}

TEST(VelocityRamp, RampsAtTheLimitsAndReversesThroughZero) {
  const VelocityRamp up = VelocityRamp::plan(0.0, 90.0, 300.0, 100.0);
  EXPECT_NEAR(up.duration_s(), 0.3, 1e-9);
  EXPECT_NEAR(up.sample(0.15).velocity_deg_s, 45.0, 1e-9);
  EXPECT_EQ(up.sample(0.15).phase, ProfilePhase::Accelerating);
  EXPECT_EQ(up.sample(1.0).phase, ProfilePhase::Traveling);
  EXPECT_NEAR(up.sample(1.0).position_deg, 0.5 * 300.0 * 0.09 + 90.0 * 0.7, 1e-9);

  const VelocityRamp rev = VelocityRamp::plan(90.0, -30.0, 300.0, 100.0);
  EXPECT_NEAR(rev.duration_s(), 0.9 + 0.1, 1e-9);
  EXPECT_EQ(rev.sample(0.5).phase, ProfilePhase::Decelerating);
  EXPECT_EQ(rev.sample(0.95).phase, ProfilePhase::Accelerating);
  EXPECT_NEAR(rev.sample(2.0).velocity_deg_s, -30.0, 1e-9);

  const VelocityRamp stop = VelocityRamp::plan(90.0, 0.0, 300.0, 100.0);
  EXPECT_EQ(stop.sample(0.5).phase, ProfilePhase::Decelerating);
  EXPECT_EQ(stop.sample(1.0).phase, ProfilePhase::Done);
}

}  // namespace
}  // namespace lss::servo
