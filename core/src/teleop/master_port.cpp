// SPDX-License-Identifier: MIT
#include "hapticon/core/teleop/master_port.hpp"

#include <algorithm>
#include <cmath>

namespace hapticon::core::teleop {

void MasterPort::update() noexcept {
  energy_ = (two_port_ ? remote_in_ : energy_in_) - energy_out_;
  min_energy_ = std::min(min_energy_, energy_);
}

void MasterPort::observe(const Vec3& held_force, const Vec3& displacement, double period) noexcept {
  if (!held_force.allFinite() || !displacement.allFinite() || !(period > 0.0)) return;
  const double work = held_force.dot(displacement);  // on the hand
  if (work > 0.0)
    energy_out_ += work;
  else
    energy_in_ -= work;
  const double kept = (nominal_ - held_force).dot(displacement);
  dissipated_ += kept;
  last_power_ = kept / period;
  update();
}

void MasterPort::remoteInput(double energy_in) noexcept {
  if (!std::isfinite(energy_in)) return;
  two_port_ = true;
  remote_in_ = std::max(remote_in_, energy_in);
  update();
}

Vec3 MasterPort::limit(const Vec3& f, const Vec3& v, double period) noexcept {
  last_alpha_ = 0.0;
  nominal_ = f.allFinite() ? f : Vec3::Zero();
  if (!params_.enabled || !v.allFinite() || !(period > 0.0)) return nominal_;
  const double v2 = v.squaredNorm();
  const double toward = nominal_.dot(v);  // > 0: the force works on the hand
  const double budget = std::max(energy_ - params_.reserve, 0.0);
  if (v2 <= 0.0 || toward * period <= budget) return nominal_;
  last_alpha_ = std::min(toward / v2, (toward * period - budget) / (v2 * period));
  ++active_cycles_;
  return nominal_ - last_alpha_ * v;
}

}  // namespace hapticon::core::teleop
