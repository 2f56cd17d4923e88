// SPDX-License-Identifier: MIT
#pragma once
// MechanismView: a QPainter drawing of the delta, wrist and handle in one orthogonal projection
// of the base frame, with grid, axes, scale bar and legend. It draws a MechanismPose computed by
// the view model; it computes nothing physical itself. When the pose is out of reach it draws
// only what is still valid (base, shoulders, upper arms) and a red overlay saying why.
//
// Threads: GUI thread only.

#include <QPointF>
#include <QString>
#include <QWidget>

#include "hapticon/ui/model/model_view_model.hpp"

namespace hapticon::ui {

// Which plane of the base frame is drawn, and how it maps onto the screen.
enum class Projection {
  Front,  // looking along -z onto the x-y plane: x up (against gravity), -y to the right
  Side,   // looking along -y onto the z-x plane: x up, z to the right (toward the operator)
};

class MechanismView : public QWidget {
  Q_OBJECT

 public:
  explicit MechanismView(Projection projection, QWidget* parent = nullptr);

  Projection projection() const { return projection_; }
  // Pose to draw; the view keeps a copy. Triggers a repaint.
  void setPose(const MechanismPose& pose);
  // Region of the base frame [m] the view always shows (fixes the scale).
  void setSceneBounds(const SceneBounds& bounds);
  const MechanismPose& pose() const { return pose_; }
  // True while the pose is out of reach or singular (the red overlay is shown).
  bool showsOverlay() const { return pose_.status != core::KinStatus::Ok; }
  // The overlay text ("configuration out of reach: <reason>"), else empty.
  QString overlayText() const;
  // Drawing scale [pixels per metre] at the current size.
  double pixelsPerMetre() const;

  QSize minimumSizeHint() const override { return {260, 260}; }
  QSize sizeHint() const override { return {560, 640}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  // Screen coordinates of the projection of a base-frame point [m].
  QPointF toScreen(const core::Vec3& p) const;
  double horizontal(const core::Vec3& p) const;  // screen-right coordinate of the projection [m]

  Projection projection_;
  MechanismPose pose_;
  SceneBounds bounds_;
};

}  // namespace hapticon::ui
