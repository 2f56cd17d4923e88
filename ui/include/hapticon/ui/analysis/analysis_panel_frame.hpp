// SPDX-License-Identifier: MIT
#pragma once
// AnalysisPanelFrame: the scaffolding the Workspace, Accuracy and Springs tabs share. On the left
// a scrolling column of fixed width holding, top to bottom: the panel's settings (addSettings),
// the Run / Cancel / progress bar (runBar), the panel's further controls (addControl), the Export
// group (addExport buttons, two per row) and an optional word-wrapped summary (addSummary); on
// the right the views area (viewsArea), which the panel fills and the PNG export grabs.
// The frame owns no analysis logic: each button's writer is the panel's.
//
// Threads: GUI thread only.

#include <QString>
#include <QWidget>
#include <cstdint>
#include <functional>

class QDoubleSpinBox;
class QGridLayout;
class QGroupBox;
class QLabel;
class QFormLayout;
class QPushButton;
class QSpinBox;
class QVBoxLayout;

namespace hapticon::ui {

class AnalysisRunBar;
class AnalysisRunner;

class AnalysisPanelFrame : public QWidget {
  Q_OBJECT

 public:
  // Width of the settings column's contents [px].
  static constexpr int kColumnWidth = 330;

  explicit AnalysisPanelFrame(AnalysisRunner& runner, QWidget* parent = nullptr);

  // Appends to the column above the run bar / below it (before the Export group).
  void addSettings(QWidget* widget);
  void addControl(QWidget* widget);
  // Adds an Export button. On click: a save dialog (title, suggested file name, filter); when a
  // path is chosen, writer(path) returns an empty string or the error, shown in a warning box.
  QPushButton* addExport(const QString& label, const QString& dialog_title,
                         const QString& suggested_name, const QString& filter,
                         std::function<QString(const QString& path)> writer);
  // Creates (once) the selectable, word-wrapped summary label at the foot of the column.
  QLabel* addSummary();

  // The rows every analysis has, appended to `form`: sample count (label `samples_label`, at
  // least `samples_min`, step `samples_step`), seed, and threads (0 shown as "all cores").
  struct RunFields {
    QSpinBox* samples = nullptr;
    QSpinBox* seed = nullptr;
    QSpinBox* threads = nullptr;
  };
  static RunFields addRunFields(QFormLayout* form, const QString& samples_label, int samples_min,
                                int samples_step, std::uint64_t samples, std::uint64_t seed,
                                unsigned threads);

  // The "Max cond(J_d)" row appended to `form`: the largest condition number of J_d kept
  // (1.01 to 1e6, two decimals), starting at `cond_max`.
  static QDoubleSpinBox* addCondField(QFormLayout* form, double cond_max);

  AnalysisRunBar* runBar() const { return run_bar_; }
  QWidget* column() const { return column_; }
  QWidget* viewsArea() const { return views_area_; }
  QLabel* summaryLabel() const { return summary_; }

  // Grabs the views area to a PNG file. `compose` may paint over the grab (e.g. an OpenGL view
  // that QWidget::grab leaves blank). Returns an empty string or the error.
  QString saveViewsPng(const QString& path,
                       const std::function<void(QPixmap&)>& compose = {}) const;

 private:
  QWidget* column_ = nullptr;
  QVBoxLayout* column_layout_ = nullptr;
  int settings_count_ = 0;
  AnalysisRunBar* run_bar_ = nullptr;
  QGroupBox* exports_ = nullptr;
  QGridLayout* export_grid_ = nullptr;
  int export_count_ = 0;
  QLabel* summary_ = nullptr;
  QWidget* views_area_ = nullptr;
};

}  // namespace hapticon::ui
