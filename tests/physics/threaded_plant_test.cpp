// ThreadedPlant: step() returns while the inner step runs on the worker, every
// other call waits for it, an exception from the step reaches the caller, and
// a plant (and a whole bus) behind it gives bit-identical results to the plant
// called directly. No sleeping: the blocking fake is released by the test.
#include "emulator/physics/threaded_plant.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tests/physics/test_support.hpp"

namespace lss::physics {
namespace {

/// A plant whose step waits for the test's go-ahead (bounded, so a bug fails instead of hanging).
class GatedPlant final : public Plant {
 public:
  std::size_t joint_count() const override { return 1; }
  TimeUs period_us() const override { return 1000; }
  void command(std::size_t, const DriveCommand& cmd) override {
    calls.push_back("command");
    last_duty_ = cmd.duty;
  }
  void step() override {
    calls.push_back("step");
    in_step = true;
    if (gated) {
      entered.set_value();
      gate.wait_for(std::chrono::seconds(10));
    }
    if (throw_next) {
      throw_next = false;
      in_step = false;
      throw std::runtime_error("step failed");
    }
    reading_.position_rad += last_duty_;
    ++steps_done;
    in_step = false;
  }
  const JointReading& reading(std::size_t) const override {
    if (in_step) read_during_step = true;
    return reading_;
  }
  void set_powered(std::size_t, bool) override { calls.push_back("set_powered"); }
  void set_supply_mv(std::int32_t) override { calls.push_back("set_supply_mv"); }
  void set_ambient_dc(std::int32_t) override { calls.push_back("set_ambient_dc"); }
  void set_external_torque_mnm(std::size_t, double) override { calls.push_back("set_external_torque_mnm"); }
  void set_blocked(std::size_t, bool) override { calls.push_back("set_blocked"); }
  void set_extra_heat_w(std::size_t, double) override { calls.push_back("set_extra_heat_w"); }

  bool gated = false;
  bool throw_next = false;
  std::promise<void> entered;
  std::shared_future<void> gate;
  std::atomic<int> steps_done{0};
  std::atomic<bool> in_step{false};
  mutable std::atomic<bool> read_during_step{false};
  std::vector<std::string> calls;

 private:
  double last_duty_ = 0.0;
  JointReading reading_;
};

/// A ThreadedPlant whose first step (at `duty`) is held at the gate on the worker.
struct HeldStep {
  explicit HeldStep(double duty) {
    auto inner = std::make_unique<GatedPlant>();
    g = inner.get();
    g->gate = release.get_future().share();
    g->gated = true;
    entered = g->entered.get_future();
    plant = std::make_unique<ThreadedPlant>(std::move(inner));
    plant->command(0, DriveCommand{.bridge_enabled = true, .duty = duty});
    plant->step();  // returns although the inner step is held at the gate
  }
  /// Calls `f` on another thread, checks that it has not returned while the
  /// step is held, opens the gate and returns what `f` returned.
  template <class F>
  auto call_and_release(F f) {
    std::atomic<bool> called{false};
    auto result = std::async(std::launch::async, [&] {
      called = true;
      return f();
    });
    while (!called) std::this_thread::yield();
    for (int i = 0; i < 1000; ++i) std::this_thread::yield();  // let it reach the plant if it would
    EXPECT_EQ(result.wait_for(std::chrono::milliseconds(0)), std::future_status::timeout)
        << "returned during the held step";
    release.set_value();
    EXPECT_EQ(result.wait_for(std::chrono::seconds(10)), std::future_status::ready);
    return result.get();
  }
  GatedPlant* g = nullptr;
  std::promise<void> release;
  std::future<void> entered;
  std::unique_ptr<ThreadedPlant> plant;
};

TEST(ThreadedPlant, StepReturnsWhileTheInnerStepRunsAndReadingWaitsForIt) {
  HeldStep h(0.25);
  ASSERT_EQ(h.entered.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  EXPECT_EQ(h.g->steps_done.load(), 0) << "step() waited for the inner step";
  // reading() must wait: called on another thread while the gate is closed.
  EXPECT_DOUBLE_EQ(h.call_and_release([&] { return h.plant->reading(0).position_rad; }), 0.25);
  EXPECT_FALSE(h.g->read_during_step.load()) << "reading() reached the plant during its step";
  EXPECT_EQ(h.g->steps_done.load(), 1);
  EXPECT_EQ(h.plant->steps_started(), 1u);
}

TEST(ThreadedPlant, SettledWaitsForTheStepInFlightAndIsTheWrappedPlant) {
  HeldStep h(0.5);
  ASSERT_EQ(h.entered.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  Plant* direct = h.call_and_release([&] { return &h.plant->settled(); });
  EXPECT_EQ(direct, static_cast<Plant*>(h.g)) << "settled() is not the wrapped plant";
  EXPECT_EQ(h.g->steps_done.load(), 1);
  EXPECT_DOUBLE_EQ(direct->reading(0).position_rad, 0.5);

  MujocoPlant plain(test::single_servo("LSS-ST1"));  // a plant that wraps nothing is its own settled plant
  EXPECT_EQ(&plain.settled(), static_cast<Plant*>(&plain));
}

TEST(ThreadedPlant, CallsReachThePlantInTheOrderMade) {
  auto inner = std::make_unique<GatedPlant>();
  GatedPlant* g = inner.get();
  ThreadedPlant plant(std::move(inner));
  plant.set_supply_mv(11000);
  plant.step();
  plant.set_powered(0, true);
  plant.step();
  plant.set_blocked(0, true);
  plant.set_external_torque_mnm(0, 5.0);
  plant.step();
  plant.set_extra_heat_w(0, 1.0);
  plant.set_ambient_dc(300);
  plant.command(0, {});
  plant.wait_idle();
  EXPECT_EQ(g->calls, (std::vector<std::string>{"set_supply_mv", "step", "set_powered", "step", "set_blocked",
                                                "set_external_torque_mnm", "step", "set_extra_heat_w",
                                                "set_ambient_dc", "command"}));
  EXPECT_EQ(plant.joint_count(), 1u);
  EXPECT_EQ(plant.period_us(), 1000);
}

TEST(ThreadedPlant, AnExceptionFromTheStepReachesTheNextCallOnce) {
  auto inner = std::make_unique<GatedPlant>();
  GatedPlant* g = inner.get();
  g->throw_next = true;
  ThreadedPlant plant(std::move(inner));
  plant.step();
  EXPECT_THROW(plant.reading(0), std::runtime_error);
  EXPECT_NO_THROW(plant.reading(0));
  plant.step();
  EXPECT_NO_THROW(plant.wait_idle());
  EXPECT_EQ(g->steps_done.load(), 1);
}

TEST(ThreadedPlant, RefusesNoPlantAndStopsWithAStepInFlight) {
  EXPECT_THROW(ThreadedPlant(nullptr), std::invalid_argument);
  auto inner = std::make_unique<GatedPlant>();
  {
    ThreadedPlant plant(std::move(inner));
    for (int i = 0; i < 100; ++i) plant.step();
  }  // the destructor waits for the last step and joins the worker
  SUCCEED();
}

/// Six generated servos with loads, stepped with changing commands, faults and environment.
PlantConfig six_servos() {
  PlantConfig c;
  c.supply_mv = 11100;
  for (std::uint8_t id = 0; id < 6; ++id) {
    PlantJoint j;
    j.servo_id = id;
    j.model = id % 2 ? "LSS-HS1" : "LSS-ST1";
    j.load = {.mass_kg = 0.05 * id, .arm_m = 0.05, .friction_nm = 0.01, .gravity = id % 3 != 0};
    c.joints.push_back(j);
  }
  return c;
}

void drive(Plant& p, int step) {
  for (std::size_t j = 0; j < p.joint_count(); ++j) {
    const JointReading& r = p.reading(j);
    const double duty = std::sin(0.01 * step + static_cast<double>(j)) - 0.2 * r.velocity_rad_s;
    p.command(j, DriveCommand{.bridge_enabled = step % 700 < 600, .duty = duty});
  }
  if (step == 300) p.set_blocked(2, true);
  if (step == 500) p.set_supply_mv(6000);
  if (step == 800) p.set_external_torque_mnm(4, 200.0);
  if (step == 900) p.set_powered(1, false);
  if (step == 1200) p.set_extra_heat_w(3, 4.0);
  if (step == 1300) p.set_ambient_dc(450);
  p.step();
}

TEST(ThreadedPlant, InlineStepsRunOnTheCallersThreadAtOnce) {
  auto inner = std::make_unique<GatedPlant>();
  GatedPlant* g = inner.get();
  ThreadedPlant plant(std::move(inner));
  plant.set_inline(true);
  plant.command(0, DriveCommand{.duty = 0.5});
  plant.step();
  EXPECT_EQ(g->steps_done.load(), 1) << "done when step() returns";
  EXPECT_EQ(plant.reading(0).position_rad, 0.5);
  plant.set_inline(false);
  plant.step();
  plant.wait_idle();
  EXPECT_EQ(g->steps_done.load(), 2);
  EXPECT_EQ(plant.steps_started(), 2u);
}

TEST(ThreadedPlant, AMujocoPlantBehindItGivesBitIdenticalReadings) {
  test::WarningGuard guard;
  MujocoPlant direct(six_servos());
  ThreadedPlant threaded(std::make_unique<MujocoPlant>(six_servos()));
  double peak_speed = 0.0;
  for (int step = 0; step < 2000; ++step) {
    threaded.set_inline(step % 250 >= 125);  // steps move between the worker and the caller, as in the daemon
    peak_speed = std::max(peak_speed, std::abs(direct.reading(0).velocity_rad_s));
    drive(direct, step);
    drive(threaded, step);
    if (step % 97 != 0) continue;
    for (std::size_t j = 0; j < 6; ++j) {
      const JointReading& a = direct.reading(j);
      const JointReading& b = threaded.reading(j);
      ASSERT_EQ(a.position_rad, b.position_rad) << "joint " << j << " step " << step;
      ASSERT_EQ(a.velocity_rad_s, b.velocity_rad_s);
      ASSERT_EQ(a.motor_current_a, b.motor_current_a);
      ASSERT_EQ(a.supply_current_a, b.supply_current_a);
      ASSERT_EQ(a.bus_voltage_v, b.bus_voltage_v);
      ASSERT_EQ(a.winding_temp_c, b.winding_temp_c);
      ASSERT_EQ(a.case_temp_c, b.case_temp_c);
    }
  }
  // The run went somewhere: joints moved and heated.
  EXPECT_GT(peak_speed, 1.0);
  EXPECT_GT(direct.reading(3).case_temp_c, 25.05);
  EXPECT_EQ(threaded.steps_started(), 2000u);
}

}  // namespace
}  // namespace lss::physics
