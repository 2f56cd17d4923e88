// SPDX-License-Identifier: MIT
// The criteria the auto-tune minimises (hapticon/core/estimation/autotune.hpp): the one-step
// innovation log-likelihood and the multi-step prediction error of the measurements.

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "estimation/autotune_detail.hpp"
#include "hapticon/core/estimation/autotune.hpp"

namespace hapticon::core {

using detail::cancelled;
using detail::kInf;
using detail::kNegInf;

double innovationLogLikelihood(Estimator& estimator, std::span<const EstimatorInput> samples,
                               std::size_t warmup, const std::atomic<bool>* cancel) {
  if (samples.empty()) return kNegInf;
  estimator.reset(samples.front().q_meas);
  EstimatorOutput out;
  double ll = 0.0;
  std::size_t invalid = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (k % 1000 == 0 && cancelled(cancel)) return kNegInf;
    estimator.step(samples[k], out);
    if (k < warmup) continue;
    if (!out.has_innovation) return kNegInf;
    if (!out.valid) ++invalid;
    const Eigen::LLT<Mat6> llt(out.innovation_cov);
    if (llt.info() != Eigen::Success) return kNegInf;
    const double logdet = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
    ll += -0.5 * (logdet + out.innovation.dot(llt.solve(out.innovation)));
  }
  if (invalid * 100 > samples.size() - std::min(warmup, samples.size())) return kNegInf;
  return std::isfinite(ll) ? ll : kNegInf;
}

PredictionErrorStats predictionErrors(Estimator& estimator, std::span<const EstimatorInput> samples,
                                      std::size_t warmup, std::span<const std::size_t> horizons,
                                      const std::atomic<bool>* cancel, bool central_acceleration) {
  PredictionErrorStats st;
  const std::size_t nh = horizons.size();
  st.rms.assign(nh, 0.0);
  st.cost = kInf;
  std::size_t hmax = 0;
  for (std::size_t h : horizons) {
    if (h == 0) throw std::invalid_argument("predictionErrors: a horizon of 0 samples");
    hmax = std::max(hmax, h);
  }
  if (samples.empty() || nh == 0 || warmup + hmax >= samples.size()) return st;
  // Ring of the last hmax + 1 estimates (joints 1-6): q, qd, qdd and whether usable; with
  // central_acceleration, of the last 2 hmax + 1 measurements too.
  const std::size_t ring = central_acceleration ? 2 * hmax + 1 : hmax + 1;
  std::vector<Vec6> rq(ring), rqd(ring), rqdd(ring), ry(central_acceleration ? ring : 0);
  std::vector<char> rok(ring, 0), ryok(central_acceleration ? ring : 0, 0);
  std::vector<double> sum(nh, 0.0);
  std::vector<Vec6> joint_sum(nh, Vec6::Zero());
  std::vector<std::size_t> count(nh, 0);
  const double dt = samples.size() > 1
                        ? (samples.back().t - samples.front().t) / double(samples.size() - 1)
                        : 0.0;
  estimator.reset(samples.front().q_meas);
  EstimatorOutput out;
  double ll = 0.0, nis = 0.0;
  std::size_t n_innov = 0;
  bool innovation_ok = true;
  bool finite = true;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (k % 1000 == 0 && cancelled(cancel)) return st;
    estimator.step(samples[k], out);
    const Vec6 y = samples[k].q_meas.head<6>();
    const bool y_ok = y.allFinite();
    const std::size_t slot = k % ring;
    rok[slot] = 0;
    if (central_acceleration) {
      ry[slot] = y;
      ryok[slot] = y_ok;
    }
    if (k < warmup) continue;
    if (!out.valid) ++st.invalid;
    if (out.valid) {
      if (!(out.q.allFinite() && out.qd.allFinite() && out.qdd.allFinite())) finite = false;
      rq[slot] = out.q.head<6>();
      rqd[slot] = out.qd.head<6>();
      rqdd[slot] = out.qdd.head<6>();
      rok[slot] = 1;
    }
    if (y_ok) {
      for (std::size_t i = 0; i < nh; ++i) {
        const std::size_t h = horizons[i];
        if (k < warmup + h) continue;
        const std::size_t from = (k - h) % ring;
        if (!rok[from]) continue;
        const double th = double(h) * dt;
        Vec6 e;
        if (central_acceleration) {  // h² q̈(k - h) against y(k) - 2 y(k - h) + y(k - 2h)
          if (k < warmup + 2 * h) continue;
          const std::size_t back = (k - 2 * h) % ring;
          if (!ryok[from] || !ryok[back]) continue;
          e = (y - 2.0 * ry[from] + ry[back]) - th * th * rqdd[from];
        } else {
          e = y - (rq[from] + th * rqd[from] + 0.5 * th * th * rqdd[from]);
        }
        sum[i] += e.squaredNorm();
        joint_sum[i] += e.cwiseAbs2();
        count[i] += 6;
      }
    }
    if (out.has_innovation && innovation_ok && out.valid) {
      const Eigen::LLT<Mat6> llt(out.innovation_cov);
      if (llt.info() != Eigen::Success) {
        innovation_ok = false;
      } else {
        const double logdet = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
        const double q = out.innovation.dot(llt.solve(out.innovation));
        ll += -0.5 * (logdet + q);
        nis += q;
        ++n_innov;
      }
    }
  }
  const std::size_t scored = samples.size() - warmup;
  st.has_innovation = innovation_ok && n_innov > 0;
  if (st.has_innovation) {
    st.log_likelihood = std::isfinite(ll) ? ll : kNegInf;
    st.nis_mean = nis / double(n_innov);
  }
  if (!finite || st.invalid * 100 > scored) return st;
  double cost = 0.0;
  for (std::size_t i = 0; i < nh; ++i) {
    if (count[i] == 0) return st;
    st.rms[i] = std::sqrt(sum[i] / double(count[i]));
    cost += std::log(std::max(sum[i] / double(count[i]), 1e-300)) / double(nh);
    for (int j = 0; j < kModelJoints; ++j) {
      const double mse_j = joint_sum[i](j) / (double(count[i]) / kModelJoints);
      st.joint_cost[std::size_t(j)] += std::log(std::max(mse_j, 1e-300)) / double(nh);
    }
  }
  st.cost = std::isfinite(cost) ? cost : kInf;
  return st;
}

}  // namespace hapticon::core
