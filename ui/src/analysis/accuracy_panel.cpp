// SPDX-License-Identifier: MIT
#include "hapticon/ui/analysis/accuracy_panel.hpp"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QSpinBox>
#include <QTableWidget>
#include <QVBoxLayout>

#include "hapticon/ui/analysis/analysis_panel_frame.hpp"
#include "hapticon/ui/analysis/analysis_plots.hpp"
#include "hapticon/ui/analysis/analysis_run_bar.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/shell/panel_busy.hpp"
#include "hapticon/ui/shell/style.hpp"

namespace hapticon::ui {

namespace {
QTableWidgetItem* cell(const QString& text, bool paper = false) {
  auto* item = new QTableWidgetItem(text);
  item->setTextAlignment(Qt::AlignCenter);
  item->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable);
  if (paper) item->setForeground(QColor(0x55, 0x5d, 0x66));
  return item;
}
}  // namespace

AccuracyPanel::AccuracyPanel(DeviceSession& session, QWidget* parent)
    : QWidget(parent), session_(session) {
  auto* layout = new QHBoxLayout(this);
  frame_ = new AnalysisPanelFrame(vm_.runner(), this);
  layout->addWidget(frame_);
  buildSettings();

  QWidget* views_area = frame_->viewsArea();
  auto* right = new QVBoxLayout(views_area);
  right->setContentsMargins(0, 0, 0, 0);
  auto* maps = new QHBoxLayout;
  static const char* const kPlanes[3] = {"x\u2013y", "x\u2013z", "y\u2013z"};
  for (std::size_t k = 0; k < 3; ++k) {
    maps_[k] = new GridMapView(views_area);
    maps_[k]->setTitle(QStringLiteral("Platform error map, %1 plane (mean |e| per cell)")
                           .arg(QString::fromUtf8(kPlanes[k])));
    maps_[k]->setEmptyText(QStringLiteral("No result yet: press Run."));
    maps->addWidget(maps_[k]);
  }
  right->addLayout(maps, 5);
  auto* bottom = new QHBoxLayout;
  auto* hists = new QVBoxLayout;
  histogram_ = new HistogramView(views_area);
  histogram_->setEmptyText(QStringLiteral("No result yet."));
  orientation_ = new HistogramView(views_area);
  orientation_->setEmptyText(QStringLiteral("No result yet."));
  hists->addWidget(histogram_, 3);
  hists->addWidget(orientation_, 2);
  bottom->addLayout(hists, 1);

  auto* table_box =
      new QGroupBox(QStringLiteral("Table 1: measurement error statistics"), views_area);
  auto* tv = new QVBoxLayout(table_box);
  table_ = new QTableWidget(7, 7, table_box);
  table_->setHorizontalHeaderLabels({QStringLiteral("Quantity"), QStringLiteral("Paper\nX"),
                                     QStringLiteral("Paper\nY"), QStringLiteral("Paper\nZ"),
                                     QStringLiteral("Ours\nX"), QStringLiteral("Ours\nY"),
                                     QStringLiteral("Ours\nZ")});
  table_->verticalHeader()->setVisible(false);
  // The figures keep their width and the quantity wraps onto two lines: at the window's
  // minimum size the stretched figure columns were too narrow for "0.171".
  table_->horizontalHeader()->setSectionResizeMode(0, QHeaderView::Stretch);
  for (int c = 1; c < 7; ++c) {
    table_->horizontalHeader()->setSectionResizeMode(c, QHeaderView::ResizeToContents);
  }
  table_->setWordWrap(true);
  table_->verticalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->setSizeAdjustPolicy(QAbstractScrollArea::AdjustToContents);
  tv->addWidget(table_);
  auto* note = new QLabel(AccuracyViewModel::table1Note(), table_box);
  note->setWordWrap(true);
  tv->addWidget(note);
  bottom->addWidget(table_box, 1);
  right->addLayout(bottom, 4);

  connect(&vm_, &AccuracyViewModel::resultChanged, this, &AccuracyPanel::refresh);
  connect(&vm_.runner(), &AnalysisRunner::busyChanged, this,
          [this](bool busy) { setPanelBusy(this, busy); });
  connect(frame_->runBar(), &AnalysisRunBar::runRequested, this, [this] { startRun(); });
  connect(&session_, &DeviceSession::modelChanged, this, [this] {
    if (!vm_.result()) return;
    frame_->runBar()->setStatus(
        QStringLiteral("The device description changed: the views show the "
                       "previous device; press Run to update."));
  });
  refresh();
}

AnalysisRunBar* AccuracyPanel::runBar() const {
  return frame_->runBar();
}

void AccuracyPanel::buildSettings() {
  auto* settings = new QGroupBox(QStringLiteral("Monte Carlo (encoder errors)"));
  auto* form = new QFormLayout(settings);
  const core::AccuracySettings& s = vm_.settings();
  const auto run = AnalysisPanelFrame::addRunFields(form, QStringLiteral("Poses"), 100, 10'000,
                                                    s.samples, s.seed, s.threads);
  samples_ = run.samples;
  seed_ = run.seed;
  threads_ = run.threads;
  cond_ = AnalysisPanelFrame::addCondField(form, s.cond_max);
  arcsec_ = new QDoubleSpinBox(settings);
  arcsec_->setRange(0.1, 36000.0);
  arcsec_->setDecimals(1);
  arcsec_->setSuffix(QStringLiteral(" \u2033"));
  arcsec_->setValue(vm_.encoderArcsec());
  mode_ = new QComboBox(settings);
  mode_->addItem(QStringLiteral("uniform in \u00b1e"));
  mode_->addItem(QStringLiteral("worst of 64 corners"));
  form->addRow(QStringLiteral("Encoder error \u00b1"), arcsec_);
  form->addRow(QStringLiteral("Error model"), mode_);
  frame_->addSettings(settings);

  frame_->addExport(QStringLiteral("Samples CSV\u2026"), QStringLiteral("Export samples"),
                    QStringLiteral("accuracy.csv"), QStringLiteral("CSV (*.csv)"),
                    [this](const QString& p) { return vm_.exportSamplesCsv(p); });
  frame_->addExport(QStringLiteral("Maps CSV\u2026"), QStringLiteral("Export maps"),
                    QStringLiteral("accuracy-maps.csv"), QStringLiteral("CSV (*.csv)"),
                    [this](const QString& p) { return vm_.exportMapsCsv(p); });
  frame_->addExport(QStringLiteral("Views PNG\u2026"), QStringLiteral("Export views"),
                    QStringLiteral("accuracy.png"), QStringLiteral("PNG (*.png)"),
                    [this](const QString& p) { return exportPng(p); });
  summary_ = frame_->addSummary();
}

bool AccuracyPanel::startRun() {
  core::AccuracySettings& s = vm_.settings();
  s.samples = std::uint64_t(samples_->value());
  s.seed = std::uint64_t(seed_->value());
  s.threads = unsigned(threads_->value());
  s.cond_max = cond_->value();
  vm_.setEncoderArcsec(arcsec_->value());
  s.mode = mode_->currentIndex() == 1 ? core::ErrorMode::Corners : core::ErrorMode::Uniform;
  return vm_.run(session_.model());
}

void AccuracyPanel::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  if (!auto_started_ && !vm_.result() && !vm_.busy()) {
    auto_started_ = true;
    startRun();
  }
}

void AccuracyPanel::refresh() {
  for (int k = 0; k < 3; ++k)
    maps_[std::size_t(k)]->setImage(vm_.errorMap(k));
  histogram_->setPlot(vm_.histogram());
  orientation_->setPlot(vm_.orientationHistogram());
  summary_->setText(vm_.summaryText());
  const std::vector<Table1Row> rows = vm_.table1();
  table_->clearSpans();
  for (int r = 0; r < int(rows.size()); ++r) {
    const Table1Row& row = rows[std::size_t(r)];
    table_->setItem(r, 0, cell(row.quantity));
    const bool span = row.paper.size() == 1;
    for (int c = 0; c < 3; ++c) {
      table_->setItem(r, 1 + c, cell(c < row.paper.size() ? row.paper[c] : QString(), true));
      const bool have = std::size_t(c) < row.ours.size();
      const int decimals = r == 6 ? 0 : 3;
      table_->setItem(
          r, 4 + c,
          cell(have ? QString::number(row.ours[std::size_t(c)], 'f', decimals)
                    : (row.ours.empty() && c == 0 ? QStringLiteral("\u2014") : QString())));
    }
    if (span) {
      table_->setSpan(r, 1, 1, 3);
      table_->setSpan(r, 4, 1, 3);
    }
  }
  table_->resizeRowsToContents();
}

QString AccuracyPanel::exportPng(const QString& path) {
  return frame_->saveViewsPng(path);
}

}  // namespace hapticon::ui
