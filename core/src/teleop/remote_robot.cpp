// SPDX-License-Identifier: MIT
#include "hapticon/core/teleop/remote_robot.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace hapticon::core::teleop {

namespace {

void check(const char* field, double v, double lo, double hi, const char* unit) {
  if (std::isfinite(v) && v >= lo && v <= hi) return;
  std::ostringstream msg;
  msg << field << ": expected a number from " << lo << " to " << hi << unit << ", got " << v;
  throw std::invalid_argument(msg.str());
}

void checkVec(const char* field, const Vec3& v, double bound) {
  for (int i = 0; i < 3; ++i)
    check(field, v(i), -bound, bound, " [m]");
}

Vec3 clampNorm(const Vec3& v, double bound) {
  const double n = v.norm();
  return n > bound && n > 0.0 ? Vec3(v * (bound / n)) : v;
}

// The one-sided contact force along unit u at penetration d > 0 with normal speed u·v.
double contactMagnitude(double k, double b, double d, double normal_speed) {
  return std::max(0.0, k * d - b * normal_speed);
}

}  // namespace

void validate(const RobotParams& p) {
  check("robot.mass", p.mass, 0.01, 100.0, " [kg]");
  check("robot.friction", p.friction, 0.0, 1000.0, " [N·s/m]");
  check("robot.stiffness", p.stiffness, 0.0, 1e5, " [N/m]");
  check("robot.damping", p.damping, 0.0, 5000.0, " [N·s/m]");
  check("robot.max_force", p.max_force, 0.0, 1000.0, " [N]");
  check("robot.period", p.period, 1e-4, 0.02, " [s]");
  check("robot.substeps", p.substeps, 1, 100, "");
  check("robot.motion_scale", p.motion_scale, 0.1, 10.0, "");
  check("robot.force_scale", p.force_scale, 0.1, 10.0, "");
  check("robot.hold_timeout", p.hold_timeout, p.period, 10.0, " [s]");
  check("robot.max_speed", p.max_speed, 1e-3, 10.0, " [m/s]");
  check("robot.drift_time_constant", p.drift_time_constant, p.period, 100.0, " [s]");
  check("robot.drift_max_speed", p.drift_max_speed, 0.0, 1.0, " [m/s]");
}

void validate(const RemoteEnvironment& e) {
  checkVec("environment.wall_point", e.wall_point, 10.0);
  checkVec("environment.soft_centre", e.soft_centre, 10.0);
  if (!e.wall_normal.allFinite() || e.wall_normal.norm() < 1e-9)
    throw std::invalid_argument("environment.wall_normal: expected a finite non-zero vector");
  check("environment.wall_stiffness", e.wall_stiffness, 0.0, 1e6, " [N/m]");
  check("environment.wall_damping", e.wall_damping, 0.0, 1000.0, " [N·s/m]");
  check("environment.soft_radius", e.soft_radius, 1e-3, 1.0, " [m]");
  check("environment.soft_stiffness", e.soft_stiffness, 0.0, 1e5, " [N/m]");
  check("environment.soft_damping", e.soft_damping, 0.0, 1000.0, " [N·s/m]");
}

RemoteRobot::RemoteRobot(const RobotParams& params, const RemoteEnvironment& env, const Vec3& start)
    : params_(params), env_(env) {
  validate(params_);
  validate(env_);
  env_.wall_normal.normalize();
  status_.position = start;
  status_.reference = start;
  status_.target = start;
  robot_origin_ = start;
  commanded_ = start;
}

void RemoteRobot::setScales(double motion_scale, double force_scale) {
  check("motion_scale", motion_scale, 0.1, 10.0, "");
  check("force_scale", force_scale, 0.1, 10.0, "");
  params_.motion_scale = motion_scale;
  params_.force_scale = force_scale;
  reregister_ = true;
}

void RemoteRobot::registerMaster(const MasterSample& s) {
  master_origin_ = s.position;
  robot_origin_ = status_.reference;
  status_.target = status_.reference;
  commanded_ = status_.reference;
  status_.registered = true;
  ++status_.registrations;
  reregister_ = false;
}

// The operator's energy at the handle from two successive samples: the force rendered over the
// older one's cycle times the displacement to the newer (exact for a zero-order hold; after a
// loss, the older force held over the gap).
void RemoteRobot::observeMaster(const MasterSample& s) {
  if (!have_last_ || s.generation != last_.generation) return;
  const double work_on_hand = last_.force.dot(s.position - last_.position);
  RobotPassivityState& e = status_.passivity;
  if (work_on_hand < 0.0)
    e.master_in -= work_on_hand;
  else
    e.master_out += work_on_hand;
}

void RemoteRobot::receive(const MasterSample& s) {
  if (have_last_ && s.seq <= last_.seq) {
    ++status_.out_of_order;
    return;
  }
  if (!s.position.allFinite() || !s.force.allFinite()) return;
  observeMaster(s);
  if (!have_last_ || s.generation != last_.generation || status_.holding) reregister_ = true;
  if (reregister_) registerMaster(s);
  last_ = s;
  have_last_ = true;
  last_sample_time_ = status_.t;
  status_.holding = false;
  ++status_.samples;
  status_.target = robot_origin_ + params_.motion_scale * (s.position - master_origin_);
}

Vec3 RemoteRobot::portForce() const {
  return params_.architecture == Architecture::PositionForce ? status_.contact_force
                                                             : Vec3(-status_.controller_force);
}

// The robot's half of the passivity layer: a step of the reference that would take more energy
// from the network than the operator has put in is shortened along the port force.
Vec3 RemoteRobot::limitStep(const Vec3& step, const Vec3& port_force) {
  RobotPassivityState& e = status_.passivity;
  const double k = params_.force_scale / params_.motion_scale;  // robot work -> handle units
  const double out = -k * port_force.dot(step);
  Vec3 limited = step;
  const double available = std::max(0.0, e.observer());
  const double f2 = port_force.squaredNorm();
  if (params_.passivity && out > available && f2 > 0.0) {
    limited += ((out - available) / (k * f2)) * port_force;
    e.dissipated += out - available;
    ++e.active_steps;
  }
  const double taken = -k * port_force.dot(limited);
  if (taken > 0.0)
    e.robot_out += taken;
  else
    e.robot_in -= taken;
  return limited;
}

// The drift compensator's step toward the target: at most drift_max_speed, and never against the
// port force (a step into a contact would spend the operator's energy and push the hand back
// out; along or across the force it costs none).
Vec3 RemoteRobot::compensationStep(const Vec3& port_force) const {
  const Vec3 drift = commanded_ - status_.reference;
  Vec3 c = clampNorm(drift * (params_.period / params_.drift_time_constant),
                     params_.drift_max_speed * params_.period);
  const double f = port_force.norm();
  if (f > 0.0) {
    const Vec3 u = port_force / f;
    c -= std::min(0.0, c.dot(u)) * u;
  }
  return c;
}

Vec3 RemoteRobot::referenceStep() {
  if (have_last_ && status_.t - last_sample_time_ > params_.hold_timeout) status_.holding = true;
  if (status_.holding || !status_.registered) return Vec3::Zero();
  const double max_step = params_.max_speed * params_.period;
  if (!params_.passivity) return clampNorm(status_.target - status_.reference, max_step);
  const Vec3 port = portForce();
  Vec3 step = status_.target - commanded_;
  if (params_.drift_compensation) step += compensationStep(port);
  return limitStep(clampNorm(step, max_step), port);
}

Vec3 RemoteRobot::controllerForce(const Vec3& reference_velocity) const {
  const Vec3 f = params_.stiffness * (status_.reference - status_.position) +
                 params_.damping * (reference_velocity - status_.velocity);
  return clampNorm(f, params_.max_force);
}

Vec3 RemoteRobot::environmentForce(const Vec3& x, const Vec3& v, bool* wall, bool* soft) const {
  Vec3 f = Vec3::Zero();
  *wall = false;
  *soft = false;
  if (env_.wall) {
    const Vec3& n = env_.wall_normal;
    const double d = -n.dot(x - env_.wall_point);
    if (d > 0.0) {
      *wall = true;
      f += contactMagnitude(env_.wall_stiffness, env_.wall_damping, d, n.dot(v)) * n;
    }
  }
  if (env_.soft) {
    const Vec3 r = x - env_.soft_centre;
    const double dist = r.norm();
    if (dist < env_.soft_radius && dist > 1e-12) {
      *soft = true;
      const Vec3 u = r / dist;
      f += contactMagnitude(env_.soft_stiffness, env_.soft_damping, env_.soft_radius - dist,
                            u.dot(v)) *
           u;
    }
  }
  return f;
}

// Semi-implicit Euler sub-steps: the controller's force held over the period (a zero-order
// hold), the environment's evaluated at every sub-step.
void RemoteRobot::integrate(const Vec3& controller_force) {
  const double h = params_.period / params_.substeps;
  Vec3 x = status_.position;
  Vec3 v = status_.velocity;
  bool wall = false, soft = false;
  for (int i = 0; i < params_.substeps; ++i) {
    const Vec3 f = controller_force + environmentForce(x, v, &wall, &soft) - params_.friction * v;
    v += (h / params_.mass) * f;
    x += h * v;
  }
  status_.position = x;
  status_.velocity = v;
  status_.contact_force = environmentForce(x, v, &wall, &soft);
  status_.wall_contact = wall;
  status_.soft_contact = soft;
}

RobotCommand RemoteRobot::step() {
  const Vec3 step = referenceStep();
  status_.reference += step;
  commanded_ = status_.holding ? status_.reference : status_.target;
  status_.controller_force = controllerForce(step / params_.period);
  integrate(status_.controller_force);
  status_.t += params_.period;
  RobotCommand c;
  c.seq = ++seq_;
  c.t = status_.t;
  c.force = portForce();
  c.echo_seq = last_.seq;
  c.echo_t = last_.t;
  c.energy_in = status_.passivity.robot_in;
  return c;
}

}  // namespace hapticon::core::teleop
