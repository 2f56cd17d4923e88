// SPDX-License-Identifier: MIT
#include "hapticon/ui/analysis/analysis_panel_frame.hpp"

#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QMessageBox>
#include <QPixmap>
#include <QPushButton>
#include <QScrollArea>
#include <QSpinBox>
#include <QVBoxLayout>
#include <limits>

#include "hapticon/ui/analysis/analysis_run_bar.hpp"

namespace hapticon::ui {

AnalysisPanelFrame::AnalysisPanelFrame(AnalysisRunner& runner, QWidget* parent) : QWidget(parent) {
  auto* layout = new QHBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  auto* scroll = new QScrollArea(this);
  column_ = new QWidget;
  column_->setMaximumWidth(kColumnWidth);
  column_layout_ = new QVBoxLayout(column_);
  run_bar_ = new AnalysisRunBar(runner, column_);
  column_layout_->addWidget(run_bar_);
  exports_ = new QGroupBox(QStringLiteral("Export"), column_);
  export_grid_ = new QGridLayout(exports_);
  column_layout_->addWidget(exports_);
  column_layout_->addStretch(1);
  scroll->setWidget(column_);
  scroll->setWidgetResizable(true);
  scroll->setFixedWidth(kColumnWidth + 20);
  scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  layout->addWidget(scroll);

  views_area_ = new QWidget(this);
  layout->addWidget(views_area_, 1);
}

void AnalysisPanelFrame::addSettings(QWidget* widget) {
  widget->setParent(column_);
  column_layout_->insertWidget(settings_count_++, widget);
}

void AnalysisPanelFrame::addControl(QWidget* widget) {
  widget->setParent(column_);
  column_layout_->insertWidget(column_layout_->indexOf(exports_), widget);
}

QPushButton* AnalysisPanelFrame::addExport(const QString& label, const QString& dialog_title,
                                           const QString& suggested_name, const QString& filter,
                                           std::function<QString(const QString& path)> writer) {
  auto* button = new QPushButton(label, exports_);
  export_grid_->addWidget(button, export_count_ / 2, export_count_ % 2);
  ++export_count_;
  connect(button, &QPushButton::clicked, this,
          [this, dialog_title, suggested_name, filter, writer = std::move(writer)] {
            const QString path =
                QFileDialog::getSaveFileName(this, dialog_title, suggested_name, filter);
            if (path.isEmpty()) return;
            const QString error = writer(path);
            if (!error.isEmpty()) {
              QMessageBox::warning(this, QStringLiteral("Export failed"), error);
            }
          });
  return button;
}

QLabel* AnalysisPanelFrame::addSummary() {
  if (summary_ != nullptr) return summary_;
  summary_ = new QLabel(column_);
  summary_->setWordWrap(true);
  summary_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  column_layout_->insertWidget(column_layout_->indexOf(exports_) + 1, summary_);
  return summary_;
}

AnalysisPanelFrame::RunFields AnalysisPanelFrame::addRunFields(
    QFormLayout* form, const QString& samples_label, int samples_min, int samples_step,
    std::uint64_t samples, std::uint64_t seed, unsigned threads) {
  QWidget* parent = form->parentWidget();
  RunFields f;
  f.samples = new QSpinBox(parent);
  f.samples->setRange(samples_min, std::numeric_limits<int>::max());
  f.samples->setSingleStep(samples_step);
  f.samples->setGroupSeparatorShown(true);
  f.samples->setValue(int(samples));
  f.seed = new QSpinBox(parent);
  f.seed->setRange(0, std::numeric_limits<int>::max());
  f.seed->setValue(int(seed));
  f.threads = new QSpinBox(parent);
  f.threads->setRange(0, 256);
  f.threads->setSpecialValueText(QStringLiteral("all cores"));
  f.threads->setValue(int(threads));
  form->addRow(samples_label, f.samples);
  form->addRow(QStringLiteral("Seed"), f.seed);
  form->addRow(QStringLiteral("Threads"), f.threads);
  return f;
}

QDoubleSpinBox* AnalysisPanelFrame::addCondField(QFormLayout* form, double cond_max) {
  auto* cond = new QDoubleSpinBox(form->parentWidget());
  cond->setRange(1.01, 1e6);
  cond->setDecimals(2);
  cond->setValue(cond_max);
  form->addRow(QStringLiteral("Max cond(J_d)"), cond);
  return cond;
}

QString AnalysisPanelFrame::saveViewsPng(const QString& path,
                                         const std::function<void(QPixmap&)>& compose) const {
  QPixmap pixmap = views_area_->grab();
  if (pixmap.isNull()) return QStringLiteral("could not render the views");
  if (compose) compose(pixmap);
  if (!pixmap.save(path, "PNG")) return QStringLiteral("cannot write '%1'").arg(path);
  return {};
}

}  // namespace hapticon::ui
