// SPDX-License-Identifier: MIT
// The 1-DoF sampled wall's exact stability boundary (zwidth_theory.hpp) against independent
// results: the Jury test of the closed loop's characteristic polynomial for d = 0 (expanded
// here by hand from the ZOH discretisation), the undamped plant's known limit, and Hulin,
// Albu-Schäffer and Hirzinger's linear approximation where it holds.

#include <gtest/gtest.h>

#include <cmath>

#include "hapticon/core/haptics/zwidth_theory.hpp"

namespace hapticon::core {
namespace {

// Jury's conditions for z^3 + a2 z^2 + a1 z + a0 (all roots inside the unit circle).
bool juryStable(double a2, double a1, double a0) {
  const double p1 = 1.0 + a2 + a1 + a0;   // P(1) > 0
  const double pm1 = 1.0 - a2 + a1 - a0;  // -P(-1) > 0 for odd degree
  return p1 > 0.0 && pm1 > 0.0 && std::abs(a0) < 1.0 &&
         std::abs(1.0 - a0 * a0) > std::abs(a1 - a0 * a2);
}

// The d = 0 closed loop's characteristic polynomial, expanded by hand from
// x+ = x + phi v + gx f, v+ = e v + gv f, f = -alpha x_k + beta x_{k-1}, alpha = K + B/T,
// beta = B/T: det(zI - A) = z^3 + (gx alpha - 1 - e) z^2 + (e - e gx alpha + phi gv alpha -
// gx beta) z + (gx beta e - phi gv beta). The discretisation is computed here from scratch.
bool juryWallStable(double m, double b, double T, double K, double B) {
  const double a = b / m;
  const double e = std::exp(-a * T);
  const double phi = b > 0.0 ? (1.0 - e) / a : T;
  const double gv = phi / m;
  const double gx = b > 0.0 ? (T - phi) / (a * m) : T * T / (2.0 * m);
  const double alpha = K + B / T, beta = B / T;
  const double a2 = gx * alpha - 1.0 - e;
  const double a1 = e - e * gx * alpha + phi * gv * alpha - gx * beta;
  const double a0 = gx * beta * e - phi * gv * beta;
  return juryStable(a2, a1, a0);
}

double juryMaxStiffness(double m, double b, double T, double B) {
  // The boundary by bisection on Jury's verdict, from a stable K up.
  double lo = 1e-3, hi = 1e8;
  EXPECT_TRUE(juryWallStable(m, b, T, lo, B));
  EXPECT_FALSE(juryWallStable(m, b, T, hi, B));
  while (hi / lo > 1.0 + 1e-9) {
    const double mid = std::sqrt(lo * hi);
    (juryWallStable(m, b, T, mid, B) ? lo : hi) = mid;
  }
  return lo;
}

TEST(ZWidthTheory, ExactBoundaryMatchesTheJuryTestWithoutDelay) {
  for (const double m : {0.05, 0.3, 1.0}) {
    for (const double b : {0.0, 0.5, 5.0}) {
      for (const double B : {0.5, 3.0, 10.0}) {
        for (const double T : {1e-3, 2.5e-4}) {
          const OneDofPlant p{m, b, T, 0};
          const double exact = exactMaxStiffness(p, B, 1e-3, 1e8, 400, 1e-9);
          const double jury = juryMaxStiffness(m, b, T, B);
          EXPECT_NEAR(exact / jury, 1.0, 1e-6)
              << "m " << m << " b " << b << " B " << B << " T " << T;
        }
      }
    }
  }
}

TEST(ZWidthTheory, TheMatrixHasTheDelayLineAndItsSpectralRadiusIsOneAtTheBoundary) {
  const OneDofPlant p{0.2, 0.1, 1e-3, 2};
  EXPECT_EQ(wallClosedLoopMatrix(p, 1000.0, 2.0).rows(), 5);
  const double k = exactMaxStiffness(p, 2.0);
  EXPECT_GT(k, 0.0);
  EXPECT_LT(wallSpectralRadius(p, k * 0.999, 2.0), 1.0);
  EXPECT_GT(wallSpectralRadius(p, k * 1.001, 2.0), 1.0);
  EXPECT_NEAR(wallSpectralRadius(p, k, 2.0), 1.0, 1e-4);
}

TEST(ZWidthTheory, AnUndampedPlantWithoutVirtualDampingHasNoStableStiffness) {
  // m x'' = -K x_k under a ZOH: the characteristic polynomial z^2 - (2 - K T^2/2m) z + (1 +
  // K T^2/2m) has a constant term above 1 for every K > 0 (Gillespie and Cutkosky's energy leak).
  const OneDofPlant p{0.2, 0.0, 1e-3, 0};
  EXPECT_EQ(exactMaxStiffness(p, 0.0), 0.0);
  for (const double K : {1.0, 100.0, 1e4})
    EXPECT_GT(wallSpectralRadius(p, K, 0.0), 1.0);
}

TEST(ZWidthTheory, HulinsLinearApproximationHoldsForSmallDampingAndDelays) {
  // K ≈ (b + B)/(T/2 + t_d) while B stays well below m/(T/2 + t_d); within 10 % there.
  for (const int d : {0, 1, 2}) {
    for (const double B : {0.5, 1.0, 2.0}) {
      const OneDofPlant p{1.0, 0.2, 1e-3, d};
      const double exact = exactMaxStiffness(p, B);
      const double hulin = hulinMaxStiffness(p, B);
      EXPECT_NEAR(exact / hulin, 1.0, 0.10) << "d " << d << " B " << B;
    }
  }
  // And it fails, as its authors say, when the damping approaches its own limit.
  const OneDofPlant light{0.05, 0.0, 1e-3, 1};
  EXPECT_LT(exactMaxStiffness(light, 40.0), 0.5 * hulinMaxStiffness(light, 40.0));
}

TEST(ZWidthTheory, ValidationNamesTheField) {
  EXPECT_EQ(validate(OneDofPlant{}), nullptr);
  EXPECT_NE(validate(OneDofPlant{0.0, 0.0, 1e-3, 0}), nullptr);
  EXPECT_NE(validate(OneDofPlant{1.0, -1.0, 1e-3, 0}), nullptr);
  EXPECT_NE(validate(OneDofPlant{1.0, 0.0, 1e-3, 17}), nullptr);
}

}  // namespace
}  // namespace hapticon::core
