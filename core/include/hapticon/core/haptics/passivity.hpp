// SPDX-License-Identifier: MIT
#pragma once
// Time-domain passivity (Hannaford and Ryu 2002) for one rendering port at the handle point:
// an observer that sums the energy exchanged between the handle and the rendering, and a
// controller that dissipates, with a variable damping, the energy the rendering generated.
// docs/haptics.md, "Passivity that adapts", gives the reasoning and the choice against an
// energy tank.
//
// Conventions (per base axis i, and their sum):
//   - f is the force the rendering applies to the handle [N], base frame;
//   - the observed energy E_i is the energy that flowed from the handle INTO the rendering [J],
//     E_i(n) = E_i(0) - sum_k f_i(k) * (p_i(k+1) - p_i(k)): the force held over period k (a
//     zero-order hold) times the handle's displacement over that same period, i.e. T sum f·v
//     with v the mean velocity over the period, with the sign of the port's input. A passive
//     rendering keeps E >= 0; E < 0 is energy it generated and gave to the hand. E(0) is the
//     energy the rendering already stored when observation began (a wall switched on with the
//     handle inside it holds (1/2) k d^2: without that credit its release would read as
//     generated energy).
//   - The observer deliberately does not pair f(k) with a velocity estimate at sample k. That
//     pairing (T f(k)·v_hat(k)) hides the zero-order hold's energy: with backward-difference
//     velocity it counts a sampled spring as k sum x_k (x_k - x_{k-1}), never below the stored
//     energy, so a generating wall reads passive; and with a lagging estimate the virtual damper
//     reads B |v_hat|^2 >= 0 while the hand feels B v_hat(t - lag)·v(t), which can be negative.
//     The controller, in contrast, needs the velocity estimate: it predicts the next period's
//     velocity to size its damping, and the observer then measures what it really dissipated.
//
// Controller (per axis): with D_i = E_i - U_i, where U_i is what the rendering stores now if it
// is known (its potential; else 0, and D = E), when D_i < -energy_threshold it adds
// f_pc,i = -alpha_i v_i with
//     alpha_i = -(D_i + energy_threshold) / (T v_i^2),
// which dissipates exactly the excess over the next period if the velocity holds (alpha_i v_i^2 T
// = -(D_i + threshold)); alpha_i is bounded by max_damping, and |f_i + f_pc,i| by the force cap.
// D is the energy dissipated so far: with the storage known it goes negative in the period the
// rendering generates, instead of only once the stored energy has been returned (E < 0), when a
// whole period's flow may already be past the threshold.
//
// Threads: plain data and pure member functions; every member is noexcept and allocation-free
// (real-time safe). Each object belongs to one thread (the engine's worker).

#include <cstdint>

#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

struct PassivityParams {
  bool enabled = true;             // the controller acts (the observer always runs)
  double max_damping = 30.0;       // bound of alpha per axis [N·s/m], in [0, kMaxPassivityDamping]
  double energy_threshold = 1e-4;  // the controller acts once E_i < -threshold [J], [0, 1]
};
inline constexpr double kMaxPassivityDamping = 200.0;  // [N·s/m]

// nullptr when valid, else a reason (a string literal).
const char* validate(const PassivityParams& p) noexcept;

class PassivityObserver {
 public:
  // Starts over with the energy the rendering stores now, per axis [J] (non-negative).
  void reset(const Vec3& stored = Vec3::Zero()) noexcept;
  // One period: the force the rendering held on the handle over it [N] (the controller's part
  // separately, so that its dissipation is reported apart) and the handle's displacement over
  // the same period [m]. Non-finite inputs are ignored (the energy stays finite).
  void step(const Vec3& rendered_force, const Vec3& controller_force,
            const Vec3& displacement) noexcept;

  const Vec3& energy() const noexcept { return energy_; }  // E_i [J], into the rendering
  double totalEnergy() const noexcept { return energy_.sum(); }
  // The energy the controller's force took out of the handle [J], per axis (>= 0 when it damps
  // as intended); part of energy().
  const Vec3& dissipated() const noexcept { return dissipated_; }
  double totalDissipated() const noexcept { return dissipated_.sum(); }
  double minTotalEnergy() const noexcept { return min_total_; }  // since the reset [J]
  std::uint64_t steps() const noexcept { return steps_; }

 private:
  Vec3 energy_ = Vec3::Zero();
  Vec3 dissipated_ = Vec3::Zero();
  double min_total_ = 0.0;
  std::uint64_t steps_ = 0;
};

// The controller's output for one period.
struct PassivityCorrection {
  Vec3 force = Vec3::Zero();    // f_pc, added to the rendering's force [N], base frame
  Vec3 damping = Vec3::Zero();  // alpha_i [N·s/m] (after the bounds)
  double power = 0.0;           // alpha·v² summed: the power it means to dissipate [W]
  bool active = false;          // some axis acts
  bool bounded = false;         // some axis was held by max_damping or the force cap
};

class PassivityController {
 public:
  void reset() noexcept { active_cycles_ = 0; }
  // The correction for the next period from the observed energy, the velocity estimate v [m/s]
  // the rendering uses, the period T [s], the rendering's force f this period [N] and the force
  // cap per axis [N] (|f_i + f_pc,i| <= cap_i; a cap <= 0 leaves no room), and what the
  // rendering stores now per axis if known [J] (zero: unknown). Zero when disabled.
  PassivityCorrection correct(const PassivityParams& p, const PassivityObserver& observer,
                              const Vec3& v, double period, const Vec3& force,
                              const Vec3& force_cap, const Vec3& stored = Vec3::Zero()) noexcept;
  std::uint64_t activeCycles() const noexcept { return active_cycles_; }

 private:
  std::uint64_t active_cycles_ = 0;
};

// One port's passivity in a cycle (TelemetrySample::passivity), for the console's energy strip,
// the streams and the run report.
struct PassivityTelemetry {
  bool observing = false;           // the port renders (force out) and is observed
  bool enabled = false;             // its controller is on
  bool active = false;              // the controller acts this cycle
  Vec3 energy = Vec3::Zero();       // E_i [J], into the rendering (>= 0: passive)
  double energy_total = 0.0;        // [J]
  Vec3 dissipated = Vec3::Zero();   // by the controller since the reset [J]
  double dissipated_total = 0.0;    // [J]
  double min_energy_total = 0.0;    // lowest energy_total since the reset [J]
  Vec3 damping = Vec3::Zero();      // alpha_i this cycle [N·s/m]
  Vec3 correction = Vec3::Zero();   // f_pc this cycle [N]
  double power = 0.0;               // the controller's dissipated power this cycle [W]
  std::uint64_t active_cycles = 0;  // cycles the controller acted since the reset
  std::uint64_t resets = 0;         // observations begun since construction
};

}  // namespace hapticon::core
