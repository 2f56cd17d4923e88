// SPDX-License-Identifier: MIT
// One automated wall test of the Z-width bench (docs/haptics.md, "The wall test"): on the 7-DoF
// plant with the engine's wall (ControlLaw) and the chosen velocity source, or on the 1-DoF
// linear plant with a backward difference. Classification: haptics/zwidth_detail.hpp.
#include <cmath>
#include <memory>

#include "hapticon/core/engine/control_law.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "haptics/zwidth_detail.hpp"

namespace hapticon::core {

namespace detail {

Vec3 wallNormal(const DeviceModel& m) {
  const double g = m.gravity.g.norm();
  // Into free space: up, against gravity (a floor under the handle, as the scene's default).
  return g > 0.0 ? Vec3(-m.gravity.g / g) : Vec3(1.0, 0.0, 0.0);
}

double handleCount(const DeviceModel& m, const Vec7& q, const Vec3& n) {
  HandlePose pose;
  Mat6 J;
  Vec6 jdot;
  if (handleKinematics(m, q.head<6>(), Vec6::Zero(), pose, J, jdot) != KinStatus::Ok) return 0.0;
  double lever = 0.0;
  for (int i = 0; i < 3; ++i)
    lever = std::max(lever, std::abs(n.dot(J.col(i).head<3>())));
  return lever * 2.0 * kPi / std::ldexp(1.0, m.encoders.bits_per_turn);
}

// ---------------------------------------------------------------- the observation

void WallObserver::begin(double duration_s, double threshold_m) {
  duration = duration_s;
  threshold = threshold_m;
}

// Windows: [duration - 2, duration - 1) is the previous second, [duration - 1, duration) last.
void WallObserver::add(double t, double normal_position) {
  const double from_end = duration - t;
  if (from_end <= 1.0 + 1e-12) {
    last.add(normal_position);
    depth_sum += -normal_position;
    ++depth_count;
  } else if (from_end <= 2.0 + 1e-12) {
    previous.add(normal_position);
  }
}

void WallObserver::addWork(double t, double work) {
  if (duration - t <= 1.0 + 1e-12) energy_last += work;
}

WallTest WallObserver::classify(double decay_ratio) const {
  WallTest r;
  r.diverged = diverged;
  r.p2p_last = last.span();
  r.p2p_previous = previous.span();
  r.threshold = threshold;
  r.wall_energy_last = energy_last;
  r.mean_depth = depth_count > 0 ? depth_sum / depth_count : 0.0;
  // Unstable: diverged, or an oscillation above the threshold that is not dying out. The energy
  // the wall returned is reported, not judged: over a window that is not a whole number of
  // periods the energy stored at its ends swamps the net feed (docs/haptics.md).
  const bool oscillating = r.p2p_last > threshold;
  const bool persisting = r.p2p_last > decay_ratio * r.p2p_previous;
  r.stable = !diverged && !(oscillating && persisting);
  return r;
}

}  // namespace detail

namespace {

using detail::WallObserver;

// Joints 4-7 held by the CLI's soft joint spring (hapticon-cli run --enable-force), so the
// wrist and the gripper do not wander; the delta (joints 1-3) is free but for the wall.
const Vec7 kWristStiffness = (Vec7() << 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.05).finished();
const Vec7 kWristDamping = (Vec7() << 0.0, 0.0, 0.0, 0.02, 0.02, 0.02, 0.001).finished();
// The start pose: the `static` scenario's set point (the delta's shoulders at 0.35 rad).
const Vec7 kStartPose = (Vec7() << 0.35, 0.35, 0.35, 0.0, 0.0, 0.0, degToRad(15)).finished();
// The handle left the wall by more than this, or a joint reached its stop: diverged. Far enough
// that a stable wall's first bounce (a stiff wall launches the released handle from 2 mm deep:
// 0.5 K d^2 against the preload, 6 cm at 15000 N/m) is not taken for a divergence.
constexpr double kEscape = 0.2;  // [m]
// The 1-DoF handle deeper than this: diverged (a soft wall under the preload may sit 5 cm deep).
constexpr double kDeepest = 1.0;  // [m]

// The hand (or its absence) as the plant's world: a pure function of (t, state).
class WallWorld final : public Scenario {
 public:
  WallWorld(const ZWidthSettings& s, HandCondition hand, const Vec3& start, const Vec3& n,
            double stiffness)
      : s_(s), hand_(hand), start_(start), n_(n) {
    const HandModel& h = s.hand;
    ref_depth_ =
        h.start_gap + h.hold_force / std::max(stiffness, 1e-9) + h.hold_force / h.stiffness;
  }
  std::string_view name() const override { return "zwidth-wall"; }
  std::string_view description() const override { return "the Z-width bench's wall test"; }
  PlantState initialState(const DeviceModel&) const override { return {}; }
  Vec6 externalWrench(const DeviceModel& m, const PlantState& st) override {
    Vec6 w = Vec6::Zero();
    if (hand_ == HandCondition::Released) {
      w.head<3>() = -s_.preload_n * n_;
      return w;
    }
    const HandModel& h = s_.hand;
    HandlePose pose;
    Mat6 J;
    Vec6 jdot;
    if (handleKinematics(m, st.q.head<6>(), st.qd.head<6>(), pose, J, jdot) != KinStatus::Ok)
      return w;
    const Vec3 v = (J * st.qd.head<6>()).head<3>();
    // The reference pushes in at push_speed until it holds hold_force at the wall's equilibrium.
    const double travel = std::min(h.push_speed * st.t, ref_depth_);
    const double speed = h.push_speed * st.t < ref_depth_ ? h.push_speed : 0.0;
    const Vec3 x_ref = start_ - travel * n_;
    const Vec3 v_ref = -speed * n_;
    // The hand carries its own weight (its mass is part of the plant: grasp(), below).
    w.head<3>() = detail::handForce(h, x_ref, v_ref, pose.position, v, m.gravity.g);
    return w;
  }
  Vec7 controllerTorque(const DeviceModel&, double, const Vec7&) override { return Vec7::Zero(); }
  void configureEncoder(EncoderModel&) const override {}

 private:
  const ZWidthSettings& s_;
  HandCondition hand_;
  Vec3 start_, n_;
  double ref_depth_ = 0.0;
};

// The plant with the grasping hand's mass moving with the delta's platform.
DeviceModel grasp(const DeviceModel& m, const ZWidthSettings& s, HandCondition hand) {
  DeviceModel plant = m;
  if (hand == HandCondition::Grasping) plant.inertia.platform_mass += s.hand.mass;
  return plant;
}

std::unique_ptr<Estimator> makeSource(const DeviceModel& m, const WallTestContext& c) {
  std::unique_ptr<Estimator> e = makeFixedEstimator(c.source.estimator, m, c.rate_hz);
  for (const auto& [key, value] : c.source.parameters)
    e->setParameter(key, value);
  for (const auto& [key, value] : c.tuned)
    e->setParameter(key, value);
  return e;
}

WallTest runDeviceWall(const DeviceModel& m, const ZWidthSettings& s, const WallTestContext& c,
                       const WallTestPoint& pt) {
  const double T = 1.0 / c.rate_hz;
  const Vec3 n = detail::wallNormal(m);
  HandlePose pose0;
  if (handleForward(m, kStartPose.head<6>(), pose0) != KinStatus::Ok) {
    WallTest r;
    r.diverged = true;
    return r;
  }
  const bool released = c.hand == HandCondition::Released;
  // Released: the handle starts start_depth inside; grasped: start_gap outside.
  const double offset = released ? s.start_depth : -s.hand.start_gap;
  const Vec3 wall_point = pose0.position + offset * n;

  PlantOptions po;
  po.substeps = substepsForRate(c.rate_hz, s.substep_hz);
  PlantSimulator plant(grasp(m, s, c.hand), po);
  plant.reset(PlantState{0.0, kStartPose, Vec7::Zero()});
  EncoderModel encoder(m, s.seed);
  WallWorld world(s, c.hand, pose0.position, n, pt.stiffness);
  std::unique_ptr<Estimator> est = makeSource(m, c);
  const ControlLaw law(m);
  ControlParams params;
  params.wall_enabled = true;
  params.wall_point = wall_point;
  params.wall_normal = n;
  params.wall_stiffness = pt.stiffness;
  params.wall_damping = pt.damping;
  params.spring_mode = SpringMode::Joint;
  params.joint_setpoint = kStartPose;
  params.joint_stiffness = kWristStiffness;
  params.joint_damping = kWristDamping;

  WallObserver obs;
  obs.begin(s.duration_s, s.oscillation_counts * detail::handleCount(m, kStartPose, n));
  const long steps = std::lround(s.duration_s * c.rate_hz);
  Vec7 tau = Vec7::Zero();
  EstimatorOutput out;
  ControlInput cin;
  ControlOutput law_out;
  Vec3 wall_force = Vec3::Zero(), last_position = Vec3::Zero();
  for (long k = 0; k < steps; ++k) {
    const PlantState& st = plant.state();
    const double t = k * T;
    // The truth along the normal, and the power the wall's force puts into the handle.
    HandlePose tp;
    Mat6 tJ;
    Vec6 tjd;
    if (plant.status() != KinStatus::Ok ||
        handleKinematics(m, st.q.head<6>(), st.qd.head<6>(), tp, tJ, tjd) != KinStatus::Ok ||
        ((st.q - m.limits.lower).array() < 0.0).any() ||
        ((st.q - m.limits.upper).array() > 0.0).any()) {
      obs.diverged = true;
      break;
    }
    const double xn = n.dot(tp.position - wall_point);
    if (xn > kEscape) {
      obs.diverged = true;
      break;
    }
    // Sample, estimate (the torque applied over the step just taken), render as the engine does.
    const Vec7 y = encoder.measure(st.q);
    est->step(EstimatorInput{t, y, tau}, out);
    cin.q = out.valid ? out.q : y;
    cin.qd = out.valid ? out.qd : Vec7::Zero();
    Vec6 jdot;
    cin.handle.valid = handleKinematics(m, cin.q.head<6>(), cin.qd.head<6>(), cin.handle.pose,
                                        cin.handle.J, jdot) == KinStatus::Ok;
    cin.handle.twist = cin.handle.J * cin.qd.head<6>();
    law.compute(cin, params, law_out);
    tau = law_out.tau;
    obs.add(t, xn);
    if (k > 0) obs.addWork(t - T, wall_force.dot(tp.position - last_position));
    wall_force = law_out.wrench.head<3>();
    last_position = tp.position;
    plant.step(tau, T, &world);
  }
  return obs.classify(s.decay_ratio);
}

// The 1-DoF plant m x'' + b x' = f along the normal (x < 0: inside the wall), RK4 sub-steps,
// backward-difference velocity of the exact position, the force d cycles late.
WallTest runOneDofWall(const ZWidthSettings& s, const WallTestContext& c, const WallTestPoint& pt) {
  const OneDofPlant& p = s.one_dof;
  const double T = 1.0 / c.rate_hz;
  const bool released = c.hand == HandCondition::Released;
  const HandModel& h = s.hand;
  const double m = p.mass + (released ? 0.0 : h.mass);
  const double ref_depth = h.start_gap + h.hold_force / pt.stiffness + h.hold_force / h.stiffness;
  double x = released ? -s.start_depth : h.start_gap;
  double v = 0.0;
  const auto accel = [&](double t, double xx, double vv, double f) {
    double push = -s.preload_n;
    if (!released) {
      const bool moving = h.push_speed * t < ref_depth;
      const double x_ref = h.start_gap - std::min(h.push_speed * t, ref_depth);
      push = h.stiffness * (x_ref - xx) + h.damping * ((moving ? -h.push_speed : 0.0) - vv);
    }
    return (f + push - p.damping * vv) / m;
  };
  constexpr int kSub = 20;
  constexpr int kMaxDelay = 16;
  double line[kMaxDelay + 1] = {};  // line[j]: the force computed j cycles ago
  const int d = std::clamp(p.delay_cycles, 0, kMaxDelay);
  double y_prev = x;
  WallObserver obs;
  obs.begin(s.duration_s, 1e-6);
  const long steps = std::lround(s.duration_s * c.rate_hz);
  for (long k = 0; k < steps; ++k) {
    const double t = k * T;
    if (!std::isfinite(x) || x > kEscape || x < -kDeepest) {
      obs.diverged = true;
      break;
    }
    const double vel = (x - y_prev) / T;
    y_prev = x;
    // The linear spring-damper of the theory: it pulls as well as pushes (docs/haptics.md).
    const double f_now = pt.stiffness * (-x) - pt.damping * vel;
    for (int j = kMaxDelay; j > 0; --j)
      line[j] = line[j - 1];
    line[0] = f_now;
    const double f = line[d];
    obs.add(t, x);
    const double x_start = x;
    const double hs = T / kSub;
    for (int i = 0; i < kSub; ++i) {
      const double ti = t + i * hs;
      const double a1 = accel(ti, x, v, f);
      const double a2 = accel(ti + hs / 2, x + hs / 2 * v, v + hs / 2 * a1, f);
      const double a3 = accel(ti + hs / 2, x + hs / 2 * (v + hs / 2 * a1), v + hs / 2 * a2, f);
      const double a4 = accel(ti + hs, x + hs * (v + hs / 2 * a2), v + hs * a3, f);
      const double v1 = v, v2 = v + hs / 2 * a1, v3 = v + hs / 2 * a2, v4 = v + hs * a3;
      x += hs / 6 * (v1 + 2 * v2 + 2 * v3 + v4);
      v += hs / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
    }
    obs.addWork(t, f * (x - x_start));
  }
  return obs.classify(s.decay_ratio);
}

}  // namespace

WallTest runWallTest(const DeviceModel& model, const ZWidthSettings& settings,
                     const WallTestContext& c, const WallTestPoint& point) {
  ZWidthSettings s = settings;
  if (s.decay_ratio == 0.0) s.decay_ratio = c.plant == ZWidthPlant::OneDof ? 0.999 : 0.95;
  if (c.plant == ZWidthPlant::OneDof) return runOneDofWall(s, c, point);
  return runDeviceWall(model, s, c, point);
}

}  // namespace hapticon::core
