// SPDX-License-Identifier: MIT
#pragma once
// ModelBasedEstimator: what the filters on the rigid-body model (nmkf, ekf) share. Both keep
// the state X = [q, qd, tau_ext] (18) with its covariance, the same noise model (sigma_q,
// tau_ext_rw, torque_noise), the same measurement update (nmkfCorrect), the dynamics B, G,
// tau_s, C qd of the description, the gripper's triple-integrator filter, the same output and
// the same restart after a divergence. Their parameters are applied here once; a filter adds
// its own in applyFilterParameters() and implements doStep() from the helpers below.
//
// Threads: as Estimator (one owning thread). The helpers are on the real-time path: they never
// allocate.

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "estimation/estimator_detail.hpp"
#include "hapticon/core/estimation/nmkf_model.hpp"
#include "hapticon/core/model/dynamics.hpp"

namespace hapticon::core::detail {

class ModelBasedEstimator : public EstimatorBase {
 public:
  // `schema` holds the shared keys sigma_q, tau_ext_rw, torque_noise, coriolis, tau_ext_p0 and
  // gripper_jerk, and optionally tau_ext_rw_j1..6 in a row (per-joint multipliers of
  // tau_ext_rw, else 1); they are found by key, whatever their order.
  ModelBasedEstimator(std::string name, double rate_hz, std::vector<ParameterInfo> schema,
                      const DeviceModel& model);

 protected:
  // The shared parameters (V, the noise PSDs, coriolis, the gripper filter), then the filter's.
  void applyParameters() final;
  virtual void applyFilterParameters() {}
  // X = [q0, 0, 0], P = diag(sigma_q², 1 rad²/s², tau_ext_p0²); the gripper at q0(6); no model.
  void resetState(const Vec7& q0) final;

  // What a measurement update reports, and whether this step's output is valid.
  // (innovation and s are always written by correct(), so they are not initialised first.)
  struct Update {
    Vec6 innovation;  // y - q_hat- [rad]
    Mat6 s;           // its covariance [rad²]
    double nis = 0.0;
    bool valid = false;  // S positive definite; a filter clears it when its model fails
  };
  // Measurement update of X, P with y = q_meas(0:6) (X and P unchanged when S is not positive
  // definite).
  Update correct(const EstimatorInput& in) {
    Update u;
    u.nis = nmkfCorrect(in.q_meas.head<6>(), r_, x_, p_, u.innovation, u.s);
    u.valid = u.nis >= 0.0;
    return u;
  }
  // B, tau_s, G and (when coriolis is on) C(q, qd) qd at (q, qd) into ws_, and B's Cholesky
  // factor in ws_.llt; false when the configuration is invalid or B not positive definite.
  bool evaluateDynamics(const Vec6& q, const Vec6& qd);
  // The known part of B qdd after evaluateDynamics: tau_m + tau_s - G - C qd [N·m].
  Vec6 knownTorque(const Vec6& tau_m) const;
  // Steps the gripper filter on q_meas(6) and writes the output from the corrected state (joints
  // 1-6), the acceleration qdd and the update.
  void emit(const EstimatorInput& in, const Vec6& qdd, const Update& update, EstimatorOutput& out);
  bool diverged() const { return !x_.allFinite() || !p_.allFinite(); }
  // After a divergence: restarts from the measurement and reports it, invalid, at rest (counted
  // by the divergence guard as a non-finite restart).
  void restart(const EstimatorInput& in, EstimatorOutput& out);
  // P and the gripper filter's (estimator_guard.cpp).
  bool covarianceHealthy(bool full) const override;

 public:
  CovarianceSummary covarianceSummary() const override;

 protected:
  DeviceModel model_;  // a copy: the estimator does not depend on the caller's lifetime
  double r_ = 1e-10;   // sigma_q² [rad²]
  Vec6 w_psd_ = Vec6::Zero();
  Vec6 tau_psd_ = Vec6::Zero();
  bool coriolis_ = true;
  Vec18 x_ = Vec18::Zero();
  Mat18 p_ = Mat18::Identity();
  Mat18 qd_ = Mat18::Zero();
  Mat6 binv_ = Mat6::Identity();
  bool have_model_ = false;  // a valid configuration has been seen since the reset
  DynamicsWorkspace ws_;

 private:
  static constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  // The index in the schema of `key`; kNone when absent and optional.
  std::size_t schemaIndex(std::string_view key, bool optional) const;

  // Where the shared parameters sit in the schema.
  std::size_t sigma_q_, tau_ext_rw_, torque_noise_, coriolis_key_, tau_ext_p0_, gripper_jerk_;
  std::size_t tau_ext_rw_j1_;  // first of the per-joint multipliers, or kNone
  TripleIntegratorKf gripper_;
};

}  // namespace hapticon::core::detail
