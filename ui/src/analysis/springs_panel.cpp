// SPDX-License-Identifier: MIT
#include "hapticon/ui/analysis/springs_panel.hpp"

#include <QDir>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMessageBox>
#include <QPushButton>
#include <QSpinBox>
#include <QTableWidget>
#include <QVBoxLayout>

#include "hapticon/ui/analysis/analysis_panel_frame.hpp"
#include "hapticon/ui/analysis/analysis_plots.hpp"
#include "hapticon/ui/analysis/analysis_run_bar.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/shell/panel_busy.hpp"

namespace hapticon::ui {

namespace {
QTableWidgetItem* cell(const QString& text) {
  auto* item = new QTableWidgetItem(text);
  item->setTextAlignment(Qt::AlignCenter);
  item->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable);
  return item;
}
}  // namespace

SpringsPanel::SpringsPanel(DeviceSession& session, QWidget* parent)
    : QWidget(parent), session_(session) {
  auto* layout = new QHBoxLayout(this);
  frame_ = new AnalysisPanelFrame(vm_.runner(), this);
  layout->addWidget(frame_);
  buildSettings();

  QWidget* views_area = frame_->viewsArea();
  auto* right = new QVBoxLayout(views_area);
  right->setContentsMargins(0, 0, 0, 0);
  auto* table_box = new QGroupBox(
      QStringLiteral("Fitted springs and the gravity torque the motors carry (joints 1\u20133)"),
      views_area);
  auto* tv = new QVBoxLayout(table_box);
  table_ = new QTableWidget(3, 9, table_box);
  table_->setHorizontalHeaderLabels(
      {QStringLiteral("Stiffness\n[N\u00b7m/rad]"), QStringLiteral("Rest angle\n[\u00b0]"),
       QStringLiteral("Preload at set\n[N\u00b7m]"), QStringLiteral("Max without\n[N\u00b7m]"),
       QStringLiteral("Max with\n[N\u00b7m]"), QStringLiteral("RMS without\n[N\u00b7m]"),
       QStringLiteral("RMS with\n[N\u00b7m]"), QStringLiteral("Mean |\u03c4| saved\n[N\u00b7m]"),
       QStringLiteral("Wind-up\nbound")});
  table_->setVerticalHeaderLabels(
      {QStringLiteral("Joint 1"), QStringLiteral("Joint 2"), QStringLiteral("Joint 3")});
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->setSizeAdjustPolicy(QAbstractScrollArea::AdjustToContents);
  table_->setVerticalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  tv->addWidget(table_);
  summary_ = new QLabel(table_box);
  summary_->setWordWrap(true);
  tv->addWidget(summary_);
  right->addWidget(table_box);
  auto* hist_row = new QHBoxLayout;
  for (std::size_t j = 0; j < 3; ++j) {
    hists_[j] = new HistogramView(views_area);
    hists_[j]->setEmptyText(QStringLiteral("No result yet: press Run."));
    hist_row->addWidget(hists_[j]);
  }
  right->addLayout(hist_row, 1);

  connect(&vm_, &SpringsViewModel::resultChanged, this, &SpringsPanel::refresh);
  connect(&vm_.runner(), &AnalysisRunner::busyChanged, this, [this](bool busy) {
    setPanelBusy(this, busy);
    write_->setEnabled(!busy && vm_.result() && !vm_.result()->cancelled);
  });
  connect(frame_->runBar(), &AnalysisRunBar::runRequested, this, [this] { startRun(); });
  refresh();
}

AnalysisRunBar* SpringsPanel::runBar() const {
  return frame_->runBar();
}

void SpringsPanel::buildSettings() {
  auto* settings = new QGroupBox(QStringLiteral("Spring fit"));
  auto* form = new QFormLayout(settings);
  for (std::size_t j = 0; j < 3; ++j) {
    set_[j] = new QDoubleSpinBox(settings);
    set_[j]->setRange(-180.0, 180.0);
    set_[j]->setDecimals(1);
    set_[j]->setSuffix(QStringLiteral(" \u00b0"));
    set_[j]->setValue(vm_.setPositionDegrees(int(j)));
    form->addRow(QStringLiteral("Set position q%1").arg(j + 1), set_[j]);
  }
  const core::SpringSettings& s = vm_.settings();
  const auto run = AnalysisPanelFrame::addRunFields(form, QStringLiteral("Samples"), 100, 10'000,
                                                    s.samples, s.seed, s.threads);
  samples_ = run.samples;
  seed_ = run.seed;
  threads_ = run.threads;
  frame_->addSettings(settings);

  write_ = new QPushButton(QStringLiteral("Write springs into device description\u2026"));
  write_->setEnabled(false);
  connect(write_, &QPushButton::clicked, this, &SpringsPanel::chooseAndWrite);
  frame_->addControl(write_);
  written_ = new QLabel;
  written_->setWordWrap(true);
  frame_->addControl(written_);

  frame_->addExport(QStringLiteral("Samples CSV\u2026"), QStringLiteral("Export samples"),
                    QStringLiteral("springs.csv"), QStringLiteral("CSV (*.csv)"),
                    [this](const QString& path) { return vm_.exportCsv(path); });
  frame_->addExport(QStringLiteral("Views PNG\u2026"), QStringLiteral("Export views"),
                    QStringLiteral("springs.png"), QStringLiteral("PNG (*.png)"),
                    [this](const QString& path) { return exportPng(path); });
}

bool SpringsPanel::startRun() {
  for (int j = 0; j < 3; ++j)
    vm_.setSetPositionDegrees(j, set_[std::size_t(j)]->value());
  core::SpringSettings& s = vm_.settings();
  s.samples = std::uint64_t(samples_->value());
  s.seed = std::uint64_t(seed_->value());
  s.threads = unsigned(threads_->value());
  return vm_.run(session_.model());
}

void SpringsPanel::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  if (!auto_started_ && !vm_.result() && !vm_.busy()) {
    auto_started_ = true;
    startRun();
  }
}

void SpringsPanel::refresh() {
  const auto rows = vm_.jointRows();
  for (int r = 0; r < 3; ++r) {
    if (rows.empty()) {
      for (int c = 0; c < 9; ++c)
        table_->setItem(r, c, cell(QStringLiteral("\u2014")));
      continue;
    }
    const SpringsViewModel::JointRow& row = rows[std::size_t(r)];
    const std::array<double, 8> values{row.stiffness,   row.rest_angle_deg, row.preload,
                                       row.max_without, row.max_with,       row.rms_without,
                                       row.rms_with,    row.mean_saved};
    const std::array<int, 8> decimals{4, 1, 3, 3, 3, 3, 3, 3};
    for (int c = 0; c < 8; ++c) {
      table_->setItem(r, c,
                      cell(QString::number(values[std::size_t(c)], 'f', decimals[std::size_t(c)])));
    }
    table_->setItem(r, 8, cell(row.at_bound ? QStringLiteral("at bound") : QStringLiteral("free")));
  }
  table_->resizeRowsToContents();
  for (int j = 0; j < 3; ++j)
    hists_[std::size_t(j)]->setPlot(vm_.residualHistogram(j));
  QString text = vm_.summaryText();
  if (vm_.result()) {
    text += QStringLiteral(
        " A joint \"at bound\" has its least-squares optimum below the softest spring whose rest "
        "angle stays within \u00b1180\u00b0 (its gravity torque grows away from the set "
        "position): the best a spring does there is a nearly constant torque.");
  }
  summary_->setText(text);
  write_->setEnabled(vm_.result() && !vm_.result()->cancelled && !vm_.busy());
}

QString SpringsPanel::writeAndReload(const QString& path) {
  const QString error = vm_.writeSprungDescription(session_.model(), path);
  if (!error.isEmpty()) return error;
  const QString load_error = session_.load(path);
  if (!load_error.isEmpty()) return QStringLiteral("written, but reloading failed: ") + load_error;
  written_->setText(QStringLiteral("Springs written to %1 and loaded.").arg(path));
  return {};
}

void SpringsPanel::chooseAndWrite() {
  if (!vm_.result()) return;
  const QString suggestion =
      SpringsViewModel::defaultSprungPath(session_.model(), QDir::currentPath());
  const QString path =
      QFileDialog::getSaveFileName(this, QStringLiteral("Write springs into device description"),
                                   suggestion, QStringLiteral("Device description (*.json)"));
  if (path.isEmpty()) return;
  if (SpringsViewModel::isShippedReference(path)) {
    QMessageBox::warning(this, QStringLiteral("Not written"),
                         QStringLiteral("%1 is the shipped reference description and is not "
                                        "overwritten. Choose another name (suggested: %2).")
                             .arg(path, suggestion));
    return;
  }
  const QString error = writeAndReload(path);
  if (!error.isEmpty()) QMessageBox::warning(this, QStringLiteral("Not written"), error);
}

QString SpringsPanel::exportPng(const QString& path) {
  return frame_->saveViewsPng(path);
}

}  // namespace hapticon::ui
