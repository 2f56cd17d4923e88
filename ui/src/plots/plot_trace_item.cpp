// SPDX-License-Identifier: MIT
#include "hapticon/ui/plots/plot_trace_item.hpp"

#include <QPainter>

namespace hapticon::ui {

PlotTraceItem::PlotTraceItem(QGraphicsItem* parent) : QGraphicsItem(parent) {
  setAcceptedMouseButtons(Qt::NoButton);
  setAcceptHoverEvents(false);
}

void PlotTraceItem::setArea(const QRectF& area) {
  if (area == area_) return;
  prepareGeometryChange();
  area_ = area;
}

void PlotTraceItem::setTraces(const std::vector<std::pair<QPen, bool>>& pens) {
  traces_.clear();
  traces_.resize(pens.size());
  for (std::size_t i = 0; i < pens.size(); ++i) {
    traces_[i].pen = pens[i].first;
    traces_[i].pen.setCosmetic(true);
    traces_[i].pen.setWidth(1);
    traces_[i].wide = pens[i].second;
  }
  update();
}

void PlotTraceItem::paint(QPainter* painter, const QStyleOptionGraphicsItem*, QWidget*) {
  ++paints_;
  painter->save();
  painter->setRenderHint(QPainter::Antialiasing, false);
  painter->setClipRect(area_, Qt::IntersectClip);
  for (const Trace& t : traces_) {
    if (t.points.size() < 2) continue;
    painter->setPen(t.pen);
    if (t.wide) {
      for (const qreal dy : {-2.0, -1.0, 1.0, 2.0}) {
        painter->translate(0.0, dy);
        painter->drawPolyline(t.points.constData(), int(t.points.size()));
        painter->translate(0.0, -dy);
      }
    }
    painter->drawPolyline(t.points.constData(), int(t.points.size()));
  }
  painter->restore();
}

}  // namespace hapticon::ui
