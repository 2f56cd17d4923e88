// SPDX-License-Identifier: MIT
// The parameters, reset, dynamics, output and restart shared by nmkf and ekf
// (estimation/model_based_estimator.hpp).

#include "estimation/model_based_estimator.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace hapticon::core::detail {

ModelBasedEstimator::ModelBasedEstimator(std::string name, double rate_hz,
                                         std::vector<ParameterInfo> schema,
                                         const DeviceModel& model)
    : EstimatorBase(std::move(name), rate_hz, std::move(schema)),
      model_(model),
      sigma_q_(schemaIndex("sigma_q", false)),
      tau_ext_rw_(schemaIndex("tau_ext_rw", false)),
      torque_noise_(schemaIndex("torque_noise", false)),
      coriolis_key_(schemaIndex("coriolis", false)),
      tau_ext_p0_(schemaIndex("tau_ext_p0", false)),
      gripper_jerk_(schemaIndex("gripper_jerk", false)),
      tau_ext_rw_j1_(schemaIndex("tau_ext_rw_j1", true)) {}

std::size_t ModelBasedEstimator::schemaIndex(std::string_view key, bool optional) const {
  const std::vector<ParameterInfo>& schema = parameters();
  for (std::size_t i = 0; i < schema.size(); ++i) {
    if (schema[i].key == key) return i;
  }
  if (optional) return kNone;
  throw std::logic_error(std::string(name()) + ": model-based schema without '" + std::string(key) +
                         "'");
}

void ModelBasedEstimator::applyParameters() {
  r_ = value(sigma_q_) * value(sigma_q_);
  const double rw = value(tau_ext_rw_), wn = value(torque_noise_);
  for (int j = 0; j < kModelJoints; ++j) {
    const double rw_j = tau_ext_rw_j1_ == kNone ? rw : rw * value(tau_ext_rw_j1_ + std::size_t(j));
    tau_psd_(j) = rw_j * rw_j;
  }
  w_psd_.setConstant(wn * wn);
  coriolis_ = value(coriolis_key_) > 0.5;
  gripper_.configure(dt(), std::pow(value(gripper_jerk_), 2), r_, 0.0, 0.0);
  applyFilterParameters();
}

void ModelBasedEstimator::resetState(const Vec7& q0) {
  x_.setZero();
  x_.head<6>() = q0.head<6>();
  p_.setZero();
  p_.diagonal().head<6>().setConstant(r_);
  p_.diagonal().segment<6>(6).setConstant(1.0);  // 1 rad/s
  const double p0 = value(tau_ext_p0_);
  p_.diagonal().tail<6>().setConstant(p0 * p0);
  gripper_.reset(q0(6));
  have_model_ = false;
}

bool ModelBasedEstimator::evaluateDynamics(const Vec6& q, const Vec6& qd) {
  if (computeDynamics(model_, q, coriolis_ ? qd : Vec6::Zero().eval(), ws_) != KinStatus::Ok) {
    return false;
  }
  ws_.llt.compute(ws_.terms.B);
  return ws_.llt.info() == Eigen::Success;
}

Vec6 ModelBasedEstimator::knownTorque(const Vec6& tau_m) const {
  return tau_m + ws_.terms.spring - ws_.terms.G - (coriolis_ ? ws_.terms.Cqd : Vec6::Zero().eval());
}

void ModelBasedEstimator::emit(const EstimatorInput& in, const Vec6& qdd, const Update& update,
                               EstimatorOutput& out) {
  gripper_.step(in.q_meas(6));
  out.q.head<6>() = x_.head<6>();
  out.qd.head<6>() = x_.segment<6>(6);
  out.qdd.head<6>() = qdd;
  out.q(6) = gripper_.q();
  out.qd(6) = gripper_.qd();
  out.qdd(6) = gripper_.qdd();
  out.tau_ext = x_.tail<6>();
  out.has_tau_ext = true;
  out.innovation = update.innovation;
  out.innovation_cov = update.s;
  out.has_innovation = true;
  out.nis = update.nis;
  out.valid = update.valid;
}

void ModelBasedEstimator::restart(const EstimatorInput& in, EstimatorOutput& out) {
  resetState(in.q_meas);
  out.q.head<6>() = in.q_meas.head<6>();
  out.qd.head<6>().setZero();
  out.qdd.head<6>().setZero();
  out.tau_ext.setZero();
  out.valid = false;
  noteRestart(RestartReason::NonFinite);
}

}  // namespace hapticon::core::detail
