// SPDX-License-Identifier: MIT
#include "hapticon/core/teleop/teleop_bench.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "hapticon/core/engine/external_wrench.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core::teleop {

namespace {

constexpr int kMasterSubsteps = 4;
constexpr double kSettle = 1.0;        // stability is judged from 1 s after contact [s]
constexpr double kSteadyWindow = 0.5;  // the steady force: the last 0.5 s of a hold [s]
constexpr double kLateWindow = 1.0;    // the sustained oscillation: the last 1 s of a hold [s]

// The handle point held by the hand, pushed by the network's force.
struct MasterPlant {
  Mat3 inverse_mass;
  double damping = 0.0;
  double hand_k = 0.0, hand_b = 0.0;
  Vec3 x = Vec3::Zero(), v = Vec3::Zero();

  void integrate(const Vec3& network_force, const HandTarget& hand, double period) {
    const double h = period / kMasterSubsteps;
    for (int i = 0; i < kMasterSubsteps; ++i) {
      const Vec3 grasp = hand_k * (hand.position - x) + hand_b * (hand.velocity - v);
      const Vec3 f = network_force + grasp - damping * v;
      v += h * (inverse_mass * f);
      x += h * v;
    }
  }
};

// Range of a vector signal over a window, per axis.
struct Range {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -Vec3::Constant(std::numeric_limits<double>::infinity());
  void add(const Vec3& x) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  double peakToPeak() const { return std::isfinite(lo(0)) ? (hi - lo).maxCoeff() : 0.0; }
};

// The contact holds (wall or soft) of the script: each from the approach to the end of its hold.
struct HoldTracker {
  struct Hold {
    bool in_hold = false;
    double contact_since = -1.0;  // time of the first contact in the approach or hold [s]
    Range range;                  // the handle from 1 s after that contact
    Range late;                   // the handle over the hold's last second
    double hand_sum = 0.0, remote_sum = 0.0;
    int steady_n = 0;
  };
  Hold now;
  std::vector<std::pair<double, double>> steady;  // mean (hand, remote) force per hold [N]
  double worst_pp = 0.0;
  double worst_late_pp = 0.0;
  int holds_with_contact = 0;

  // One cycle; time_left: until the hold ends [s].
  void update(bool approach_or_hold, bool hold, bool contact, double t, double time_left,
              const Vec3& handle, double hand_force, double remote_force) {
    if (!approach_or_hold) {
      finish();
      return;
    }
    if (contact && now.contact_since < 0.0) now.contact_since = t;
    if (!hold || now.contact_since < 0.0) return;
    now.in_hold = true;
    if (t >= now.contact_since + kSettle) now.range.add(handle);
    if (time_left <= kLateWindow) now.late.add(handle);
    if (time_left <= kSteadyWindow) {
      now.hand_sum += hand_force;
      now.remote_sum += remote_force;
      ++now.steady_n;
    }
  }
  void finish() {
    if (now.in_hold) {
      ++holds_with_contact;
      worst_pp = std::max(worst_pp, now.range.peakToPeak());
      worst_late_pp = std::max(worst_late_pp, now.late.peakToPeak());
      if (now.steady_n > 0)
        steady.emplace_back(now.hand_sum / now.steady_n, now.remote_sum / now.steady_n);
    }
    now = Hold{};
  }
};

// The engine's external wrench path for the master: the newest command that arrived, through
// the shaper, then the passivity half.
struct MasterSide {
  ExternalWrenchShaper shaper;
  MasterPort port;
  std::uint64_t last_seq = 0;
  Vec3 held = Vec3::Zero();  // the force over the current cycle [N]

  MasterSide(const MasterParams& p, double period) : shaper(p.limits, period) {
    port.params() = p.port;
  }
};

void checkOptions(const BenchOptions& o) {
  validate(o.forward, "forward link");
  validate(o.backward, "backward link");
  const MasterParams& m = o.master;
  if (!(m.rate_hz >= 100.0 && m.rate_hz <= 10000.0))
    throw std::invalid_argument("master.rate_hz: expected 100 to 10000 [Hz]");
  if (std::abs(1.0 / m.rate_hz - o.robot.period) > 1e-12)
    throw std::invalid_argument("robot.period: expected the master's period 1/rate_hz");
  if (!m.mass.allFinite() || m.mass.determinant() <= 0.0)
    throw std::invalid_argument("master.mass: expected a positive definite inertia [kg]");
  if (!(m.force_scale >= 0.1 && m.force_scale <= 10.0))
    throw std::invalid_argument("master.force_scale: expected 0.1 to 10");
  if (!(o.script.cycles >= 1 && o.script.cycles <= 100))
    throw std::invalid_argument("script.cycles: expected 1 to 100");
}

}  // namespace

Mat3 reflectedMass(const DeviceModel& model, const Vec7& q) {
  const Vec6 q6 = q.head<6>();
  DynamicsWorkspace ws;
  if (computeInertia(model, q6, ws) != KinStatus::Ok)
    throw std::invalid_argument("reflectedMass: the inertia cannot be computed at this pose");
  Mat6 J;
  handleJacobian(model, ws, J);
  const Eigen::Matrix<double, 3, 6> Jv = J.topRows<3>();
  const Mat3 inv = Jv * ws.terms.B.inverse() * Jv.transpose();
  return inv.inverse();
}

namespace {

// Figures gathered over a run, per cycle.
struct Metrics {
  HoldTracker wall, soft;
  double force_sq = 0.0, track_sq = 0.0;
  std::uint64_t force_n = 0, track_n = 0;
  double drift_max = 0.0, peak_hand = 0.0, peak_remote = 0.0, peak_speed = 0.0;

  void record(double t, ScriptPhase phase, const Vec3& handle, const Vec3& velocity,
              const Vec3& hand_force, const RobotStatus& rs, double force_scale,
              double motion_scale) {
    const double hand = hand_force.norm();
    const double remote = force_scale * rs.contact_force.norm();
    const double tau = std::fmod(t, 10.0);
    const bool wall_phase = phase == ScriptPhase::WallApproach || phase == ScriptPhase::WallHold;
    const bool soft_phase = phase == ScriptPhase::SoftApproach || phase == ScriptPhase::SoftHold;
    wall.update(wall_phase, phase == ScriptPhase::WallHold, rs.wall_contact, t, kWallHoldEnd - tau,
                handle, hand, remote);
    soft.update(soft_phase, phase == ScriptPhase::SoftHold, rs.soft_contact, t, kSoftHoldEnd - tau,
                handle, hand, remote);
    if (phase == ScriptPhase::WallHold && rs.wall_contact) {
      force_sq += (hand_force - force_scale * rs.contact_force).squaredNorm();
      ++force_n;
    }
    if (phase == ScriptPhase::Free && !rs.wall_contact && !rs.soft_contact) {
      track_sq += (rs.position - motion_scale * handle).squaredNorm();
      ++track_n;
    }
    drift_max = std::max(drift_max, rs.drift());
    peak_hand = std::max(peak_hand, hand);
    peak_remote = std::max(peak_remote, remote);
    peak_speed = std::max(peak_speed, velocity.norm());
  }

  void finish(BenchResult& r) {
    wall.finish();
    soft.finish();
    r.wall_oscillation_pp = wall.worst_pp;
    r.wall_oscillation_late_pp = wall.worst_late_pp;
    r.soft_oscillation_pp = soft.worst_pp;
    r.wall_holds = wall.holds_with_contact;
    r.force_error = wall.steady.empty() ? 1.0 : 0.0;
    for (const auto& [hand, remote] : wall.steady) {
      const double err = remote > 0.0 ? std::abs(hand - remote) / remote : 1.0;
      if (err >= r.force_error) {
        r.force_error = err;
        r.hand_force = hand;
        r.remote_force = remote;
      }
    }
    r.contact_force_rms_error = force_n > 0 ? std::sqrt(force_sq / force_n) : 0.0;
    r.free_tracking_rms = track_n > 0 ? std::sqrt(track_sq / track_n) : 0.0;
    r.drift_max = drift_max;
    r.peak_hand_force = peak_hand;
    r.peak_remote_force = peak_remote;
    r.peak_handle_speed = peak_speed;
  }
};

// One run: the master's cycle, the robot's period and the hand's motion in one time base.
class Bench {
 public:
  explicit Bench(const BenchOptions& o)
      : o_(o),
        T_(1.0 / o.master.rate_hz),
        robot_(robotParams(o), o.environment),
        master_(masterParams(o), T_),
        plant_{o.master.mass.inverse(), o.master.damping, o.master.hand_stiffness,
               o.master.hand_damping},
        forward_(o.forward, o.seed * 2 + 1),
        backward_(o.backward, o.seed * 2 + 2),
        script_(o.script) {}

  BenchResult run() {
    const auto cycles = static_cast<std::uint64_t>(std::llround(script_.duration() / T_));
    Metrics m;
    for (std::uint64_t k = 0; k < cycles; ++k) {
      const double t = static_cast<double>(k) * T_;
      const Vec3 x = plant_.x;
      const Vec3 dx = masterCycle(k, t);
      robotPeriod(t);
      ScriptPhase phase = ScriptPhase::Free;
      const HandTarget hand = script_.at(t, &phase);
      plant_.integrate(master_.held, hand, T_);
      m.record(t, phase, x, dx / T_, master_.held, robot_.status(), o_.master.force_scale,
               o_.robot.motion_scale);
    }
    BenchResult r;
    m.finish(r);
    summarise(r, cycles);
    return r;
  }

 private:
  static RobotParams robotParams(const BenchOptions& o) {
    RobotParams rp = o.robot;
    rp.passivity = o.layer;
    rp.drift_compensation = o.layer && o.robot.drift_compensation;
    rp.force_scale = o.master.force_scale;
    return rp;
  }
  static MasterParams masterParams(const BenchOptions& o) {
    MasterParams mp = o.master;
    mp.port.enabled = o.layer && o.master.port.enabled;
    return mp;
  }

  // The master's cycle at t: sample, observe the last period, take the newest command through
  // the command path, render, send the state. Returns the handle's displacement over the last
  // period [m].
  Vec3 masterCycle(std::uint64_t k, double t) {
    const Vec3 x = plant_.x;
    const Vec3 dx = x - x_prev_;
    x_prev_ = x;
    master_.port.observe(master_.held, dx, T_);
    takeCommands(t);
    Vec6 w;
    double gripper_torque = 0.0;
    master_.shaper.step(true, w, gripper_torque);
    // The velocity at the sample: the last period's mean (the backward difference) carried half a
    // period on by the last change.
    const Vec3 v = (1.5 * dx - 0.5 * dx_prev_) / T_;
    dx_prev_ = dx;
    master_.held = master_.port.limit(w.head<3>(), v, T_);
    forward_.push(t, MasterSample{k + 1, t, x, master_.held, 0});
    return dx;
  }

  // The commands that arrived by t: the newest goes to the shaper (the receiver's order rule
  // drops older ones, the engine's slot keeps the last).
  void takeCommands(double t) {
    RobotCommand cmd;
    bool fresh = false;
    ExternalWrenchCommand ext;
    while (backward_.pop(t, cmd)) {
      if (cmd.seq <= master_.last_seq) continue;
      master_.last_seq = cmd.seq;
      ext.sender = 1;
      ext.seq = cmd.seq;
      ext.wrench.head<3>() = o_.master.force_scale * cmd.force;
      fresh = true;
      if (o_.two_port) master_.port.remoteInput(cmd.energy_in);
    }
    if (fresh) master_.shaper.accept(ext, 0.0);
  }

  // The robot's period at the same time: the samples that arrived, a step, the command back.
  void robotPeriod(double t) {
    MasterSample s;
    while (forward_.pop(t, s))
      robot_.receive(s);
    backward_.push(t + T_, robot_.step());
  }

  void summarise(BenchResult& r, std::uint64_t cycles) const {
    const RobotStatus& rs = robot_.status();
    r.duration = static_cast<double>(cycles) * T_;
    r.cycles = cycles;
    r.observer_min = master_.port.minEnergy();
    r.observer_end = master_.port.energy();
    r.dissipated_master = master_.port.dissipated();
    r.dissipated_robot = rs.passivity.dissipated;
    r.drift_end = (rs.target - rs.position).norm();
    r.forward_sent = forward_.link().sent();
    r.forward_lost = forward_.link().lost();
    r.backward_sent = backward_.link().sent();
    r.backward_lost = backward_.link().lost();
    r.command_timeouts = master_.shaper.state().timeouts;
    r.robot_holds = rs.registrations > 0 ? rs.registrations - 1 : 0;
    r.master_active_cycles = master_.port.activeCycles();
    r.robot_active_steps = rs.passivity.active_steps;
    r.stable = r.wall_holds > 0 && r.wall_oscillation_pp <= 0.5e-3 && r.observer_min >= -1e-3;
  }

  const BenchOptions& o_;
  double T_;
  RemoteRobot robot_;
  MasterSide master_;
  MasterPlant plant_;
  DelayLine<MasterSample> forward_;
  DelayLine<RobotCommand> backward_;
  TeleopScript script_;
  Vec3 x_prev_ = Vec3::Zero();
  Vec3 dx_prev_ = Vec3::Zero();
};

}  // namespace

BenchResult runTeleopBench(const BenchOptions& o) {
  checkOptions(o);
  return Bench(o).run();
}

}  // namespace hapticon::core::teleop
