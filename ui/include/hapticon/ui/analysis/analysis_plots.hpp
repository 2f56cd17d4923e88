// SPDX-License-Identifier: MIT
#pragma once
// Painted plots of the analysis tabs: a colour map on a grid with equal axis scales, outlines and
// a colour-bar legend (GridMapView), and a histogram of several series drawn as step lines with a
// legend (HistogramView). They draw the plain data of analysis_plot_data.hpp and hold no logic.
//
// Threads: GUI thread only.

#include <QColor>
#include <QWidget>
#include <vector>

#include "hapticon/ui/analysis/analysis_plot_data.hpp"

namespace hapticon::ui {

// Perceptually ordered colour ramp (viridis-like) for t in [0, 1].
QColor colourRamp(double t);
// "Nice" tick step (1, 2 or 5 times a power of ten) for about `ticks` ticks over `span`.
double niceStep(double span, int ticks);

class GridMapView : public QWidget {
  Q_OBJECT

 public:
  explicit GridMapView(QWidget* parent = nullptr);
  void setTitle(const QString& title);
  void setImage(GridImage image);
  void setOutlines(std::vector<Polyline> outlines);
  // Message drawn in the middle when there is no image (e.g. "no result yet").
  void setEmptyText(const QString& text);
  const GridImage& image() const { return image_; }
  QSize minimumSizeHint() const override { return {260, 220}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  QString title_;
  QString empty_text_;
  GridImage image_;
  std::vector<Polyline> outlines_;
};

class HistogramView : public QWidget {
  Q_OBJECT

 public:
  explicit HistogramView(QWidget* parent = nullptr);
  void setPlot(HistogramPlot plot);
  void setEmptyText(const QString& text);
  const HistogramPlot& plot() const { return plot_; }
  QSize minimumSizeHint() const override { return {260, 180}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  HistogramPlot plot_;
  QString empty_text_;
};

}  // namespace hapticon::ui
