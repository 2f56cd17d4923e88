// SPDX-License-Identifier: MIT
// The Haptics tab's Z-width view: a description with a `zwidth` section shows one curve per
// velocity source of the group at the loop rate, and a selector for its other groups; the scene's
// default is the passivity condition's closed form K = (b - B) / (1.5 T); an element beyond the
// measured boundary (times its margin, interpolated as the boundary's documentation says,
// computed here by hand) is marked outside, one within it inside.

#include <gtest/gtest.h>

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QTest>
#include <cmath>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/ui/analysis/analysis_runner.hpp"
#include "hapticon/ui/haptics/haptics_controller.hpp"
#include "hapticon/ui/haptics/haptics_panel.hpp"
#include "hapticon/ui/haptics/zwidth_box.hpp"
#include "hapticon/ui/haptics/zwidth_plot.hpp"
#include "hapticon/ui/haptics/zwidth_view_model.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "qt_app.hpp"
#include "stepped_sim.hpp"

namespace hapticon::ui {
namespace {

core::ZWidthCurve curve(double rate, const std::string& source, const std::string& hand,
                        std::vector<core::ZWidthPoint> points) {
  core::ZWidthCurve c;
  c.rate_hz = rate;
  c.source = source;
  c.hand = hand;
  c.points = std::move(points);
  return c;
}

// The reference unit with a measured Z-width for `primary` (and one other source) at 1 kHz, hand
// released, and one more group at 4 kHz.
core::DeviceModel measuredModel(const std::string& primary) {
  core::DeviceModel m = core::referenceDevice();
  m.zwidth.margin = 0.5;
  m.zwidth.curves.push_back(curve(1000.0, primary, "released", {{0.0, 1000.0}, {10.0, 800.0}}));
  const std::string other = primary == "window" ? "levant" : "window";
  m.zwidth.curves.push_back(curve(1000.0, other, "released", {{0.5, 600.0}, {5.0, 300.0}}));
  m.zwidth.curves.push_back(curve(4000.0, primary, "released", {{1.0, 4000.0}}));
  EXPECT_EQ(core::validate(m.zwidth), "");
  return m;
}

const ZWidthPlotCurve* find(const ZWidthPlotData& d, ZWidthCurveKind kind,
                            const std::string& label = {}) {
  for (const ZWidthPlotCurve& c : d.curves)
    if (c.kind == kind && (label.empty() || c.label == label)) return &c;
  return nullptr;
}

TEST(ZWidthViewModel, TheDefaultIsThePassivityConditionsClosedForm) {
  const core::SceneLimits limits = core::sceneLimits(1000.0);
  const ZWidthPlotCurve c = defaultCurve(limits, 0.01, 20);
  ASSERT_EQ(c.points.size(), 21u);
  for (const core::ZWidthPoint& p : c.points) {
    // b > K (T/2 + T) + B with b = 10 N·s/m, T = 1 ms.
    EXPECT_NEAR(p.max_stiffness, std::max(0.0, (10.0 - p.damping) / 1.5e-3), 1e-6) << p.damping;
  }
  EXPECT_NEAR(c.points.front().damping, 0.01, 1e-12);
  EXPECT_EQ(c.points.back().damping, 10.0);
  EXPECT_EQ(c.points.back().max_stiffness, 0.0);
}

TEST(ZWidthViewModel, TheTheoryCurveIsTheClosedLoopsEigenvalueBoundary) {
  core::OneDofPlant plant;
  plant.mass = 0.2;
  plant.period = 1e-3;
  plant.delay_cycles = 1;
  const ZWidthPlotCurve c = theoryCurve(plant, 0.1, 1000.0, 16);
  ASSERT_GE(c.points.size(), 4u);
  EXPECT_EQ(c.label, "1-DoF theory: 0.2 kg, 1 cycle delay");
  for (const core::ZWidthPoint& p : c.points) {
    if (p.max_stiffness <= 0.0) continue;
    // Just inside the boundary every eigenvalue is inside the unit circle, just outside one is not.
    EXPECT_LT(core::wallSpectralRadius(plant, 0.98 * p.max_stiffness, p.damping), 1.0) << p.damping;
    EXPECT_GT(core::wallSpectralRadius(plant, 1.02 * p.max_stiffness, p.damping), 1.0) << p.damping;
  }
  // The curve ends at the first damping with nothing stable (a damping alone destabilises the
  // delayed loop beyond about m / (T/2 + T)).
  EXPECT_EQ(c.points.back().max_stiffness, 0.0);
  EXPECT_LT(c.points.back().damping, 1000.0);
}

TEST(ZWidthViewModel, ASweepBecomesBoundariesOfItsFinishedSearches) {
  core::ZWidthResult r;
  core::ZWidthSweepCurve c;
  c.source = "window";
  c.rate_hz = 2000.0;
  c.hand = core::HandCondition::Released;
  c.boundary = {{1.0, 900.0, 1000.0, true}, {3.0, 0.0, 50.0, true}, {9.0, 700.0, 0.0, false}};
  r.curves.push_back(c);
  const core::ZWidthBoundary b = boundaryFromSweep(r);
  ASSERT_EQ(b.curves.size(), 1u);
  EXPECT_EQ(b.curves[0].source, "window");
  EXPECT_EQ(b.curves[0].hand, "released");
  EXPECT_EQ(b.curves[0].rate_hz, 2000.0);
  ASSERT_EQ(b.curves[0].points.size(), 1u);  // none stable at B = 3; B = 9 did not finish
  EXPECT_EQ(b.curves[0].points[0].damping, 1.0);
  EXPECT_EQ(b.curves[0].points[0].max_stiffness, 900.0);
}

TEST(ZWidthViewModel, GroupsAndCurvesComeFromTheSection) {
  const core::DeviceModel m = measuredModel("nmkf");
  const std::vector<ZWidthGroup> groups = zwidthGroups(m.zwidth);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groupLabel(groups[0]), "1000 Hz, hand released");
  EXPECT_EQ(groupLabel(groups[1]), "4000 Hz, hand released");
  const std::vector<ZWidthPlotCurve> at1k = measuredCurves(m.zwidth, groups[0]);
  ASSERT_EQ(at1k.size(), 2u);
  EXPECT_EQ(at1k[0].label, "nmkf");
  EXPECT_EQ(at1k[1].label, "window");
  EXPECT_EQ(at1k[1].points.size(), 2u);
  EXPECT_EQ(measuredCurves(m.zwidth, {1000.0, "grasping"}).size(), 0u);
}

class ZWidthTab : public ::testing::Test {
 protected:
  ZWidthTab() { test::qtApp(); }
};

TEST_F(ZWidthTab, ShowsTheDescriptionsCurvesAndMarksAnElementBeyondItsLimit) {
  test::QtWarningGuard warnings;
  // The primary estimator's name, from a first connection of the nominal unit.
  std::string primary;
  {
    DeviceSession probe(core::referenceDevice());
    EngineController c(probe);
    ASSERT_EQ(c.connectDevice(test::steppedStaticSim()), QString());
    primary = c.engine()->estimatorTable().primary;
    c.disconnectDevice();
  }
  ASSERT_FALSE(primary.empty());

  DeviceSession session(measuredModel(primary));
  EngineController controller(session);
  HapticsController& haptics = hapticsController(controller);
  HapticsPanel panel(controller, haptics);
  ZWidthBox& box = *panel.zwidth();
  ASSERT_EQ(controller.connectDevice(test::steppedStaticSim()), QString());
  EXPECT_EQ(box.source(), primary);

  // The group at the loop rate (1 kHz), hand released, is shown; the 4 kHz one can be chosen.
  ASSERT_EQ(box.groupSelector()->count(), 2);
  EXPECT_EQ(box.groupSelector()->currentText(),
            QStringLiteral("description: 1000 Hz, hand released"));
  const ZWidthPlotData& d = box.plot()->data();
  ASSERT_NE(find(d, ZWidthCurveKind::Measured, primary), nullptr);
  ASSERT_NE(find(d, ZWidthCurveKind::Measured, primary == "window" ? "levant" : "window"), nullptr);
  ASSERT_NE(find(d, ZWidthCurveKind::Default), nullptr);
  EXPECT_EQ(find(d, ZWidthCurveKind::Measured, primary)->points.size(), 2u);
  // The axes hold every measured point.
  EXPECT_LE(box.plot()->dampingMin(), 0.5);
  EXPECT_GE(box.plot()->dampingMax(), 10.0);
  EXPECT_LE(box.plot()->stiffnessMin(), 300.0);
  EXPECT_GE(box.plot()->stiffnessMax(), 1000.0);
  box.groupSelector()->setCurrentIndex(1);
  EXPECT_EQ(box.plot()->data().curves.size(), 3u);  // the 4 kHz curve, the theory, the default
  box.groupSelector()->setCurrentIndex(0);

  // A wall at 1500 N/m, b = 3: the boundary at B = 3 is on the segment from B = 0 (linear in B):
  // 1000 - 200 * 3/10 = 940 N/m, times the margin 0.5: 470 N/m allowed, so the wall is outside.
  // A spring at 100 N/m, b = 1: 0.5 * (1000 - 20) = 490 N/m allowed: inside.
  panel.wallStiffness()->setValue(1500.0);
  panel.wallDamping()->setValue(3.0);
  panel.wallEnabled()->setChecked(true);
  panel.springEnabled()->setChecked(true);
  ASSERT_TRUE(haptics.scene().wall.enabled) << panel.message()->text().toStdString();
  ASSERT_TRUE(haptics.scene().spring.enabled) << panel.message()->text().toStdString();
  const std::vector<ZWidthPlotElement>& e = box.plot()->data().elements;
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].name, "wall");
  EXPECT_NEAR(e[0].allowed, 470.0, 1e-9);
  EXPECT_FALSE(e[0].inside);
  EXPECT_EQ(e[1].name, "spring");
  EXPECT_NEAR(e[1].allowed, 490.0, 1e-9);
  EXPECT_TRUE(e[1].inside);
  EXPECT_NE(box.limitLabel()->text().indexOf(QStringLiteral("measured boundary for ") +
                                             QString::fromStdString(primary)),
            -1)
      << box.limitLabel()->text().toStdString();

  panel.grab();  // paints the plot with the curves and the points
  controller.disconnectDevice();
  EXPECT_TRUE(warnings.warnings().isEmpty()) << warnings.warnings().join('\n').toStdString();
}

TEST_F(ZWidthTab, WithoutAMeasurementTheElementsAreCheckedAgainstTheDefault) {
  DeviceSession session(core::referenceDevice());
  EngineController controller(session);
  HapticsController& haptics = hapticsController(controller);
  HapticsPanel panel(controller, haptics);
  ZWidthBox& box = *panel.zwidth();
  EXPECT_FALSE(box.groupSelector()->isEnabled());
  panel.wallStiffness()->setValue(3000.0);
  panel.wallDamping()->setValue(2.0);
  panel.wallEnabled()->setChecked(true);
  ASSERT_TRUE(haptics.scene().wall.enabled) << panel.message()->text().toStdString();
  const ZWidthPlotData& d = box.plot()->data();
  ASSERT_EQ(d.curves.size(), 2u);
  EXPECT_EQ(d.curves[0].kind, ZWidthCurveKind::Theory);
  EXPECT_EQ(d.curves[1].kind, ZWidthCurveKind::Default);
  ASSERT_EQ(d.elements.size(), 1u);
  EXPECT_NEAR(d.elements[0].allowed, (10.0 - 2.0) / 1.5e-3, 1e-6);
  EXPECT_TRUE(d.elements[0].inside);
  EXPECT_NE(box.limitLabel()->text().indexOf(QStringLiteral("Nothing measured")), -1);
}

// A small sweep: one source, two dampings, two bisection steps: 2 x (2 + 2) wall tests.
core::ZWidthSettings smallSweep() {
  core::ZWidthSettings s;
  s.sources = {"window"};
  s.duration_s = 2.0;
  s.damping_points = 2;
  s.b_min = 1.0;
  s.b_max = 10.0;
  s.bisection_steps = 2;
  s.threads = 2;
  return s;
}

TEST_F(ZWidthTab, MeasureRunsTheBenchOnTheSimulatorAndCanBeCancelled) {
  test::QtWarningGuard warnings;
  DeviceSession session(core::referenceDevice());
  EngineController controller(session);
  HapticsController& haptics = hapticsController(controller);
  HapticsPanel panel(controller, haptics);
  ZWidthBox& box = *panel.zwidth();
  EXPECT_FALSE(box.measureButton()->isEnabled());
  EXPECT_NE(box.measureNote()->text().indexOf(QStringLiteral("connect the simulated device")), -1);
  EXPECT_FALSE(box.measure().isEmpty());

  ASSERT_EQ(controller.connectDevice(test::steppedStaticSim()), QString());
  controller.runCycles(3);
  controller.refreshStatus();
  EXPECT_TRUE(box.measureButton()->isEnabled()) << box.measureNote()->text().toStdString();
  ASSERT_EQ(controller.enableForce(true), QString());
  controller.runCycles(2);
  controller.refreshStatus();
  EXPECT_FALSE(box.measureButton()->isEnabled());
  EXPECT_EQ(box.measureNote()->text(), QStringLiteral("Switch force output off to measure."));
  ASSERT_EQ(controller.enableForce(false), QString());
  controller.runCycles(2);
  controller.refreshStatus();
  ASSERT_TRUE(box.measureButton()->isEnabled()) << box.measureNote()->text().toStdString();

  // A run to the end: the boundary it plots is the bench's own result for these settings.
  box.setMeasureSettings(smallSweep());
  box.measureButton()->click();
  ASSERT_TRUE(box.runner().busy());
  EXPECT_TRUE(box.progressBar()->isVisibleTo(&box));
  EXPECT_TRUE(box.cancelButton()->isEnabled());
  EXPECT_FALSE(box.measureButton()->isEnabled());
  ASSERT_TRUE(QTest::qWaitFor([&] { return !box.runner().busy(); }, 600000));
  EXPECT_FALSE(box.lastRunCancelled());
  EXPECT_FALSE(box.progressBar()->isVisibleTo(&box));
  core::ZWidthSettings s = smallSweep();
  s.rates_hz = {1000.0};
  s.hands = {core::HandCondition::Released};
  const core::ZWidthBoundary expected = boundaryFromSweep(core::runZWidth(session.model(), s));
  ASSERT_EQ(expected.curves.size(), 1u);  // window at 1 kHz has a stable wall in that range
  ASSERT_EQ(box.measured().curves.size(), 1u);
  EXPECT_EQ(box.groupSelector()->currentText(),
            QStringLiteral("measured here: 1000 Hz, hand released"));
  const ZWidthPlotCurve* window = find(box.plot()->data(), ZWidthCurveKind::Measured, "window");
  ASSERT_NE(window, nullptr);
  ASSERT_EQ(window->points.size(), expected.curves[0].points.size());
  for (std::size_t i = 0; i < window->points.size(); ++i) {
    EXPECT_EQ(window->points[i].damping, expected.curves[0].points[i].damping);
    EXPECT_EQ(window->points[i].max_stiffness, expected.curves[0].points[i].max_stiffness);
  }
  EXPECT_NE(box.measureNote()->text().indexOf(QStringLiteral("Measured: 8 wall tests")), -1)
      << box.measureNote()->text().toStdString();

  // A longer run cancelled as soon as it started: it ends early and says so.
  core::ZWidthSettings longer = smallSweep();
  longer.damping_points = 6;
  longer.bisection_steps = 8;  // 6 x 10 wall tests
  box.setMeasureSettings(longer);
  ASSERT_EQ(box.measure(), QString());
  box.cancelButton()->click();
  ASSERT_TRUE(QTest::qWaitFor([&] { return !box.runner().busy(); }, 600000));
  EXPECT_TRUE(box.lastRunCancelled());
  EXPECT_NE(box.measureNote()->text().indexOf(QStringLiteral("Cancelled after")), -1)
      << box.measureNote()->text().toStdString();
  EXPECT_TRUE(box.measureButton()->isEnabled());
  controller.disconnectDevice();
  EXPECT_TRUE(warnings.warnings().isEmpty()) << warnings.warnings().join('\n').toStdString();
}

}  // namespace
}  // namespace hapticon::ui
