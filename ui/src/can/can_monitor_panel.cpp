// SPDX-License-Identifier: MIT
#include "hapticon/ui/can/can_monitor_panel.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMessageBox>
#include <QPushButton>
#include <QSizePolicy>
#include <QSplitter>
#include <QTableView>
#include <QTableWidget>
#include <QTimer>
#include <QVBoxLayout>
#include <string>

#include "hapticon/core/util/input_file.hpp"
#include "hapticon/ui/can/can_link.hpp"
#include "hapticon/ui/can/can_settings_form.hpp"
#include "hapticon/ui/device/device_panel.hpp"
#include "hapticon/ui/shell/main_window.hpp"
#include "hapticon/ui/shell/style.hpp"

namespace hapticon::ui {

namespace {

QString rateText(double hz) {
  if (hz <= 0.0) return QStringLiteral("\u2014");
  return hz >= 100.0 ? QString::number(hz, 'f', 0) : QString::number(hz, 'f', 1);
}

}  // namespace

CanMonitorPanel::CanMonitorPanel(CanopenLink& link, std::size_t capacity, QWidget* parent)
    : QWidget(parent), link_(link), model_(capacity) {
  // Controls.
  pause_ = new QPushButton(QStringLiteral("Pause"));
  pause_->setObjectName(QStringLiteral("canPause"));
  pause_->setCheckable(true);
  pause_->setToolTip(
      QStringLiteral("Freeze the list; frames arriving meanwhile are kept and shown on resume"));
  clear_ = new QPushButton(QStringLiteral("Clear"));
  clear_->setObjectName(QStringLiteral("canClear"));
  follow_ = new QCheckBox(QStringLiteral("Follow newest"));
  follow_->setObjectName(QStringLiteral("canFollow"));
  follow_->setChecked(true);
  node_ = new QComboBox;
  node_->setObjectName(QStringLiteral("canNodeFilter"));
  export_ = new QPushButton(QStringLiteral("Export shown\u2026"));
  export_->setObjectName(QStringLiteral("canExport"));
  export_->setToolTip(QStringLiteral("Write the frames shown (after the filter) as a candump log"));
  import_ = new QPushButton(QStringLiteral("Import log\u2026"));
  import_->setObjectName(QStringLiteral("canImport"));
  import_->setToolTip(QStringLiteral("Show a recorded candump log offline"));
  live_ = new QPushButton(QStringLiteral("Back to live"));
  live_->setObjectName(QStringLiteral("canBackToLive"));

  auto* top = new QHBoxLayout;
  top->addWidget(pause_);
  top->addWidget(clear_);
  top->addWidget(follow_);
  top->addSpacing(16);
  top->addWidget(new QLabel(QStringLiteral("Node:")));
  top->addWidget(node_);
  top->addStretch(1);
  top->addWidget(export_);
  top->addWidget(import_);
  top->addWidget(live_);
  auto* services = new QHBoxLayout;
  services->addWidget(new QLabel(QStringLiteral("Services:")));
  for (int g = 0; g < kCanServiceGroups; ++g) {
    auto* box = new QCheckBox(QString::fromLatin1(toString(CanServiceGroup(g))));
    box->setObjectName(
        QStringLiteral("canService_%1").arg(QString::fromLatin1(toString(CanServiceGroup(g)))));
    box->setChecked(true);
    groups_[std::size_t(g)] = box;
    services->addWidget(box);
    connect(box, &QCheckBox::toggled, this, &CanMonitorPanel::applyFilter);
  }
  services->addStretch(1);

  source_ = new QLabel;
  source_->setObjectName(QStringLiteral("canSource"));
  source_->setTextFormat(Qt::RichText);
  error_ = new QLabel;
  error_->setObjectName(QStringLiteral("canError"));
  error_->setStyleSheet(QStringLiteral("color: #c0171d; font-weight: bold;"));
  error_->setWordWrap(true);
  error_->hide();

  // Frame list.
  view_ = new QTableView;
  view_->setObjectName(QStringLiteral("canFrames"));
  view_->setModel(&model_);
  view_->setFont(monospaceFont(0));
  view_->verticalHeader()->hide();
  view_->verticalHeader()->setSectionResizeMode(QHeaderView::Fixed);
  view_->verticalHeader()->setDefaultSectionSize(QFontMetrics(view_->font()).height() + 4);
  view_->setSelectionBehavior(QAbstractItemView::SelectRows);
  view_->setAlternatingRowColors(true);
  view_->setWordWrap(false);
  QHeaderView* h = view_->horizontalHeader();
  h->setSectionResizeMode(QHeaderView::Interactive);
  const QFontMetrics fm(view_->font());
  h->resizeSection(CanMonitorModel::ColTime,
                   fm.horizontalAdvance(QStringLiteral("00000.000000")) + 16);
  h->resizeSection(CanMonitorModel::ColBus, fm.horizontalAdvance(QStringLiteral("can0000")) + 16);
  h->resizeSection(CanMonitorModel::ColDir, fm.horizontalAdvance(QStringLiteral("Dir")) + 16);
  h->resizeSection(CanMonitorModel::ColId,
                   fm.horizontalAdvance(QStringLiteral("ERR 00000000")) + 12);
  h->resizeSection(CanMonitorModel::ColService,
                   fm.horizontalAdvance(QStringLiteral("heartbeat")) + 16);
  h->resizeSection(CanMonitorModel::ColData,
                   fm.horizontalAdvance(QStringLiteral("[FD] 00 00 00 00 00 00 00 00")) + 16);
  h->setSectionResizeMode(CanMonitorModel::ColMeaning, QHeaderView::Stretch);
  h->setStretchLastSection(false);

  // Rates and counters.
  rates_ = new QTableWidget(kCanServiceGroups + 1, 1);
  rates_->setObjectName(QStringLiteral("canRates"));
  rates_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  rates_->setSelectionMode(QAbstractItemView::NoSelection);
  rates_->setFocusPolicy(Qt::NoFocus);
  QStringList rows;
  for (int g = 0; g < kCanServiceGroups; ++g)
    rows << QString::fromLatin1(toString(CanServiceGroup(g)));
  rows << QStringLiteral("all");
  rates_->setVerticalHeaderLabels(rows);
  rates_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  rates_->verticalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  rates_->setVerticalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  rates_->setSizeAdjustPolicy(QAbstractScrollArea::AdjustToContents);
  rates_->setSizePolicy(QSizePolicy::Preferred, QSizePolicy::Fixed);
  counters_ = new QLabel;
  counters_->setObjectName(QStringLiteral("canCounters"));
  counters_->setTextFormat(Qt::RichText);
  counters_->setWordWrap(true);
  counters_->setAlignment(Qt::AlignTop | Qt::AlignLeft);
  auto* rate_box = new QGroupBox(QStringLiteral("Frame rates [frames/s], newest 1 s"));
  auto* rl = new QVBoxLayout(rate_box);
  rl->addWidget(rates_);
  auto* counter_box = new QGroupBox(QStringLiteral("Bus counters (since connect)"));
  auto* cl = new QVBoxLayout(counter_box);
  cl->addWidget(counters_);
  auto* side = new QWidget;
  auto* sl = new QVBoxLayout(side);
  sl->setContentsMargins(0, 0, 0, 0);
  sl->addWidget(rate_box);
  sl->addWidget(counter_box);
  sl->addStretch(1);

  auto* split = new QSplitter(Qt::Horizontal);
  split->addWidget(view_);
  split->addWidget(side);
  split->setStretchFactor(0, 4);
  split->setStretchFactor(1, 1);
  split->setSizes({1150, 420});

  status_ = new QLabel;
  status_->setObjectName(QStringLiteral("canStatus"));

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(top);
  layout->addLayout(services);
  layout->addWidget(source_);
  layout->addWidget(error_);
  layout->addWidget(split, 1);
  layout->addWidget(status_);

  rate_timer_ = new QTimer(this);
  rate_timer_->setInterval(500);
  connect(rate_timer_, &QTimer::timeout, this, [this] {
    if (isVisible()) refreshRates();
  });
  rate_timer_->start();

  connect(pause_, &QPushButton::toggled, this, &CanMonitorPanel::setPaused);
  connect(clear_, &QPushButton::clicked, this, [this] {
    model_.clear();
    model_.setBusNames(offline_ ? model_.busNames() : link_.busNames());
    refreshRates();
  });
  connect(node_, &QComboBox::currentIndexChanged, this, &CanMonitorPanel::applyFilter);
  connect(export_, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getSaveFileName(
        this, QStringLiteral("Export candump log"), QStringLiteral("hapticon-can.log"),
        QStringLiteral("candump logs (*.log);;All files (*)"));
    if (path.isEmpty()) return;
    const QString error = exportTo(path);
    if (!error.isEmpty()) QMessageBox::warning(this, QStringLiteral("Export failed"), error);
  });
  connect(import_, &QPushButton::clicked, this, [this] {
    const QString path =
        QFileDialog::getOpenFileName(this, QStringLiteral("Import candump log"), QString(),
                                     QStringLiteral("candump logs (*.log);;All files (*)"));
    if (path.isEmpty()) return;
    const QString error = importFrom(path);
    if (!error.isEmpty()) QMessageBox::warning(this, QStringLiteral("Import failed"), error);
  });
  connect(live_, &QPushButton::clicked, this, &CanMonitorPanel::backToLive);
  connect(&link_, &CanopenLink::framesArrived, this, &CanMonitorPanel::onFrames);
  connect(&link_, &CanopenLink::activeChanged, this, &CanMonitorPanel::onActiveChanged);
  connect(&link_, &CanopenLink::statusUpdated, this, [this] {
    if (isVisible()) refreshSource();
  });
  connect(&model_, &CanMonitorModel::framesAdded, this, [this] {
    if (follow_->isChecked() && !model_.paused()) view_->scrollToBottom();
  });
  fillNodes();
  refreshSource();
  refreshRates();
}

void CanMonitorPanel::fillNodes() {
  const int current = node_->currentIndex() >= 0 ? node_->currentData().toInt() : -1;
  QSignalBlocker block(node_);
  node_->clear();
  node_->addItem(QStringLiteral("all nodes"), -1);
  node_->addItem(QStringLiteral("broadcasts (NMT, SYNC)"), 0);
  // Nodes of the connected master's mapping first, by joint.
  std::array<QString, 128> names{};
  if (device::CanopenDevice* dev = link_.device()) {
    for (const device::BusMapping& b : dev->mapping().buses)
      for (const device::DriveMapping& d : b.drives)
        names[std::size_t(d.node_id)] = QStringLiteral("node %1 (J%2, %3)")
                                            .arg(d.node_id)
                                            .arg(d.joint + 1)
                                            .arg(QString::fromStdString(b.interface_name));
  }
  for (int n = 1; n <= 127; ++n)
    node_->addItem(
        names[std::size_t(n)].isEmpty() ? QStringLiteral("node %1").arg(n) : names[std::size_t(n)],
        n);
  const int i = node_->findData(current);
  node_->setCurrentIndex(i >= 0 ? i : 0);
}

void CanMonitorPanel::setPaused(bool paused) {
  if (pause_->isChecked() != paused) {
    QSignalBlocker block(pause_);
    pause_->setChecked(paused);
  }
  pause_->setText(paused ? QStringLiteral("Resume") : QStringLiteral("Pause"));
  model_.setPaused(paused);
  if (!paused && follow_->isChecked()) view_->scrollToBottom();
  refreshStatusLine();
}

void CanMonitorPanel::setNodeFilter(int node) {
  const int i = node_->findData(node);
  if (i >= 0) node_->setCurrentIndex(i);
}

void CanMonitorPanel::setGroupFilter(CanServiceGroup group, bool shown) {
  groups_[std::size_t(group)]->setChecked(shown);
}

void CanMonitorPanel::applyFilter() {
  CanFrameFilter f;
  f.node = node_->currentData().toInt();
  for (int g = 0; g < kCanServiceGroups; ++g)
    f.setGroup(CanServiceGroup(g), groups_[std::size_t(g)]->isChecked());
  model_.setFilter(f);
  if (follow_->isChecked()) view_->scrollToBottom();
  refreshStatusLine();
}

void CanMonitorPanel::onFrames(const std::vector<device::TimedFrame>& frames) {
  if (offline_) {
    live_ignored_ += frames.size();
    return;
  }
  model_.append(frames);
  if (isVisible()) refreshStatusLine();
}

void CanMonitorPanel::onActiveChanged(bool active) {
  if (active && !offline_) {
    model_.clear();
    model_.setBusNames(link_.busNames());
  }
  fillNodes();
  refreshSource();
  refreshRates();
}

void CanMonitorPanel::showError(const QString& text) {
  error_->setText(text);
  error_->setVisible(!text.isEmpty());
}

QString CanMonitorPanel::exportTo(const QString& path) {
  QFile file(path);
  if (!file.open(QIODevice::WriteOnly | QIODevice::Truncate | QIODevice::Text)) {
    const QString error = QStringLiteral("%1: cannot write: %2").arg(path, file.errorString());
    showError(error);
    return error;
  }
  const std::string text = model_.exportCandump();
  if (file.write(text.data(), qint64(text.size())) != qint64(text.size())) {
    const QString error = QStringLiteral("%1: write failed: %2").arg(path, file.errorString());
    showError(error);
    return error;
  }
  showError({});
  status_->setText(QStringLiteral("Exported %1 frames to %2").arg(model_.rowCount()).arg(path));
  return {};
}

QString CanMonitorPanel::importFrom(const QString& path) {
  // core::readInputFile refuses a pipe, a directory or an oversized file without blocking.
  std::string bytes;
  try {
    bytes = core::readInputFile(path.toStdString(), core::kMaxCandumpFileBytes, "a candump log");
  } catch (const core::InputFileError& e) {
    const QString error = QString::fromStdString(e.what());
    showError(error);
    return error;
  }
  const QString error = model_.importCandump(bytes);
  if (!error.isEmpty()) {
    const QString full = QStringLiteral("%1: %2").arg(QFileInfo(path).fileName(), error);
    showError(full);
    return full;
  }
  showError({});
  offline_ = true;
  offline_file_ = path;
  live_ignored_ = 0;
  if (model_.paused()) setPaused(false);
  applyFilter();
  view_->scrollToTop();
  refreshSource();
  refreshRates();
  return {};
}

void CanMonitorPanel::backToLive() {
  if (!offline_) return;
  offline_ = false;
  offline_file_.clear();
  model_.clear();
  model_.setBusNames(link_.busNames());
  showError({});
  refreshSource();
  refreshRates();
}

QString CanMonitorPanel::sourceText() const {
  return source_->text();
}

void CanMonitorPanel::refreshSource() {
  live_->setEnabled(offline_);
  if (offline_) {
    source_->setText(
        QStringLiteral("<b>Offline:</b> %1 &mdash; %2 frames on %3 bus(es); live frames not "
                       "shown (%4 since import)")
            .arg(offline_file_.toHtmlEscaped())
            .arg(model_.keptCount())
            .arg(model_.busNames().size())
            .arg(live_ignored_));
    return;
  }
  if (!link_.active()) {
    source_->setText(
        QStringLiteral("<b>Live:</b> not connected to a CANopen device (Device tab: backend "
                       "CANopen, Connect) &mdash; or import a candump log"));
    return;
  }
  QStringList buses;
  const std::vector<std::string>& names = link_.busNames();
  const std::vector<std::string>& ends = link_.endpoints();
  for (std::size_t i = 0; i < names.size(); ++i) {
    const QString name = QString::fromStdString(names[i]);
    const QString end = i < ends.size() ? QString::fromStdString(ends[i]) : name;
    buses << (end == name ? name : QStringLiteral("%1 = %2").arg(name, end)).toHtmlEscaped();
  }
  const device::CanopenStatus& s = link_.status();
  source_->setText(QStringLiteral("<b>Live:</b> CANopen master, %1 &mdash; cycle %2%3")
                       .arg(buses.join(QStringLiteral(", ")))
                       .arg(s.cycle)
                       .arg(s.fault ? QStringLiteral(", <span style='color:#c0171d'><b>fault: "
                                                     "%1</b></span>")
                                          .arg(QString::fromUtf8(s.fault_reason).toHtmlEscaped())
                                    : QString()));
}

void CanMonitorPanel::refreshStatusLine() {
  QString text = QStringLiteral("Showing %1 of %2 kept frames (capacity %3")
                     .arg(model_.rowCount())
                     .arg(model_.keptCount())
                     .arg(model_.capacity());
  if (model_.evicted() > 0) text += QStringLiteral(", %1 older evicted").arg(model_.evicted());
  text += QLatin1Char(')');
  if (model_.paused()) {
    text += QStringLiteral("  |  PAUSED: %1 frames waiting").arg(model_.pendingCount());
    if (model_.pendingDropped() > 0)
      text += QStringLiteral(" (%1 dropped)").arg(model_.pendingDropped());
  }
  if (!offline_ && link_.framesDropped() > 0)
    text += QStringLiteral("  |  master's frame log dropped %1").arg(link_.framesDropped());
  status_->setText(text);
}

void CanMonitorPanel::refreshRates() {
  const CanRateMeter& m = model_.rates();
  const std::vector<std::string>& names = offline_ ? model_.busNames() : link_.busNames();
  const int buses = std::max(m.busCount(), int(names.size()));
  const int cols = std::max(buses, 1);
  if (rates_->columnCount() != cols) rates_->setColumnCount(cols);
  QStringList headers;
  for (int b = 0; b < cols; ++b)
    headers << (b < int(names.size()) ? QString::fromStdString(names[std::size_t(b)])
                                      : QStringLiteral("can%1").arg(b));
  rates_->setHorizontalHeaderLabels(headers);
  for (int b = 0; b < cols; ++b) {
    for (int g = 0; g <= kCanServiceGroups; ++g) {
      const double hz = g < kCanServiceGroups ? m.rate(b, CanServiceGroup(g)) : m.busRate(b);
      QTableWidgetItem* item = rates_->item(g, b);
      if (item == nullptr) {
        item = new QTableWidgetItem;
        item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
        rates_->setItem(g, b, item);
      }
      item->setText(rateText(hz));
    }
  }
  // Counters of the live master.
  if (!offline_ && link_.hasStatus() && link_.status().bus_count > 0) {
    const device::CanopenStatus& s = link_.status();
    QString html = QStringLiteral(
        "<table cellspacing='4'><tr><th align='left'>bus</th><th>tx</th>"
        "<th>rx</th><th>errors</th><th>dropped</th><th>malformed"
        "</th><th align='left'>state</th></tr>");
    for (int b = 0; b < s.bus_count; ++b) {
      const device::BusStatusView& v = s.buses[std::size_t(b)];
      const QString name = b < int(names.size()) ? QString::fromStdString(names[std::size_t(b)])
                                                 : QStringLiteral("can%1").arg(b);
      const QString state = !v.connected ? QStringLiteral("<span style='color:#c0171d'>lost</span>")
                            : v.bus_off
                                ? QStringLiteral("<span style='color:#c0171d'>bus-off</span>")
                                : QStringLiteral("<span style='color:#1b7a2e'>ok</span>");
      html += QStringLiteral(
                  "<tr><td>%1</td><td align='right'>%2</td><td align='right'>%3</td>"
                  "<td align='right'>%4</td><td align='right'>%5</td>"
                  "<td align='right'>%6</td><td>&nbsp;%7</td></tr>")
                  .arg(name.toHtmlEscaped())
                  .arg(v.counters.tx_frames)
                  .arg(v.counters.rx_frames)
                  .arg(v.counters.rx_errors + v.counters.io_errors)
                  .arg(v.counters.tx_dropped)
                  .arg(v.counters.malformed)
                  .arg(state);
    }
    html += QStringLiteral("</table>");
    counters_->setText(html);
  } else {
    counters_->setText(offline_ ? QStringLiteral("Offline log: no live counters")
                                : QStringLiteral("Not connected"));
  }
  refreshStatusLine();
}

void addCanMonitor(MainWindow& window, EngineController& controller) {
  window.addPanel(QString::fromLatin1(CanMonitorPanel::kId), QStringLiteral("CAN"),
                  new CanMonitorPanel(canopenLink(controller)));
}

QString connectCanopenFromCommandLine(MainWindow& window, const QStringList& endpoints,
                                      double rate_hz, bool lockstep) {
  auto* device = qobject_cast<DevicePanel*>(window.panel(QString::fromLatin1(DevicePanel::kId)));
  if (device == nullptr) return QStringLiteral("the Device panel is missing");
  CanopenSettingsForm* form = device->canopenForm();
  if (!device->selectBackend(form->backendName())) return QStringLiteral("no CANopen form");
  if (!endpoints.isEmpty()) {
    if (endpoints.size() != form->busCount()) {
      return QStringLiteral(
                 "--can: %1 endpoint(s) given, the description's CAN mapping has %2 "
                 "buses (one each, comma-separated)")
          .arg(endpoints.size())
          .arg(form->busCount());
    }
    form->setEndpoints(endpoints);
  }
  form->setRate(rate_hz);
  form->setLockstep(lockstep);
  return device->connectSelected();
}

}  // namespace hapticon::ui
