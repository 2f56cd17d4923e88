// SPDX-License-Identifier: MIT
#pragma once
// Test helpers shared by every test executable.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <sstream>

namespace hapticon::test {

// Element-wise comparison |a - b| <= atol + rtol |b|, with the worst entry in the message.
template <typename A, typename B>
::testing::AssertionResult matricesNear(const Eigen::MatrixBase<A>& a,
                                        const Eigen::MatrixBase<B>& b, double atol,
                                        double rtol = 0.0) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure()
           << "shape " << a.rows() << "x" << a.cols() << " vs " << b.rows() << "x" << b.cols();
  }
  double worst = 0.0;
  Eigen::Index wi = 0, wj = 0;
  bool ok = true;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      const double diff = std::abs(double(a(i, j)) - double(b(i, j)));
      const double tol = atol + rtol * std::abs(double(b(i, j)));
      if (!(diff <= tol)) ok = false;
      if (!(diff <= worst)) {
        worst = diff;
        wi = i;
        wj = j;
      }
    }
  }
  if (ok) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os << "worst entry (" << wi << "," << wj << "): " << a(wi, wj) << " vs " << b(wi, wj)
     << " (|diff| " << worst << ", atol " << atol << ", rtol " << rtol << ")\n"
     << "actual:\n"
     << a << "\nexpected:\n"
     << b;
  return ::testing::AssertionFailure() << os.str();
}

}  // namespace hapticon::test
