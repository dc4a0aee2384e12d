// What the MuJoCo plant adds to each servo joint of a model — the motor's
// reflected armature, the gearbox's viscous damping and its Coulomb friction —
// and the marker that tells a plant a model already holds those edits, so a
// file written by --write-mjcf is the model as simulated and is not edited a
// second time when it is loaded again (docs/daemon.md "--write-mjcf").
//
// The marker is an MJCF custom text element named kEditsMarker whose data lists
// "joint=model" pairs separated by spaces: each named joint already holds the
// edits of that servo model. A plant takes such a joint's values as they are
// (and refuses a servo of another model on it); any joint not listed gets the
// edits added to its own values, as a user's robot always has.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "emulator/physics/servo_model.hpp"

namespace lss::physics {

/// A servo joint's MuJoCo properties once the plant's edits are in.
struct JointEdit {
  double armature_kg_m2 = 0.0;       ///< the MJCF's armature + the motor's reflected inertia
  double damping_nm_s_rad = 0.0;     ///< the MJCF's damping + the gearbox's viscous friction (Kv)
  double frictionloss_nm = 0.0;      ///< the MJCF's frictionloss + the servo's Coulomb friction
};

/// The joint values the plant simulates for a joint whose MJCF gives `base`,
/// driven by a servo of `model`. (The back-EMF damping of a driven motor is
/// added per step on top of damping_nm_s_rad; it is not part of the model.)
JointEdit edited_joint(const JointEdit& base, const ServoModel& model);

/// Name of the MJCF custom text element that marks joints already edited.
inline constexpr char kEditsMarker[] = "lss-emu:plant-edits";

/// The marker of `m`: joint name -> servo model name (empty: no marker).
/// Throws PhysicsConfigError on a malformed marker.
std::map<std::string, std::string> marked_joints(const mjModel& m);

/// The marker's data for these (joint name, model name) pairs. Throws
/// PhysicsConfigError for a name holding a space, '=' or '"'.
std::string edits_marker_data(const std::vector<std::pair<std::string, std::string>>& joints);

/// MJCF text `xml` (as MuJoCo writes it) with the marker set to `data`: an
/// existing marker's data is replaced, else a <custom> section is added (none
/// for empty data).
std::string with_edits_marker(const std::string& xml, const std::string& data);

}  // namespace lss::physics
