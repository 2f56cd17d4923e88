// SPDX-License-Identifier: MIT
#pragma once
// AccuracyViewModel: the logic of the "Accuracy" tab. Holds the accuracy Monte Carlo's settings
// (core::AccuracySettings, SI), runs core::runAccuracy off the GUI thread through an
// AnalysisRunner, and derives what the tab shows: the error maps in the three planes (figure 4),
// the error histograms per axis and of the norm (figure 5), and the paper's Table 1 with our
// figures beside it. CSV export of the kept samples and of the maps. No widgets.
//
// Threads: GUI thread only (the analysis runs on the runner's worker thread on copies).

#include <QObject>
#include <QString>
#include <QStringList>
#include <optional>
#include <vector>

#include "hapticon/core/analysis/analysis.hpp"
#include "hapticon/ui/analysis/analysis_plot_data.hpp"
#include "hapticon/ui/analysis/analysis_runner.hpp"

namespace hapticon::ui {

// One row of the Table 1 view: the quantity, the paper's figure as printed, ours (X, Y, Z or a
// single value spanning the columns).
struct Table1Row {
  QString quantity;          // e.g. "Max. value of abs. err., mm"
  QStringList paper;         // 3 entries (X, Y, Z) or 1 (spans the columns)
  std::vector<double> ours;  // same count as `paper`; empty without a result
};

class AccuracyViewModel : public QObject {
  Q_OBJECT

 public:
  explicit AccuracyViewModel(QObject* parent = nullptr);

  // Settings of the next run (SI). Defaults: 20 000 poses, seed 1, ±150″ uniform.
  core::AccuracySettings& settings() { return settings_; }
  const core::AccuracySettings& settings() const { return settings_; }
  void setEncoderArcsec(double arcsec);  // sets settings().encoder_error
  double encoderArcsec() const;

  bool run(const core::DeviceModel& model);
  void cancel() { runner_.cancel(); }
  bool busy() const { return runner_.busy(); }
  double progress() const { return runner_.progress(); }
  AnalysisRunner& runner() { return runner_; }
  const std::optional<core::AccuracyResult>& result() const { return result_; }

  // Mean error-norm map of the platform in plane k (0 = x-y, 1 = x-z, 2 = y-z) [mm]. The colour
  // range is shared by the three planes so that one legend reads all of them.
  GridImage errorMap(int k) const;
  // Histograms of the platform's |e_x|, |e_y|, |e_z| and |e| [mm] (figure 5).
  HistogramPlot histogram() const;
  // Orientation error histogram [arcsec].
  HistogramPlot orientationHistogram() const;
  // The paper's Table 1 beside ours (platform position errors, orientation).
  std::vector<Table1Row> table1() const;
  // How the paper's table was read from the garbled text (shown under the table).
  static QString table1Note();
  QString summaryText() const;

  // Kept poses: header kSamplesHeader (q in degrees, positions and errors in mm, orientation
  // error in arcsec). Maps: header kMapsHeader, one row per non-empty cell of the platform maps.
  QString exportSamplesCsv(const QString& path) const;
  QString exportMapsCsv(const QString& path) const;
  static constexpr const char* kSamplesHeader =
      "q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,px_mm,py_mm,pz_mm,hx_mm,hy_mm,hz_mm,"
      "epx_mm,epy_mm,epz_mm,ehx_mm,ehy_mm,ehz_mm,eo_arcsec";
  static constexpr const char* kMapsHeader = "plane,u_mm,v_mm,count,mean_norm_mm,max_norm_mm";

 signals:
  void resultChanged();

 private:
  core::AccuracySettings settings_;
  std::optional<core::AccuracyResult> result_;
  AnalysisRunner runner_;
};

}  // namespace hapticon::ui
