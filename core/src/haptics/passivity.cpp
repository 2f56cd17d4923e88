// SPDX-License-Identifier: MIT
// The time-domain passivity observer and controller (passivity.hpp): per axis, real-time safe.
#include "hapticon/core/haptics/passivity.hpp"

#include <algorithm>
#include <cmath>

namespace hapticon::core {

const char* validate(const PassivityParams& p) noexcept {
  if (!std::isfinite(p.max_damping) || p.max_damping < 0.0 || p.max_damping > kMaxPassivityDamping)
    return "passivity max_damping must be in [0, 200] N*s/m";
  if (!std::isfinite(p.energy_threshold) || p.energy_threshold < 0.0 || p.energy_threshold > 1.0)
    return "passivity energy_threshold must be in [0, 1] J";
  return nullptr;
}

void PassivityObserver::reset(const Vec3& stored) noexcept {
  energy_ = stored.allFinite() ? Vec3(stored.cwiseMax(0.0)) : Vec3::Zero();
  dissipated_.setZero();
  min_total_ = energy_.sum();
  steps_ = 0;
}

void PassivityObserver::step(const Vec3& rendered_force, const Vec3& controller_force,
                             const Vec3& displacement) noexcept {
  if (!rendered_force.allFinite() || !controller_force.allFinite() || !displacement.allFinite())
    return;
  // Energy into the rendering: minus the work its held force did on the handle.
  const Vec3 by_controller = -controller_force.cwiseProduct(displacement);
  energy_ += -rendered_force.cwiseProduct(displacement) + by_controller;
  dissipated_ += by_controller;
  min_total_ = std::min(min_total_, energy_.sum());
  ++steps_;
}

namespace {

// alpha = -(E + threshold) / (T v^2), bounded by max_damping, written without dividing by a
// velocity that may be zero.
double dampingFor(double excess, double v, double period, double max_damping, bool& bounded) {
  const double tv2 = period * v * v;
  if (excess >= max_damping * tv2) {
    bounded = true;
    return max_damping;
  }
  return excess / tv2;  // tv2 > 0 here: excess > 0 and excess < max_damping * tv2
}

// f_pc never pushes f + f_pc beyond the cap in its own direction, and never changes its sign.
double capped(double f_pc, double f, double cap) {
  const double room = std::max(0.0, f_pc < 0.0 ? cap + f : cap - f);
  return std::clamp(f_pc, -room, room);
}

}  // namespace

PassivityCorrection PassivityController::correct(const PassivityParams& p,
                                                 const PassivityObserver& observer, const Vec3& v,
                                                 double period, const Vec3& force,
                                                 const Vec3& force_cap,
                                                 const Vec3& stored) noexcept {
  PassivityCorrection c;
  if (!p.enabled || !(period > 0.0) || !v.allFinite() || !force.allFinite() || !stored.allFinite())
    return c;
  for (int i = 0; i < 3; ++i) {
    const double excess = -(observer.energy()(i) - stored(i) + p.energy_threshold);
    if (!(excess > 0.0) || v(i) == 0.0) continue;
    bool bounded = false;
    const double alpha = dampingFor(excess, v(i), period, p.max_damping, bounded);
    const double wanted = -alpha * v(i);
    const double f_pc = capped(wanted, force(i), std::max(0.0, force_cap(i)));
    if (f_pc != wanted) bounded = true;
    c.force(i) = f_pc;
    c.damping(i) = -f_pc / v(i);
    c.power += -f_pc * v(i);
    c.active = c.active || f_pc != 0.0;
    c.bounded = c.bounded || bounded;
  }
  if (c.active) ++active_cycles_;
  return c;
}

}  // namespace hapticon::core
