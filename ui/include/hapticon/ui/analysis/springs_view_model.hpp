// SPDX-License-Identifier: MIT
#pragma once
// SpringsViewModel: the logic of the "Springs" tab. Holds the spring fit's settings
// (core::SpringSettings, SI; the set position is entered in degrees), runs core::runSprings off
// the GUI thread through an AnalysisRunner, and derives what the tab shows: the residual gravity
// torque per joint with and without springs (histograms and max / RMS), the fitted stiffness and
// rest angles, the motor torque saved, and the device description with the fitted springs written
// into a copy of the loaded one. No widgets.
//
// Threads: GUI thread only (the analysis runs on the runner's worker thread on copies).

#include <QObject>
#include <QString>
#include <optional>

#include "hapticon/core/analysis/analysis.hpp"
#include "hapticon/ui/analysis/analysis_plot_data.hpp"
#include "hapticon/ui/analysis/analysis_runner.hpp"

namespace hapticon::ui {

class SpringsViewModel : public QObject {
  Q_OBJECT

 public:
  explicit SpringsViewModel(QObject* parent = nullptr);

  // Settings of the next run (SI). Defaults: set position home, 50 000 samples, seed 1.
  core::SpringSettings& settings() { return settings_; }
  const core::SpringSettings& settings() const { return settings_; }
  void setSetPositionDegrees(int joint, double degrees);  // joint 0..2
  double setPositionDegrees(int joint) const;

  bool run(const core::DeviceModel& model);
  void cancel() { runner_.cancel(); }
  bool busy() const { return runner_.busy(); }
  double progress() const { return runner_.progress(); }
  AnalysisRunner& runner() { return runner_; }
  const std::optional<core::SpringResult>& result() const { return result_; }

  // |G_j| without springs and |G_j - tau_s,j| with them over the kept samples, joint j in 0..2
  // [N·m], on one common bin range.
  HistogramPlot residualHistogram(int joint) const;
  // Rows of the fitted-values table: joint, k [N·m/rad], rest angle [deg], G(q*) [N·m],
  // max and RMS without / with [N·m], RMS saved [%]. Empty without a result.
  struct JointRow {
    double stiffness = 0.0;       // [N·m/rad]
    double rest_angle_deg = 0.0;  // [deg]
    double preload = 0.0;         // spring torque at the set position [N·m]
    double max_without = 0.0, max_with = 0.0, rms_without = 0.0, rms_with = 0.0;  // [N·m]
    double mean_saved = 0.0;  // mean |motor torque| saved [N·m]
    bool at_bound = false;
  };
  std::vector<JointRow> jointRows() const;
  QString summaryText() const;

  // The loaded model with the fitted springs, enabled. Requires a result.
  core::DeviceModel sprungModel(const core::DeviceModel& base) const;
  // Writes sprungModel(base) as a description (core::deviceModelToJson) to `path`. Refuses the
  // shipped reference description. Returns an empty string or what went wrong.
  QString writeSprungDescription(const core::DeviceModel& base, const QString& path) const;
  // "<dir of source>/<stem>-springs.json" (numbered -springs-2 … when taken); for a model
  // without a source file, in `fallback_dir`.
  static QString defaultSprungPath(const core::DeviceModel& base, const QString& fallback_dir);
  // True when `path` is the shipped reference description (core::referenceDevicePath()).
  static bool isShippedReference(const QString& path);

  QString exportCsv(const QString& path) const;
  static constexpr const char* kCsvHeader =
      "q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,px_mm,py_mm,pz_mm,g1_nm,g2_nm,g3_nm,r1_nm,r2_nm,"
      "r3_nm";

 signals:
  void resultChanged();

 private:
  core::SpringSettings settings_;
  std::optional<core::SpringResult> result_;
  AnalysisRunner runner_;
};

}  // namespace hapticon::ui
