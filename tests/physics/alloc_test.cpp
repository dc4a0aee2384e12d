// The hot path allocates nothing: control_step + MujocoPlant::command/step for a
// bus of servos, counted by replacing the global operator new in this test binary.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "tests/physics/test_support.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

// Out of line: g++ 12 warns (-Wmismatched-new-delete) when free() is called inline
// from a replaced operator delete.
[[gnu::noinline]] void release(void* p) noexcept { std::free(p); }
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t) noexcept { release(p); }

namespace lss::physics {
namespace {

TEST(HotPath, StepAndControlLawAllocateNothing) {
  test::WarningGuard guard;
  PlantConfig c;
  for (int id = 0; id < 18; ++id) {
    PlantJoint j;
    j.servo_id = static_cast<std::uint8_t>(id);
    j.load.mass_kg = 0.05 * (id % 3);
    j.load.arm_m = 0.1;
    c.joints.push_back(j);
  }
  MujocoPlant plant(c);
  plant.set_blocked(3, true);
  plant.set_external_torque_mnm(4, 50.0);
  plant.set_powered(5, false);
  std::vector<servo::ControllerState> states(c.joints.size());
  const servo::ControllerMotor motor = test::motor_of(plant.servo_model(0));
  servo::ControlInput in;
  in.mode = servo::DriveMode::Position;
  in.moving = true;
  in.current_limit_a = 2.0;
  // The counter counts (the test could fail).
  g_allocations = 0;
  g_counting = true;
  delete new std::vector<double>(4);
  g_counting = false;
  ASSERT_EQ(g_allocations.load(), 2);

  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 2000; ++k) {
    in.ref_position_rad = 1e-3 * k;
    in.ref_velocity_rad_s = 1.0;
    for (std::size_t i = 0; i < plant.joint_count(); ++i) {
      plant.command(i, servo::control_step(in, plant.reading(i), motor, 1e-3, states[i]));
    }
    plant.step();
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(plant.reading(0).position_rad, 1.0) << "the servos did move";
}

}  // namespace
}  // namespace lss::physics
