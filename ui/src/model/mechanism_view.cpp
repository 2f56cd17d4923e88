// SPDX-License-Identifier: MIT
#include "hapticon/ui/model/mechanism_view.hpp"

#include <QFontMetrics>
#include <QLineF>
#include <QPainter>
#include <QPainterPath>
#include <QPolygonF>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "hapticon/ui/shell/style.hpp"

namespace hapticon::ui {

using core::Vec3;

namespace {

constexpr double kPadding = 0.05;  // fraction of the scene added around the bounds
constexpr int kMarginLeft = 56;    // room for the vertical tick labels [px]
constexpr int kMarginRight = 14;
constexpr int kMarginBottom = 44;  // tick labels and the horizontal axis title [px]
constexpr int kLegendSpacing = 14;

const std::array<QColor, 3> kAxisColors{QColor(0xd3, 0x2f, 0x2f), QColor(0x38, 0x8e, 0x3c),
                                        QColor(0x19, 0x76, 0xd2)};

struct LegendItem {
  QString text;
  QColor color;
  enum Kind { Line, Fill, Dot, Axes } kind;
};

// A "nice" step from {1, 2, 5} x 10^k [mm] at least `min_mm` long.
double niceStepMm(double min_mm) {
  double decade = std::pow(10.0, std::floor(std::log10(std::max(min_mm, 1e-3))));
  for (;;) {
    for (double f : {1.0, 2.0, 5.0}) {
      if (f * decade >= min_mm) return f * decade;
    }
    decade *= 10.0;
  }
}

QString formatMm(double mm) {
  const long rounded = std::lround(mm);
  if (rounded == 0) return QStringLiteral("0");
  return (rounded > 0 ? QStringLiteral("+") : QStringLiteral("\u2212")) +
         QString::number(std::labs(rounded));
}

}  // namespace

MechanismView::MechanismView(Projection projection, QWidget* parent)
    : QWidget(parent), projection_(projection) {
  setAttribute(Qt::WA_OpaquePaintEvent);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
  bounds_.extend(Vec3(-0.2, -0.2, -0.1));
  bounds_.extend(Vec3(0.2, 0.2, 0.4));
}

void MechanismView::setPose(const MechanismPose& pose) {
  pose_ = pose;
  update();
}

void MechanismView::setSceneBounds(const SceneBounds& bounds) {
  if (bounds.has_points) bounds_ = bounds;
  update();
}

QString MechanismView::overlayText() const {
  if (!showsOverlay()) return {};
  const QString prefix = pose_.status == core::KinStatus::Singular
                             ? QStringLiteral("singular configuration: ")
                             : QStringLiteral("configuration out of reach: ");
  return prefix + QString::fromStdString(pose_.reason);
}

double MechanismView::horizontal(const Vec3& p) const {
  return projection_ == Projection::Front ? -p.y() : p.z();
}

namespace {

struct Frame {
  QRectF plot;      // drawing area [px]
  double scale;     // [px/m]
  double h_centre;  // scene centre, horizontal [m]
  double v_centre;  // scene centre, vertical (x) [m]
  int legend_height;
};

std::vector<LegendItem> legendItems() {
  return {{QStringLiteral("base plate"), palette::kBase, LegendItem::Fill},
          {QStringLiteral("upper arms"), palette::kUpperArm, LegendItem::Line},
          {QStringLiteral("forearms"), palette::kForearm, LegendItem::Line},
          {QStringLiteral("platform"), palette::kPlatform, LegendItem::Fill},
          {QStringLiteral("wrist links"), palette::kWrist, LegendItem::Line},
          {QStringLiteral("handle point"), palette::kHandle, LegendItem::Dot},
          {QStringLiteral("handle axes x y z"), palette::kAxis, LegendItem::Axes}};
}

// Lays the legend out in rows across `width`; returns the height used and fills positions.
int layoutLegend(const QFontMetrics& fm, int width, const std::vector<LegendItem>& items,
                 std::vector<QPoint>* positions) {
  const int swatch = 22;
  const int row_height = fm.height() + 6;
  int x = 0;
  int y = 0;
  for (const LegendItem& item : items) {
    const int w = swatch + 6 + fm.horizontalAdvance(item.text);
    if (x > 0 && x + w > width) {
      x = 0;
      y += row_height;
    }
    if (positions) positions->push_back(QPoint(x, y));
    x += w + kLegendSpacing;
  }
  return y + row_height;
}

}  // namespace

double MechanismView::pixelsPerMetre() const {
  const QFontMetrics fm(font());
  const int legend = layoutLegend(fm, width() - 16, legendItems(), nullptr) + 12;
  const QRectF plot(kMarginLeft, legend, width() - kMarginLeft - kMarginRight,
                    height() - legend - kMarginBottom);
  const double h_lo = projection_ == Projection::Front ? -bounds_.max.y() : bounds_.min.z();
  const double h_hi = projection_ == Projection::Front ? -bounds_.min.y() : bounds_.max.z();
  // The same horizontal span in both projections (the larger of the y and z extents), so a
  // front and a side view of equal size share one scale.
  const double h_span = std::max(h_hi - h_lo, std::max(bounds_.max.y() - bounds_.min.y(),
                                                       bounds_.max.z() - bounds_.min.z())) *
                        (1.0 + 2.0 * kPadding);
  const double v_span = (bounds_.max.x() - bounds_.min.x()) * (1.0 + 2.0 * kPadding);
  return std::max(
      1.0, std::min(plot.width() / std::max(h_span, 1e-3), plot.height() / std::max(v_span, 1e-3)));
}

QPointF MechanismView::toScreen(const Vec3& p) const {
  const QFontMetrics fm(font());
  const int legend = layoutLegend(fm, width() - 16, legendItems(), nullptr) + 12;
  const QRectF plot(kMarginLeft, legend, width() - kMarginLeft - kMarginRight,
                    height() - legend - kMarginBottom);
  const double h_lo = projection_ == Projection::Front ? -bounds_.max.y() : bounds_.min.z();
  const double h_hi = projection_ == Projection::Front ? -bounds_.min.y() : bounds_.max.z();
  const double scale = pixelsPerMetre();
  const double hc = 0.5 * (h_lo + h_hi);
  const double vc = 0.5 * (bounds_.min.x() + bounds_.max.x());
  return {plot.center().x() + (horizontal(p) - hc) * scale,
          plot.center().y() - (p.x() - vc) * scale};
}

void MechanismView::paintEvent(QPaintEvent* /*event*/) {
  QPainter painter(this);
  painter.setRenderHint(QPainter::Antialiasing);
  painter.fillRect(rect(), palette().color(QPalette::Base));

  const QFontMetrics fm(font());
  const std::vector<LegendItem> items = legendItems();
  std::vector<QPoint> legend_pos;
  const int legend_height = layoutLegend(fm, width() - 16, items, &legend_pos) + 12;
  const QRectF plot(kMarginLeft, legend_height, width() - kMarginLeft - kMarginRight,
                    height() - legend_height - kMarginBottom);
  const double scale = pixelsPerMetre();
  const QColor text = palette().color(QPalette::Text);

  // Grid and tick labels, in mm.
  const double tick_mm = niceStepMm(70.0 / scale * 1000.0);
  const QPointF origin = toScreen(Vec3::Zero());
  auto screenToH = [&](double sx) { return (sx - origin.x()) / scale; };  // [m]
  auto screenToV = [&](double sy) { return (origin.y() - sy) / scale; };  // [m]
  painter.save();
  painter.setClipRect(plot);
  const double h_first = std::ceil(screenToH(plot.left()) * 1000.0 / tick_mm) * tick_mm;
  const double v_first = std::ceil(screenToV(plot.bottom()) * 1000.0 / tick_mm) * tick_mm;
  for (int pass = 0; pass < 2; ++pass) {  // minor grid first, then major lines
    const double step = pass == 0 ? tick_mm / 2.0 : tick_mm;
    painter.setPen(QPen(pass == 0 ? palette::kGrid.lighter(104) : palette::kGrid, 1.0));
    for (double h = h_first - tick_mm; origin.x() + h / 1000.0 * scale <= plot.right(); h += step) {
      const double sx = origin.x() + h / 1000.0 * scale;
      painter.drawLine(QPointF(sx, plot.top()), QPointF(sx, plot.bottom()));
    }
    for (double v = v_first - tick_mm; origin.y() - v / 1000.0 * scale >= plot.top(); v += step) {
      const double sy = origin.y() - v / 1000.0 * scale;
      painter.drawLine(QPointF(plot.left(), sy), QPointF(plot.right(), sy));
    }
  }
  // Axis lines through the base-frame origin.
  painter.setPen(QPen(palette::kAxis, 1.0, Qt::DashLine));
  painter.drawLine(QPointF(origin.x(), plot.top()), QPointF(origin.x(), plot.bottom()));
  painter.drawLine(QPointF(plot.left(), origin.y()), QPointF(plot.right(), origin.y()));

  auto pen = [](const QColor& c, double w) {
    QPen p(c, w);
    p.setCapStyle(Qt::RoundCap);
    p.setJoinStyle(Qt::RoundJoin);
    return p;
  };
  auto joint = [&](const Vec3& at, const QColor& border, double radius) {
    painter.setPen(pen(border, 1.6));
    painter.setBrush(Qt::white);
    painter.drawEllipse(toScreen(at), radius, radius);
  };

  // Base plate: the circle through the shoulders, in the z = 0 plane.
  {
    QPolygonF circle;
    const double radius = pose_.shoulder[0].norm();
    for (int k = 0; k <= 96; ++k) {
      const double a = 2.0 * core::kPi * k / 96.0;
      circle << toScreen(Vec3(radius * std::cos(a), radius * std::sin(a), 0.0));
    }
    QColor fill = palette::kBase;
    fill.setAlpha(70);
    painter.setBrush(fill);
    painter.setPen(pen(palette::kBase, projection_ == Projection::Side ? 6.0 : 2.0));
    painter.drawPolygon(circle);
  }
  // Upper arms A_i -> E_i and the shoulders.
  if (pose_.elbows_valid) {
    painter.setPen(pen(palette::kUpperArm, 6.0));
    for (int i = 0; i < 3; ++i) {
      painter.drawLine(toScreen(pose_.shoulder[i]), toScreen(pose_.elbow[i]));
    }
  }
  painter.setPen(pen(palette::kAxis, 1.5));
  painter.setBrush(palette::kAxis);
  for (int i = 0; i < 3; ++i) {
    const QPointF a = toScreen(pose_.shoulder[i]);
    painter.drawRect(QRectF(a.x() - 4.5, a.y() - 4.5, 9.0, 9.0));
  }
  if (pose_.delta_valid) {
    painter.setPen(pen(palette::kForearm, 3.5));
    for (int i = 0; i < 3; ++i) {
      painter.drawLine(toScreen(pose_.elbow[i]), toScreen(pose_.attach[i]));
    }
    QPolygonF platform;
    for (const Vec3& c : pose_.attach)
      platform << toScreen(c);
    QColor fill = palette::kPlatform;
    fill.setAlpha(90);
    painter.setBrush(fill);
    painter.setPen(pen(palette::kPlatform, 2.5));
    painter.drawPolygon(platform);
  }
  if (pose_.elbows_valid) {
    for (const Vec3& e : pose_.elbow)
      joint(e, palette::kUpperArm, 4.0);
  }
  if (pose_.delta_valid) {
    QPolygonF wrist;
    wrist << toScreen(pose_.platform) << toScreen(pose_.joint5) << toScreen(pose_.joint6)
          << toScreen(pose_.handle);
    painter.setPen(pen(palette::kWrist, 4.5));
    painter.setBrush(Qt::NoBrush);
    painter.drawPolyline(wrist);
    joint(pose_.platform, palette::kPlatform, 4.5);
    joint(pose_.joint5, palette::kWrist, 4.5);
    joint(pose_.joint6, palette::kWrist, 4.5);
    // Handle axes (x, y, z of the handle frame), 40 mm long.
    for (int k = 2; k >= 0; --k) {
      const Vec3 tip = pose_.handle + 0.04 * pose_.handle_rotation.col(k);
      painter.setPen(pen(kAxisColors[k], 2.0));
      painter.drawLine(toScreen(pose_.handle), toScreen(tip));
    }
    painter.setPen(pen(palette::kHandle.darker(140), 1.5));
    painter.setBrush(palette::kHandle);
    painter.drawEllipse(toScreen(pose_.handle), 6.0, 6.0);
  }
  // Arm numbers beside the shoulders; shoulders that project onto one point share a label.
  painter.setPen(text);
  {
    std::array<bool, 3> done{};
    for (int i = 0; i < 3; ++i) {
      if (done[i]) continue;
      const QPointF a = toScreen(pose_.shoulder[i]);
      QString label = QStringLiteral("A%1").arg(i + 1);
      for (int j = i + 1; j < 3; ++j) {
        if (QLineF(a, toScreen(pose_.shoulder[j])).length() < 4.0) {
          label += QStringLiteral(", A%1").arg(j + 1);
          done[j] = true;
        }
      }
      painter.drawText(QRectF(a.x() + 8, a.y() + 2, fm.horizontalAdvance(label) + 4, fm.height()),
                       Qt::AlignLeft, label);
    }
  }

  // Scale bar, bottom left inside the plot.
  {
    const double bar_mm = niceStepMm(90.0 / scale * 1000.0);
    const double bar_px = bar_mm / 1000.0 * scale;
    const QPointF start(plot.left() + 14, plot.bottom() - 14);
    const QPointF end(start.x() + bar_px, start.y());
    const QString label = QStringLiteral("%1 mm").arg(bar_mm, 0, 'f', 0);
    QRectF box(start.x() - 6, start.y() - fm.height() - 10, bar_px + 12, fm.height() + 18);
    box.setWidth(std::max(box.width(), fm.horizontalAdvance(label) + 12.0));
    painter.setPen(Qt::NoPen);
    painter.setBrush(QColor(255, 255, 255, 220));
    painter.drawRect(box);
    painter.setPen(pen(text, 2.0));
    painter.drawLine(start, end);
    painter.drawLine(start + QPointF(0, -5), start + QPointF(0, 5));
    painter.drawLine(end + QPointF(0, -5), end + QPointF(0, 5));
    painter.drawText(QRectF(start.x(), start.y() - fm.height() - 6, box.width(), fm.height()),
                     Qt::AlignLeft | Qt::AlignVCenter, label);
  }
  // Gravity arrow, top right inside the plot: g points along -x, i.e. down the screen.
  {
    const QPointF top(plot.right() - 24, plot.top() + 14);
    const QPointF tip(top.x(), top.y() + 44);
    painter.setPen(pen(palette::kAxis, 2.0));
    painter.drawLine(top, tip);
    QPolygonF head;
    head << tip << tip + QPointF(-5, -9) << tip + QPointF(5, -9);
    painter.setBrush(palette::kAxis);
    painter.drawPolygon(head);
    painter.setPen(text);
    painter.drawText(QRectF(top.x() - 60, tip.y() + 2, 72, fm.height()), Qt::AlignRight,
                     QStringLiteral("g = \u2212x"));
  }
  painter.restore();

  // Plot frame, ticks and axis titles.
  const bool bad = showsOverlay();
  painter.setPen(QPen(bad ? palette::kError : palette::kAxis, bad ? 2.5 : 1.0));
  painter.setBrush(Qt::NoBrush);
  painter.drawRect(plot);
  painter.setPen(text);
  for (double h = h_first; origin.x() + h / 1000.0 * scale <= plot.right() + 0.5; h += tick_mm) {
    const double sx = origin.x() + h / 1000.0 * scale;
    painter.drawLine(QPointF(sx, plot.bottom()), QPointF(sx, plot.bottom() + 4));
    // Front view: screen-right is -y, so the label shows the y value itself.
    const double value = projection_ == Projection::Front ? -h : h;
    painter.drawText(QRectF(sx - 40, plot.bottom() + 5, 80, fm.height()), Qt::AlignHCenter,
                     formatMm(value));
  }
  for (double v = v_first; origin.y() - v / 1000.0 * scale >= plot.top() - 0.5; v += tick_mm) {
    const double sy = origin.y() - v / 1000.0 * scale;
    painter.drawLine(QPointF(plot.left() - 4, sy), QPointF(plot.left(), sy));
    painter.drawText(QRectF(0, sy - fm.height() / 2.0, plot.left() - 7, fm.height()),
                     Qt::AlignRight | Qt::AlignVCenter, formatMm(v));
  }
  QFont bold = font();
  bold.setBold(true);
  painter.setFont(bold);
  const QString h_title =
      projection_ == Projection::Front
          ? QStringLiteral("\u2190 y [mm]   (viewed from +z, looking along \u2212z)")
          : QStringLiteral("z [mm] \u2192   (viewed from +y, looking along \u2212y)");
  // Centred under the plot but free to use the widget's width; in the regular weight when the
  // bold one does not fit (a narrow window), elided only as the last resort.
  const double half = std::min(plot.center().x(), width() - plot.center().x()) - 2.0;
  if (QFontMetrics(bold).horizontalAdvance(h_title) > 2.0 * half) painter.setFont(font());
  const QString shown = painter.fontMetrics().elidedText(h_title, Qt::ElideMiddle, int(2.0 * half));
  painter.drawText(QRectF(plot.center().x() - half, plot.bottom() + 5 + fm.height(), 2.0 * half,
                          fm.height() + 4),
                   Qt::AlignHCenter, shown);
  painter.setFont(bold);
  painter.save();
  painter.translate(12, plot.center().y());
  painter.rotate(-90);
  painter.drawText(
      QRectF(-plot.height() / 2, -fm.height() / 2.0 - 2, plot.height(), fm.height() + 4),
      Qt::AlignHCenter, QStringLiteral("x [mm] \u2192 (up)"));
  painter.restore();
  painter.setFont(font());

  // Legend.
  for (std::size_t k = 0; k < items.size(); ++k) {
    const QPointF at(8 + legend_pos[k].x(), 8 + legend_pos[k].y());
    const double cy = at.y() + fm.height() / 2.0;
    const LegendItem& item = items[k];
    if (item.kind == LegendItem::Line) {
      painter.setPen(pen(item.color, 4.0));
      painter.drawLine(QPointF(at.x() + 2, cy), QPointF(at.x() + 20, cy));
    } else if (item.kind == LegendItem::Fill) {
      QColor fill = item.color;
      fill.setAlpha(110);
      painter.setPen(pen(item.color, 1.5));
      painter.setBrush(fill);
      painter.drawRect(QRectF(at.x() + 2, cy - 5, 18, 10));
    } else if (item.kind == LegendItem::Axes) {
      for (int axis = 0; axis < 3; ++axis) {
        painter.setPen(pen(kAxisColors[axis], 2.5));
        painter.drawLine(QPointF(at.x() + 2 + 6 * axis, cy + 5),
                         QPointF(at.x() + 6 + 6 * axis, cy - 5));
      }
    } else {
      painter.setPen(pen(item.color.darker(140), 1.2));
      painter.setBrush(item.color);
      painter.drawEllipse(QPointF(at.x() + 11, cy), 5, 5);
    }
    painter.setPen(text);
    painter.drawText(QPointF(at.x() + 28, at.y() + fm.ascent()), item.text);
  }

  // Out-of-reach overlay: say so plainly; nothing invalid was drawn above.
  if (bad) {
    QFont big = font();
    big.setBold(true);
    big.setPointSizeF(big.pointSizeF() * 1.15);
    painter.setFont(big);
    const QFontMetrics bfm(big);
    // At the top of the plot, left of the gravity arrow, so the valid part stays visible.
    const double banner_width = plot.width() - 12 - 64;
    const QRectF text_area(0, 0, banner_width - 24, 1000);
    const QRect needed =
        bfm.boundingRect(text_area.toRect(), Qt::TextWordWrap | Qt::AlignCenter, overlayText());
    const QRectF banner(plot.left() + 12, plot.top() + 12, banner_width, needed.height() + 24);
    painter.setPen(QPen(palette::kError, 2.0));
    painter.setBrush(QColor(0xfd, 0xec, 0xea, 235));
    painter.drawRoundedRect(banner, 6, 6);
    painter.setPen(palette::kError.darker(115));
    painter.drawText(banner.adjusted(12, 12, -12, -12), Qt::TextWordWrap | Qt::AlignCenter,
                     overlayText());
    painter.setFont(font());
  }
}

}  // namespace hapticon::ui
