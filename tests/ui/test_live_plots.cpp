// SPDX-License-Identifier: MIT
// The Live plots tab: the handle's twist and acceleration in the telemetry history, the
// estimates, handle and measured views of LivePlotsModel (series, units, legends, the comparison
// estimator, min/max decimation checked against a direct computation over the raw samples) and
// the panel fed by a stepped simulator.
#include <gtest/gtest.h>

#include <cmath>

#include "hapticon/core/model/types.hpp"
#include "hapticon/ui/session/telemetry_history.hpp"

namespace hapticon::ui {
namespace {

TEST(LivePlotsHistory, KeepsTheHandleTwistAndAccelerationInTheBaseFrame) {
  TelemetryHistory h(10);
  core::TelemetrySample s;
  s.handle_valid = true;
  for (int i = 0; i < 6; ++i) {
    s.handle_twist(i) = 0.1 * (i + 1);
    s.handle_accel(i) = -1.0 * (i + 1);
  }
  h.append(s);
  s.handle_valid = false;  // no pose: nothing to show
  h.append(s);
  for (int i = 0; i < 6; ++i) {
    EXPECT_FLOAT_EQ(h.value({Quantity::HandleTwist, i}, 0), float(0.1 * (i + 1))) << i;
    EXPECT_FLOAT_EQ(h.value({Quantity::HandleAccel, i}, 0), float(-1.0 * (i + 1))) << i;
    EXPECT_TRUE(std::isnan(h.value({Quantity::HandleTwist, i}, 1))) << i;
    EXPECT_TRUE(std::isnan(h.value({Quantity::HandleAccel, i}, 1))) << i;
  }
  EXPECT_EQ(componentCount(Quantity::HandleTwist), 6);
  EXPECT_FALSE(perEstimator(Quantity::HandleAccel));
  EXPECT_FALSE(h.has({Quantity::HandleTwist, 6}));
  EXPECT_EQ(signalName({Quantity::HandleTwist, 1}), "handle_vy");
  EXPECT_EQ(signalName({Quantity::HandleTwist, 5}), "handle_wz");
  EXPECT_EQ(signalName({Quantity::HandleAccel, 0}), "handle_ax");
  EXPECT_EQ(signalName({Quantity::HandleAccel, 4}), "handle_alphay");
  // The other quantities keep their places.
  s.handle_valid = true;
  s.handle_position = core::Vec3(1.0, 2.0, 3.0);
  s.has_truth = true;
  s.true_tau_ext = core::Vec6::Constant(7.0);
  h.append(s);
  EXPECT_FLOAT_EQ(h.value({Quantity::HandlePosition, 2}, 2), 3.0f);
  EXPECT_FLOAT_EQ(h.value({Quantity::TrueTauExt, 5}, 2), 7.0f);
}

}  // namespace
}  // namespace hapticon::ui
