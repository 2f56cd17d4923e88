// SPDX-License-Identifier: MIT
// fd-lpf: backward differences with 2nd-order Butterworth low-passes (the industry default), and
// window: a fixed-window difference like commercial haptic SDKs use. Per joint, all 7 joints.

#include <array>
#include <cmath>
#include <vector>

#include "estimation/estimator_detail.hpp"

namespace hapticon::core::detail {
namespace {

// ---------------------------------------------------------------- fd-lpf

enum FdParam : std::size_t { kCutoffV, kCutoffA };

std::vector<ParameterInfo> fdSchema(double rate_hz) {
  const double fmax = 0.45 * rate_hz;
  return {
      {"cutoff_hz", "Hz", "cut-off of the 2nd-order Butterworth on the velocity difference", 100.0,
       0.1, fmax, true, false},
      {"cutoff_acc_hz", "Hz",
       "cut-off of the 2nd-order Butterworth on the difference of the filtered velocity", 50.0, 0.1,
       fmax, true, false},
  };
}

class FdLpf final : public EstimatorBase {
 public:
  FdLpf(const DeviceModel&, double rate_hz) : EstimatorBase("fd-lpf", rate_hz, fdSchema(rate_hz)) {}

 protected:
  void applyParameters() override {
    for (auto& f : lpv_)
      f.design(value(kCutoffV), rateHz());
    for (auto& f : lpa_)
      f.design(value(kCutoffA), rateHz());
  }
  void resetState(const Vec7& q0) override {
    q_prev_ = q0;
    v_prev_.setZero();
    for (auto& f : lpv_)
      f.reset(0.0);
    for (auto& f : lpa_)
      f.reset(0.0);
  }
  void doStep(const EstimatorInput& in, EstimatorOutput& out) override {
    const double rate = rateHz();
    for (int i = 0; i < kAllJoints; ++i) {
      const auto k = std::size_t(i);
      const double v = lpv_[k].step((in.q_meas(i) - q_prev_(i)) * rate);
      const double a = lpa_[k].step((v - v_prev_(i)) * rate);
      v_prev_(i) = v;
      out.q(i) = in.q_meas(i);
      out.qd(i) = v;
      out.qdd(i) = a;
    }
    q_prev_ = in.q_meas;
    out.has_innovation = false;
    out.has_tau_ext = false;
    out.nis = 0.0;
    out.valid = true;
  }

 private:
  std::array<Butterworth2, kAllJoints> lpv_, lpa_;
  Vec7 q_prev_ = Vec7::Zero();
  Vec7 v_prev_ = Vec7::Zero();
};

// ---------------------------------------------------------------- window

constexpr double kMaxWindowS = 0.2;

std::vector<ParameterInfo> windowSchema(double rate_hz) {
  return {
      {"window_s", "s",
       "window length W: velocity (q_k - q_{k-N})/W, acceleration from the two half-window "
       "velocities, so both lag about W/2; N = W * rate rounded to an even count >= 2",
       0.02, 2.0 / rate_hz, kMaxWindowS, true, true},
  };
}

class Window final : public EstimatorBase {
 public:
  Window(const DeviceModel&, double rate_hz)
      : EstimatorBase("window", rate_hz, windowSchema(rate_hz)),
        ring_(std::size_t(std::ceil(kMaxWindowS * rate_hz)) + 3, Vec7::Zero()) {}

 protected:
  void applyParameters() override {
    int n = int(std::lround(value(0) * rateHz()));
    n = std::max(2, n + (n % 2));
    n_ = std::min(n, int(ring_.size()) - 1);
    if (n_ % 2) --n_;
  }
  void resetState(const Vec7& q0) override {
    for (Vec7& q : ring_)
      q = q0;
    head_ = 0;
  }
  void doStep(const EstimatorInput& in, EstimatorOutput& out) override {
    const std::size_t size = ring_.size();
    head_ = (head_ + 1) % size;
    ring_[head_] = in.q_meas;
    const Vec7& q_half = ring_[(head_ + size - std::size_t(n_ / 2)) % size];
    const Vec7& q_full = ring_[(head_ + size - std::size_t(n_)) % size];
    const double w = n_ * dt();
    const double h = 0.5 * w;
    out.q = in.q_meas;
    out.qd = (in.q_meas - q_full) / w;
    out.qdd = ((in.q_meas - q_half) - (q_half - q_full)) / (h * h);
    out.has_innovation = false;
    out.has_tau_ext = false;
    out.nis = 0.0;
    out.valid = true;
  }

 private:
  std::vector<Vec7> ring_;  // preallocated for the longest window
  std::size_t head_ = 0;
  int n_ = 2;
};

}  // namespace

std::unique_ptr<EstimatorBase> makeFdLpf(const DeviceModel& model, double rate_hz) {
  return std::make_unique<FdLpf>(model, rate_hz);
}
std::unique_ptr<EstimatorBase> makeWindow(const DeviceModel& model, double rate_hz) {
  return std::make_unique<Window>(model, rate_hz);
}

}  // namespace hapticon::core::detail
