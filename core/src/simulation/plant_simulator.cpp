// SPDX-License-Identifier: MIT
#include "hapticon/core/simulation/plant_simulator.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace hapticon::core {

namespace {

// Full state as one vector: q (7) then qd (7).
using Vec14 = Eigen::Matrix<double, 14, 1>;

// One-sided damped spring outside [lower, upper]: pushes back into the range, never pulls
// toward the stop (the damping part is clipped so the total always points inward).
double endStopTorque(double q, double qd, double lower, double upper, double k, double b) {
  if (q > upper) {
    const double tau = -k * (q - upper) - b * qd;
    return tau < 0.0 ? tau : 0.0;
  }
  if (q < lower) {
    const double tau = -k * (q - lower) - b * qd;
    return tau > 0.0 ? tau : 0.0;
  }
  return 0.0;
}

}  // namespace

struct PlantSimulator::Impl {
  DeviceModel model;        // as given (returned by model())
  DeviceModel plant_model;  // as integrated (springs off when options.springs is false)
  PlantOptions options;
  PlantState state;
  KinStatus status = KinStatus::Ok;
  double failure_time = 0.0;
  DynamicsWorkspace ws;

  Impl(const DeviceModel& m, const PlantOptions& o) : model(m), plant_model(m), options(o) {
    if (!options.springs) plant_model.springs.enabled = false;
    if (options.drives) {
      delay = std::clamp(m.drives.compute_delay_cycles, 0, kMaxDelay);
      bandwidth_hz = m.drives.current_loop_bandwidth_hz;
    }
  }

  // ---- Drives: a delay line of whole steps, then the current loop's first-order lag.
  static constexpr int kMaxDelay = 4;
  int delay = 0;
  double bandwidth_hz = 0.0;               // 0: ideal current loop
  std::array<Vec7, kMaxDelay + 1> line{};  // line[0]: the newest command
  Vec7 lagged = Vec7::Zero();              // the current loop's output at the step's start [N·m]

  void resetDrives() {
    for (Vec7& v : line)
      v.setZero();
    lagged.setZero();
  }
  // The command due now: tau_m itself, or the one `delay` steps before.
  Vec7 dueCommand(const Vec7& tau_m) const { return delay == 0 ? tau_m : line[delay - 1]; }
  // The lag's exact response to a command u held over dt, from `lagged`: its mean over the
  // step and its end value (a = 2 pi f_c dt; mean = u + (y0 - u)(1 - e^-a)/a).
  void lagStep(const Vec7& u, double dt, Vec7& mean, Vec7& end) const {
    if (bandwidth_hz <= 0.0 || !(dt > 0.0)) {
      mean = u;
      end = u;
      return;
    }
    const double a = 2.0 * 3.14159265358979323846 * bandwidth_hz * dt;
    const double decay = std::exp(-a);
    const double share = -std::expm1(-a) / a;
    mean = u + (lagged - u) * share;
    end = u + (lagged - u) * decay;
  }
  Vec7 applied(const Vec7& tau_m, double dt) const {
    Vec7 mean, end;
    lagStep(dueCommand(tau_m), dt, mean, end);
    return mean;
  }
  // Commits one step of the drives for command tau_m; returns the torque to hold.
  Vec7 advanceDrives(const Vec7& tau_m, double dt) {
    Vec7 mean, end;
    lagStep(dueCommand(tau_m), dt, mean, end);
    lagged = end;
    for (int i = kMaxDelay; i > 0; --i)
      line[i] = line[i - 1];
    line[0] = tau_m;
    return mean;
  }
  double last_dt = 0.0;  // the last step's length, for appliedTorque() between steps

  // Friction and end-stop torque on joint i [N·m].
  double passiveTorque(int i, double q, double qd) const {
    double tau = 0.0;
    if (options.friction) {
      tau -= plant_model.friction.viscous(i) * qd;
      const double c = plant_model.friction.coulomb(i);
      if (c != 0.0) tau -= c * std::tanh(qd / options.coulomb_velocity_eps);
    }
    if (options.end_stops) {
      tau += endStopTorque(q, qd, plant_model.limits.lower(i), plant_model.limits.upper(i),
                           options.stop_stiffness, options.stop_damping);
    }
    return tau;
  }

  // Accelerations at (t, q, qd) under motor torques tau_m; fills the external torques when asked.
  // The wrench's joint torques J_h^T w join the right-hand side of one Cholesky solve of B, with
  // J_h built from the delta state and wrist frames the dynamics already computed.
  KinStatus accel(double t, const Vec7& q, const Vec7& qd, const Vec7& tau_m, Scenario* world,
                  Vec7& qdd, PlantTruth* truth) {
    if (!q.allFinite() || !qd.allFinite() || !tau_m.allFinite()) return KinStatus::NotFinite;
    const Vec6 q6 = q.head<6>();
    const Vec6 qd6 = qd.head<6>();
    Vec6 wrench = Vec6::Zero();
    double grip_ext = 0.0;
    if (world != nullptr) {
      const PlantState s{t, q, qd};
      wrench = world->externalWrench(plant_model, s);
      grip_ext = world->gripperExternalTorque(plant_model, s);
      if (!wrench.allFinite() || !std::isfinite(grip_ext)) return KinStatus::NotFinite;
    }
    Vec6 tau = tau_m.head<6>();
    for (int i = 0; i < kModelJoints; ++i)
      tau(i) += passiveTorque(i, q(i), qd(i));
    Vec6 qdd6;
    Vec6 tau_ext;
    const KinStatus st = forwardDynamics(plant_model, q6, qd6, tau, wrench, ws, qdd6, tau_ext);
    if (st != KinStatus::Ok) return st;
    const double tau7 = tau_m(6) + grip_ext + passiveTorque(6, q(6), qd(6));
    qdd.head<6>() = qdd6;
    qdd(6) = tau7 / plant_model.inertia.gripper_inertia;
    if (!qdd.allFinite()) return KinStatus::NotFinite;
    if (truth != nullptr) {
      truth->tau_ext = tau_ext;
      truth->wrench = wrench;
      truth->gripper_tau_ext = grip_ext;
    }
    return KinStatus::Ok;
  }

  // The last truth() evaluation, reused as the first RK4 stage of a step() from the same time,
  // state, torque and world (the same function of the same arguments: bit-identical).
  struct Evaluation {
    bool valid = false;
    double t = 0.0;
    Vec7 q, qd, tau_m, qdd;
    const Scenario* world = nullptr;
  };
  Evaluation last_eval;

  bool reuse(double t, const Vec7& q, const Vec7& qd, const Vec7& tau_m, const Scenario* world,
             Vec7& qdd) const {
    const Evaluation& e = last_eval;
    if (!e.valid || e.t != t || e.world != world || e.q != q || e.qd != qd || e.tau_m != tau_m)
      return false;
    qdd = e.qdd;
    return true;
  }

  // Derivative of the full state x = (q, qd).
  KinStatus deriv(double t, const Vec14& x, const Vec7& tau_m, Scenario* world, Vec14& dx) {
    Vec7 qdd;
    const Vec7 q = x.head<7>();
    const Vec7 qd = x.tail<7>();
    const KinStatus st = accel(t, q, qd, tau_m, world, qdd, nullptr);
    if (st != KinStatus::Ok) return st;
    dx.head<7>() = qd;
    dx.tail<7>() = qdd;
    return KinStatus::Ok;
  }

  // The latest state at which the dynamics were evaluated successfully (the start of a sub-step
  // whose first stage succeeded, or a truth() state): where a failure leaves the simulator. The
  // end of a sub-step is not evaluated until the next one starts, so it may be invalid itself.
  PlantState last_valid;

  // Stops integrating: the state goes back to the last valid one.
  void fail(KinStatus st) {
    state = last_valid;
    status = st;
    failure_time = state.t;
  }

  void step(const Vec7& tau_cmd, double dt, Scenario* world) {
    if (status != KinStatus::Ok) return;
    if (!tau_cmd.allFinite() || !std::isfinite(dt)) {
      fail(KinStatus::NotFinite);
      return;
    }
    last_dt = dt;
    const Vec7 tau_m = advanceDrives(tau_cmd, dt);
    const int n = options.substeps > 0 ? options.substeps : 1;
    const double h = dt / n;
    const double t0 = state.t;
    Vec14 x;
    x << state.q, state.qd;
    Vec14 k1, k2, k3, k4;
    for (int k = 0; k < n; ++k) {
      // Stage times from the step start so that n sub-steps end exactly at t0 + dt.
      const double t = t0 + k * h;
      KinStatus st = KinStatus::Ok;
      Vec7 qdd0;
      if (k == 0 && reuse(t, state.q, state.qd, tau_m, world, qdd0)) {
        // truth() evaluated this very stage (and recorded the state as valid).
        k1 << state.qd, qdd0;
      } else {
        st = deriv(t, x, tau_m, world, k1);
        if (st == KinStatus::Ok) last_valid = PlantState{t, x.head<7>(), x.tail<7>()};
      }
      if (st == KinStatus::Ok) st = deriv(t + 0.5 * h, x + (0.5 * h) * k1, tau_m, world, k2);
      if (st == KinStatus::Ok) st = deriv(t + 0.5 * h, x + (0.5 * h) * k2, tau_m, world, k3);
      if (st == KinStatus::Ok) st = deriv(t + h, x + h * k3, tau_m, world, k4);
      Vec14 next;
      if (st == KinStatus::Ok) {
        next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        if (!next.allFinite()) st = KinStatus::NotFinite;
      }
      if (st != KinStatus::Ok) {
        fail(st);
        return;
      }
      x = next;
    }
    state.t = t0 + dt;
    state.q = x.head<7>();
    state.qd = x.tail<7>();
    last_eval.valid = false;
  }
};

int substepsForRate(double rate_hz, double substep_hz) {
  if (!(rate_hz > 0.0) || !(substep_hz > 0.0)) return 1;
  // The 1e-9 keeps exact ratios (10000 / 1000) from rounding up to the next integer.
  const double n = std::ceil(substep_hz / rate_hz - 1e-9);
  return n < 1.0 ? 1 : (n > 1e6 ? 1000000 : static_cast<int>(n));
}

PlantSimulator::PlantSimulator(const DeviceModel& model, PlantOptions options)
    : impl_(std::make_unique<Impl>(model, options)) {}
PlantSimulator::~PlantSimulator() = default;
PlantSimulator::PlantSimulator(PlantSimulator&&) noexcept = default;
PlantSimulator& PlantSimulator::operator=(PlantSimulator&&) noexcept = default;

void PlantSimulator::reset(const PlantState& s) {
  impl_->last_eval.valid = false;
  impl_->resetDrives();
  impl_->state = s;
  impl_->last_valid = s;
  impl_->status = KinStatus::Ok;
  impl_->failure_time = 0.0;
  if (!s.q.allFinite() || !s.qd.allFinite() || !std::isfinite(s.t)) {
    impl_->state = PlantState{};
    impl_->last_valid = PlantState{};
    impl_->fail(KinStatus::NotFinite);
  }
}

void PlantSimulator::step(const Vec7& tau_m, double dt, Scenario* world) {
  impl_->step(tau_m, dt, world);
}

const PlantState& PlantSimulator::state() const {
  return impl_->state;
}

Vec7 PlantSimulator::appliedTorque(const Vec7& tau_m) const {
  return impl_->applied(tau_m, impl_->last_dt);
}

PlantTruth PlantSimulator::truth(const Vec7& tau_cmd, Scenario* world) {
  // The truth is at the torque the joints feel (the drives' output), not the command.
  const Vec7 tau_m = impl_->applied(tau_cmd, impl_->last_dt);
  PlantTruth truth;
  truth.state = impl_->state;
  if (impl_->status != KinStatus::Ok) return truth;
  Vec7 qdd;
  const KinStatus st =
      impl_->accel(impl_->state.t, impl_->state.q, impl_->state.qd, tau_m, world, qdd, &truth);
  if (st != KinStatus::Ok) {
    impl_->fail(st);
    truth.state = impl_->state;
    truth.tau_ext.setZero();
    truth.wrench.setZero();
    truth.gripper_tau_ext = 0.0;
    return truth;
  }
  truth.qdd = qdd;
  impl_->last_valid = impl_->state;
  Impl::Evaluation& e = impl_->last_eval;
  e.valid = true;
  e.t = impl_->state.t;
  e.q = impl_->state.q;
  e.qd = impl_->state.qd;
  e.tau_m = tau_m;
  e.qdd = qdd;
  e.world = world;
  return truth;
}

const DeviceModel& PlantSimulator::model() const {
  return impl_->model;
}
const PlantOptions& PlantSimulator::options() const {
  return impl_->options;
}
KinStatus PlantSimulator::status() const {
  return impl_->status;
}
double PlantSimulator::failureTime() const {
  return impl_->failure_time;
}

double PlantSimulator::energy() {
  const PlantState& s = impl_->state;
  const DeviceModel& m = impl_->plant_model;
  const Vec6 q6 = s.q.head<6>();
  const Vec6 qd6 = s.qd.head<6>();
  double V = 0.0;
  if (impl_->status != KinStatus::Ok || potentialEnergy(m, q6, V) != KinStatus::Ok) return 0.0;
  const double T = kineticEnergy(m, q6, qd6, impl_->ws);
  const double grip = 0.5 * m.inertia.gripper_inertia * s.qd(6) * s.qd(6);
  const double total = T + V + springEnergy(m, q6) + grip;
  return std::isfinite(total) ? total : 0.0;
}

}  // namespace hapticon::core
