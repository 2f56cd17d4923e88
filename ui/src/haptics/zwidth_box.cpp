// SPDX-License-Identifier: MIT
#include "hapticon/ui/haptics/zwidth_box.hpp"

#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <memory>
#include <thread>

#include "hapticon/ui/analysis/analysis_runner.hpp"
#include "hapticon/ui/haptics/haptics_controller.hpp"
#include "hapticon/ui/haptics/zwidth_plot.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::ui {

ZWidthBox::ZWidthBox(EngineController& controller, HapticsController& haptics, QWidget* parent)
    : QGroupBox(QStringLiteral("Z-width: the stiffness and damping rendered stably"), parent),
      controller_(controller),
      haptics_(haptics) {
  auto* layout = new QVBoxLayout(this);
  auto* top = new QHBoxLayout;
  top->addWidget(new QLabel(QStringLiteral("Measured boundaries")));
  show_ = new QComboBox(this);
  show_->setSizeAdjustPolicy(QComboBox::AdjustToContents);
  show_->setToolTip(QStringLiteral("Which measured boundaries to draw: loop rate and hand"));
  top->addWidget(show_);
  top->addStretch(1);
  measure_ = new QPushButton(QStringLiteral("Measure"), this);
  measure_->setToolTip(QStringLiteral(
      "Run the Z-width bench on this description's simulated plant at the loop rate, hand "
      "released: every velocity source, the largest stable stiffness at each damping"));
  cancel_ = new QPushButton(QStringLiteral("Cancel"), this);
  progress_ = new QProgressBar(this);
  progress_->setRange(0, 1000);
  progress_->setTextVisible(true);
  progress_->setFormat(QStringLiteral("%p %"));
  progress_->setMaximumWidth(140);
  top->addWidget(measure_);
  top->addWidget(progress_);
  top->addWidget(cancel_);
  layout->addLayout(top);
  note_ = new QLabel(this);
  note_->setWordWrap(true);
  plot_ = new ZWidthPlot(this);
  layout->addWidget(plot_, 1);
  limit_ = new QLabel(this);
  limit_->setWordWrap(true);
  layout->addWidget(limit_);
  layout->addWidget(note_);
  layout->setSpacing(3);

  settings_.rates_hz = {1000.0};
  settings_.hands = {core::HandCondition::Released};
  settings_.threads = int(std::max(1u, std::thread::hardware_concurrency() - 1u));
  runner_ = new AnalysisRunner(this);
  connect(measure_, &QPushButton::clicked, this, [this] { measure(); });
  connect(cancel_, &QPushButton::clicked, runner_, &AnalysisRunner::cancel);
  connect(runner_, &AnalysisRunner::progressChanged, this,
          [this](double f) { progress_->setValue(int(std::lround(f * 1000.0))); });
  connect(runner_, &AnalysisRunner::busyChanged, this, &ZWidthBox::refreshMeasure);
  connect(runner_, &AnalysisRunner::finished, this, &ZWidthBox::onFinished);
  connect(runner_, &AnalysisRunner::failed, this, [this](const QString& message) {
    refreshMeasure();
    note_->setText(QStringLiteral("The measurement failed: ") + message);
  });
  connect(&controller_, &EngineController::statusChanged, this, &ZWidthBox::refreshMeasure);
  connect(show_, &QComboBox::currentIndexChanged, this, [this] {
    if (!loading_) refresh();
  });
  connect(&haptics_, &HapticsController::changed, this, &ZWidthBox::refresh);
  connect(&controller_.session(), &DeviceSession::modelChanged, this, [this] {
    rebuildGroups();
    refresh();
  });
  connect(&controller_, &EngineController::engineChanged, this, [this] {
    rebuildGroups();
    refresh();
    refreshMeasure();
  });
  rebuildGroups();
  refresh();
  refreshMeasure();
}

QString ZWidthBox::whyNotMeasure() const {
  if (controller_.engine() == nullptr || controller_.status().backend != "sim")
    return QStringLiteral("Measure runs on the simulator: connect the simulated device.");
  if (controller_.status().force_enabled)
    return QStringLiteral("Switch force output off to measure.");
  return {};
}

void ZWidthBox::refreshMeasure() {
  const bool busy = runner_->busy();
  const QString why = whyNotMeasure();
  measure_->setEnabled(!busy && why.isEmpty());
  measure_->setToolTip(why.isEmpty() ? QString() : why);
  cancel_->setEnabled(busy);
  cancel_->setVisible(busy);
  progress_->setVisible(busy);
  if (busy) {
    note_->setText(QStringLiteral("Measuring at %1 Hz, hand released, on the simulated plant.")
                       .arg(haptics_.limits().rate_hz, 0, 'f', 0));
  } else if (!why.isEmpty()) {
    note_->setText(why);
  } else if (note_->text().isEmpty() || note_->text().startsWith(QStringLiteral("Measure runs")) ||
             note_->text().startsWith(QStringLiteral("Switch force"))) {
    note_->setText(QStringLiteral("Measure finds this unit's boundary on the simulated plant."));
  }
}

QString ZWidthBox::measure() {
  const QString why =
      runner_->busy() ? QStringLiteral("a measurement is running") : whyNotMeasure();
  if (!why.isEmpty()) return why;
  auto model = std::make_shared<const core::DeviceModel>(controller_.session().model());
  core::ZWidthSettings s = settings_;
  s.rates_hz = {haptics_.limits().rate_hz};
  s.hands = {core::HandCondition::Released};
  runner_->start([this, model, s](core::AnalysisControl& control) -> AnalysisRunner::Commit {
    auto result = std::make_shared<core::ZWidthResult>(core::runZWidth(
        *model, s,
        [&control](std::size_t done, std::size_t total) {
          control.total = total;
          control.done = done;
        },
        &control.cancel));
    return [this, result] { last_ = *result; };
  });
  return {};
}

void ZWidthBox::onFinished(bool cancelled) {
  cancelled_ = cancelled || last_.cancelled;
  measured_ = boundaryFromSweep(last_);
  rebuildGroups();
  // Show what was just measured.
  for (std::size_t i = 0; i < entries_.size(); ++i)
    if (entries_[i].measured_now) {
      show_->setCurrentIndex(int(i));
      break;
    }
  refreshMeasure();
  note_->setText((cancelled_
                      ? QStringLiteral("Cancelled after %1 wall tests (%2 s): the searches that "
                                       "finished are drawn.")
                      : QStringLiteral("Measured: %1 wall tests in %2 s."))
                     .arg(last_.wall_tests)
                     .arg(last_.wall_clock_s, 0, 'f', 1));
  refresh();
}

std::string ZWidthBox::source() const {
  if (core::Engine* engine = controller_.engine()) return engine->estimatorTable().primary;
  return controller_.settings().estimator;
}

const core::ZWidthBoundary& ZWidthBox::boundaryOf(const Entry& e) const {
  return e.measured_now ? measured_ : controller_.session().model().zwidth;
}

void ZWidthBox::rebuildGroups() {
  loading_ = true;
  const QString previous = show_->currentText();
  entries_.clear();
  show_->clear();
  for (const ZWidthGroup& g : zwidthGroups(measured_))
    entries_.push_back(
        {QStringLiteral("measured here: ") + QString::fromStdString(groupLabel(g)), g, true});
  for (const ZWidthGroup& g : zwidthGroups(controller_.session().model().zwidth))
    entries_.push_back(
        {QStringLiteral("description: ") + QString::fromStdString(groupLabel(g)), g, false});
  int choice = -1;
  const double rate = haptics_.limits().rate_hz;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    show_->addItem(entries_[i].label);
    if (entries_[i].label == previous) choice = int(i);
    if (choice < 0 && std::abs(entries_[i].group.rate_hz - rate) < 0.5 &&
        entries_[i].group.hand == core::kHandReleased)
      choice = int(i);
  }
  if (entries_.empty()) show_->addItem(QStringLiteral("none (this description has no zwidth)"));
  show_->setEnabled(!entries_.empty());
  show_->setCurrentIndex(std::max(0, choice));
  loading_ = false;
}

void ZWidthBox::refresh() {
  ZWidthPlotData plot_data;
  const int index = show_->currentIndex();
  if (index >= 0 && std::size_t(index) < entries_.size()) {
    const Entry& e = entries_[std::size_t(index)];
    plot_data.curves = measuredCurves(boundaryOf(e), e.group);
  }
  const core::SceneLimits& limits = haptics_.limits();
  const std::string src = source();
  const core::ZWidthLimit limit =
      sceneZWidthLimit(controller_.session().model().zwidth, limits, src);
  if (theory_rate_ != limits.rate_hz) {
    // The 1-DoF plant of the bench's defaults, with the scene's one cycle of delay.
    core::OneDofPlant plant = settings_.one_dof;
    plant.period = 1.0 / limits.rate_hz;
    plant.delay_cycles = int(core::kSceneDelayCycles);
    theory_ = theoryCurve(plant, 0.1, 1000.0);
    theory_rate_ = limits.rate_hz;
  }
  plot_data.curves.push_back(theory_);
  plot_data.curves.push_back(defaultCurve(limits, 0.1));
  plot_data.elements = sceneElements(haptics_.scene(), limit);
  const QString checked =
      limit.measured
          ? QStringLiteral(
                "Elements checked against the measured boundary for %1 at %2 Hz, "
                "hand released, times the margin %3.")
                .arg(QString::fromStdString(src))
                .arg(limits.rate_hz, 0, 'f', 0)
                .arg(limit.margin, 0, 'g', 3)
          : QStringLiteral(
                "Nothing measured for %1 at %2 Hz: elements checked against the "
                "default, the passivity condition with %3 N\u00b7s/m at the handle.")
                .arg(src.empty() ? QStringLiteral("this estimator") : QString::fromStdString(src))
                .arg(limits.rate_hz, 0, 'f', 0)
                .arg(limits.budget, 0, 'f', 0);
  limit_->setText(checked);
  plot_data.limit_description = checked.toStdString();
  plot_->setData(std::move(plot_data));
}

}  // namespace hapticon::ui
