// SPDX-License-Identifier: MIT
#include "hapticon/ui/plots/plot_trace_item.hpp"

#include <QPainter>
#include <QStyleOptionGraphicsItem>
#include <algorithm>

namespace hapticon::ui {

PlotTraceItem::PlotTraceItem(QGraphicsItem* parent) : QGraphicsItem(parent) {
  setAcceptedMouseButtons(Qt::NoButton);
  setAcceptHoverEvents(false);
  setFlag(QGraphicsItem::ItemUsesExtendedStyleOption);  // option->exposedRect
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

void PlotTraceItem::paint(QPainter* painter, const QStyleOptionGraphicsItem* option, QWidget*) {
  ++paints_;
  const QRectF exposed = option->exposedRect.intersected(area_);
  if (exposed.isEmpty()) return;
  painter->save();
  painter->setRenderHint(QPainter::Antialiasing, false);
  painter->setClipRect(exposed, Qt::IntersectClip);
  // Points run left to right: only those over the exposed part (and one beyond each side) are
  // drawn, so repainting the newest columns costs those columns.
  const auto before = [](const QPointF& p, double x) { return p.x() < x; };
  for (const Trace& t : traces_) {
    if (t.points.size() < 2) continue;
    const QPointF* begin = t.points.constData();
    const QPointF* end = begin + t.points.size();
    const QPointF* first = std::lower_bound(begin, end, exposed.left() - 1.0, before);
    const QPointF* last = std::lower_bound(first, end, exposed.right() + 1.0, before);
    if (first != begin) --first;
    if (last != end) ++last;
    const int n = int(last - first);
    if (n < 2) continue;
    painter->setPen(t.pen);
    if (t.wide) {
      for (const qreal dy : {-2.0, -1.0, 1.0, 2.0}) {
        painter->translate(0.0, dy);
        painter->drawPolyline(first, n);
        painter->translate(0.0, -dy);
      }
    }
    painter->drawPolyline(first, n);
  }
  painter->restore();
}

}  // namespace hapticon::ui
