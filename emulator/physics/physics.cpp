// MujocoPlant: the motor, supply and thermal model of every servo around one
// mj_step per period, the generated bus MJCF and the one joint binding.
// The hot path (step) allocates nothing and touches a few numbers per servo.
#include "emulator/physics/physics.hpp"
#include "emulator/physics/plant_edits.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

namespace lss::physics {
namespace {

/// Joint damping that turns a blocked joint into a true stall: 1.8 N·m of stall
/// torque moves it by 1.8e-6 rad/s. MuJoCo's Euler step treats damping
/// implicitly, so this stays stable at any period.
constexpr double kLockDamping_nm_s_rad = 1e6;
/// R(T) never drops below this fraction of R25 (an absurdly cold ambient).
constexpr double kMinResistanceFraction = 0.2;

std::string default_joint_name(std::uint8_t id) { return "lss_" + std::to_string(static_cast<int>(id)); }

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

/// The shortest text that reads back as the very same double (the plant's edits).
std::string exact(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

// ---------------------------------------------------------------- generated MJCF

std::string generate_bus_mjcf(const std::vector<PlantJoint>& joints, const ServoModelTable& table, TimeUs period_us) {
  std::ostringstream x;
  const BusPhysics& bus = table.bus();
  const std::size_t n = joints.size();
  std::vector<std::pair<std::string, std::string>> marked;
  x << "<mujoco model=\"lss-bus\">\n"
    << "  <compiler angle=\"radian\" autolimits=\"true\"/>\n"
    << "  <option timestep=\"" << fmt(static_cast<double>(period_us) * 1e-6)
    << "\" integrator=\"Euler\" gravity=\"0 0 -9.81\">\n"
    << "    <flag contact=\"disable\"/>\n"
    << "  </option>\n"
    << "  <size njmax=\"" << 2 * n + 16 << "\" nconmax=\"4\"/>\n"
    << "  <default><geom contype=\"0\" conaffinity=\"0\"/></default>\n"
    << "  <worldbody>\n";
  for (std::size_t i = 0; i < n; ++i) {
    const PlantJoint& j = joints[i];
    const HornLoad& load = j.load;
    const std::string id = std::to_string(static_cast<int>(j.servo_id));
    const std::string name = j.joint_name.empty() ? default_joint_name(j.servo_id) : j.joint_name;
    const ServoModel& model = table.get(j.model);
    const JointEdit edit = edited_joint({.frictionloss_nm = std::max(load.friction_nm, 0.0)}, model);
    marked.emplace_back(name, model.name);
    const double ih = bus.horn_inertia_kg_m2;
    const double e = std::max(load.inertia_kg_m2, 0.0);
    // A disc's inertia about its axis is twice that about a diameter: keeps the triangle inequality.
    const std::string diag = load.gravity ? fmt(ih + e / 2) + " " + fmt(ih + e) + " " + fmt(ih + e / 2)
                                          : fmt(ih + e / 2) + " " + fmt(ih + e / 2) + " " + fmt(ih + e);
    x << "    <body name=\"servo_" << id << "\" pos=\"" << fmt(0.1 * static_cast<double>(i % 16)) << ' '
      << fmt(0.1 * static_cast<double>(i / 16)) << " 0.2\">\n"
      << "      <joint name=\"" << name << "\" type=\"hinge\" axis=\"" << (load.gravity ? "0 1 0" : "0 0 1")
      << "\" armature=\"" << exact(edit.armature_kg_m2) << "\" damping=\"" << exact(edit.damping_nm_s_rad)
      << "\" frictionloss=\"" << exact(edit.frictionloss_nm) << "\"/>\n"
      << "      <inertial pos=\"0 0 0\" mass=\"" << fmt(bus.horn_mass_kg) << "\" diaginertia=\"" << diag << "\"/>\n"
      << "      <geom name=\"horn_" << id << "\" type=\"cylinder\" size=\"0.012 0.002\" zaxis=\""
      << (load.gravity ? "0 1 0" : "0 0 1") << "\" rgba=\"0.25 0.25 0.28 1\"/>\n"
      // A pointer on the horn's face along the arm (0 rad), so a view of the world shows it turn.
      // The body's <inertial> gives its mass: geoms add none, and contacts are off.
      << "      <geom name=\"pointer_" << id << "\" type=\"box\" size=\""
      << (load.gravity ? "0.009 0.001 0.002\" pos=\"0.008 0.003 0" : "0.009 0.002 0.001\" pos=\"0.008 0 0.003")
      << "\" rgba=\"0.95 0.55 0.1 1\"/>\n";
    if (load.mass_kg > 0.0) {
      x << "      <body name=\"load_" << id << "\" pos=\"" << fmt(load.arm_m) << " 0 0\">\n"
        << "        <inertial pos=\"0 0 0\" mass=\"" << fmt(load.mass_kg) << "\" diaginertia=\"1e-7 1e-7 1e-7\"/>\n"
        << "        <geom type=\"sphere\" size=\"0.01\"/>\n"
        << "      </body>\n";
    }
    x << "    </body>\n";
  }
  x << "  </worldbody>\n";
  // The servos' edits are in the joints above: a plant loading this adds none.
  if (!marked.empty()) {  // (MuJoCo refuses an empty text)
    x << "  <custom>\n    <text name=\"" << kEditsMarker << "\" data=\"" << edits_marker_data(marked)
      << "\"/>\n  </custom>\n";
  }
  x << "</mujoco>\n";
  return x.str();
}

// ---------------------------------------------------------------- joint binding

std::vector<int> bind_joints(const mjModel& m, const std::vector<PlantJoint>& joints) {
  std::vector<int> out;
  std::set<int> servo_ids;
  std::set<int> used;
  for (const PlantJoint& j : joints) {
    const std::string name = j.joint_name.empty() ? default_joint_name(j.servo_id) : j.joint_name;
    if (!servo_ids.insert(j.servo_id).second) {
      throw PhysicsConfigError("servo ID " + std::to_string(static_cast<int>(j.servo_id)) +
                               " appears twice on the bus");
    }
    const int jid = mj_name2id(&m, mjOBJ_JOINT, name.c_str());
    if (jid < 0) {
      throw PhysicsConfigError("MJCF has no joint \"" + name + "\" for servo " +
                               std::to_string(static_cast<int>(j.servo_id)));
    }
    if (m.jnt_type[jid] != mjJNT_HINGE) {
      throw PhysicsConfigError("joint \"" + name + "\" for servo " + std::to_string(static_cast<int>(j.servo_id)) +
                               " is not a hinge; a servo can only drive a hinge");
    }
    if (!used.insert(jid).second) {
      throw PhysicsConfigError("joint \"" + name + "\" is mapped to two servos");
    }
    out.push_back(jid);
  }
  for (int jid = 0; jid < m.njnt; ++jid) {
    const char* raw = mj_id2name(&m, mjOBJ_JOINT, jid);
    if (raw == nullptr) continue;
    const std::string_view name(raw);
    if (name.substr(0, 4) != "lss_" || used.count(jid) != 0) continue;
    const std::string_view digits = name.substr(4);
    int id = -1;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), id);
    if (ec != std::errc() || end != digits.data() + digits.size() || id < 0 || id > 253) {
      throw PhysicsConfigError("joint \"" + std::string(name) +
                               "\" looks like a servo joint but lss_<id> needs an ID 0..253");
    }
    throw PhysicsConfigError("joint \"" + std::string(name) + "\" has no servo " + std::to_string(id) +
                             " on the bus (add the servo or rename the joint)");
  }
  return out;
}

// ---------------------------------------------------------------- the plant

/// The constants of one servo model, cached for step() (no division there).
struct MujocoPlant::ModelConstants {
  const ServoModel* model = nullptr;           ///< the model these are of
  double r25_ohm = 0.0, tempco_per_k = 0.0;   ///< R(T): winding_resistance_ohm
  double min_resistance_ohm = 0.0;
  double ke = 0.0;
  double eta_ke = 0.0;
  double eta_ke_ke = 0.0;        ///< η·Ke·Ke: the back-EMF damping is this over R
  double duty_limit = 0.0;
  double idle_current_a = 0.0;
  // The thermal network's constants per step.
  double g_wc_w_k = 0.0, g_ca_w_k = 0.0;          ///< conductances winding→case, case→ambient
  double dt_per_c_w = 0.0, dt_per_c_c = 0.0;      ///< period over the nodes' heat capacities
};

/// What step() uses of a DriveCommand.
struct MujocoPlant::Command {
  double duty = 0.0;
  bool bridge_enabled = false;
};

/// A joint's inputs and the state step() keeps between its two loops: one cache line.
/// The thermal nodes, the applied duty and the volts live in its reading.
struct alignas(64) MujocoPlant::Slot {
  const ModelConstants* k = nullptr;
  int dof = -1;
  int qpos_adr = -1;
  double passive_damping = 0.0;  ///< MJCF damping + Kv
  double external_torque_nm = 0.0;
  double extra_heat_w = 0.0;
  double resistance_ohm = 0.0;
  double conductance_s = 0.0;  ///< 1 / resistance_ohm
  bool powered = true;
  bool blocked = false;
  bool driving = false;
};

MujocoPlant::MujocoPlant(const PlantConfig& config, const ServoModelTable& table) {
  install_mujoco_warning_handler();
  if (config.period_us <= 0 || config.period_us > 100'000) {
    throw PhysicsConfigError("physics period " + std::to_string(config.period_us) + " us outside 1..100000");
  }
  period_us_ = config.period_us;
  supply_v_ = static_cast<double>(config.supply_mv) / 1000.0;
  supply_resistance_ohm_ = config.supply_resistance_ohm.value_or(table.bus().supply_resistance_ohm);
  if (!(supply_resistance_ohm_ >= 0.0) || !std::isfinite(supply_resistance_ohm_)) {
    throw PhysicsConfigError("supply resistance must be a finite value >= 0");
  }
  ambient_c_ = static_cast<double>(config.ambient_dc) / 10.0;

  std::vector<const ServoModel*> models;
  for (const PlantJoint& j : config.joints) models.push_back(&table.get(j.model));

  if (!config.mjcf_text.empty()) {
    m_ = load_mjcf_text(config.mjcf_text, "(text)");
  } else if (!config.mjcf_path.empty()) {
    m_ = load_mjcf_file(config.mjcf_path);
  } else {
    m_ = load_mjcf_text(generate_bus_mjcf(config.joints, table, config.period_us), "(generated)");
  }
  // One fixed period; the back-EMF damping needs the Euler step (implicit in damping).
  m_->opt.timestep = static_cast<double>(period_us_) * 1e-6;
  m_->opt.integrator = mjINT_EULER;

  const std::vector<int> bound = bind_joints(*m_, config.joints);
  const std::map<std::string, std::string> marked = marked_joints(*m_);
  static_assert(sizeof(Slot) == 64 && sizeof(Sensors) == 64);
  const std::size_t n = config.joints.size();
  // One row of constants per distinct model (rows are never added after this, so pointers stay valid).
  std::vector<std::size_t> row(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto known = std::find_if(constants_.begin(), constants_.end(),
                                    [&](const ModelConstants& k) { return k.model == models[i]; });
    row[i] = static_cast<std::size_t>(known - constants_.begin());
    if (known != constants_.end()) continue;
    const ServoModel& model = *models[i];
    ModelConstants& k = constants_.emplace_back();
    k.model = &model;
    k.r25_ohm = model.r25_ohm;
    k.tempco_per_k = model.resistance_tempco_per_k;
    k.min_resistance_ohm = kMinResistanceFraction * model.r25_ohm;
    k.ke = model.ke_v_s_rad;
    k.eta_ke = model.kt_nm_a();
    k.eta_ke_ke = k.eta_ke * k.ke;
    k.duty_limit = model.duty_limit;
    k.idle_current_a = model.idle_current_a;
    k.g_wc_w_k = 1.0 / model.r_wc_k_w;
    k.g_ca_w_k = 1.0 / model.r_ca_k_w;
    k.dt_per_c_w = m_->opt.timestep / model.c_w_j_k;
    k.dt_per_c_c = m_->opt.timestep / model.c_c_j_k;
  }
  slots_.resize(n);
  commands_.resize(n);
  readings_.resize(n);
  motor_torque_nm_.assign(n, 0.0);
  joints_ = bound;
  for (std::size_t i = 0; i < n; ++i) {
    Slot& s = slots_[i];
    s.k = &constants_[row[i]];
    const ServoModel& model = *s.k->model;
    s.dof = m_->jnt_dofadr[bound[i]];
    s.qpos_adr = m_->jnt_qposadr[bound[i]];
    // The servo's edits go onto the joint's own values, unless the model says it holds them already.
    const std::string name = mj_id2name(m_.get(), mjOBJ_JOINT, bound[i]);
    const auto mark = marked.find(name);
    if (mark == marked.end()) {
      const JointEdit e = edited_joint({.armature_kg_m2 = m_->dof_armature[s.dof],
                                        .damping_nm_s_rad = m_->dof_damping[s.dof],
                                        .frictionloss_nm = m_->dof_frictionloss[s.dof]},
                                       model);
      m_->dof_armature[s.dof] = e.armature_kg_m2;
      m_->dof_damping[s.dof] = e.damping_nm_s_rad;
      m_->dof_frictionloss[s.dof] = e.frictionloss_nm;
    } else if (mark->second != model.name) {
      throw PhysicsConfigError("joint \"" + name + "\" already holds the edits of an " + mark->second +
                               " (MJCF custom text \"" + kEditsMarker + "\"), but servo " +
                               std::to_string(static_cast<int>(config.joints[i].servo_id)) + " is an " +
                               model.name + ": write the model again with --write-mjcf");
    }
    s.passive_damping = m_->dof_damping[s.dof];
  }
  d_.reset(mj_makeData(m_.get()));
  if (!d_) throw PhysicsConfigError("MuJoCo could not allocate the world's data");
  // Constants that depend on armature (constraint regularisation) follow the edits above.
  mj_setConst(m_.get(), d_.get());
  mj_forward(m_.get(), d_.get());
  world_ = describe_world(*m_);
  for (std::size_t i = 0; i < n; ++i) {
    JointReading& r = readings_[i].r;
    r.position_rad = d_->qpos[slots_[i].qpos_adr];
    r.winding_temp_c = ambient_c_;
    r.case_temp_c = ambient_c_;
    r.bus_voltage_v = supply_v_;
  }
}

MujocoPlant::~MujocoPlant() = default;

std::size_t MujocoPlant::joint_count() const { return slots_.size(); }

void MujocoPlant::command(std::size_t joint, const DriveCommand& cmd) {
  commands_.at(joint) = {cmd.duty, cmd.bridge_enabled};
}

void MujocoPlant::step() {
  mjModel* m = m_.get();
  mjData* d = d_.get();
  const std::size_t n = slots_.size();
  // The supply sags under the bus current of the previous step.
  const double v_bus = std::max(0.0, supply_v_ - supply_resistance_ohm_ * last_bus_current_a_);

  for (std::size_t i = 0; i < n; ++i) {
    Slot& s = slots_[i];
    const Command& c = commands_[i];
    const ModelConstants& k = *s.k;
    JointReading& out = readings_[i].r;
    s.driving = s.powered && c.bridge_enabled;
    const double duty = std::isfinite(c.duty) ? c.duty : 0.0;
    out.duty_applied = s.driving ? std::clamp(duty, -k.duty_limit, k.duty_limit) : 0.0;
    out.bus_voltage_v = s.powered ? v_bus : 0.0;
    s.resistance_ohm =
        std::max(winding_resistance_ohm(k.r25_ohm, k.tempco_per_k, out.winding_temp_c), k.min_resistance_ohm);
    s.conductance_s = 1.0 / s.resistance_ohm;
    double damping = s.passive_damping;
    double drive_torque = 0.0;
    if (s.driving) {
      // Torque = η·Ke·(u·V − Ke·ω)/R: the u·V part is applied, the −Ke·ω part is damping.
      drive_torque = k.eta_ke * out.duty_applied * v_bus * s.conductance_s;
      damping += k.eta_ke_ke * s.conductance_s;
    }
    if (s.blocked) damping = kLockDamping_nm_s_rad;
    m->dof_damping[s.dof] = damping;
    d->qfrc_applied[s.dof] = drive_torque + s.external_torque_nm;
  }

  mj_step(m, d);

  double bus_current_a = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Slot& s = slots_[i];
    const ModelConstants& k = *s.k;
    JointReading& out = readings_[i].r;
    const double omega = d->qvel[s.dof];
    const double r = s.resistance_ohm;
    const double duty = out.duty_applied;
    const double current = s.driving ? (duty * out.bus_voltage_v - k.ke * omega) * s.conductance_s : 0.0;
    const double supply_current = s.powered ? std::abs(duty * current) + k.idle_current_a : 0.0;
    motor_torque_nm_[i] = k.eta_ke * current;
    // Two thermal nodes, explicit Euler (τ ≥ seconds ≫ the period).
    const double winding_c = out.winding_temp_c;
    const double case_c = out.case_temp_c;
    const double copper_w = current * current * r;
    const double winding_to_case_w = (winding_c - case_c) * k.g_wc_w_k;
    const double case_to_ambient_w = (case_c - ambient_c_) * k.g_ca_w_k;
    out.winding_temp_c = winding_c + (copper_w - winding_to_case_w) * k.dt_per_c_w;
    out.case_temp_c = case_c + (winding_to_case_w - case_to_ambient_w + s.extra_heat_w) * k.dt_per_c_c;
    out.position_rad = d->qpos[s.qpos_adr];
    out.velocity_rad_s = omega;
    out.motor_current_a = current;
    out.supply_current_a = supply_current;
    bus_current_a += supply_current;
  }
  last_bus_current_a_ = bus_current_a;
}

const JointReading& MujocoPlant::reading(std::size_t joint) const { return readings_.at(joint).r; }

void MujocoPlant::set_powered(std::size_t joint, bool powered) {
  slots_.at(joint).powered = powered;
  if (!powered) {
    JointReading& r = readings_[joint].r;
    r.motor_current_a = 0.0;
    r.supply_current_a = 0.0;
    r.bus_voltage_v = 0.0;
    r.duty_applied = 0.0;
  }
}

void MujocoPlant::set_supply_mv(std::int32_t supply_mv) { supply_v_ = std::max(0.0, supply_mv / 1000.0); }

void MujocoPlant::set_ambient_dc(std::int32_t ambient_dc) { ambient_c_ = ambient_dc / 10.0; }

void MujocoPlant::set_external_torque_mnm(std::size_t joint, double torque_mnm) {
  slots_.at(joint).external_torque_nm = std::isfinite(torque_mnm) ? torque_mnm / 1000.0 : 0.0;
}

void MujocoPlant::set_blocked(std::size_t joint, bool blocked) { slots_.at(joint).blocked = blocked; }

void MujocoPlant::set_extra_heat_w(std::size_t joint, double watts) {
  slots_.at(joint).extra_heat_w = std::isfinite(watts) ? watts : 0.0;
}

const ServoModel& MujocoPlant::servo_model(std::size_t joint) const { return *slots_.at(joint).k->model; }

double MujocoPlant::motor_torque_nm(std::size_t joint) const { return motor_torque_nm_.at(joint); }

void MujocoPlant::set_position_rad(std::size_t joint, double position_rad) {
  const Slot& s = slots_.at(joint);
  d_->qpos[s.qpos_adr] = position_rad;
  d_->qvel[s.dof] = 0.0;
  mj_forward(m_.get(), d_.get());
  JointReading& r = readings_[joint].r;
  r.position_rad = position_rad;
  r.velocity_rad_s = 0.0;
}

void MujocoPlant::set_temperatures_c(std::size_t joint, double winding_c, double case_c) {
  JointReading& r = readings_.at(joint).r;
  r.winding_temp_c = winding_c;
  r.case_temp_c = case_c;
}

void MujocoPlant::set_supply_resistance_ohm(double ohm) {
  if (std::isfinite(ohm) && ohm >= 0.0) supply_resistance_ohm_ = ohm;
}

std::string MujocoPlant::joint_name(std::size_t joint) const {
  const char* name = mj_id2name(m_.get(), mjOBJ_JOINT, joints_.at(joint));
  return name != nullptr ? name : "";
}

}  // namespace lss::physics
