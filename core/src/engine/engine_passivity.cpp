// SPDX-License-Identifier: MIT
// The engine's passivity stage (docs/architecture.md, "One engine cycle", step 7; the reasoning
// in docs/haptics.md, "Passivity that adapts"): one time-domain passivity port per rendering
// path, the control law's environment (wall and Cartesian spring) and the external command
// path (clients and the haptic scene). Runs on the worker: no allocation, lock or I/O.
#include <algorithm>

#include "hapticon/core/engine/engine.hpp"

namespace hapticon::core {

void Engine::startPort(PassivityPort& port, const Vec3& stored) {
  port.active_before += port.controller.activeCycles();
  port.dissipated_before += port.observer.totalDissipated();
  port.observer.reset(stored);
  port.controller.reset();
  port.observing = true;
  ++port.resets;
}

void Engine::passivityStage(bool render_environment, bool render_external, ControlInput& cin) {
  const bool valid = handle_.valid;
  const Vec3 p = handle_.pose.position;
  const Vec3 v = handle_.twist.head<3>();  // the estimate the rendering uses

  // The period now ending: the forces each path held over it against the handle's displacement
  // over it (the primary estimate's positions, the rendering's own).
  if (valid && have_passivity_position_) {
    const Vec3 d = p - passivity_position_;
    if (env_port_.observing) env_port_.observer.step(env_port_.held, env_port_.held_pc, d);
    if (ext_port_.observing) ext_port_.observer.step(ext_port_.held, ext_port_.held_pc, d);
  }
  passivity_position_ = p;
  have_passivity_position_ = valid;

  // A path is observed while it renders. Its observation starts over when it begins to, and for
  // the environment also when its parameters change (the wall moved: what it stores changed),
  // with what it stores at the handle now as the credit.
  const ControlParams& cp = control_params_;
  const bool env_renders = render_environment && valid &&
                           (cp.wall_enabled || cp.spring_mode == SpringMode::Cartesian);
  if (!env_renders || environment_changed_) env_port_.observing = false;
  environment_changed_ = false;
  if (env_renders && !env_port_.observing) startPort(env_port_, environmentStoredEnergy(cp, p));
  const bool ext_renders = render_external && valid && external_.state().active;
  if (!ext_renders) {
    ext_port_.observing = false;
  } else if (!ext_port_.observing) {
    startPort(ext_port_, Vec3::Zero());  // a client's rendering stores nothing the engine knows
  }

  // The controllers, with the velocity estimate and the caps: the environment's correction
  // alone within the per-axis force cap, the external path's with the shaped command. The
  // environment's storage is known (its potential at the handle), so its controller acts on the
  // energy dissipated so far; the external path's is not, so on the port's energy.
  const Vec3& cap = model_.commands.force_cap;
  env_port_.correction = PassivityCorrection{};
  if (env_port_.observing) {
    env_port_.correction =
        env_port_.controller.correct(cp.environment_passivity, env_port_.observer, v, period_,
                                     Vec3::Zero(), cap, environmentStoredEnergy(cp, p));
  }
  ext_port_.correction = PassivityCorrection{};
  if (ext_port_.observing) {
    ext_port_.correction =
        ext_port_.controller.correct(cp.external_passivity, ext_port_.observer, v, period_,
                                     cin.external_wrench.head<3>(), cap);
  }
  cin.environment_correction = env_port_.correction.force;
  cin.external_wrench.head<3>() += ext_port_.correction.force;
}

void Engine::holdPassivity(bool environment_written, bool external_written,
                           double predicted_scale, bool predicted, const ControlInput& cin) {
  const auto hold = [&](PassivityPort& port, bool written, const Vec3& rendered) {
    if (!written) {
      port.held.setZero();
      port.held_pc.setZero();
    } else if (predicted) {  // the torque is the last fresh one, scaled toward zero
      port.held = port.fresh * predicted_scale;
      port.held_pc = port.fresh_pc * predicted_scale;
    } else {
      port.held = rendered - port.correction.force;
      port.held_pc = port.correction.force;
      port.fresh = port.held;
      port.fresh_pc = port.held_pc;
    }
  };
  hold(env_port_, environment_written && env_port_.observing, control_out_.wrench.head<3>());
  hold(ext_port_, external_written && ext_port_.observing, cin.external_wrench.head<3>());
}

void Engine::publishPassivity(TelemetrySample& s) {
  const auto fill = [](PassivityTelemetry& t, PassivityPort& port, const PassivityParams& params,
                       PassivityAtomics& a) {
    const PassivityObserver& o = port.observer;
    t.observing = port.observing;
    t.enabled = params.enabled;
    t.active = port.observing && port.correction.active;
    t.energy = port.observing ? o.energy() : Vec3::Zero();
    t.energy_total = port.observing ? o.totalEnergy() : 0.0;
    t.dissipated = port.observing ? o.dissipated() : Vec3::Zero();
    t.dissipated_total = port.observing ? o.totalDissipated() : 0.0;
    t.min_energy_total = port.observing ? o.minTotalEnergy() : 0.0;
    t.damping = port.correction.damping;
    t.correction = port.correction.force;
    t.power = port.correction.power;
    t.active_cycles = port.controller.activeCycles();
    t.resets = port.resets;
    if (port.observing) port.min_energy = std::min(port.min_energy, o.minTotalEnergy());
    a.enabled.store(params.enabled, std::memory_order_relaxed);
    a.energy.store(t.energy_total, std::memory_order_relaxed);
    a.min_energy.store(port.min_energy, std::memory_order_relaxed);
    a.dissipated.store(port.dissipated_before + o.totalDissipated(), std::memory_order_relaxed);
    a.active_cycles.store(port.active_before + port.controller.activeCycles(),
                          std::memory_order_relaxed);
    a.observations.store(port.resets, std::memory_order_relaxed);
  };
  fill(s.passivity_environment, env_port_, control_params_.environment_passivity, env_passivity_);
  fill(s.passivity_external, ext_port_, control_params_.external_passivity, ext_passivity_);
}

}  // namespace hapticon::core
