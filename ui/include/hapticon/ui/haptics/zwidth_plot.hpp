// SPDX-License-Identifier: MIT
#pragma once
// ZWidthPlot: the K-B plane of the Haptics tab (docs/haptics.md, "The Haptics tab"), log-log,
// drawn with QPainter: virtual damping B [N·s/m] across, wall stiffness K [N/m] up. Each curve
// of a ZWidthPlotData (measured boundaries solid, one colour per velocity source; the 1-DoF
// theory dashed; the scene's default dotted), the scene's enabled elements as labelled points
// (filled green inside the limit, a red ring with a cross outside), and a legend under the axes. A
// value at or below an axis's lower end (B = 0, K = 0) is drawn on that axis.
//
// Threads: GUI thread only.

#include <QPen>
#include <QPointF>
#include <QWidget>
#include <vector>

#include "hapticon/ui/haptics/zwidth_view_model.hpp"

namespace hapticon::ui {

class ZWidthPlot : public QWidget {
  Q_OBJECT

 public:
  explicit ZWidthPlot(QWidget* parent = nullptr);

  void setData(ZWidthPlotData data);
  const ZWidthPlotData& data() const { return data_; }
  // The axes' ranges, powers of ten enclosing the data [N·s/m], [N/m].
  double dampingMin() const { return b_lo_; }
  double dampingMax() const { return b_hi_; }
  double stiffnessMin() const { return k_lo_; }
  double stiffnessMax() const { return k_hi_; }

  QSize sizeHint() const override { return {520, 340}; }
  QSize minimumSizeHint() const override { return {360, 230}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  void fitAxes();
  QPointF toPixel(double damping, double stiffness) const;
  void drawAxes(class QPainter& p) const;
  void drawCurves(QPainter& p) const;
  void drawElements(QPainter& p) const;
  void drawLegend(QPainter& p) const;
  struct LegendEntry {
    QPen pen;
    int marker = 0;  // 0 a line, 1 an element within the limit, 2 beyond it
    QString text;
  };
  std::vector<LegendEntry> legend() const;
  double legendHeight(double avail) const;
  double layoutLegend(double avail, std::vector<QPointF>* at) const;

  ZWidthPlotData data_;
  double b_lo_ = 0.1, b_hi_ = 100.0, k_lo_ = 10.0, k_hi_ = 1e5;
  QRectF area_;
};

// The colour of the i-th measured curve (the legend and the tests share it).
QColor zwidthCurveColour(int index);

}  // namespace hapticon::ui
