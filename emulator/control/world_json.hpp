// GET /v1/world and /v1/world/poses as JSON (docs/control-api.md "World"):
// a bus's bodies and geoms and every body's pose, lengths in metres and
// quaternions w x y z, rounded to 1e-6 (a micrometre) to keep streams small.
#pragma once

#include "emulator/control/json.hpp"
#include "emulator/control/target.hpp"

namespace lss::control {

/// {"t_us","poses":[[x,y,z,qw,qx,qy,qz],...]}, one per body id.
Json to_json(const physics::BodyPoses& poses);

/// The whole world of `bus` at `now_us`: {"physics":"mujoco"|"kinematic","t_us",
/// "bodies":[{id,name,parent,pos,quat}],"geoms":[{id,name,body,type,size,rgba,pos,quat}]}.
Json world_json(const ControlTarget& bus, TimeUs now_us);

/// GET /v1/world/poses of `bus` (kinematic: no poses, t_us = now_us).
Json poses_json(const ControlTarget& bus, TimeUs now_us);

}  // namespace lss::control
