// SPDX-License-Identifier: MIT
// The Haptics tab on the simulated device in stepped mode: with force enabled, switching the wall
// on (2 mm into it, 1500 N/m) makes the engine apply, one cycle later, exactly the wall's closed
// form k d at the handle position of the sample before (TelemetrySample::external); the tab says
// who owns the command slot and when force output is off; a combination beyond the passivity
// budget is refused with its reason; switching off frees the slot. The energy strip shows the
// command path's observer energy once the scene renders (not observed while force is off).

#include <gtest/gtest.h>

#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QTest>
#include <cmath>
#include <string>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/ui/haptics/energy_strip.hpp"
#include "hapticon/ui/haptics/haptics_controller.hpp"
#include "hapticon/ui/haptics/haptics_panel.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "qt_app.hpp"
#include "stepped_sim.hpp"

namespace hapticon::ui {
namespace {

ConnectionSettings stepped() {
  return test::steppedStaticSim();
}

class HapticsTab : public ::testing::Test {
 protected:
  HapticsTab() : session_(core::referenceDevice()) { test::qtApp(); }
  DeviceSession session_;
};

TEST_F(HapticsTab, TheWallSwitchedOnWithForceAppliesItsClosedFormAtTheHandle) {
  test::QtWarningGuard warnings;
  EngineController controller(session_);
  HapticsController& haptics = hapticsController(controller);
  EXPECT_EQ(&haptics, &hapticsController(controller));
  HapticsPanel panel(controller, haptics);
  EXPECT_NE(panel.forceNote()->text().indexOf(QStringLiteral("No device connected")), -1);

  ASSERT_EQ(controller.connectDevice(stepped()), QString());
  controller.runCycles(3);
  controller.refreshStatus();
  controller.drain();
  EXPECT_TRUE(std::isnan(panel.energyStrip()->latestEnergy()));  // force off: not observed
  EXPECT_NE(
      panel.forceNote()->text().indexOf(QStringLiteral("Force output is off: nothing is "
                                                       "felt until \u201cEnable force\u201d")),
      -1)
      << panel.forceNote()->text().toStdString();
  ASSERT_EQ(controller.enableForce(true), QString());
  controller.runCycles(2);
  controller.refreshStatus();
  ASSERT_TRUE(controller.status().force_enabled);

  panel.wallOffset()->setValue(2.0);  // the surface 2 mm above the handle: 2 mm in
  panel.wallStiffness()->setValue(1500.0);
  panel.wallDamping()->setValue(0.0);
  EXPECT_FALSE(haptics.running());
  panel.wallEnabled()->setChecked(true);
  ASSERT_TRUE(haptics.running()) << haptics.problem().toStdString();
  EXPECT_EQ(panel.message()->isVisibleTo(&panel), false);

  // One cycle at a time, each time until the scene's thread has seen the sample.
  const auto step = [&] {
    haptics.refresh();
    const std::uint64_t seen = haptics.status().samples;
    controller.runCycles(1);
    return QTest::qWaitFor(
        [&] {
          haptics.refresh();
          return haptics.status().samples > seen;
        },
        10000);
  };
  ASSERT_TRUE(step());  // places the scene at this sample's handle
  int checked = 0, settled = 0;
  for (int k = 0; k < 40; ++k) {
    const core::TelemetrySample prev = controller.latest();
    ASSERT_TRUE(step());
    const core::TelemetrySample& cur = controller.latest();
    ASSERT_EQ(cur.cycle, prev.cycle + 1);
    if (!cur.external.fresh) continue;
    // The wall: x_w = origin_x + 2 mm, normal +x: f = 1500 (x_w - x) e_x inside, 0 outside.
    const double x_wall = haptics.status().origin.x() + 0.002;
    const double d = x_wall - prev.handle_position.x();
    const double f = d > 0.0 ? 1500.0 * d : 0.0;
    EXPECT_NEAR(cur.external.demanded(0), f, 1e-9) << k;
    EXPECT_NEAR(cur.external.demanded.tail<5>().norm(), 0.0, 1e-15) << k;
    if (!cur.external.rate_limited) {
      EXPECT_NEAR((cur.external.applied - cur.external.demanded).norm(), 0.0, 1e-12) << k;
      if (f > 0.5) ++settled;
    }
    ++checked;
  }
  EXPECT_GE(checked, 39);
  EXPECT_GE(settled, 1);  // a force above 0.5 N was applied in full (after the rate limit)

  // The energy strip: the command path's observer energy and dissipated power from the history,
  // in mJ and mW, its newest values the latest sample's.
  controller.drain();
  const core::PassivityTelemetry& pc = controller.latest().passivity_external;
  ASSERT_TRUE(pc.observing);
  ASSERT_TRUE(std::isfinite(panel.energyStrip()->latestEnergy()));
  EXPECT_NEAR(panel.energyStrip()->latestEnergy(), pc.energy_total * 1e3,
              1e-6 * std::max(1.0, std::abs(pc.energy_total * 1e3)));
  EXPECT_NEAR(panel.energyStrip()->latestPower(), pc.power * 1e3,
              1e-6 * std::max(1.0, std::abs(pc.power * 1e3)));
  EXPECT_GT(panel.energyStrip()->data().t.size(), 30u);
  EXPECT_EQ(panel.energyStrip()->data().t.back(), 0.0);
  EXPECT_EQ(panel.ownerLabel()->text(), QStringLiteral("scene (this tab)"));
  EXPECT_NE(panel.forceLabel()->text().indexOf(QStringLiteral(" N, |f| ")), -1)
      << panel.forceLabel()->text().toStdString();
  EXPECT_NE(panel.forceNote()->text().indexOf(QStringLiteral("the scene is rendered")), -1);

  // Beyond the budget: refused with the reason, the sphere stays off.
  panel.sphereEnabled()->setChecked(true);  // 2.25 + 0 + 1.2 + 2: fits
  ASSERT_TRUE(haptics.scene().sphere.enabled) << panel.message()->text().toStdString();
  panel.wallDamping()->setValue(8.0);  // 2.25 + 8 + 3.2: 13.45 > 10
  EXPECT_TRUE(panel.message()->isVisibleTo(&panel));
  EXPECT_EQ(panel.message()->text().indexOf(QStringLiteral("scene: passivity: ")), 0)
      << panel.message()->text().toStdString();
  EXPECT_EQ(haptics.scene().wall.damping, 0.0);
  EXPECT_EQ(panel.wallDamping()->value(), 0.0);  // the form shows the scene in force again

  // All off: the runner stops, a zero command goes out and the slot is free.
  panel.sphereEnabled()->setChecked(false);
  panel.wallEnabled()->setChecked(false);
  EXPECT_FALSE(haptics.running());
  EXPECT_EQ(haptics.status().releases, 1u);
  haptics.refresh();
  EXPECT_EQ(panel.ownerLabel()->text(), QStringLiteral("free"));
  controller.runCycles(1);
  EXPECT_EQ(controller.latest().external.demanded, core::Vec6::Zero());
  controller.disconnectDevice();
  EXPECT_TRUE(warnings.warnings().isEmpty()) << warnings.warnings().join('\n').toStdString();
}

}  // namespace
}  // namespace hapticon::ui
