// --write-mjcf: the model a plant simulates, as MJCF (see physics.hpp).
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <stdexcept>

#include "emulator/physics/physics.hpp"
#include "emulator/physics/plant_edits.hpp"

namespace lss::physics {
namespace {

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (out) out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write the file (" + std::string(std::strerror(errno)) + ")");
}

}  // namespace

void write_simulated_mjcf(const PlantConfig& config, const std::string& path, const ServoModelTable& table) {
  if (config.mjcf_text.empty() && config.mjcf_path.empty()) {
    write_text(path, generate_bus_mjcf(config.joints, table, config.period_us));
    return;
  }
  // The plant loads the user's model (the last XML MuJoCo parsed) and edits its
  // servo joints; MuJoCo's writer copies the edited values back into that XML.
  const MujocoPlant plant(config, table);
  char error[1024] = {0};
  if (mj_saveLastXML(path.c_str(), &plant.model(), error, sizeof error) == 0) {
    throw std::runtime_error(error[0] != '\0' ? std::string(error) : "cannot write the file (" + std::string(std::strerror(errno)) + ")");
  }
  std::ifstream in(path, std::ios::binary);
  const std::string written{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (!in && !in.eof()) throw std::runtime_error("cannot read back the written file");
  // Joints an earlier write marked stay marked (their values hold edits), bound or not.
  std::map<std::string, std::string> marks = marked_joints(plant.model());
  for (std::size_t i = 0; i < plant.joint_count(); ++i) marks[plant.joint_name(i)] = plant.servo_model(i).name;
  write_text(path, with_edits_marker(written, edits_marker_data({marks.begin(), marks.end()})));
}

}  // namespace lss::physics
