// SPDX-License-Identifier: MIT
#pragma once
// The master's half of the teleoperation passivity layer (docs/teleoperation.md, "The two
// halves"): time-domain passivity on the network port at the handle, the port through which the
// remote force reaches the hand.
//
//   observer:   the work the network's force does on the hand, per cycle f(k)·(x(k+1) - x(k)):
//               f(k) the force held on the handle over cycle k (a zero-order hold) [N], x the
//               handle point [m], base frame. Its negative parts sum to E_in (the hand's energy
//               into the network) and its positive parts to E_out (the network's to the hand).
//               One-port: W = E_in - E_out; two-port (the time-delay power network of Ryu,
//               Artigas and Preusche 2010): W = E_in,r - E_out, with E_in,r the energy that
//               entered the network at the remote side, as the remote last reported it. The port
//               is passive while W >= 0.
//   controller: before a cycle, the force f the network would render is checked against what
//               it may give the hand. If the work predicted over the next period, f·v T with v
//               the handle's velocity estimate, exceeds the budget B = max(W - E_r, 0), the
//               component of f along v is reduced by a damping alpha (Hannaford and Ryu's
//               impedance-type controller, made predictive because the remote force arrives
//               late):
//                   f' = f - alpha v,  alpha = (f·v T - B) / (|v|^2 T),
//               at most cancelling f's component along v (alpha <= f·v / |v|^2): the force then
//               takes no more than the energy available, and never pulls the hand along. The
//               reserve E_r pays for a prediction that falls short (the handle's velocity
//               changes within the period), so that such a shortfall does not take W below 0:
//               the port gives the hand nothing until the hand has put E_r in.
//
// The one-port mode needs nothing from the remote side but its force, so it keeps the master
// passive with any client; the two-port mode needs E_in,r with every command.
//
// Threads: plain object, one owner (the loop that renders the force); allocation-free, noexcept.

#include <cstdint>

#include "hapticon/core/model/types.hpp"

namespace hapticon::core::teleop {

struct MasterPortParams {
  bool enabled = true;    // the controller acts (the observer always runs)
  double reserve = 1e-3;  // E_r [J], [0, 0.1]: the budget is max(W - E_r, 0)
};

class MasterPort {
 public:
  // One cycle done: the force held on the handle over it [N], the handle's displacement over it
  // [m] and the period [s]. Non-finite inputs are ignored.
  void observe(const Vec3& held_force, const Vec3& displacement, double period) noexcept;
  // The force to hold over the next period [N] from the network's force f [N], the handle's
  // velocity estimate v [m/s] and the period [s].
  Vec3 limit(const Vec3& f, const Vec3& v, double period) noexcept;
  // Two-port mode: the remote side's input energy E_in,r [J] (monotonic; a smaller value, from
  // a command that came late, is ignored). From the first call on, W = E_in,r - E_out.
  void remoteInput(double energy_in) noexcept;

  double energy() const noexcept { return energy_; }         // W [J]
  double minEnergy() const noexcept { return min_energy_; }  // lowest W so far [J]
  double energyIn() const noexcept { return energy_in_; }    // E_in [J]
  double energyOut() const noexcept { return energy_out_; }  // E_out [J]
  double remoteIn() const noexcept { return remote_in_; }    // E_in,r [J]
  bool twoPort() const noexcept { return two_port_; }
  // The work the network's force would have done on the hand beyond the force held, summed [J]
  // (what the controller dissipated), and its power in the last cycle [W].
  double dissipated() const noexcept { return dissipated_; }
  double lastPower() const noexcept { return last_power_; }
  double lastDamping() const noexcept { return last_alpha_; }  // alpha [N·s/m]
  std::uint64_t activeCycles() const noexcept { return active_cycles_; }
  MasterPortParams& params() noexcept { return params_; }
  const MasterPortParams& params() const noexcept { return params_; }

 private:
  void update() noexcept;

  MasterPortParams params_;
  double energy_ = 0.0;
  double energy_in_ = 0.0;
  double energy_out_ = 0.0;
  double remote_in_ = 0.0;
  bool two_port_ = false;
  double min_energy_ = 0.0;
  double dissipated_ = 0.0;
  double last_power_ = 0.0;
  double last_alpha_ = 0.0;
  Vec3 nominal_ = Vec3::Zero();  // the network's force of the last limit() [N]
  std::uint64_t active_cycles_ = 0;
};

}  // namespace hapticon::core::teleop
