// The plant's per-joint edits and the marker of a model that already holds
// them (see plant_edits.hpp).
#include "emulator/physics/plant_edits.hpp"

#include <sstream>

namespace lss::physics {

JointEdit edited_joint(const JointEdit& base, const ServoModel& model) {
  return {.armature_kg_m2 = base.armature_kg_m2 + model.armature_kg_m2,
          .damping_nm_s_rad = base.damping_nm_s_rad + model.viscous_friction_nm_s_rad,
          .frictionloss_nm = base.frictionloss_nm + model.coulomb_friction_nm};
}

std::map<std::string, std::string> marked_joints(const mjModel& m) {
  std::map<std::string, std::string> out;
  const int id = mj_name2id(&m, mjOBJ_TEXT, kEditsMarker);
  if (id < 0) return out;
  std::istringstream in(std::string(m.text_data + m.text_adr[id]));
  std::string pair;
  while (in >> pair) {
    const std::size_t eq = pair.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == pair.size() || !out.emplace(pair.substr(0, eq), pair.substr(eq + 1)).second) {
      throw PhysicsConfigError(std::string("MJCF custom text \"") + kEditsMarker + "\": \"" + pair +
                               "\" is not one joint=model pair of its own");
    }
  }
  return out;
}

std::string edits_marker_data(const std::vector<std::pair<std::string, std::string>>& joints) {
  std::string out;
  for (const auto& [joint, model] : joints) {
    for (const std::string* s : {&joint, &model}) {
      if (s->empty() || s->find_first_of(" =\"\t\n") != std::string::npos) {
        throw PhysicsConfigError("cannot mark joint \"" + joint + "\" (servo model \"" + model +
                                 "\") as edited: a name with a space, '=' or '\"' cannot be listed");
      }
    }
    if (!out.empty()) out += ' ';
    out += joint + '=' + model;
  }
  return out;
}

std::string with_edits_marker(const std::string& xml, const std::string& data) {
  const std::string name_attr = std::string("name=\"") + kEditsMarker + "\"";
  const std::size_t at = xml.find(name_attr);
  if (at != std::string::npos) {
    const std::size_t open = xml.find("data=\"", at);
    const std::size_t close = open == std::string::npos ? open : xml.find('"', open + 6);
    if (close == std::string::npos) throw PhysicsConfigError("the written MJCF's edit marker has no data");
    return xml.substr(0, open + 6) + data + xml.substr(close);
  }
  if (data.empty()) return xml;  // nothing to mark (MuJoCo refuses an empty text)
  const std::size_t end = xml.rfind("</mujoco>");
  if (end == std::string::npos) throw PhysicsConfigError("the written MJCF has no </mujoco>");
  return xml.substr(0, end) + "  <custom>\n    <text name=\"" + kEditsMarker + "\" data=\"" + data +
         "\"/>\n  </custom>\n" + xml.substr(end);
}

}  // namespace lss::physics
