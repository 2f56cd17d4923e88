// SPDX-License-Identifier: MIT
// nmkf's linear algebra against independent computations: Phi and Gamma against Eigen's matrix
// exponential, Q_d against Van Loan's method, the structured covariance prediction against the
// dense product, the Joseph update against the textbook formula, and symmetry / positive
// semi-definiteness of P over 10k steps.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>
#include <unsupported/Eigen/MatrixFunctions>

#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/estimation/nmkf_model.hpp"
#include "matrix_compare.hpp"

namespace hc = hapticon::core;
using hapticon::test::matricesNear;

namespace {

hc::Mat6 randomSpd(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  hc::Mat6 a;
  for (int i = 0; i < 36; ++i)
    a(i) = n(rng);
  return scale * (a * a.transpose() + 6.0 * hc::Mat6::Identity());
}

// The continuous model of nmkf_model.hpp written out: A, input N, noise input G.
hc::Mat18 continuousA(const hc::Mat6& binv) {
  hc::Mat18 a = hc::Mat18::Zero();
  a.block<6, 6>(0, 6).setIdentity();
  a.block<6, 6>(6, 12) = binv;
  return a;
}

TEST(NmkfModel, DiscretisationEqualsMatrixExponential) {
  std::mt19937_64 rng(11);
  const hc::Mat6 binv = randomSpd(rng, 100.0);  // B ~ 1e-3 kg·m²: B^-1 ~ 1e3
  const double dt = 1e-3;
  hc::Vec6 w, tq;
  w << 1e-6, 2e-6, 3e-6, 1e-7, 2e-7, 3e-7;
  tq << 1.0, 2.0, 0.5, 0.1, 0.2, 0.3;
  hc::NmkfDiscrete d;
  hc::nmkfDiscretise(binv, dt, w, tq, d);

  const hc::Mat18 a = continuousA(binv);
  const hc::Mat18 phi = Eigen::MatrixXd(a * dt).exp();
  EXPECT_TRUE(matricesNear(d.phi, phi, 1e-12, 1e-12));

  // Gamma = int_0^T e^{As} ds N from the exponential of [[A, N], [0, 0]] T.
  Eigen::Matrix<double, 24, 24> aug = Eigen::Matrix<double, 24, 24>::Zero();
  aug.topLeftCorner<18, 18>() = a;
  aug.block<6, 6>(6, 18) = binv;
  const Eigen::MatrixXd eaug = Eigen::MatrixXd(aug * dt).exp();
  EXPECT_TRUE(matricesNear(d.gamma, eaug.block(0, 18, 18, 6), 1e-14, 1e-10));

  // Van Loan: exp([[-A, G Wc G^T], [0, A^T]] T) = [[., F12], [0, F22]], Q_d = F22^T F12.
  Eigen::Matrix<double, 18, 12> g = Eigen::Matrix<double, 18, 12>::Zero();
  g.block<6, 6>(6, 0) = binv;
  g.block<6, 6>(12, 6).setIdentity();
  Eigen::Matrix<double, 12, 12> wc = Eigen::Matrix<double, 12, 12>::Zero();
  wc.diagonal().head<6>() = w;
  wc.diagonal().tail<6>() = tq;
  Eigen::Matrix<double, 36, 36> vl = Eigen::Matrix<double, 36, 36>::Zero();
  vl.topLeftCorner<18, 18>() = -a;
  vl.topRightCorner<18, 18>() = g * wc * g.transpose();
  vl.bottomRightCorner<18, 18>() = a.transpose();
  const Eigen::MatrixXd evl = Eigen::MatrixXd(vl * dt).exp();
  const hc::Mat18 qd = evl.bottomRightCorner(18, 18).transpose() * evl.topRightCorner(18, 18);
  // Entries span T⁵ M² q ~ 1e-9 down to 1e-21: compare block by block relative to each block.
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const hc::Mat6 ref = qd.block<6, 6>(6 * i, 6 * j);
      EXPECT_TRUE(matricesNear(d.qd.block<6, 6>(6 * i, 6 * j), ref, 1e-9 * ref.norm() + 1e-30))
          << "block " << i << "," << j;
    }
  }
  EXPECT_TRUE(matricesNear(d.qd, d.qd.transpose(), 0.0));
}

TEST(NmkfModel, StructuredPredictionEqualsDenseProduct) {
  std::mt19937_64 rng(12);
  const hc::Mat6 binv = randomSpd(rng, 100.0);
  std::normal_distribution<double> n(0.0, 1.0);
  hc::Mat18 x;
  for (int i = 0; i < 18 * 18; ++i)
    x(i) = n(rng);
  hc::Mat18 p = x * x.transpose();
  hc::NmkfDiscrete d;
  hc::nmkfDiscretise(binv, 2.5e-4, hc::Vec6::Constant(1e-6), hc::Vec6::Constant(0.3), d);
  const hc::Mat18 dense = d.phi * p * d.phi.transpose() + d.qd;
  hc::nmkfPredictCovariance(binv, 2.5e-4, d.qd, p);
  EXPECT_TRUE(matricesNear(p, dense, 1e-10, 1e-10));
  EXPECT_TRUE(matricesNear(p, p.transpose(), 0.0));
}

TEST(NmkfModel, JosephUpdateEqualsTextbookForm) {
  std::mt19937_64 rng(13);
  std::normal_distribution<double> n(0.0, 1.0);
  hc::Mat18 x;
  for (int i = 0; i < 18 * 18; ++i)
    x(i) = n(rng);
  hc::Mat18 p = 1e-3 * (x * x.transpose()) + 1e-4 * hc::Mat18::Identity();
  hc::Vec18 state;
  for (int i = 0; i < 18; ++i)
    state(i) = n(rng);
  hc::Vec6 y;
  for (int i = 0; i < 6; ++i)
    y(i) = state(i) + 0.01 * n(rng);
  const double r = 1e-4;

  Eigen::Matrix<double, 6, 18> z = Eigen::Matrix<double, 6, 18>::Zero();
  z.leftCols<6>().setIdentity();
  const hc::Mat6 s_ref = z * p * z.transpose() + r * hc::Mat6::Identity();
  const hc::Mat18x6 k = p * z.transpose() * s_ref.inverse();
  const hc::Mat18 ikz = hc::Mat18::Identity() - k * z;
  const hc::Mat18 p_ref =
      ikz * p * ikz.transpose() + k * (r * hc::Mat6::Identity()) * k.transpose();
  const hc::Vec18 x_ref = state + k * (y - z * state);
  const double nis_ref = (y - z * state).dot(s_ref.inverse() * (y - z * state));

  hc::Vec6 nu;
  hc::Mat6 s;
  const double nis = hc::nmkfCorrect(y, r, state, p, nu, s);
  EXPECT_NEAR(nis, nis_ref, 1e-9 * nis_ref);
  EXPECT_TRUE(matricesNear(s, s_ref, 1e-15));
  EXPECT_TRUE(matricesNear(state, x_ref, 1e-12));
  EXPECT_TRUE(matricesNear(p, p_ref, 1e-13, 1e-9));
  // For the optimal gain the Joseph form equals (I - K Z) P.
  EXPECT_TRUE(matricesNear(p, ikz * (1e-3 * (x * x.transpose()) + 1e-4 * hc::Mat18::Identity()),
                           1e-12, 1e-8));
}

// 10k predict/correct cycles with the reference device's B at a moving configuration and
// device-scale noise (sigma 3.5e-6 rad, quantisation-sized): P stays exactly symmetric and
// positive semi-definite to round-off.
TEST(NmkfModel, JosephFormKeepsCovarianceSymmetricPsd) {
  const hc::DeviceModel m = hc::referenceDevice();
  hc::DynamicsWorkspace ws;
  std::mt19937_64 rng(14);
  std::normal_distribution<double> n(0.0, 1.0);
  const double dt = 1e-3, r = std::pow(3.5e-6, 2);
  hc::Mat18 p = hc::Mat18::Zero();
  p.diagonal().head<6>().setConstant(r);
  p.diagonal().segment<6>(6).setConstant(1.0);
  p.diagonal().tail<6>().setConstant(1.0);
  hc::Vec18 x = hc::Vec18::Zero();
  hc::Mat18 qd;
  for (int k = 0; k < 10000; ++k) {
    hc::Vec6 q;
    for (int j = 0; j < 6; ++j)
      q(j) = 0.3 * std::sin(1e-3 * k + j);
    ASSERT_EQ(hc::computeInertia(m, q, ws), hc::KinStatus::Ok);
    const hc::Mat6 binv = ws.terms.B.inverse();
    hc::Vec6 y, nu;
    for (int j = 0; j < 6; ++j)
      y(j) = q(j) + 3.5e-6 * n(rng);
    hc::Mat6 s;
    ASSERT_GE(hc::nmkfCorrect(y, r, x, p, nu, s), 0.0) << "step " << k;
    hc::nmkfProcessNoise(binv, dt, hc::Vec6::Constant(1e-6), hc::Vec6::Constant(10.0), qd);
    hc::nmkfPredictCovariance(binv, dt, qd, p);
    ASSERT_EQ(p, p.transpose()) << "step " << k;
    if (k % 1000 == 999) {
      // Scale-free check: eigenvalues of D^-1 P D^-1 with D = sqrt(diag P).
      const hc::Vec18 dinv = p.diagonal().cwiseSqrt().cwiseInverse();
      const hc::Mat18 c = dinv.asDiagonal() * p * dinv.asDiagonal();
      const Eigen::SelfAdjointEigenSolver<hc::Mat18> es(c);
      EXPECT_GT(es.eigenvalues().minCoeff(), -1e-9) << "step " << k;
      EXPECT_TRUE(p.diagonal().minCoeff() > 0.0);
    }
  }
}

}  // namespace
