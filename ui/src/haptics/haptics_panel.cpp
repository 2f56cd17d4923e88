// SPDX-License-Identifier: MIT
#include "hapticon/ui/haptics/haptics_panel.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QScrollArea>
#include <QVBoxLayout>
#include <array>
#include <cmath>

#include "hapticon/stream/state_packet.hpp"
#include "hapticon/ui/haptics/energy_strip.hpp"
#include "hapticon/ui/haptics/haptics_controller.hpp"
#include "hapticon/ui/haptics/zwidth_box.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/shell/main_window.hpp"
#include "hapticon/ui/shell/style.hpp"

namespace hapticon::ui {

namespace {

const std::array<core::Vec3, 6> kNormals{core::Vec3(1, 0, 0), core::Vec3(-1, 0, 0),
                                         core::Vec3(0, 1, 0), core::Vec3(0, -1, 0),
                                         core::Vec3(0, 0, 1), core::Vec3(0, 0, -1)};

QDoubleSpinBox* spin(QWidget* parent, double lo, double hi, int decimals, const QString& suffix,
                     double step) {
  auto* s = new QDoubleSpinBox(parent);
  s->setRange(lo, hi);
  s->setDecimals(decimals);
  s->setSuffix(suffix);
  s->setSingleStep(step);
  s->setKeyboardTracking(false);
  s->setAlignment(Qt::AlignRight);
  s->setMinimumWidth(130);
  return s;
}

QString mm(double m) {
  return QString::number(m * 1e3, 'f', 2) + QStringLiteral(" mm");
}

QString mmVec(const core::Vec3& v) {
  return QStringLiteral("(%1, %2, %3) mm")
      .arg(v.x() * 1e3, 0, 'f', 2)
      .arg(v.y() * 1e3, 0, 'f', 2)
      .arg(v.z() * 1e3, 0, 'f', 2);
}

QString warningStyle() {
  return QStringLiteral(
      "QLabel { background: #fff4e0; color: #8a4b00; border: 1px solid #e0a040; "
      "border-radius: 3px; padding: 6px; }");
}

QString infoStyle() {
  return QStringLiteral(
      "QLabel { background: #eef5ee; color: #1f5f23; border: 1px solid #9cc49f; "
      "border-radius: 3px; padding: 6px; }");
}

}  // namespace

HapticsPanel::HapticsPanel(EngineController& controller, HapticsController& haptics,
                           QWidget* parent)
    : QWidget(parent), controller_(controller), haptics_(haptics) {
  auto* outer = new QHBoxLayout(this);

  // Left: the elements.
  auto* form_host = new QWidget;
  auto* left = new QVBoxLayout(form_host);
  left->setContentsMargins(0, 0, 0, 0);
  const QString kN = QStringLiteral(" N/m"), kB = QStringLiteral(" N\u00b7s/m"),
                kMm = QStringLiteral(" mm");

  auto* wall_box = new QGroupBox(QStringLiteral("Wall"), form_host);
  auto* wall_form = new QFormLayout(wall_box);
  wall_form->setFieldGrowthPolicy(QFormLayout::FieldsStayAtSizeHint);
  wall_on_ = new QCheckBox(QStringLiteral("On: a one-sided plane, pushing out along its normal"));
  wall_form->addRow(wall_on_);
  wall_normal_ = new QComboBox;
  for (const char* n : {"+x (up)", "\u2212x (down)", "+y", "\u2212y", "+z", "\u2212z"})
    wall_normal_->addItem(QString::fromUtf8(n));
  wall_form->addRow(QStringLiteral("Free side (normal)"), wall_normal_);
  wall_offset_ = spin(wall_box, -50.0, 50.0, 2, kMm, 0.5);
  wall_offset_->setToolTip(QStringLiteral(
      "Where the surface is, along the normal from the origin (the handle's position when the "
      "scene was switched on): positive puts the handle inside the wall"));
  wall_form->addRow(QStringLiteral("Surface along the normal"), wall_offset_);
  wall_k_ = spin(wall_box, 0.0, 1e5, 0, kN, 100.0);
  wall_form->addRow(QStringLiteral("Stiffness k"), wall_k_);
  wall_b_ = spin(wall_box, 0.0, core::kHandleDamping, 2, kB, 0.5);
  wall_form->addRow(QStringLiteral("Damping b"), wall_b_);
  left->addWidget(wall_box);

  auto* sphere_box = new QGroupBox(QStringLiteral("Sphere"), form_host);
  auto* sphere_form = new QFormLayout(sphere_box);
  sphere_form->setFieldGrowthPolicy(QFormLayout::FieldsStayAtSizeHint);
  sphere_on_ = new QCheckBox(QStringLiteral("On: solid, keeps the handle outside"));
  sphere_form->addRow(sphere_on_);
  auto* centre_row = new QHBoxLayout;
  for (int i = 0; i < 3; ++i) {
    sphere_c_[i] = spin(sphere_box, -200.0, 200.0, 1, kMm, 1.0);
    sphere_c_[i]->setMinimumWidth(100);
    centre_row->addWidget(sphere_c_[i]);
  }
  sphere_form->addRow(QStringLiteral("Centre x, y, z"), centre_row);
  sphere_r_ = spin(sphere_box, 1.0, core::kSceneMaxRadius * 1e3, 1, kMm, 1.0);
  sphere_form->addRow(QStringLiteral("Radius"), sphere_r_);
  sphere_k_ = spin(sphere_box, 0.0, 1e5, 0, kN, 100.0);
  sphere_form->addRow(QStringLiteral("Stiffness k"), sphere_k_);
  sphere_b_ = spin(sphere_box, 0.0, core::kHandleDamping, 2, kB, 0.5);
  sphere_form->addRow(QStringLiteral("Damping b"), sphere_b_);
  left->addWidget(sphere_box);

  auto* spring_box = new QGroupBox(QStringLiteral("Spring"), form_host);
  auto* spring_form = new QFormLayout(spring_box);
  spring_form->setFieldGrowthPolicy(QFormLayout::FieldsStayAtSizeHint);
  spring_on_ = new QCheckBox(QStringLiteral("On: pulls the handle to its anchor (rest length 0)"));
  spring_form->addRow(spring_on_);
  auto* anchor_row = new QHBoxLayout;
  for (int i = 0; i < 3; ++i) {
    spring_a_[i] = spin(spring_box, -200.0, 200.0, 1, kMm, 1.0);
    spring_a_[i]->setMinimumWidth(100);
    anchor_row->addWidget(spring_a_[i]);
  }
  spring_form->addRow(QStringLiteral("Anchor x, y, z"), anchor_row);
  spring_k_ = spin(spring_box, 0.0, 1e5, 0, kN, 10.0);
  spring_form->addRow(QStringLiteral("Stiffness k"), spring_k_);
  spring_b_ = spin(spring_box, 0.0, core::kHandleDamping, 2, kB, 0.5);
  spring_form->addRow(QStringLiteral("Damping b"), spring_b_);
  left->addWidget(spring_box);

  auto* common = new QHBoxLayout;
  common->addWidget(new QLabel(QStringLiteral("Force clamp |f| \u2264")));
  max_force_ = spin(form_host, 0.1, core::kSceneMaxForce, 1, QStringLiteral(" N"), 0.5);
  common->addWidget(max_force_);
  place_ = new QPushButton(QStringLiteral("Place at handle"));
  place_->setToolTip(QStringLiteral("Move the scene's origin to the handle's position now"));
  common->addWidget(place_);
  common->addStretch(1);
  left->addLayout(common);
  message_ = new QLabel(form_host);
  message_->setWordWrap(true);
  message_->setStyleSheet(QStringLiteral("color: %1;").arg(palette::kError.name()));
  message_->hide();
  left->addWidget(message_);
  left->addStretch(1);

  auto* scroll = new QScrollArea(this);
  scroll->setWidget(form_host);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  scroll->setMinimumWidth(form_host->sizeHint().width() + 24);
  auto* left_column = new QVBoxLayout;
  left_column->addWidget(scroll, 1);
  auto* energy_box = new QGroupBox(QStringLiteral("Energy at the handle (passivity)"), this);
  auto* energy_layout = new QVBoxLayout(energy_box);
  energy_ = new EnergyStrip(energy_box);
  energy_layout->addWidget(energy_);
  left_column->addWidget(energy_box);
  outer->addLayout(left_column, 3);

  // Right: live.
  auto* right = new QVBoxLayout;
  note_ = new QLabel(this);
  note_->setWordWrap(true);
  right->addWidget(note_);
  auto* live_box = new QGroupBox(QStringLiteral("Live"), this);
  auto* live = new QFormLayout(live_box);
  const auto value = [&](const QString& label) {
    auto* l = new QLabel(QStringLiteral("\u2014"));
    l->setFont(monospaceFont());
    l->setTextInteractionFlags(Qt::TextSelectableByMouse);
    live->addRow(label, l);
    return l;
  };
  owner_ = value(QStringLiteral("Command slot"));
  force_ = value(QStringLiteral("Scene force"));
  wall_pen_ = value(QStringLiteral("Wall penetration"));
  sphere_pen_ = value(QStringLiteral("Sphere penetration"));
  spring_len_ = value(QStringLiteral("Spring stretch"));
  handle_ = value(QStringLiteral("Handle from origin"));
  posted_ = value(QStringLiteral("Commands"));
  latency_ = value(QStringLiteral("Sample \u2192 torque"));
  budget_ = value(QStringLiteral("Passivity budget"));
  for (QLabel* l : {owner_, latency_, budget_, posted_})
    l->setWordWrap(true);
  right->addWidget(live_box);
  // One short line on the tab; the details in its tooltip (the Z-width box needs the height).
  auto* help = new QLabel(
      QStringLiteral("Sent like a command-port client (caps, rate limit, 20 ms timeout), one "
                     "cycle behind its sample; budget \u03a3 (k\u00b71.5\u00b7T + b) \u2264 "
                     "%1 N\u00b7s/m.")
          .arg(core::kHandleDamping, 0, 'f', 0),
      this);
  help->setToolTip(QStringLiteral(
      "The scene is computed on a thread of its own from each telemetry sample and sent through "
      "the same command path as a client on the command port. Stiffness and damping share a "
      "passivity budget at the loop rate. The same scene without the console: "
      "hapticon-cli run --scene FILE.json"));
  help->setWordWrap(true);
  right->addWidget(help);
  zwidth_ = new ZWidthBox(controller_, haptics_, this);
  right->addWidget(zwidth_, 1);
  outer->addLayout(right, 2);

  loadForm(haptics_.scene());
  refreshRanges();

  const auto changed = [this] {
    if (!loading_) apply();
  };
  for (QCheckBox* c : {wall_on_, sphere_on_, spring_on_})
    connect(c, &QCheckBox::toggled, this, changed);
  connect(wall_normal_, &QComboBox::currentIndexChanged, this, changed);
  for (QDoubleSpinBox* s : {wall_offset_, wall_k_, wall_b_, sphere_r_, sphere_k_, sphere_b_,
                            spring_k_, spring_b_, max_force_, sphere_c_[0], sphere_c_[1],
                            sphere_c_[2], spring_a_[0], spring_a_[1], spring_a_[2]})
    connect(s, &QDoubleSpinBox::valueChanged, this, changed);
  connect(place_, &QPushButton::clicked, this, [this] { haptics_.placeAtHandle(); });
  connect(&haptics_, &HapticsController::changed, this, [this] {
    refreshRanges();
    refreshReadout();
  });
  connect(&controller_, &EngineController::statusChanged, this, &HapticsPanel::refreshReadout);
  connect(&controller_, &EngineController::telemetryUpdated, this, &HapticsPanel::refreshEnergy);
  refreshReadout();
  refreshEnergy();
}

void HapticsPanel::refreshEnergy() {
  // The scene's command path (the history's path 1), the last few seconds, J and W as mJ and mW.
  constexpr double kWindowS = 5.0;
  const TelemetryHistory& h = controller_.history();
  EnergyStripData d;
  d.window_s = kWindowS;
  if (!h.empty()) {
    const double now = h.newestTime();
    std::vector<double> t;
    h.copy({Quantity::PassivityEnergy, 1, -1}, now - kWindowS, now, d.t, d.energy_mj);
    h.copy({Quantity::PassivityPower, 1, -1}, now - kWindowS, now, t, d.power_mw);
    for (double& x : d.t)
      x -= now;
    for (double& x : d.energy_mj)
      x *= 1e3;
    for (double& x : d.power_mw)
      x *= 1e3;
  }
  energy_->setData(std::move(d));
}

core::HapticScene HapticsPanel::formScene() const {
  core::HapticScene s;
  s.relative = true;
  s.max_force = max_force_->value();
  s.wall.enabled = wall_on_->isChecked();
  s.wall.normal = kNormals[static_cast<std::size_t>(std::max(0, wall_normal_->currentIndex()))];
  s.wall.point = s.wall.normal * (wall_offset_->value() * 1e-3);
  s.wall.stiffness = wall_k_->value();
  s.wall.damping = wall_b_->value();
  s.sphere.enabled = sphere_on_->isChecked();
  for (int i = 0; i < 3; ++i) {
    s.sphere.centre(i) = sphere_c_[i]->value() * 1e-3;
    s.spring.anchor(i) = spring_a_[i]->value() * 1e-3;
  }
  s.sphere.radius = sphere_r_->value() * 1e-3;
  s.sphere.stiffness = sphere_k_->value();
  s.sphere.damping = sphere_b_->value();
  s.spring.enabled = spring_on_->isChecked();
  s.spring.stiffness = spring_k_->value();
  s.spring.damping = spring_b_->value();
  return s;
}

void HapticsPanel::loadForm(const core::HapticScene& s) {
  loading_ = true;
  max_force_->setValue(s.max_force);
  wall_on_->setChecked(s.wall.enabled);
  int normal = 0;
  const core::Vec3 n = s.wall.normal.normalized();
  for (std::size_t i = 0; i < kNormals.size(); ++i) {
    if (kNormals[i].dot(n) > 0.999) normal = static_cast<int>(i);
  }
  wall_normal_->setCurrentIndex(normal);
  wall_offset_->setValue(kNormals[static_cast<std::size_t>(normal)].dot(s.wall.point) * 1e3);
  wall_k_->setValue(s.wall.stiffness);
  wall_b_->setValue(s.wall.damping);
  sphere_on_->setChecked(s.sphere.enabled);
  for (int i = 0; i < 3; ++i) {
    sphere_c_[i]->setValue(s.sphere.centre(i) * 1e3);
    spring_a_[i]->setValue(s.spring.anchor(i) * 1e3);
  }
  sphere_r_->setValue(s.sphere.radius * 1e3);
  sphere_k_->setValue(s.sphere.stiffness);
  sphere_b_->setValue(s.sphere.damping);
  spring_on_->setChecked(s.spring.enabled);
  spring_k_->setValue(s.spring.stiffness);
  spring_b_->setValue(s.spring.damping);
  loading_ = false;
}

QString HapticsPanel::apply() {
  const QString error = haptics_.setScene(formScene());
  message_->setText(error);
  message_->setVisible(!error.isEmpty());
  if (!error.isEmpty()) loadForm(haptics_.scene());
  refreshReadout();
  return error;
}

void HapticsPanel::refreshRanges() {
  const double kmax = std::floor(haptics_.limits().max_stiffness);
  loading_ = true;
  for (QDoubleSpinBox* s : {wall_k_, sphere_k_, spring_k_}) {
    s->setMaximum(kmax);
    s->setToolTip(QStringLiteral("0 to %1 N/m at %2 Hz (and within the passivity budget)")
                      .arg(kmax, 0, 'f', 0)
                      .arg(haptics_.limits().rate_hz, 0, 'f', 0));
  }
  loading_ = false;
}

void HapticsPanel::refreshReadout() {
  const bool connected = controller_.engine() != nullptr;
  const bool force_on = connected && controller_.status().force_enabled;
  const core::HapticScene& scene = haptics_.scene();
  if (!connected) {
    note_->setText(
        QStringLiteral("No device connected: the scene starts when one connects "
                       "(Device tab, or --connect sim)."));
    note_->setStyleSheet(warningStyle());
  } else if (!haptics_.problem().isEmpty()) {
    note_->setText(QStringLiteral("\u26a0 Not rendering: ") + haptics_.problem());
    note_->setStyleSheet(warningStyle());
  } else if (!force_on) {
    note_->setText(QStringLiteral(
        "\u26a0 Force output is off: nothing is felt until \u201cEnable force\u201d (tool bar). "
        "The read-out shows what the scene would push."));
    note_->setStyleSheet(warningStyle());
  } else if (!scene.anyEnabled()) {
    note_->setText(QStringLiteral("Force output is on. Switch an element on to feel it."));
    note_->setStyleSheet(infoStyle());
  } else {
    note_->setText(QStringLiteral("Force output is on: the scene is rendered."));
    note_->setStyleSheet(infoStyle());
  }
  const QString owner = haptics_.ownerName();
  owner_->setText(owner.isEmpty()
                      ? QStringLiteral("free")
                      : (haptics_.sceneOwnsSlot() ? QStringLiteral("scene (this tab)")
                                                  : owner + QStringLiteral(" (the scene waits)")));
  const stream::SceneRunnerStatus& st = haptics_.status();
  const bool live = haptics_.running() && st.handle_valid;
  if (live) {
    force_->setText(QStringLiteral("(%1, %2, %3) N, |f| %4 N")
                        .arg(st.force.x(), 0, 'f', 2)
                        .arg(st.force.y(), 0, 'f', 2)
                        .arg(st.force.z(), 0, 'f', 2)
                        .arg(st.force.norm(), 0, 'f', 2));
    wall_pen_->setText(scene.wall.enabled
                           ? mm(st.contact.wall_penetration) + QStringLiteral("  (peak ") +
                                 mm(st.peak_wall_penetration) + QLatin1Char(')')
                           : QStringLiteral("off"));
    sphere_pen_->setText(scene.sphere.enabled
                             ? mm(st.contact.sphere_penetration) + QStringLiteral("  (peak ") +
                                   mm(st.peak_sphere_penetration) + QLatin1Char(')')
                             : QStringLiteral("off"));
    spring_len_->setText(scene.spring.enabled ? mm(st.contact.spring_stretch)
                                              : QStringLiteral("off"));
    handle_->setText(mmVec(st.handle_position - st.origin));
  } else {
    for (QLabel* l : {force_, wall_pen_, sphere_pen_, spring_len_, handle_})
      l->setText(QStringLiteral("\u2014"));
  }
  posted_->setText(QStringLiteral("%1 posted; skipped: %2 force off, %3 no estimate")
                       .arg(st.posted)
                       .arg(st.skipped_force_off)
                       .arg(st.skipped_invalid));
  if (st.latency_count > 0) {
    latency_->setText(QStringLiteral("p50 %1 \u00b5s, p99 %2 \u00b5s, max %3 \u00b5s; "
                                     "%4 of %5 one cycle behind")
                          .arg(st.latency_us.p50, 0, 'f', 0)
                          .arg(st.latency_us.p99, 0, 'f', 0)
                          .arg(st.latency_us.max, 0, 'f', 0)
                          .arg(st.delay_cycles[1])
                          .arg(st.latency_count));
  } else {
    latency_->setText(QStringLiteral("\u2014 (no command taken yet)"));
  }
  const core::SceneLimits& l = haptics_.limits();
  budget_->setText(QStringLiteral("%1 of %2 N\u00b7s/m used at %3 Hz (k \u2264 %4 N/m alone)")
                       .arg(l.used(scene), 0, 'f', 2)
                       .arg(l.budget, 0, 'f', 0)
                       .arg(l.rate_hz, 0, 'f', 0)
                       .arg(l.max_stiffness, 0, 'f', 0));
}

void addHapticsPanel(MainWindow& window, EngineController& controller) {
  window.addPanel(QString::fromLatin1(HapticsPanel::kId), QStringLiteral("Haptics"),
                  new HapticsPanel(controller, hapticsController(controller)));
}

}  // namespace hapticon::ui
