// SPDX-License-Identifier: MIT
// levant: Levant's 2nd-order robust exact differentiator in its non-recursive form
//   dz0 = -k1 |e|^(2/3) sign(e) + z1,  dz1 = -k2 |e|^(1/3) sign(e) + z2,  dz2 = -k3 sign(e),
//   e = z0 - f,  k1 = 2 L^(1/3), k2 = 2.12 L^(2/3), k3 = 1.1 L  (L: bound on |f'''| [rad/s³]),
// discretised by implicit Euler (e taken at the new sample, sign set-valued at 0): chattering-
// free, since once the error is inside the set-valued band the differentiator is exact on the
// sample. Each step solves one scalar cubic (monotone, solved by Newton from an upper bound).
//
// levant-tanh: the saturated smooth variant of paper ref. [13], sign(e) replaced by
// tanh(e / eps), discretised by explicit Euler.

#include <algorithm>
#include <array>
#include <cmath>

#include "estimation/estimator_detail.hpp"

namespace hapticon::core::detail {
namespace {

enum LevantParam : std::size_t { kLipschitz, kEps };

std::vector<ParameterInfo> levantSchema(bool tanh_variant, const DeviceNoise& n) {
  std::vector<ParameterInfo> s = {
      {"lipschitz", "rad/s³",
       "L: bound on the third derivative of the joint angle (sets k1 = 2 L^1/3, k2 = 2.12 L^2/3, "
       "k3 = 1.1 L)",
       3.0e3, 1.0, 1.0e9, true, false},
  };
  if (tanh_variant) {
    s.push_back({"eps", "rad", "width of the tanh boundary layer replacing sign(e)", n.lsb, 1e-9,
                 1.0, true, false});
  }
  return s;
}

class Levant final : public EstimatorBase {
 public:
  Levant(const DeviceModel& model, double rate_hz, bool tanh_variant)
      : EstimatorBase(tanh_variant ? "levant-tanh" : "levant", rate_hz,
                      levantSchema(tanh_variant, deviceNoise(model))),
        tanh_(tanh_variant) {}

 protected:
  void applyParameters() override {
    const double l = value(kLipschitz);
    k1_ = 2.0 * std::cbrt(l);
    k2_ = 2.12 * std::cbrt(l * l);
    k3_ = 1.1 * l;
    eps_ = tanh_ ? value(kEps) : 0.0;
  }
  void resetState(const Vec7& q0) override {
    z0_ = q0;
    z1_.setZero();
    z2_.setZero();
  }
  void doStep(const EstimatorInput& in, EstimatorOutput& out) override {
    if (tanh_) {
      // Explicit Euler: z_k (from samples up to k-1) is the estimate at t_k; the sample f_k
      // then moves the state on to t_{k+1}.
      out.q = z0_;
      out.qd = z1_;
      out.qdd = z2_;
      for (int i = 0; i < kAllJoints; ++i)
        explicitTanh(i, in.q_meas(i));
    } else {
      // Implicit Euler: the update with f_k gives the estimate at t_k.
      for (int i = 0; i < kAllJoints; ++i)
        implicitStep(i, in.q_meas(i));
      out.q = z0_;
      out.qd = z1_;
      out.qdd = z2_;
    }
    out.has_innovation = false;
    out.has_tau_ext = false;
    out.nis = 0.0;
    out.valid = true;
  }

 private:
  void implicitStep(int i, double f) {
    const double t = dt();
    const double w = z0_(i) + t * z1_(i) + t * t * z2_(i) - f;  // error if nothing corrected
    const double c3 = t * t * t * k3_;
    if (std::abs(w) <= c3) {  // inside the set-valued band: e+ = 0 exactly
      const double s = w / c3;
      z2_(i) -= t * k3_ * s;
      z1_(i) += t * z2_(i);
      z0_(i) = f;
      return;
    }
    // |e+| = x³, x > 0 the root of x³ + a x² + b x + (c3 - |w|) = 0 (increasing, convex for
    // x > 0), Newton from the upper bound cbrt(|w| - c3) converges monotonically.
    const double a = t * k1_, b = t * t * k2_, c = c3 - std::abs(w);
    double x = std::cbrt(-c);
    for (int it = 0; it < 60; ++it) {
      const double g = ((x + a) * x + b) * x + c;
      const double dg = (3.0 * x + 2.0 * a) * x + b;
      const double step = g / dg;
      x -= step;
      if (x <= 0.0) {
        x = 0.0;
        break;
      }
      if (std::abs(step) <= 1e-15 * x) break;
    }
    const double s = w > 0 ? 1.0 : -1.0;
    z2_(i) -= t * k3_ * s;
    z1_(i) += t * (-k2_ * x * s + z2_(i));
    z0_(i) += t * (-k1_ * x * x * s + z1_(i));
  }

  void explicitTanh(int i, double f) {
    const double t = dt();
    const double e = z0_(i) - f;
    const double sat = std::tanh(e / eps_);
    const double d0 = -k1_ * std::pow(std::abs(e), 2.0 / 3.0) * sat + z1_(i);
    const double d1 = -k2_ * std::cbrt(std::abs(e)) * sat + z2_(i);
    const double d2 = -k3_ * sat;
    z0_(i) += t * d0;
    z1_(i) += t * d1;
    z2_(i) += t * d2;
  }

  bool tanh_;
  double k1_ = 0, k2_ = 0, k3_ = 0, eps_ = 0;
  Vec7 z0_ = Vec7::Zero(), z1_ = Vec7::Zero(), z2_ = Vec7::Zero();
};

}  // namespace

std::unique_ptr<EstimatorBase> makeLevant(const DeviceModel& model, double rate_hz,
                                          bool tanh_variant) {
  return std::make_unique<Levant>(model, rate_hz, tanh_variant);
}

}  // namespace hapticon::core::detail
