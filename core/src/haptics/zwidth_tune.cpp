// SPDX-License-Identifier: MIT
// The self-tuned velocity source's warm-up (docs/haptics.md, "How the nmkf is tuned"): the
// estimator's own self-tuning (adapt = 1, synchronous) runs alongside a wall that the grasping
// hand taps for kWarmupS, rendered with the 20 ms window; its adapted parameters are then fixed
// for every wall test of that rate.
#include <cmath>
#include <memory>

#include "hapticon/core/engine/control_law.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "haptics/zwidth_detail.hpp"

namespace hapticon::core::detail {

namespace {

constexpr double kWarmupS = 8.0;          // four of the self-tuning's 2 s windows
constexpr double kTapAmplitude = 0.008;   // the hand's reference travel [m]
constexpr double kTapHz = 1.5;            // taps per second
constexpr double kTapWallDepth = 0.003;   // the wall's surface below the start [m]
constexpr double kTapStiffness = 1000.0;  // [N/m]
constexpr double kTapDamping = 2.0;       // [N·s/m]
const Vec7 kPose = (Vec7() << 0.35, 0.35, 0.35, 0.0, 0.0, 0.0, degToRad(15)).finished();

// The grasping hand's spring-damper to a reference that moves up and down through the wall.
class TapWorld final : public Scenario {
 public:
  TapWorld(const HandModel& h, const Vec3& start, const Vec3& n) : h_(h), start_(start), n_(n) {}
  std::string_view name() const override { return "zwidth-warmup"; }
  std::string_view description() const override { return "the self-tuning warm-up's taps"; }
  PlantState initialState(const DeviceModel&) const override { return {}; }
  Vec6 externalWrench(const DeviceModel& m, const PlantState& st) override {
    Vec6 w = Vec6::Zero();
    HandlePose pose;
    Mat6 J;
    Vec6 jdot;
    if (handleKinematics(m, st.q.head<6>(), st.qd.head<6>(), pose, J, jdot) != KinStatus::Ok)
      return w;
    const double wt = 2.0 * kPi * kTapHz * st.t;
    const Vec3 x_ref = start_ - n_ * (kTapAmplitude * 0.5 * (1.0 - std::cos(wt)));
    const Vec3 v_ref = -n_ * (kTapAmplitude * 0.5 * 2.0 * kPi * kTapHz * std::sin(wt));
    const Vec3 v = (J * st.qd.head<6>()).head<3>();
    w.head<3>() = detail::handForce(h_, x_ref, v_ref, pose.position, v, m.gravity.g);
    return w;
  }
  Vec7 controllerTorque(const DeviceModel&, double, const Vec7&) override { return Vec7::Zero(); }
  void configureEncoder(EncoderModel&) const override {}

 private:
  HandModel h_;
  Vec3 start_, n_;
};

}  // namespace

std::vector<std::pair<std::string, double>> selfTuneOnWarmup(const DeviceModel& m,
                                                             const ZWidthSettings& s,
                                                             const VelocitySource& source,
                                                             double rate_hz) {
  const double T = 1.0 / rate_hz;
  const Vec3 n = wallNormal(m);
  HandlePose pose0;
  if (handleForward(m, kPose.head<6>(), pose0) != KinStatus::Ok) return {};
  DeviceModel plant_model = m;
  plant_model.inertia.platform_mass += s.hand.mass;
  PlantOptions po;
  po.substeps = substepsForRate(rate_hz, s.substep_hz);
  PlantSimulator plant(plant_model, po);
  plant.reset(PlantState{0.0, kPose, Vec7::Zero()});
  EncoderModel encoder(m, s.seed);
  TapWorld world(s.hand, pose0.position, n);

  std::unique_ptr<Estimator> renderer = makeFixedEstimator("window", m, rate_hz);
  std::unique_ptr<Estimator> tuning = makeEstimator(source.estimator, m, rate_hz);
  for (const auto& [key, value] : source.parameters)
    tuning->setParameter(key, value);
  tuning->setParameter("adapt", 1.0);

  const ControlLaw law(m);
  ControlParams params;
  params.wall_enabled = true;
  params.wall_point = pose0.position - kTapWallDepth * n;
  params.wall_normal = n;
  params.wall_stiffness = kTapStiffness;
  params.wall_damping = kTapDamping;
  params.spring_mode = SpringMode::Joint;
  params.joint_setpoint = kPose;
  params.joint_stiffness << 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.05;
  params.joint_damping << 0.0, 0.0, 0.0, 0.02, 0.02, 0.02, 0.001;

  Vec7 tau = Vec7::Zero();
  EstimatorOutput out, tuned_out;
  ControlInput cin;
  ControlOutput law_out;
  const long steps = std::lround(kWarmupS * rate_hz);
  for (long k = 0; k < steps && plant.status() == KinStatus::Ok; ++k) {
    const Vec7 y = encoder.measure(plant.state().q);
    const EstimatorInput in{k * T, y, tau};
    renderer->step(in, out);
    tuning->step(in, tuned_out);
    cin.q = out.valid ? out.q : y;
    cin.qd = out.valid ? out.qd : Vec7::Zero();
    Vec6 jdot;
    cin.handle.valid = handleKinematics(m, cin.q.head<6>(), cin.qd.head<6>(), cin.handle.pose,
                                        cin.handle.J, jdot) == KinStatus::Ok;
    cin.handle.twist = cin.handle.J * cin.qd.head<6>();
    law.compute(cin, params, law_out);
    tau = law_out.tau;
    plant.step(tau, T, &world);
  }
  std::vector<std::pair<std::string, double>> tuned;
  for (const ParameterInfo& p : tuning->parameters())
    if (p.adaptive) tuned.emplace_back(p.key, tuning->parameter(p.key));
  return tuned;
}

}  // namespace hapticon::core::detail
