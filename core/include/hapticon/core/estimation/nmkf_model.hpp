// SPDX-License-Identifier: MIT
#pragma once
// The linear algebra of the nonlinear model-based Kalman filter `nmkf` (docs/estimation.md,
// docs/estimators.md), exposed so that tests can check it against independent computations
// (matrix exponential, Van Loan's integral, the textbook update). The filter itself
// (makeEstimator("nmkf", ...)) calls exactly these functions every step.
//
// State X = [q (6) [rad]; qd (6) [rad/s]; tau_ext (6) [N·m]] (18). With M = B(q)^-1 [1/(kg·m²)]
// and sample time T [s], the continuous model is
//   d/dt X = A X + [0; M; 0] u + [0; M; 0] w + [0; 0; I] n,
//   A = [[0, I, 0], [0, 0, M], [0, 0, 0]],
// where w is white torque noise of power spectral density diag(w_psd) [N²·m²·s] (model
// uncertainty: an input torque the model does not know) and n drives the random walk of tau_ext
// with PSD diag(tau_psd) [N²·m²/s]. A is nilpotent (A³ = 0), so the exact discretisation is
//   Phi = e^{AT} = [[I, T I, T²/2 M], [0, I, T M], [0, 0, I]],  Gamma = [T²/2 M; T M; 0],
//   Q_d = int_0^T e^{As} G Wc G^T e^{A^T s} ds (closed form in nmkfDiscretise).
// Functions are pure and allocation free (fixed-size Eigen); any thread.

#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

using Vec18 = Eigen::Matrix<double, 18, 1>;
using Mat18 = Eigen::Matrix<double, 18, 18>;
using Mat18x6 = Eigen::Matrix<double, 18, 6>;

struct NmkfDiscrete {
  Mat18 phi = Mat18::Identity();    // e^{AT}
  Mat18x6 gamma = Mat18x6::Zero();  // input matrix for u [N·m]
  Mat18 qd = Mat18::Zero();         // process noise covariance over one step (SI units)
};

// Exact discretisation for M = B^-1, step dt [s], torque-noise PSD w_psd [N²·m²·s] and
// tau_ext random-walk PSD tau_psd [N²·m²/s] (per joint).
void nmkfDiscretise(const Mat6& binv, double dt, const Vec6& w_psd, const Vec6& tau_psd,
                    NmkfDiscrete& out);

// Process noise covariance only (the closed form of nmkfDiscretise's qd).
void nmkfProcessNoise(const Mat6& binv, double dt, const Vec6& w_psd, const Vec6& tau_psd,
                      Mat18& qd);

// P <- Phi P Phi^T + Qd, exploiting the block structure of Phi (about a tenth of the flops of
// the dense product). Keeps P exactly symmetric.
void nmkfPredictCovariance(const Mat6& binv, double dt, const Mat18& qd, Mat18& p);

// Measurement update with y = q_meas [rad] (Z = [I 0 0]) and V = r I [rad²], Joseph form
// P+ = (I - K Z) P- (I - K Z)^T + K V K^T, P kept symmetric. Writes the innovation y - Z X-
// [rad] and its covariance S = Z P- Z^T + V [rad²]; returns NIS = nu^T S^-1 nu, or a negative
// value when S is not positive definite (then X and P are left unchanged).
double nmkfCorrect(const Vec6& y, double r, Vec18& x, Mat18& p, Vec6& innovation, Mat6& s);

}  // namespace hapticon::core
