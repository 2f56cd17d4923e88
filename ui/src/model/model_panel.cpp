// SPDX-License-Identifier: MIT
#include "hapticon/ui/model/model_panel.hpp"

#include <QDoubleSpinBox>
#include <QFileInfo>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QScrollArea>
#include <QScrollBar>
#include <QSlider>
#include <QVBoxLayout>
#include <cmath>

#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/model/mechanism_view.hpp"
#include "hapticon/ui/shell/style.hpp"

namespace hapticon::ui {

namespace {

constexpr int kLeftColumnWidth = 500;

QString signedNumber(double value, int decimals, int width) {
  QString s = QString::number(std::abs(value), 'f', decimals);
  const bool zero = s.toDouble() == 0.0;
  s.prepend(zero ? QStringLiteral(" ")
                 : (value < 0 ? QStringLiteral("\u2212") : QStringLiteral("+")));
  return s.rightJustified(width, QLatin1Char(' '));
}

QString mm(double metres) {
  return QString::number(metres * 1000.0, 'f', 1);
}

QString degreesText(double deg) {
  return (deg > 0   ? QStringLiteral("+")
          : deg < 0 ? QStringLiteral("\u2212")
                    : QString()) +
         QString::number(std::abs(deg), 'f', std::abs(deg - std::round(deg)) < 1e-9 ? 0 : 1) +
         QStringLiteral("\u00b0");
}

// "q1–q3 −45°…+90°   q4–q6 −90°…+90°   q7 0°…+30°": consecutive joints with equal limits grouped.
QString limitsText(const core::DeviceModel& m) {
  QStringList groups;
  int first = 0;
  for (int i = 1; i <= core::kAllJoints; ++i) {
    const bool same = i < core::kAllJoints && m.limits.lower(i) == m.limits.lower(first) &&
                      m.limits.upper(i) == m.limits.upper(first);
    if (same) continue;
    const QString joints = first == i - 1 ? QStringLiteral("q%1").arg(first + 1)
                                          : QStringLiteral("q%1\u2013q%2").arg(first + 1).arg(i);
    groups << joints + QStringLiteral(" ") + degreesText(toDegrees(m.limits.lower(first))) +
                  QStringLiteral("\u2026") + degreesText(toDegrees(m.limits.upper(first)));
    first = i;
  }
  return groups.join(QStringLiteral("\n"));
}

QString vectorMm(const core::Vec3& v) {
  return QStringLiteral("(%1, %2, %3)").arg(mm(v.x()), mm(v.y()), mm(v.z()));
}

// Breaks `text` into lines no wider than `width` pixels, at spaces.
QString wrapWords(const QString& text, const QFontMetrics& fm, int width) {
  QStringList lines;
  QString line;
  for (const QString& word : text.split(QLatin1Char(' '), Qt::SkipEmptyParts)) {
    const QString candidate = line.isEmpty() ? word : line + QLatin1Char(' ') + word;
    if (!line.isEmpty() && fm.horizontalAdvance(candidate) > width) {
      lines << line;
      line = word;
    } else {
      line = candidate;
    }
  }
  if (!line.isEmpty()) lines << line;
  return lines.join(QLatin1Char('\n'));
}

QLabel* keyLabel(const QString& text) {
  auto* label = new QLabel(text);
  label->setAlignment(Qt::AlignLeft | Qt::AlignTop);
  return label;
}

QLabel* valueLabel() {
  auto* label = new QLabel;
  label->setFont(monospaceFont());
  label->setTextInteractionFlags(Qt::TextSelectableByMouse);
  label->setAlignment(Qt::AlignLeft | Qt::AlignTop);
  return label;
}

QLabel* numberLabel() {
  auto* label = new QLabel;
  label->setFont(monospaceFont(1));
  label->setAlignment(Qt::AlignRight | Qt::AlignVCenter);
  label->setTextInteractionFlags(Qt::TextSelectableByMouse);
  label->setMinimumWidth(
      QFontMetrics(label->font()).horizontalAdvance(QStringLiteral("\u2212000.000")) + 6);
  return label;
}

QLabel* headerLabel(const QString& text) {
  auto* label = new QLabel(text);
  label->setAlignment(Qt::AlignRight | Qt::AlignVCenter);
  QPalette pal = label->palette();
  pal.setColor(QPalette::WindowText, QColor(0x5f, 0x67, 0x70));
  label->setPalette(pal);
  return label;
}

}  // namespace

ModelPanel::ModelPanel(DeviceSession& session, QWidget* parent)
    : QWidget(parent), session_(session), vm_(session.model()) {
  auto* left = new QVBoxLayout;
  left->setSpacing(10);
  left->addWidget(buildDeviceBox());
  left->addWidget(buildJointBox());
  left->addWidget(buildPoseBox());
  left->addStretch(1);
  auto* left_widget = new QWidget;
  left_widget->setLayout(left);
  left->setContentsMargins(0, 0, 0, 0);
  // The column scrolls vertically when the window is short, so nothing is ever clipped.
  auto* left_scroll = new QScrollArea;
  left_scroll->setWidget(left_widget);
  left_scroll->setWidgetResizable(true);
  left_scroll->setFrameShape(QFrame::NoFrame);
  left_scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  left_scroll->setFixedWidth(kLeftColumnWidth +
                             left_scroll->verticalScrollBar()->sizeHint().width());

  front_ = new MechanismView(Projection::Front);
  front_->setObjectName(QStringLiteral("frontView"));
  side_ = new MechanismView(Projection::Side);
  side_->setObjectName(QStringLiteral("sideView"));
  auto wrap = [](const QString& title, QWidget* view) {
    auto* box = new QGroupBox(title);
    auto* layout = new QVBoxLayout(box);
    layout->setContentsMargins(6, 6, 6, 6);
    layout->addWidget(view);
    return box;
  };
  auto* views = new QHBoxLayout;
  views->setSpacing(10);
  views->addWidget(wrap(QStringLiteral("Front view \u2014 x\u2013y plane"), front_), 1);
  views->addWidget(wrap(QStringLiteral("Side view \u2014 z\u2013x plane"), side_), 1);

  auto* root = new QHBoxLayout(this);
  root->setContentsMargins(10, 10, 10, 10);
  root->setSpacing(12);
  root->addWidget(left_scroll);
  root->addLayout(views, 1);

  connect(&session_, &DeviceSession::modelChanged, this, &ModelPanel::onModelChanged);
  refreshDevice();
  refreshJointRanges();
  refreshPose();
}

QWidget* ModelPanel::buildDeviceBox() {
  auto* box = new QGroupBox(QStringLiteral("Device description"));
  auto* grid = new QGridLayout(box);
  grid->setHorizontalSpacing(12);
  grid->setVerticalSpacing(5);
  grid->setColumnStretch(1, 1);
  int row = 0;
  auto add = [&](const QString& key, QLabel*& value, const QString& object_name) {
    value = valueLabel();
    value->setObjectName(object_name);
    grid->addWidget(keyLabel(key), row, 0);
    grid->addWidget(value, row, 1);
    ++row;
  };
  add(QStringLiteral("File"), file_label_, QStringLiteral("deviceFile"));
  add(QStringLiteral("Name"), name_label_, QStringLiteral("deviceName"));
  add(QStringLiteral("Delta [mm]"), delta_label_, QStringLiteral("deviceDelta"));
  add(QStringLiteral("Masses"), mass_label_, QStringLiteral("deviceMasses"));
  add(QStringLiteral("Wrist [mm]"), wrist_label_, QStringLiteral("deviceWrist"));
  add(QStringLiteral("Joint limits"), limits_label_, QStringLiteral("deviceLimits"));
  add(QStringLiteral("Encoders"), encoder_label_, QStringLiteral("deviceEncoders"));
  add(QStringLiteral("Motors"), motor_label_, QStringLiteral("deviceMotors"));
  return box;
}

QWidget* ModelPanel::buildJointBox() {
  auto* box = new QGroupBox(QStringLiteral("Joints [\u00b0]"));
  auto* grid = new QGridLayout(box);
  grid->setHorizontalSpacing(8);
  grid->setVerticalSpacing(4);
  grid->setColumnStretch(2, 1);
  for (int i = 0; i < core::kAllJoints; ++i) {
    auto* name =
        new QLabel(QStringLiteral("q%1  %2").arg(i + 1).arg(QString::fromStdString(jointName(i))));
    lower_labels_[i] = new QLabel;
    upper_labels_[i] = new QLabel;
    for (QLabel* l : {lower_labels_[i], upper_labels_[i]}) {
      l->setFont(monospaceFont(-1));
      l->setMinimumWidth(
          QFontMetrics(l->font()).horizontalAdvance(QStringLiteral("\u2212180\u00b0")));
    }
    lower_labels_[i]->setAlignment(Qt::AlignRight | Qt::AlignVCenter);
    upper_labels_[i]->setAlignment(Qt::AlignLeft | Qt::AlignVCenter);
    sliders_[i] = new QSlider(Qt::Horizontal);
    sliders_[i]->setObjectName(QStringLiteral("jointSlider%1").arg(i + 1));
    sliders_[i]->setSingleStep(kSliderSteps);
    sliders_[i]->setPageStep(10 * kSliderSteps);
    spins_[i] = new QDoubleSpinBox;
    spins_[i]->setObjectName(QStringLiteral("jointSpin%1").arg(i + 1));
    spins_[i]->setDecimals(1);
    spins_[i]->setSingleStep(1.0);
    spins_[i]->setSuffix(QStringLiteral(" \u00b0"));
    spins_[i]->setKeyboardTracking(false);
    spins_[i]->setAlignment(Qt::AlignRight);
    spins_[i]->setFont(monospaceFont());
    spins_[i]->setMinimumWidth(92);
    grid->addWidget(name, i, 0);
    grid->addWidget(lower_labels_[i], i, 1);
    grid->addWidget(sliders_[i], i, 2);
    grid->addWidget(upper_labels_[i], i, 3);
    grid->addWidget(spins_[i], i, 4);
    connect(sliders_[i], &QSlider::valueChanged, this, [this, i](int value) {
      vm_.setJointDegrees(i, double(value) / kSliderSteps);
      syncJointWidgets(i);
      refreshPose();
    });
    connect(spins_[i], &QDoubleSpinBox::valueChanged, this, [this, i](double value) {
      vm_.setJointDegrees(i, value);
      syncJointWidgets(i);
      refreshPose();
    });
  }
  auto* home_button = new QPushButton(QStringLiteral("Home (all joints 0\u00b0)"));
  home_button->setObjectName(QStringLiteral("homeButton"));
  connect(home_button, &QPushButton::clicked, this, &ModelPanel::home);
  grid->addWidget(home_button, core::kAllJoints, 0, 1, 5, Qt::AlignRight);
  return box;
}

QWidget* ModelPanel::buildPoseBox() {
  auto* box = new QGroupBox(QStringLiteral("Handle pose (base frame)"));
  auto* grid = new QGridLayout(box);
  grid->setHorizontalSpacing(10);
  grid->setVerticalSpacing(5);
  grid->setColumnStretch(0, 1);
  grid->addWidget(headerLabel(QStringLiteral("x")), 0, 1);
  grid->addWidget(headerLabel(QStringLiteral("y")), 0, 2);
  grid->addWidget(headerLabel(QStringLiteral("z")), 0, 3);
  const std::array<QString, 3> names{QStringLiteral("Handle point [mm]"),
                                     QStringLiteral("Platform centre [mm]"),
                                     QStringLiteral("Orientation Rz\u00b7Ry\u00b7Rx [\u00b0]")};
  const std::array<QString, 3> objects{QStringLiteral("handle"), QStringLiteral("platform"),
                                       QStringLiteral("euler")};
  int row = 1;
  for (int r = 0; r < 3; ++r) {
    if (r == 2) {
      grid->addWidget(headerLabel(QStringLiteral("about z")), row, 1);
      grid->addWidget(headerLabel(QStringLiteral("about y")), row, 2);
      grid->addWidget(headerLabel(QStringLiteral("about x")), row, 3);
      ++row;
    }
    grid->addWidget(new QLabel(names[r]), row, 0);
    for (int c = 0; c < 3; ++c) {
      pose_values_[r][c] = numberLabel();
      pose_values_[r][c]->setObjectName(objects[r] + QString::number(c));
      grid->addWidget(pose_values_[r][c], row, 1 + c);
    }
    ++row;
  }
  grid->addWidget(new QLabel(QStringLiteral("Gripper q7 [\u00b0]")), row, 0);
  gripper_value_ = numberLabel();
  grid->addWidget(gripper_value_, row++, 3);
  grid->addWidget(new QLabel(QStringLiteral("Delta condition number cond(J_d)")), row, 0, 1, 3);
  cond_jd_value_ = numberLabel();
  cond_jd_value_->setObjectName(QStringLiteral("condJd"));
  grid->addWidget(cond_jd_value_, row++, 3);
  grid->addWidget(new QLabel(QStringLiteral("Forward singularity cond(J_x)")), row, 0, 1, 3);
  cond_jx_value_ = numberLabel();
  grid->addWidget(cond_jx_value_, row++, 3);
  status_label_ = new QLabel;
  status_label_->setObjectName(QStringLiteral("poseStatus"));
  QFont bold = status_label_->font();
  bold.setBold(true);
  status_label_->setFont(bold);
  grid->addWidget(status_label_, row, 0, 1, 4);
  return box;
}

void ModelPanel::setJointDegrees(int i, double degrees) {
  vm_.setJointDegrees(i, degrees);
  syncJointWidgets(i);
  refreshPose();
}

void ModelPanel::home() {
  vm_.home();
  for (int i = 0; i < core::kAllJoints; ++i)
    syncJointWidgets(i);
  refreshPose();
}

QString ModelPanel::statusText() const {
  return status_label_->text();
}

QString ModelPanel::handleText() const {
  return QStringList{pose_values_[0][0]->text().trimmed(), pose_values_[0][1]->text().trimmed(),
                     pose_values_[0][2]->text().trimmed()}
      .join(QStringLiteral("  "));
}

void ModelPanel::onModelChanged() {
  vm_.setModel(session_.model());
  refreshDevice();
  refreshJointRanges();
  refreshPose();
}

void ModelPanel::refreshDevice() {
  const core::DeviceModel& m = vm_.model();
  const QString path = session_.sourceText();
  file_label_->setText(
      QFontMetrics(file_label_->font()).elidedText(path, Qt::ElideMiddle, kLeftColumnWidth - 130));
  file_label_->setToolTip(path);
  name_label_->setText(m.name.empty() ? QStringLiteral("(unnamed)")
                                      : QString::fromStdString(m.name));
  delta_label_->setText(QStringLiteral("R %1   r %2   l %3   L %4")
                            .arg(mm(m.delta.base_radius), mm(m.delta.platform_radius),
                                 mm(m.delta.upper_arm), mm(m.delta.forearm)));
  const auto& w = m.inertia.wrist;
  auto grams = [](double kg) { return QString::number(kg * 1000.0, 'f', 0); };
  mass_label_->setText(QStringLiteral("arm m1 %1 g  forearm m2 %2 g  platform %3 g\n"
                                      "wrist %4 / %5 / %6 g   rotor J_m %7 kg\u00b7m\u00b2")
                           .arg(grams(m.inertia.upper_arm_mass), grams(m.inertia.forearm_mass),
                                grams(m.inertia.platform_mass), grams(w[0].mass), grams(w[1].mass),
                                grams(w[2].mass))
                           .arg(m.inertia.motor_inertia, 0, 'g', 3));
  wrist_label_->setText(QStringLiteral("t5 %1\nt6 %2\nth %3")
                            .arg(vectorMm(m.wrist.t5), vectorMm(m.wrist.t6), vectorMm(m.wrist.th)));
  limits_label_->setText(limitsText(m));
  const double resolution_arcsec = 360.0 * 3600.0 / std::ldexp(1.0, m.encoders.bits_per_turn);
  encoder_label_->setText(QStringLiteral("%1 bit/turn (%2\u2033/count), accuracy \u00b1%3\u2033")
                              .arg(m.encoders.bits_per_turn)
                              .arg(resolution_arcsec, 0, 'f', 2)
                              .arg(m.encoders.accuracy_arcsec, 0, 'f', 0));
  QStringList torques;
  for (int i = 0; i < core::kAllJoints; ++i) {
    torques << QString::number(m.motors.torque_limit(i), 'f', 2);
  }
  motor_label_->setText(QStringLiteral("torque limit [N\u00b7m]\n") +
                        torques.join(QStringLiteral(" ")));
}

void ModelPanel::refreshJointRanges() {
  for (int i = 0; i < core::kAllJoints; ++i) {
    const double lo = vm_.lowerDegrees(i);
    const double hi = vm_.upperDegrees(i);
    QSignalBlocker block_slider(sliders_[i]);
    QSignalBlocker block_spin(spins_[i]);
    // Slider ticks stay inside the limits: round the ends inward.
    sliders_[i]->setRange(int(std::ceil(lo * kSliderSteps - 1e-9)),
                          int(std::floor(hi * kSliderSteps + 1e-9)));
    sliders_[i]->setTickInterval(15 * kSliderSteps);
    spins_[i]->setRange(std::ceil(lo * 10.0 - 1e-9) / 10.0, std::floor(hi * 10.0 + 1e-9) / 10.0);
    lower_labels_[i]->setText(degreesText(lo));
    upper_labels_[i]->setText(degreesText(hi));
    syncJointWidgets(i);
  }
}

void ModelPanel::syncJointWidgets(int i) {
  const double deg = vm_.jointDegrees(i);
  QSignalBlocker block_slider(sliders_[i]);
  QSignalBlocker block_spin(spins_[i]);
  sliders_[i]->setValue(int(std::lround(deg * kSliderSteps)));
  spins_[i]->setValue(deg);
}

void ModelPanel::refreshPose() {
  const MechanismPose& pose = vm_.pose();
  front_->setSceneBounds(vm_.sceneBounds());
  side_->setSceneBounds(vm_.sceneBounds());
  front_->setPose(pose);
  side_->setPose(pose);
  const bool ok = pose.delta_valid;
  const std::array<core::Vec3, 3> rows{
      pose.handle * 1000.0, pose.platform * 1000.0,
      core::Vec3(toDegrees(pose.euler_zyx(0)), toDegrees(pose.euler_zyx(1)),
                 toDegrees(pose.euler_zyx(2)))};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      pose_values_[r][c]->setText(ok ? signedNumber(rows[r](c), r == 2 ? 2 : 3, 9)
                                     : QStringLiteral("\u2014"));
    }
  }
  gripper_value_->setText(signedNumber(toDegrees(pose.gripper), 2, 9));
  cond_jd_value_->setText(ok ? QString::number(pose.cond_jd, 'f', 3) : QStringLiteral("\u2014"));
  cond_jx_value_->setText(ok ? QString::number(pose.cond_jx, 'f', 3) : QStringLiteral("\u2014"));
  QPalette pal = status_label_->palette();
  if (pose.status == core::KinStatus::Ok) {
    const bool gimbal = std::abs(std::abs(pose.euler_zyx(1)) - core::kPi / 2) < 1e-6;
    status_text_ = gimbal ? QStringLiteral("\u2713 reachable (gimbal lock: q5 = \u00b190\u00b0)")
                          : QStringLiteral("\u2713 reachable");
    pal.setColor(QPalette::WindowText, palette::kOk);
  } else {
    status_text_ = front_->overlayText();
    pal.setColor(QPalette::WindowText, palette::kError);
  }
  // Wrapped by hand: a word-wrapping QLabel in a grid under-reports its height and gets clipped.
  status_label_->setText(
      wrapWords(status_text_, QFontMetrics(status_label_->font()), kLeftColumnWidth - 40));
  status_label_->setPalette(pal);
  emit poseChanged();
}

}  // namespace hapticon::ui
