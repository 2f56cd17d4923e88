// SPDX-License-Identifier: MIT
#pragma once
// Plant simulator: integrates the full dynamics of docs/device-model.md (B, C, G, springs,
// optional viscous and Coulomb friction, joint-limit end stops as stiff damped springs) with a
// fixed-step RK4 at a configurable sub-step, driven by motor torques (held constant over one
// control step, as a zero-order hold) and by an external wrench at the handle supplied by a
// Scenario's world model. The gripper (joint 7) is a separate 1-DoF body.
//
// Threads: one PlantSimulator belongs to one thread (the engine's worker through the simulated
// device, or an offline `simulate` run). step() is real-time safe: no allocation, no I/O.
// The same holds for an EncoderModel and a Scenario: each instance is used by one thread.
//
// Invalid configurations: if the dynamics report a non-Ok status (e.g. the delta cannot close)
// or a value stops being finite during a sub-step, the simulator keeps the last valid state,
// stops integrating and reports the reason through status(); reset() clears it. It never
// produces NaN.
//
// Scenario recipes, gains and rationale: docs/scenarios.md.

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

struct PlantState {
  double t = 0.0;          // [s]
  Vec7 q = Vec7::Zero();   // [rad]
  Vec7 qd = Vec7::Zero();  // [rad/s]
};

// Ground truth at a control instant: the state, the forward-dynamics acceleration at that state,
// time and torque (not a finite difference), and the external torque on joints 1-6.
struct PlantTruth {
  PlantState state;
  Vec7 qdd = Vec7::Zero();       // [rad/s²]
  Vec6 tau_ext = Vec6::Zero();   // J_h^T w(t) plus any other external joint torque [N·m]
  Vec6 wrench = Vec6::Zero();    // external wrench at the handle (f [N]; n [N·m]), base frame
  double gripper_tau_ext = 0.0;  // external torque on the gripper (joint 7) [N·m]
};

// The integrator's default sub-step rate: RK4 at 10 kHz (10 sub-steps in a 1 ms control step).
inline constexpr double kDefaultSubstepRateHz = 10000.0;

// Sub-steps per control step that keep the sub-step no longer than 1/substep_hz at control rate
// rate_hz: ceil(substep_hz / rate_hz), at least 1 (10 kHz: 10 at 1 kHz, 3 at 4 kHz, 20 at 500 Hz).
int substepsForRate(double rate_hz, double substep_hz = kDefaultSubstepRateHz);

struct PlantOptions {
  int substeps = 10;             // RK4 sub-steps per control step (10: 10 kHz at 1 kHz)
  bool friction = true;          // apply DeviceModel::friction
  bool springs = true;           // apply DeviceModel::springs (when enabled there)
  bool end_stops = true;         // joint-limit end stops
  double stop_stiffness = 50.0;  // end-stop stiffness [N·m/rad]
  double stop_damping = 0.2;     // end-stop damping [N·m·s/rad]
  // Coulomb friction is smoothed as -c tanh(qd / eps) so the RK4 right-hand side stays smooth;
  // eps [rad/s]. Near rest this acts as a viscous damper c/eps, which must stay resolvable by
  // the sub-step (c/(eps·inertia)·h well below 2.8): see docs/scenarios.md.
  double coulomb_velocity_eps = 0.01;
  // Apply DeviceModel::drives: the commanded torque reaches the joints compute_delay_cycles
  // steps later, through the current loop's first-order lag (docs/scenarios.md, "Drives").
  bool drives = true;
};

// Encoder model: quantisation to bits_per_turn, a bounded smooth accuracy error (±accuracy, a
// smooth function of angle), optional Gaussian noise; deterministic for a given seed.
class EncoderModel {
 public:
  EncoderModel(const DeviceModel& model, std::uint64_t seed);
  // Overrides of the description's encoder figures (e.g. a scenario's noise): the same
  // Gaussian noise std [rad] on every joint, or one per joint (7; 0 leaves a joint noise-free).
  void setNoiseStd(double sigma_rad);
  void setNoiseStd(const Vec7& sigma_rad);
  void setQuantisation(bool on);
  void setAccuracyError(bool on);
  // Measured positions [rad] for true positions q [rad].
  Vec7 measure(const Vec7& q);

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

// A scenario's world: the external wrench on the handle and, for the offline `simulate`
// recipe, the motor torques its own controller commands. Implementations are seeded.
class Scenario {
 public:
  virtual ~Scenario() = default;
  virtual std::string_view name() const = 0;
  virtual std::string_view description() const = 0;
  // Initial state.
  virtual PlantState initialState(const DeviceModel& m) const = 0;
  // External wrench at the handle (f [N]; n [N·m], base frame) at time t and state s: the
  // operator's hand or the paper's eq. (7). Real-time safe. Must be a pure function of (t, s)
  // (as gripperExternalTorque): the simulator reuses an evaluation at the same (t, s).
  virtual Vec6 externalWrench(const DeviceModel& m, const PlantState& s) = 0;
  // Motor torques [N·m] the scenario's own controller commands at a control instant, from the
  // measured positions (and any state it keeps); used by `simulate`. Real-time safe.
  virtual Vec7 controllerTorque(const DeviceModel& m, double t, const Vec7& q_meas) = 0;
  // Measurement noise settings of the scenario applied to an encoder.
  virtual void configureEncoder(EncoderModel& enc) const = 0;

  // Plant options the recipe asks for (e.g. `paper`: no friction, springs or end stops).
  virtual PlantOptions plantOptions() const { return PlantOptions{}; }
  // External torque on the gripper (joint 7) [N·m] at state s (the hand squeezing). RT safe.
  virtual double gripperExternalTorque(const DeviceModel& m, const PlantState& s) {
    (void)m;
    (void)s;
    return 0.0;
  }
  // Control period [s] of the calls to controllerTorque (called once before the first one).
  virtual void setControlPeriod(double seconds) { (void)seconds; }
};

// "paper", "operator", "static", "smooth", "impacts", "release", "noisy"
std::vector<std::string> scenarioNames();
// Throws std::invalid_argument naming the unknown scenario and the known ones.
std::unique_ptr<Scenario> makeScenario(std::string_view name, std::uint64_t seed);

class PlantSimulator {
 public:
  // Copies the model. With options.springs false the model's springs are ignored.
  PlantSimulator(const DeviceModel& model, PlantOptions options = {});
  ~PlantSimulator();
  PlantSimulator(PlantSimulator&&) noexcept;
  PlantSimulator& operator=(PlantSimulator&&) noexcept;
  void reset(const PlantState& s);
  // Advances one control step of length dt [s] with motor torques tau_m [N·m] (7) commanded
  // (held constant: a zero-order hold; with options.drives, delayed and lagged by the drives
  // first, appliedTorque()); the wrench is evaluated at every RK4 stage through `world` (may be
  // null: none).
  void step(const Vec7& tau_m, double dt, Scenario* world);
  const PlantState& state() const;
  // The torque [N·m] the next step() will hold over its step for the command tau_m: tau_m
  // itself without drive dynamics; else the command of compute_delay_cycles steps before
  // (zero before there was one) through the current loop, averaged over the step.
  Vec7 appliedTorque(const Vec7& tau_m) const;
  // Truth at the current state for motor torques tau_m (forward dynamics at appliedTorque(tau_m),
  // wrench from world).
  // If the state is invalid, qdd is zero and status() says why.
  PlantTruth truth(const Vec7& tau_m, Scenario* world);
  const DeviceModel& model() const;
  const PlantOptions& options() const;
  // Ok while integrating; otherwise the reason integration stopped (the state is the last
  // valid one, at time failureTime() [s]).
  KinStatus status() const;
  double failureTime() const;
  // Total energy T + V + spring energy of joints 1-6 plus the gripper's kinetic energy [J] at
  // the current state (NaN-free: 0 if the state is invalid). For conservation checks.
  double energy();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hapticon::core
