// Cost of one emulator physics tick (control_step + MujocoPlant::command for every
// servo, then MujocoPlant::step) against a bare mj_step on a copy of the very same
// mjModel/mjData, for 1, 18 and 251 servos. The two are timed in alternating rounds
// in the same process, so machine noise hits both; the median ratio is reported.
// Times are this thread's CPU time (CLOCK_THREAD_CPUTIME_ID): on a shared, loaded
// machine wall time mostly measures the scheduler; CPU time is the cost "on one
// core". The wall-clock figures are printed beside them.
// With --bare-mjcf FILE (a model lss-emu --write-mjcf wrote) it prints only the CPU
// time of a bare mj_step of that file, loaded as it is: the file already holds
// the plant's edits (motor armature, friction, damping of every servo joint), so
// this is the daemon's physics with nothing of lss-emu around it.
// With --worlds N it loads N separate copies of the file (each its own mjModel
// and mjData, as N buses of a daemon are N worlds) and steps them in turn; the
// figure is still per step of one world.
//   lss_bench_physics [--rounds N] [--sizes 1,18,251]
//   lss_bench_physics --bare-mjcf FILE [--steps N] [--worlds N] [--paced [--batch N]]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "emulator/physics/physics.hpp"
#include "emulator/servo/controller.hpp"

namespace {

using lss::physics::MujocoPlant;
using lss::physics::PlantConfig;
using lss::physics::PlantJoint;
using Clock = std::chrono::steady_clock;

/// This thread's CPU time, microseconds.
double cpu_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

PlantConfig bus_of(int n) {
  PlantConfig c;
  static const char* const kModels[] = {"LSS-ST1", "LSS-HS1", "LSS-HT1"};
  for (int i = 0; i < n; ++i) {
    PlantJoint j;
    j.servo_id = static_cast<std::uint8_t>(i);
    j.model = kModels[i % 3];
    j.load.mass_kg = 0.05 * (i % 4);
    j.load.arm_m = 0.08;
    j.load.inertia_kg_m2 = 1e-4 * (i % 5);
    j.load.gravity = i % 2 == 0;
    c.joints.push_back(j);
  }
  return c;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Emulator {
  MujocoPlant plant;
  std::vector<lss::servo::ControllerState> states;
  std::vector<lss::servo::ControllerMotor> motors;
  std::vector<lss::servo::ControlInput> inputs;
  long tick_count = 0;

  explicit Emulator(const PlantConfig& c) : plant(c), states(c.joints.size()), inputs(c.joints.size()) {
    for (std::size_t i = 0; i < c.joints.size(); ++i) {
      const auto& m = plant.servo_model(i);
      motors.push_back({m.r25_ohm, m.ke_v_s_rad, m.duty_limit});
      inputs[i].mode = lss::servo::DriveMode::Position;
      inputs[i].moving = true;
    }
  }

  // One physics tick of the whole bus: a cheap reference (a triangle wave, about
  // the arithmetic of a trapezoid profile), the control law, the plant.
  void tick() {
    const double period_s = 1e-3;
    const long phase = tick_count % 2000;
    const double v = phase < 1000 ? 1.0 : -1.0;
    const double p = phase < 1000 ? 1e-3 * static_cast<double>(phase) : 2.0 - 1e-3 * static_cast<double>(phase);
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      lss::servo::ControlInput& in = inputs[i];
      in.ref_position_rad = p;
      in.ref_velocity_rad_s = v;
      in.target_position_rad = p;
      plant.command(i, lss::servo::control_step(in, plant.reading(i), motors[i], period_s, states[i]));
    }
    plant.step();
    ++tick_count;
  }
};

void run(int n, int rounds) {
  Emulator emu(bus_of(n));
  for (int k = 0; k < 500; ++k) emu.tick();  // warm up, servos moving
  // The bare world: a copy of the plant's model (armature, friction, damping
  // edits included) and of its data (qfrc_applied from the last tick).
  mjModel* m = mj_copyModel(nullptr, &emu.plant.model());
  mjData* d = mj_makeData(m);
  mj_copyData(d, m, &emu.plant.data());

  const int ticks = n >= 100 ? 500 : 3000;
  std::vector<double> emu_us, bare_us, ratio, emu_wall_us, bare_wall_us;
  for (int r = 0; r < rounds; ++r) {
    const auto w0 = Clock::now();
    const double c0 = cpu_now_us();
    for (int k = 0; k < ticks; ++k) emu.tick();
    const double c1 = cpu_now_us();
    const auto w1 = Clock::now();
    for (int k = 0; k < ticks; ++k) mj_step(m, d);
    const double c2 = cpu_now_us();
    const auto w2 = Clock::now();
    const double e = (c1 - c0) / ticks;
    const double b = (c2 - c1) / ticks;
    emu_us.push_back(e);
    bare_us.push_back(b);
    ratio.push_back(e / b);
    emu_wall_us.push_back(std::chrono::duration<double, std::micro>(w1 - w0).count() / ticks);
    bare_wall_us.push_back(std::chrono::duration<double, std::micro>(w2 - w1).count() / ticks);
  }
  const int warnings = emu.plant.warning_count() + lss::physics::data_warning_count(*d);
  mj_deleteData(d);
  mj_deleteModel(m);

  const double e = median(emu_us), b = median(bare_us), q = median(ratio);
  const double headroom = 1000.0 / e;
  std::printf("physics %3d servos: tick %8.2f us  bare mj_step %8.2f us  ratio %.3f  headroom %6.1fx"
              "  [wall: %.2f / %.2f us]", n, e, b, q, headroom, median(emu_wall_us), median(bare_wall_us));
  if (n == 251) std::printf("  (targets: ratio <= 1.15, headroom >= 4x)");
  if (warnings != 0) std::printf("  MUJOCO WARNINGS: %d", warnings);
  std::printf("\n");
  std::fflush(stdout);
}

// Bare mj_step of a written bus model, the servos at rest (as an idle daemon's).
// paced: one step per millisecond of wall time, sleeping between (as the daemon's physics thread,
// whose caches go cold between steps); else back to back (caches hot).
int run_bare_file(const std::string& path, int steps, int worlds, bool paced, int batch) {
  // Nothing is added: a file --write-mjcf wrote already holds the plant's edits.
  std::vector<lss::physics::ModelPtr> models;
  std::vector<mjData*> data;
  for (int w = 0; w < worlds; ++w) {
    models.push_back(lss::physics::load_mjcf_file(path));
    data.push_back(mj_makeData(models.back().get()));
    mj_forward(models.back().get(), data.back());
    for (int k = 0; k < 400; ++k) mj_step(models.back().get(), data.back());
  }
  const double c0 = cpu_now_us();
  auto next = Clock::now();
  for (int k = 0; k < steps; ++k) {
    for (int w = 0; w < worlds; ++w) mj_step(models[static_cast<std::size_t>(w)].get(), data[static_cast<std::size_t>(w)]);
    if (paced && (k + 1) % batch == 0) std::this_thread::sleep_until(next += std::chrono::milliseconds(batch));
  }
  const double us = (cpu_now_us() - c0) / steps / worlds;
  for (mjData* d : data) mj_deleteData(d);
  std::printf("bare mj_step %.3f us per step (%d joints, %d steps%s%s, thread CPU)\n", us, models[0]->njnt, steps,
              worlds == 1 ? "" : (" of each of " + std::to_string(worlds) + " worlds in turn").c_str(),
              !paced ? "" : batch == 1 ? ", one per ms" : ", a batch of them every few ms");
  return lss::physics::mujoco_warning_count() == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  int rounds = 21;
  std::vector<int> sizes = {1, 18, 251};
  std::string bare_mjcf;
  int steps = 2000;
  bool paced = false;
  int batch = 1;
  int worlds = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--rounds") == 0 && i + 1 < argc) {
      rounds = std::max(1, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--sizes") == 0 && i + 1 < argc) {
      sizes.clear();
      std::string list = argv[++i];
      for (std::size_t pos = 0; pos < list.size();) {
        const std::size_t comma = list.find(',', pos);
        const int n = std::atoi(list.substr(pos, comma - pos).c_str());
        if (n >= 1 && n <= 254) sizes.push_back(n);
        pos = comma == std::string::npos ? list.size() : comma + 1;
      }
    } else if (std::strcmp(argv[i], "--bare-mjcf") == 0 && i + 1 < argc) {
      bare_mjcf = argv[++i];
    } else if (std::strcmp(argv[i], "--paced") == 0) {
      paced = true;
    } else if (std::strcmp(argv[i], "--batch") == 0 && i + 1 < argc) {
      batch = std::max(1, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--steps") == 0 && i + 1 < argc) {
      steps = std::max(1, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--worlds") == 0 && i + 1 < argc) {
      worlds = std::clamp(std::atoi(argv[++i]), 1, 64);
    } else {
      std::fprintf(stderr, "usage: %s [--rounds N] [--sizes 1,18,251] | --bare-mjcf FILE [--steps N] [--worlds N] "
                           "[--paced [--batch N]]\n",
                   argv[0]);
      return 2;
    }
  }
  lss::physics::install_mujoco_warning_handler();
  if (!bare_mjcf.empty()) return run_bare_file(bare_mjcf, steps, worlds, paced, batch);
  for (const int n : sizes) run(n, rounds);
  return lss::physics::mujoco_warning_count() == 0 ? 0 : 1;
}
