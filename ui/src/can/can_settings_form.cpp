// SPDX-License-Identifier: MIT
#include "hapticon/ui/can/can_settings_form.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QRegularExpression>
#include <QScrollArea>
#include <QSpinBox>
#include <QTableWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <exception>
#include <map>
#include <string>
#include <utility>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/device/can/can_channel.hpp"

namespace hapticon::ui {

namespace {

constexpr int kBitrates[] = {125000, 250000, 500000, 800000, 1000000};
constexpr int kDataBitrates[] = {0, 2000000, 4000000, 5000000, 8000000};
constexpr int kRates[] = {250, 500, 1000, 2000, 4000};

QString bitrateText(int b) {
  if (b == 0) return QStringLiteral("classic CAN");
  if (b % 1000000 == 0) return QStringLiteral("%1 Mbit/s").arg(b / 1000000);
  return QStringLiteral("%1 kbit/s").arg(b / 1000);
}

void selectData(QComboBox* box, int value) {
  int i = box->findData(value);
  if (i < 0) {
    box->addItem(bitrateText(value), value);
    i = box->count() - 1;
  }
  box->setCurrentIndex(i);
}

// Default when the description has no "can" section: q1..q3 on can0, q4..q7 on can1 (classic,
// 1 Mbit/s), nodes 1..7, the mapping's default scaling.
device::CanopenMapping defaultMapping() {
  device::CanopenMapping m;
  m.tpdos = {{1, true, {device::PdoObject::PositionActual, device::PdoObject::Statusword}}};
  m.rpdos = {{1, true, {device::PdoObject::TargetTorque, device::PdoObject::Controlword}}};
  for (int b = 0; b < 2; ++b) {
    device::BusMapping bus;
    bus.interface_name = "can" + std::to_string(b);
    m.buses.push_back(bus);
  }
  for (int j = 0; j < core::kAllJoints; ++j) {
    device::DriveMapping d;
    d.joint = j;
    d.node_id = j + 1;
    m.buses[j < 3 ? 0 : 1].drives.push_back(d);
  }
  return m;
}

}  // namespace

CanopenSettingsForm::CanopenSettingsForm(const core::DeviceModel& model, QWidget* parent)
    : BackendSettingsForm(parent) {
  // The settings scroll when the panel is short (the window's minimum height stays small).
  auto* scroll = new QScrollArea;
  scroll->setObjectName(QStringLiteral("canSettingsScroll"));
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  auto* inner = new QWidget;
  scroll->setWidget(inner);
  auto* top_layout = new QVBoxLayout(this);
  top_layout->setContentsMargins(0, 0, 0, 0);
  top_layout->addWidget(scroll);
  auto* outer = new QVBoxLayout(inner);
  outer->setContentsMargins(0, 0, 4, 0);
  source_ = new QLabel;
  source_->setObjectName(QStringLiteral("canMappingSource"));
  source_->setWordWrap(true);
  outer->addWidget(source_);

  auto* form = new QFormLayout;
  form->setContentsMargins(0, 0, 0, 0);
  auto* detect_row = new QHBoxLayout;
  detected_label_ = new QLabel;
  detected_label_->setObjectName(QStringLiteral("canDetected"));
  detected_label_->setWordWrap(true);
  rescan_ = new QPushButton(QStringLiteral("Rescan"));
  rescan_->setObjectName(QStringLiteral("canRescan"));
  rescan_->setToolTip(QStringLiteral("List the SocketCAN interfaces of this machine again"));
  detect_row->addWidget(detected_label_, 1);
  detect_row->addWidget(rescan_);
  form->addRow(QStringLiteral("SocketCAN:"), detect_row);
  bus_count_ = new QSpinBox;
  bus_count_->setObjectName(QStringLiteral("canBusCount"));
  bus_count_->setRange(1, kMaxBuses);
  form->addRow(QStringLiteral("Buses:"), bus_count_);
  outer->addLayout(form);

  buses_ = new QTableWidget(0, 4);
  buses_->setObjectName(QStringLiteral("canBuses"));
  buses_->setHorizontalHeaderLabels({QStringLiteral("Bus"), QStringLiteral("Endpoint"),
                                     QStringLiteral("Bit rate"), QStringLiteral("FD data rate")});
  buses_->verticalHeader()->hide();
  buses_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  buses_->horizontalHeader()->setSectionResizeMode(1, QHeaderView::Stretch);
  buses_->setSelectionMode(QAbstractItemView::NoSelection);
  buses_->setToolTip(QStringLiteral(
      "Endpoint: a SocketCAN interface (can0, vcan0) or unix:PATH served by hapticon-devsim "
      "--listen unix:PATH"));
  outer->addWidget(buses_);

  joints_ = new QTableWidget(core::kAllJoints, 2);
  joints_->setObjectName(QStringLiteral("canJoints"));
  joints_->setHorizontalHeaderLabels({QStringLiteral("Bus"), QStringLiteral("Node ID")});
  QStringList rows;
  for (int j = 0; j < core::kAllJoints; ++j)
    rows << (j == 6 ? QStringLiteral("J7 gripper") : QStringLiteral("J%1").arg(j + 1));
  joints_->setVerticalHeaderLabels(rows);
  joints_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  joints_->setSelectionMode(QAbstractItemView::NoSelection);
  for (int j = 0; j < core::kAllJoints; ++j) {
    auto* bus = new QComboBox;
    bus->setObjectName(QStringLiteral("canJointBus%1").arg(j + 1));
    joints_->setCellWidget(j, 0, bus);
    auto* node = new QSpinBox;
    node->setObjectName(QStringLiteral("canJointNode%1").arg(j + 1));
    node->setRange(1, 127);
    joints_->setCellWidget(j, 1, node);
    connect(bus, &QComboBox::currentIndexChanged, this, &CanopenSettingsForm::refreshLoad);
    connect(node, &QSpinBox::valueChanged, this, &CanopenSettingsForm::refreshLoad);
  }
  outer->addWidget(joints_);

  auto* form2 = new QFormLayout;
  form2->setContentsMargins(0, 0, 0, 0);
  rate_ = new QComboBox;
  rate_->setObjectName(QStringLiteral("canRate"));
  for (int hz : kRates)
    rate_->addItem(QStringLiteral("%1 Hz").arg(hz), hz);
  rate_->setCurrentIndex(rate_->findData(1000));
  layout_ = new QComboBox;
  layout_->setObjectName(QStringLiteral("canPdoLayout"));
  layout_->addItem(QStringLiteral("as in the description"), LayoutDescription);
  layout_->addItem(QStringLiteral("TPDO1 position+status, RPDO1 torque+control"), LayoutStandard);
  layout_->addItem(QStringLiteral("TPDO1 position, RPDO1 torque (status/control on change)"),
                   LayoutMinimal);
  layout_->addItem(QStringLiteral("TPDO1 position+status+torque actual, RPDO1 torque+control"),
                   LayoutTorqueActual);
  limit_ = new QSpinBox;
  limit_->setObjectName(QStringLiteral("canLoadLimit"));
  limit_->setRange(10, 100);
  limit_->setSuffix(QStringLiteral(" %"));
  limit_->setToolTip(
      QStringLiteral("Connect is refused when a bus's worst-case load exceeds this"));
  lockstep_ = new QCheckBox(QStringLiteral("Lock-step (emulator started with --lockstep)"));
  lockstep_->setObjectName(QStringLiteral("canLockstep"));
  lockstep_->setToolTip(QStringLiteral(
      "Time by SYNC count and a long TPDO wait: deterministic against hapticon-devsim "
      "--lockstep; off for real drives"));
  max_missed_ = new QSpinBox;
  max_missed_->setObjectName(QStringLiteral("canMaxMissed"));
  max_missed_->setRange(-1, 1000);
  max_missed_->setValue(-1);
  max_missed_->setSpecialValueText(QStringLiteral("within 2 ms (2 at 1 kHz, 4 at 2 kHz)"));
  max_missed_->setToolTip(QStringLiteral(
      "Consecutive SYNCs a drive may miss before the fault 'TPDO missing': a missed one is a "
      "late sample, the engine runs on its prediction and ramps the torque toward zero; 0: fault "
      "at the first"));
  form2->addRow(QStringLiteral("Loop rate:"), rate_);
  form2->addRow(QStringLiteral("Missed SYNCs tolerated:"), max_missed_);
  form2->addRow(QStringLiteral("PDO layout:"), layout_);
  form2->addRow(QStringLiteral("Load limit:"), limit_);
  form2->addRow(QString(), lockstep_);
  outer->addLayout(form2);

  load_ = new QLabel;
  load_->setObjectName(QStringLiteral("canBusLoad"));
  load_->setTextFormat(Qt::RichText);
  load_->setWordWrap(true);
  outer->addWidget(load_);

  connect(rescan_, &QPushButton::clicked, this, &CanopenSettingsForm::rescanInterfaces);
  connect(bus_count_, &QSpinBox::valueChanged, this, [this](int n) {
    if (!building_) rebuildBusRows(n);
  });
  connect(rate_, &QComboBox::currentIndexChanged, this, &CanopenSettingsForm::refreshLoad);
  connect(layout_, &QComboBox::currentIndexChanged, this, &CanopenSettingsForm::refreshLoad);
  connect(limit_, &QSpinBox::valueChanged, this, &CanopenSettingsForm::refreshLoad);
  rescanInterfaces();
  setModel(model);
}

QComboBox* CanopenSettingsForm::endpointBox(int bus) const {
  return qobject_cast<QComboBox*>(buses_->cellWidget(bus, 1));
}
QComboBox* CanopenSettingsForm::bitrateBox(int bus) const {
  return qobject_cast<QComboBox*>(buses_->cellWidget(bus, 2));
}
QComboBox* CanopenSettingsForm::dataBitrateBox(int bus) const {
  return qobject_cast<QComboBox*>(buses_->cellWidget(bus, 3));
}
QComboBox* CanopenSettingsForm::jointBusBox(int joint) const {
  return qobject_cast<QComboBox*>(joints_->cellWidget(joint, 0));
}
QSpinBox* CanopenSettingsForm::jointNodeSpin(int joint) const {
  return qobject_cast<QSpinBox*>(joints_->cellWidget(joint, 1));
}

void CanopenSettingsForm::rescanInterfaces() {
  detected_.clear();
  QStringList shown;
  for (const device::CanInterfaceInfo& i : device::listCanInterfaces()) {
    detected_ << QString::fromStdString(i.name);
    shown << QStringLiteral("%1 (%2%3)")
                 .arg(QString::fromStdString(i.name),
                      i.up ? QStringLiteral("up") : QStringLiteral("down"),
                      i.mtu == 72 ? QStringLiteral(", FD") : QString());
  }
  detected_label_->setText(
      shown.isEmpty() ? QStringLiteral("none found (no kernel CAN here): type unix:PATH served by "
                                       "hapticon-devsim --listen unix:PATH")
                      : shown.join(QStringLiteral(", ")));
  for (int b = 0; b < buses_->rowCount(); ++b) {
    QComboBox* box = endpointBox(b);
    const QString text = box->currentText();
    QSignalBlocker block(box);
    box->clear();
    box->addItems(detected_);
    box->setEditText(text);
  }
}

void CanopenSettingsForm::setModel(const core::DeviceModel& model) {
  try {
    base_ = device::canMappingOf(model);
    from_description_ = true;
    source_->setText(QStringLiteral("Mapping from the description (%1 buses, %2 drives); "
                                    "scaling, timeouts and PDOs as there.")
                         .arg(base_.buses.size())
                         .arg(base_.driveCount()));
    source_->setStyleSheet(QString());
  } catch (const std::exception&) {
    base_ = defaultMapping();
    from_description_ = false;
    source_->setText(QStringLiteral(
        "This description has no \"can\" section: defaults (524288 increments/rev, rated "
        "torque 1 N\u00b7m); the master checks them against each drive at connect."));
    source_->setStyleSheet(QStringLiteral("color: #7a4a00;"));
  }
  building_ = true;
  bus_count_->setValue(int(base_.buses.size()));
  building_ = false;
  rebuildBusRows(int(base_.buses.size()));
  building_ = true;
  for (std::size_t b = 0; b < base_.buses.size(); ++b) {
    const device::BusMapping& bus = base_.buses[b];
    endpointBox(int(b))->setEditText(QString::fromStdString(bus.interface_name));
    selectData(bitrateBox(int(b)), bus.bitrate);
    selectData(dataBitrateBox(int(b)), bus.data_bitrate);
    for (const device::DriveMapping& d : bus.drives) {
      if (d.joint < 0 || d.joint >= core::kAllJoints) continue;
      jointBusBox(d.joint)->setCurrentIndex(int(b));
      jointNodeSpin(d.joint)->setValue(d.node_id);
    }
  }
  limit_->setValue(int(std::lround(100.0 * base_.load_limit)));
  layout_->setCurrentIndex(LayoutDescription);
  building_ = false;
  refreshLoad();
}

void CanopenSettingsForm::rebuildBusRows(int n) {
  n = std::clamp(n, 1, kMaxBuses);
  const bool was_building = building_;
  building_ = true;
  const int old = buses_->rowCount();
  buses_->setRowCount(n);
  for (int b = old; b < n; ++b) {
    const std::string name = b < int(base_.buses.size())
                                 ? base_.buses[std::size_t(b)].interface_name
                                 : "can" + std::to_string(b);
    auto* item = new QTableWidgetItem(QString::fromStdString(name));
    item->setFlags(Qt::ItemIsEnabled);
    buses_->setItem(b, 0, item);
    auto* end = new QComboBox;
    end->setObjectName(QStringLiteral("canEndpoint%1").arg(b));
    end->setEditable(true);
    end->addItems(detected_);
    end->setEditText(QString::fromStdString(name));
    end->setMinimumContentsLength(14);
    buses_->setCellWidget(b, 1, end);
    auto* rate = new QComboBox;
    rate->setObjectName(QStringLiteral("canBitrate%1").arg(b));
    for (int r : kBitrates)
      rate->addItem(bitrateText(r), r);
    rate->setCurrentIndex(rate->findData(1000000));
    buses_->setCellWidget(b, 2, rate);
    auto* data_rate = new QComboBox;
    data_rate->setObjectName(QStringLiteral("canDataBitrate%1").arg(b));
    for (int r : kDataBitrates)
      data_rate->addItem(bitrateText(r), r);
    buses_->setCellWidget(b, 3, data_rate);
    connect(end, &QComboBox::editTextChanged, this, &CanopenSettingsForm::refreshLoad);
    connect(rate, &QComboBox::currentIndexChanged, this, &CanopenSettingsForm::refreshLoad);
    connect(data_rate, &QComboBox::currentIndexChanged, this, &CanopenSettingsForm::refreshLoad);
  }
  const int row_h = buses_->verticalHeader()->defaultSectionSize();
  buses_->setFixedHeight(buses_->horizontalHeader()->sizeHint().height() + n * row_h + 4);
  joints_->setFixedHeight(joints_->horizontalHeader()->sizeHint().height() +
                          core::kAllJoints * joints_->verticalHeader()->defaultSectionSize() + 4);
  if (bus_count_->value() != n) {
    QSignalBlocker block(bus_count_);
    bus_count_->setValue(n);
  }
  refreshJointBusChoices();
  building_ = was_building;
  refreshLoad();
}

void CanopenSettingsForm::refreshJointBusChoices() {
  const int n = buses_->rowCount();
  for (int j = 0; j < core::kAllJoints; ++j) {
    QComboBox* box = jointBusBox(j);
    const int current = box->currentIndex();
    QSignalBlocker block(box);
    box->clear();
    for (int b = 0; b < n; ++b)
      box->addItem(buses_->item(b, 0)->text(), b);
    box->setCurrentIndex(std::clamp(current, 0, n - 1));
  }
}

int CanopenSettingsForm::busCount() const {
  return buses_->rowCount();
}

device::CanopenMapping CanopenSettingsForm::mapping() const {
  device::CanopenMapping m = base_;
  m.load_limit = limit_->value() / 100.0;
  std::vector<device::DriveMapping> by_joint(core::kAllJoints);
  for (int j = 0; j < core::kAllJoints; ++j) {
    by_joint[std::size_t(j)].joint = j;
    by_joint[std::size_t(j)].node_id = j + 1;
  }
  for (const device::BusMapping& b : base_.buses)
    for (const device::DriveMapping& d : b.drives)
      if (d.joint >= 0 && d.joint < core::kAllJoints) by_joint[std::size_t(d.joint)] = d;
  m.buses.clear();
  for (int b = 0; b < buses_->rowCount(); ++b) {
    device::BusMapping bus;
    bus.interface_name = buses_->item(b, 0)->text().toStdString();
    bus.bitrate = bitrateBox(b)->currentData().toInt();
    bus.data_bitrate = dataBitrateBox(b)->currentData().toInt();
    m.buses.push_back(bus);
  }
  for (int j = 0; j < core::kAllJoints; ++j) {
    device::DriveMapping d = by_joint[std::size_t(j)];
    d.node_id = jointNodeSpin(j)->value();
    const int b = std::clamp(jointBusBox(j)->currentIndex(), 0, int(m.buses.size()) - 1);
    m.buses[std::size_t(b)].drives.push_back(d);
  }
  using device::PdoObject;
  switch (PdoLayout(layout_->currentData().toInt())) {
    case LayoutDescription:
      break;
    case LayoutStandard:
      m.tpdos = {{1, true, {PdoObject::PositionActual, PdoObject::Statusword}}};
      m.rpdos = {{1, true, {PdoObject::TargetTorque, PdoObject::Controlword}}};
      break;
    case LayoutMinimal:
      m.tpdos = {{1, true, {PdoObject::PositionActual}}, {2, false, {PdoObject::Statusword}}};
      m.rpdos = {{1, true, {PdoObject::TargetTorque}}, {2, false, {PdoObject::Controlword}}};
      break;
    case LayoutTorqueActual:
      m.tpdos = {
          {1, true, {PdoObject::PositionActual, PdoObject::Statusword, PdoObject::TorqueActual}}};
      m.rpdos = {{1, true, {PdoObject::TargetTorque, PdoObject::Controlword}}};
      break;
  }
  return m;
}

double CanopenSettingsForm::rateHz() const {
  return rate_->currentData().toDouble();
}

std::vector<device::BusLoad> CanopenSettingsForm::busLoads() const {
  return device::computeBusLoad(mapping(), rateHz());
}

QStringList CanopenSettingsForm::endpoints() const {
  QStringList out;
  for (int b = 0; b < buses_->rowCount(); ++b)
    out << endpointBox(b)->currentText().trimmed();
  return out;
}

QString CanopenSettingsForm::loadText() const {
  QString html = load_->text();
  html.replace(QStringLiteral("<br>"), QStringLiteral("\n"));
  html.remove(QRegularExpression(QStringLiteral("<[^>]*>")));
  html.replace(QStringLiteral("&mdash;"), QStringLiteral("\u2014"));
  html.replace(QStringLiteral("&amp;"), QStringLiteral("&"));
  return html;
}

void CanopenSettingsForm::refreshLoad() {
  if (building_) return;
  const device::CanopenMapping m = mapping();
  const std::vector<device::BusLoad> loads = device::computeBusLoad(m, rateHz());
  QStringList lines;
  bool over = false;
  for (const device::BusLoad& l : loads) {
    const bool bad = l.over_limit;
    over = over || bad;
    QString line = QStringLiteral(
                       "%1 (%2, %3 drive%4, %5 frames/cycle): <b>%6 %</b> unstuffed, "
                       "<b>%7 %</b> worst case")
                       .arg(QString::fromStdString(l.interface_name).toHtmlEscaped(),
                            l.fd ? QStringLiteral("CAN FD") : QStringLiteral("classic"))
                       .arg(l.drives)
                       .arg(l.drives == 1 ? QString() : QStringLiteral("s"))
                       .arg(l.frames_per_cycle)
                       .arg(100.0 * l.load_unstuffed, 0, 'f', 1)
                       .arg(100.0 * l.load_worst, 0, 'f', 1);
    if (bad) line += QStringLiteral(" &mdash; over the %1 % limit").arg(limit_->value());
    if (l.drives == 0) line += QStringLiteral(" &mdash; no drives");
    lines << QStringLiteral("<span style='color:%1'>%2</span>")
                 .arg(bad ? QStringLiteral("#c0171d") : QStringLiteral("#1b7a2e"), line);
  }
  QString head = QStringLiteral("<b>Bus load at %1 Hz</b>").arg(rateHz(), 0, 'f', 0);
  if (over)
    head += QStringLiteral(
        " <span style='color:#c0171d'><b>&mdash; Connect refused: split the "
        "drives, use CAN FD or lower the rate</b></span>");
  load_->setText(head + QStringLiteral("<br>") + lines.join(QStringLiteral("<br>")));
  emit settingsChanged();
}

void CanopenSettingsForm::setBusCount(int n) {
  rebuildBusRows(n);
}

void CanopenSettingsForm::setEndpoints(const QStringList& endpoints) {
  if (endpoints.size() != buses_->rowCount()) rebuildBusRows(int(endpoints.size()));
  for (int b = 0; b < buses_->rowCount() && b < endpoints.size(); ++b)
    endpointBox(b)->setEditText(endpoints[b]);
}

void CanopenSettingsForm::setBitrate(int bus, int nominal, int data_rate) {
  if (bus < 0 || bus >= buses_->rowCount()) return;
  selectData(bitrateBox(bus), nominal);
  selectData(dataBitrateBox(bus), data_rate);
}

void CanopenSettingsForm::setJoint(int joint, int bus, int node_id) {
  if (joint < 0 || joint >= core::kAllJoints) return;
  jointBusBox(joint)->setCurrentIndex(std::clamp(bus, 0, buses_->rowCount() - 1));
  jointNodeSpin(joint)->setValue(node_id);
}

void CanopenSettingsForm::setRate(double hz) {
  const int i = rate_->findData(int(std::lround(hz)));
  if (i >= 0) rate_->setCurrentIndex(i);
}

void CanopenSettingsForm::setPdoLayout(PdoLayout layout) {
  layout_->setCurrentIndex(layout_->findData(int(layout)));
}

void CanopenSettingsForm::setLoadLimitPercent(int percent) {
  limit_->setValue(percent);
}

void CanopenSettingsForm::setLockstep(bool on) {
  lockstep_->setChecked(on);
}

void CanopenSettingsForm::setMaxMissed(int count) {
  max_missed_->setValue(count);
}

QString CanopenSettingsForm::fill(ConnectionSettings& out) const {
  const device::CanopenMapping m = mapping();
  const double rate = rateHz();
  if (!(rate >= core::kMinEngineRate && rate <= core::kMaxEngineRate))
    return QStringLiteral("loop rate %1 Hz out of range").arg(rate);
  const QStringList ends = endpoints();
  for (int b = 0; b < ends.size(); ++b) {
    if (ends[b].isEmpty())
      return QStringLiteral("bus %1 (%2): no endpoint (a SocketCAN interface or unix:PATH)")
          .arg(b)
          .arg(QString::fromStdString(m.buses[std::size_t(b)].interface_name));
    if (ends[b].contains(QLatin1Char(',')) || ends[b].contains(QLatin1Char(' ')))
      return QStringLiteral("bus %1: endpoint '%2' must not contain ',' or spaces")
          .arg(b)
          .arg(ends[b]);
    if (ends[b].startsWith(QStringLiteral("unix:")) && ends[b].size() == 5)
      return QStringLiteral("bus %1: unix: needs a path, e.g. unix:/tmp/hc%1").arg(b);
  }
  for (std::size_t b = 0; b < m.buses.size(); ++b) {
    if (m.buses[b].drives.empty())
      return QStringLiteral("bus %1 (%2) has no drives: give it a joint or use fewer buses")
          .arg(b)
          .arg(QString::fromStdString(m.buses[b].interface_name));
  }
  const std::string json = device::canMappingToJson(m);
  try {
    (void)device::parseCanMapping(json, "CANopen form");
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  const std::string load = device::checkBusLoad(m, rate);
  if (!load.empty()) return QString::fromStdString(load);
  std::map<std::string, std::string> options{
      {"can", ends.join(QLatin1Char(',')).toStdString()},
      {"mapping_json", json},
      {"lockstep", std::string(1, lockstep_->isChecked() ? '1' : '0')}};
  if (max_missed_->value() >= 0) options["max_missed"] = std::to_string(max_missed_->value());
  out.backend = backendName().toStdString();
  out.config.rate_hz = rate;
  out.config.options = std::move(options);
  return {};
}

}  // namespace hapticon::ui
