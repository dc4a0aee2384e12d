// Motion-profile generator (see motion_profile.hpp): segment planning for
// trapezoid/triangle moves from any initial state, T stretching, wheel ramps.
#include "emulator/servo/motion_profile.hpp"

#include <algorithm>
#include <cmath>

namespace lss::servo {
namespace {

constexpr double kMinRate = 1e-3;        // deg/s or deg/s² floor for degenerate limits
constexpr double kPositionEps_deg = 1e-9;
constexpr double kSpeedEps_deg_s = 1e-9;

double sane(double x) { return (std::isfinite(x) && x > kMinRate) ? x : kMinRate; }
double finite_or_zero(double x) { return std::isfinite(x) ? x : 0.0; }

ProfilePhase phase_of(double v_deg_s, double accel_deg_s2) {
  if (accel_deg_s2 == 0.0) return ProfilePhase::Traveling;
  // speed magnitude rising when acceleration and velocity share a sign (or v is 0)
  if (v_deg_s == 0.0 || (v_deg_s > 0) == (accel_deg_s2 > 0)) return ProfilePhase::Accelerating;
  return ProfilePhase::Decelerating;
}

}  // namespace

void MotionProfile::push(double duration_s, double accel_deg_s2) {
  if (!(duration_s > 0.0) || count_ >= kMaxSegments) return;
  Segment s;
  s.t0_s = duration_s_;
  s.duration_s = duration_s;
  s.p0_deg = end_p_deg_;
  s.v0_deg_s = end_v_deg_s_;
  s.accel_deg_s2 = accel_deg_s2;
  segments_[count_++] = s;
  end_p_deg_ += end_v_deg_s_ * duration_s + 0.5 * accel_deg_s2 * duration_s * duration_s;
  end_v_deg_s_ += accel_deg_s2 * duration_s;
  duration_s_ += duration_s;
}

void MotionProfile::build(double p, double v, double target, double vc, double a, double d, int depth) {
  const double delta = target - p;
  if (std::fabs(delta) <= kPositionEps_deg && std::fabs(v) <= kSpeedEps_deg_s) return;
  if (depth > 3) return;  // cannot happen with sane inputs; the final clamp lands on target
  const double dir = delta > 0 ? 1.0 : (delta < 0 ? -1.0 : (v > 0 ? -1.0 : 1.0));
  const double dist = std::fabs(delta);
  const double w = dir * v;  // speed towards the target (negative: moving away)

  if (w < 0) {  // moving away: brake to rest first, then plan again
    push(-w / d, dir * d);
    build(end_p_deg_, 0.0, target, vc, a, d, depth + 1);
    return;
  }
  const double stop_dist = w * w / (2.0 * d);
  if (stop_dist > dist + kPositionEps_deg) {  // cannot stop in time: overshoot, then come back
    push(w / d, -dir * d);
    end_v_deg_s_ = 0.0;
    build(end_p_deg_, 0.0, target, vc, a, d, depth + 1);
    return;
  }
  if (w > vc) {  // faster than the new cruise speed: slow to it, cruise, stop
    const double t1 = (w - vc) / d;
    const double d1 = (w * w - vc * vc) / (2.0 * d);
    const double d3 = vc * vc / (2.0 * d);
    const double cruise = std::max(0.0, dist - d1 - d3);
    push(t1, -dir * d);
    push(cruise / vc, 0.0);
    push(vc / d, -dir * d);
    return;
  }
  const double vp = std::sqrt((2.0 * a * d * dist + d * w * w) / (a + d));
  if (vp <= vc) {  // triangle
    push((vp - w) / a, dir * a);
    push(vp / d, -dir * d);
  } else {  // trapezoid
    const double d1 = (vc * vc - w * w) / (2.0 * a);
    const double d3 = vc * vc / (2.0 * d);
    push((vc - w) / a, dir * a);
    push(std::max(0.0, dist - d1 - d3) / vc, 0.0);
    push(vc / d, -dir * d);
  }
}

MotionProfile MotionProfile::plan(double start_deg, double start_velocity_deg_s, double target_deg,
                                  const ProfileLimits& limits, double min_duration_s) {
  const double p0 = finite_or_zero(start_deg);
  const double v0 = finite_or_zero(start_velocity_deg_s);
  const double p1 = finite_or_zero(target_deg);
  const double a = sane(limits.accel_deg_s2);
  const double d = sane(limits.decel_deg_s2);
  const double vmax = sane(limits.max_speed_deg_s);

  auto make = [&](double vc) {
    MotionProfile m;
    m.start_deg_ = p0;
    m.start_velocity_deg_s_ = v0;
    m.target_deg_ = p1;
    m.end_p_deg_ = p0;
    m.end_v_deg_s_ = v0;
    m.cruise_speed_deg_s_ = vc;
    m.build(p0, v0, p1, vc, a, d, 0);
    return m;
  };

  MotionProfile fastest = make(vmax);
  const double want_s = finite_or_zero(min_duration_s);
  if (want_s <= 0.0 || fastest.duration_s_ >= want_s || std::fabs(p1 - p0) <= kPositionEps_deg) return fastest;

  // Lower the cruise speed until the move lasts at least want_s. Duration falls
  // as the cruise speed rises; keep `lo` on the "long enough" side.
  double lo = kMinRate, hi = vmax;
  MotionProfile best = make(lo);
  if (best.duration_s_ < want_s) return best;  // even the slowest cruise is too fast (tiny move)
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    MotionProfile m = make(mid);
    if (m.duration_s_ >= want_s) {
      lo = mid;
      best = m;
    } else {
      hi = mid;
    }
  }
  return best;
}

ProfileSample MotionProfile::sample(double t_s) const {
  ProfileSample out;
  if (!(t_s < duration_s_) || count_ == 0) {  // also catches NaN
    out.position_deg = target_deg_;
    out.velocity_deg_s = 0.0;
    out.phase = ProfilePhase::Done;
    return out;
  }
  if (t_s < 0.0) t_s = 0.0;
  std::size_t i = 0;
  while (i + 1 < count_ && t_s >= segments_[i].t0_s + segments_[i].duration_s) ++i;
  const Segment& s = segments_[i];
  const double dt = std::clamp(t_s - s.t0_s, 0.0, s.duration_s);
  out.position_deg = s.p0_deg + s.v0_deg_s * dt + 0.5 * s.accel_deg_s2 * dt * dt;
  out.velocity_deg_s = s.v0_deg_s + s.accel_deg_s2 * dt;
  out.phase = phase_of(s.v0_deg_s + s.accel_deg_s2 * dt * 0.5, s.accel_deg_s2);
  return out;
}

double MotionProfile::peak_speed_deg_s() const {
  double peak = std::fabs(start_velocity_deg_s_);
  for (std::size_t i = 0; i < count_; ++i) {
    const Segment& s = segments_[i];
    peak = std::max(peak, std::fabs(s.v0_deg_s));
    peak = std::max(peak, std::fabs(s.v0_deg_s + s.accel_deg_s2 * s.duration_s));
  }
  return peak;
}

VelocityRamp VelocityRamp::plan(double start_velocity_deg_s, double target_velocity_deg_s, double accel_deg_s2,
                                double decel_deg_s2) {
  VelocityRamp r;
  r.v0_ = finite_or_zero(start_velocity_deg_s);
  r.v1_ = finite_or_zero(target_velocity_deg_s);
  const double a = sane(accel_deg_s2);
  const double d = sane(decel_deg_s2);
  const bool crosses_zero = (r.v0_ > 0 && r.v1_ < 0) || (r.v0_ < 0 && r.v1_ > 0);
  if (crosses_zero) {
    r.v_split_ = 0.0;
    r.rate1_ = r.v0_ > 0 ? -d : d;
    r.t_split_s_ = std::fabs(r.v0_) / d;
    r.rate2_ = r.v1_ > 0 ? a : -a;
    r.t_end_s_ = r.t_split_s_ + std::fabs(r.v1_) / a;
  } else {
    const bool rising = std::fabs(r.v1_) > std::fabs(r.v0_);
    const double rate = rising ? a : d;
    r.rate1_ = r.v1_ > r.v0_ ? rate : -rate;
    r.t_split_s_ = std::fabs(r.v1_ - r.v0_) / rate;
    r.v_split_ = r.v1_;
    r.rate2_ = 0.0;
    r.t_end_s_ = r.t_split_s_;
  }
  return r;
}

double VelocityRamp::duration_s() const { return t_end_s_; }

ProfileSample VelocityRamp::sample(double t_s) const {
  ProfileSample out;
  if (!std::isfinite(t_s) || t_s < 0.0) t_s = 0.0;
  auto piece = [](double v, double rate, double dt, ProfileSample& o) {
    o.position_deg += v * dt + 0.5 * rate * dt * dt;
    o.velocity_deg_s = v + rate * dt;
  };
  const double t1 = std::min(t_s, t_split_s_);
  piece(v0_, rate1_, t1, out);
  if (t_s <= t_split_s_ && t_split_s_ > 0.0 && t_s < t_end_s_) {
    out.phase = phase_of(v0_ + rate1_ * t1 * 0.5, rate1_);
    return out;
  }
  const double t2 = std::min(t_s, t_end_s_) - t_split_s_;
  if (t2 > 0.0) piece(v_split_, rate2_, t2, out);
  if (t_s < t_end_s_) {
    out.phase = phase_of(out.velocity_deg_s, rate2_);
    return out;
  }
  out.velocity_deg_s = v1_;
  out.position_deg += v1_ * (t_s - t_end_s_);
  out.phase = v1_ == 0.0 ? ProfilePhase::Done : ProfilePhase::Traveling;
  return out;
}

}  // namespace lss::servo
