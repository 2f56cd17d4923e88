// SPDX-License-Identifier: MIT
#pragma once
// PlotTraceItem: the lines of one Live plots chart, drawn as polylines in pixel coordinates over
// the chart's plot area with 1 px cosmetic pens (QPainter::drawPolyline, no antialiasing), which
// the raster engine draws without building a stroke. A QLineSeries given new points instead
// rebuilds its path and strokes all of it again for its mouse shape (QPainterPathStroker in Qt
// Charts' LineChartItem::updateGeometry) on every replace(), which was most of the tab's cost at
// 4 kHz. The chart keeps empty QLineSeries for its legend; the owner maps the decimated points
// to pixels and calls update(), which repaints the plot area only.
//
// Threads: GUI thread only.

#include <QGraphicsItem>
#include <QPen>
#include <QPolygonF>
#include <cstdint>
#include <vector>

namespace hapticon::ui {

class PlotTraceItem : public QGraphicsItem {
 public:
  struct Trace {
    QPen pen;           // cosmetic, 1 px
    bool wide = false;  // drawn five times, one pixel apart vertically: a 5 px band that shows
                        // on both sides of the lines drawn after it (the truth under the
                        // estimates)
    QPolygonF points;   // pixel coordinates in the chart, x non-decreasing
  };

  explicit PlotTraceItem(QGraphicsItem* parent = nullptr);

  // The plot area in the chart's coordinates; lines are clipped to it.
  void setArea(const QRectF& area);
  const QRectF& area() const { return area_; }
  // Replaces the traces' pens (their points are cleared).
  void setTraces(const std::vector<std::pair<QPen, bool>>& pens);
  std::vector<Trace>& traces() { return traces_; }
  const std::vector<Trace>& traces() const { return traces_; }
  // paint() calls since construction (frames that reached the screen).
  std::uint64_t paints() const { return paints_; }

  QRectF boundingRect() const override { return area_; }
  void paint(QPainter* painter, const QStyleOptionGraphicsItem* option, QWidget* widget) override;

 private:
  QRectF area_;
  std::vector<Trace> traces_;
  std::uint64_t paints_ = 0;
};

}  // namespace hapticon::ui
