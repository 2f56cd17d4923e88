// SPDX-License-Identifier: MIT
#pragma once
// EnergyStrip: the Haptics tab's live strip (docs/haptics.md, "The Haptics tab"): over the last
// few seconds, the passivity observer's energy [mJ] (what flowed from the handle into the
// rendering: >= 0 passive, below 0 the rendering generated energy) and the passivity
// controller's dissipated power [mW], two panels on one time axis (seconds before now), with
// the newest values in their titles. Drawn with QPainter; the data is set by the panel.
//
// Threads: GUI thread only.

#include <QWidget>
#include <vector>

namespace hapticon::ui {

struct EnergyStripData {
  std::vector<double> t;          // [s], increasing; 0 is "now" (the newest sample)
  std::vector<double> energy_mj;  // [mJ], NaN where not observed
  std::vector<double> power_mw;   // [mW]
  double window_s = 5.0;          // the time axis spans [-window_s, 0]
};

class EnergyStrip : public QWidget {
  Q_OBJECT

 public:
  explicit EnergyStrip(QWidget* parent = nullptr);

  void setData(EnergyStripData data);
  const EnergyStripData& data() const { return data_; }
  // The newest finite values (NaN when none).
  double latestEnergy() const;
  double latestPower() const;

  QSize sizeHint() const override { return {480, 170}; }
  QSize minimumSizeHint() const override { return {320, 140}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  void drawPanel(class QPainter& p, const QRectF& r, const std::vector<double>& v,
                 const QString& title, const QString& unit, const QColor& colour) const;

  EnergyStripData data_;
};

}  // namespace hapticon::ui
