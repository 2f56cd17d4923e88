// SPDX-License-Identifier: MIT
#pragma once
// WorkspaceViewModel: the logic of the "Workspace" tab. Holds the workspace Monte Carlo's
// settings (core::WorkspaceSettings, SI), runs core::runWorkspace off the GUI thread through an
// AnalysisRunner, keeps the result, and derives what the tab draws: the three 2D projections
// (x-y, y-z, z-x) coloured by a chosen quantity, the required workspace's outline in each, the
// coverage text, and the CSV export of the kept samples. No widgets; tested without a screen.
//
// Threads: GUI thread only (the analysis itself runs on the runner's worker thread on a copy of
// the model and settings).

#include <QObject>
#include <QString>
#include <array>
#include <optional>
#include <vector>

#include "hapticon/core/analysis/analysis.hpp"
#include "hapticon/ui/analysis/analysis_plot_data.hpp"
#include "hapticon/ui/analysis/analysis_runner.hpp"

namespace hapticon::ui {

enum class Plane { XY, YZ, ZX };  // projection planes: (u, v) = (x, y), (y, z), (z, x)
enum class CloudPoint { Platform, Handle };
enum class ColourQuantity {
  Condition,    // cond(J_d) of the samples, mean per cell
  Orientation,  // reachable wrist rotation: smallest of the q4..q6 ranges [deg], mean per cell
                // (handle positions only: the orientation map is over the handle position)
};

// True when the 3D view can be created: the platform is not "offscreen"/"minimal", and a test
// OpenGL context on an offscreen surface is created, valid, and at least OpenGL (ES) 2.1. Needs a
// QGuiApplication. Computed once per process.
bool openGlAvailable();
inline constexpr const char* kNo3dNotice =
    "3D view not available (no OpenGL): showing 2D projections";

class WorkspaceViewModel : public QObject {
  Q_OBJECT

 public:
  explicit WorkspaceViewModel(QObject* parent = nullptr);

  // Settings of the next run (SI units, as core takes them). Defaults: a quick run of 200 000
  // joint-space samples, seed 1.
  core::WorkspaceSettings& settings() { return settings_; }
  const core::WorkspaceSettings& settings() const { return settings_; }

  // Starts runWorkspace on a copy of `model` and the settings. False while busy.
  bool run(const core::DeviceModel& model);
  void cancel() { runner_.cancel(); }
  bool busy() const { return runner_.busy(); }
  double progress() const { return runner_.progress(); }
  AnalysisRunner& runner() { return runner_; }
  // The last completed (possibly cancelled) run, if any.
  const std::optional<core::WorkspaceResult>& result() const { return result_; }
  void clear();

  // Projection of the kept samples (or, for Orientation, of the orientation cells) onto `plane`,
  // in mm, coloured by `quantity`. Empty without a result.
  GridImage projection(Plane plane, CloudPoint point, ColourQuantity quantity) const;
  // Outline of the required workspace in `plane` [mm], at the apex placement found for `point`.
  std::vector<Polyline> requiredOutline(Plane plane, CloudPoint point) const;
  // "Required workspace: ... Covered by the platform: 32.9 ± 0.2 %" for `point` (the
  // hit-or-miss estimate and its standard error).
  QString coverageText(CloudPoint point) const;
  // "Volume 8.12 ± 0.02 L (hit-or-miss, N points; first half ...: converged)" for `point`.
  QString volumeText(CloudPoint point) const;
  // One-paragraph summary: samples, valid, bbox, volume, time, throughput.
  QString summaryText(CloudPoint point) const;

  // Writes the kept samples as CSV: header kCsvHeader, one row per kept sample (q in degrees,
  // positions in mm). Returns an empty string or what went wrong.
  QString exportCsv(const QString& path) const;
  static constexpr const char* kCsvHeader =
      "q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,px_mm,py_mm,pz_mm,hx_mm,hy_mm,hz_mm,cond";

  // Points for the 3D view [mm]: at most `max_points`, evenly strided over the kept samples.
  std::vector<std::array<float, 3>> cloudPoints(CloudPoint point, std::size_t max_points) const;

  // The same points split into `bins` equal-width classes of `quantity` over [lo, hi] (the
  // smallest and largest value among them), for a 3D view with one colour per class: Condition
  // takes each sample's cond(J_d); Orientation the wrist range [deg] of the orientation cell
  // holding the sample's handle point (handle points only, as in the projections). Class k holds
  // values in [lo + k w, lo + (k + 1) w), the last class includes hi.
  struct CloudClasses {
    QString value_title;  // e.g. "cond(J_d)"
    double lo = 0.0, hi = 0.0;
    std::vector<std::vector<std::array<float, 3>>> points;  // per class [mm]
    std::size_t total() const {
      std::size_t n = 0;
      for (const auto& c : points)
        n += c.size();
      return n;
    }
  };
  CloudClasses cloudClasses(CloudPoint point, ColourQuantity quantity, std::size_t max_points,
                            int bins) const;

 signals:
  void resultChanged();

 private:
  core::WorkspaceSettings settings_;
  std::optional<core::WorkspaceResult> result_;
  AnalysisRunner runner_;
};

// Axis indices (0 = x, 1 = y, 2 = z) of a plane's u and v.
std::array<int, 2> planeAxes(Plane plane);
QString planeName(Plane plane);  // "x–y", "y–z", "z–x"

}  // namespace hapticon::ui
