// SPDX-License-Identifier: MIT
// Encoder model of docs/scenarios.md ("Encoder model"): reading = round((q + e(q)) / LSB)·LSB
// + n, with e(q) a smooth, bounded accuracy error (a few harmonics of the angle per turn with
// seeded amplitudes and phases) and n optional Gaussian noise.

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "hapticon/core/simulation/plant_simulator.hpp"
#include "simulation/sim_random.hpp"

namespace hapticon::core {

namespace {

constexpr double kArcsec = kPi / (180.0 * 3600.0);  // one arc second [rad]
// Orders of the accuracy-error harmonics per turn (eccentricity, ovality, and two higher ones).
constexpr std::array<int, 4> kOrders{1, 2, 3, 5};
constexpr int kGrid = 4096;  // points per turn used to find the harmonic sum's maximum

struct JointError {
  std::array<double, kOrders.size()> amplitude{};  // [rad], after scaling
  std::array<double, kOrders.size()> phase{};      // [rad]

  double operator()(double q) const {
    double e = 0.0;
    for (std::size_t h = 0; h < kOrders.size(); ++h) {
      e += amplitude[h] * std::sin(kOrders[h] * q + phase[h]);
    }
    return e;
  }
};

}  // namespace

struct EncoderModel::Impl {
  double lsb = 0.0;                 // [rad]
  Vec7 zero_offset = Vec7::Zero();  // the unit's encoder zeros [rad]
  Vec7 noise_std = Vec7::Zero();    // per joint [rad]
  bool quantise = true;
  bool accuracy = true;
  std::array<JointError, kAllJoints> error;
  std::mt19937_64 noise_rng;
  std::normal_distribution<double> normal{0.0, 1.0};
};

EncoderModel::EncoderModel(const DeviceModel& model, std::uint64_t seed)
    : impl_(std::make_shared<Impl>()) {
  Impl& im = *impl_;
  const int bits = std::clamp(model.encoders.bits_per_turn, 1, 62);
  im.lsb = 2.0 * kPi / std::ldexp(1.0, bits);
  im.noise_std.setConstant(model.encoders.noise_std);
  im.zero_offset = model.encoders.zero_offset;
  im.noise_rng.seed(detail::mixSeed(seed, detail::kStreamEncoderNoise));
  const double bound = std::abs(model.encoders.accuracy_arcsec) * kArcsec;

  std::mt19937_64 shape_rng(detail::mixSeed(seed, detail::kStreamEncoderShape));
  std::uniform_real_distribution<double> weight(0.2, 1.0);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * kPi);
  for (JointError& je : im.error) {
    double curvature = 0.0;  // max |e''| bound for unit amplitudes: sum a_h n_h^2
    for (std::size_t h = 0; h < kOrders.size(); ++h) {
      // Higher orders get smaller weights, as in real discs (the 1/rev term dominates).
      je.amplitude[h] = weight(shape_rng) / kOrders[h];
      je.phase[h] = angle(shape_rng);
      curvature += je.amplitude[h] * kOrders[h] * kOrders[h];
    }
    // Maximum of |e| on a grid, plus the largest amount it can rise between grid points: near
    // an extremum e deviates from its grid value by at most curvature/2 · (half spacing)^2.
    double grid_max = 0.0;
    for (int k = 0; k < kGrid; ++k) {
      grid_max = std::max(grid_max, std::abs(je(2.0 * kPi * k / kGrid)));
    }
    const double half_spacing = kPi / kGrid;
    const double true_max_bound = grid_max + 0.5 * curvature * half_spacing * half_spacing;
    const double scale = true_max_bound > 0.0 ? bound / true_max_bound : 0.0;
    for (double& a : je.amplitude)
      a *= scale;
  }
}

void EncoderModel::setNoiseStd(double sigma_rad) {
  impl_->noise_std.setConstant(std::abs(sigma_rad));
}
void EncoderModel::setNoiseStd(const Vec7& sigma_rad) {
  impl_->noise_std = sigma_rad.cwiseAbs();
}
void EncoderModel::setQuantisation(bool on) {
  impl_->quantise = on;
}
void EncoderModel::setAccuracyError(bool on) {
  impl_->accuracy = on;
}

Vec7 EncoderModel::measure(const Vec7& q) {
  Impl& im = *impl_;
  Vec7 y;
  for (int i = 0; i < kAllJoints; ++i) {
    double x = q(i) + im.zero_offset(i);
    if (im.accuracy) x += im.error[static_cast<std::size_t>(i)](q(i));
    if (im.quantise) x = std::nearbyint(x / im.lsb) * im.lsb;
    // A joint without noise draws nothing from the stream.
    if (im.noise_std(i) > 0.0) x += im.noise_std(i) * im.normal(im.noise_rng);
    y(i) = x;
  }
  return y;
}

}  // namespace hapticon::core
