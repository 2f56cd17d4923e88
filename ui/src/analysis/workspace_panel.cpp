// SPDX-License-Identifier: MIT
#include "hapticon/ui/analysis/workspace_panel.hpp"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFontMetrics>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPainter>
#include <QPixmap>
#include <QSpinBox>
#include <QTimer>
#include <QVBoxLayout>
#include <functional>

#ifdef HAPTICON_HAVE_DATAVIS
#include <Q3DCamera>
#include <Q3DScatter>
#include <Q3DScene>
#include <Q3DTheme>
#include <QScatter3DSeries>
#include <QScatterDataProxy>
#include <QValue3DAxis>
#endif

#include "hapticon/ui/analysis/analysis_panel_frame.hpp"
#include "hapticon/ui/analysis/analysis_plots.hpp"
#include "hapticon/ui/analysis/analysis_run_bar.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/shell/panel_busy.hpp"
#include "hapticon/ui/shell/style.hpp"

namespace hapticon::ui {

namespace {
constexpr std::size_t kMax3dPoints = 100'000;
constexpr int kCloudClasses = 8;  // colour classes of the 3D cloud
constexpr int kSnapshotDelayMs = 250;

}  // namespace

// The 3D slot: the graph's window container (and legend) over a widget that paints the graph's
// last rendering where the container is. On screen the native OpenGL window covers that
// picture; QWidget::grab (the window screenshot, the PNG export) skips native windows, so the
// picture shows there instead of a blank.
class Graph3dSlot : public QWidget {
 public:
  using QWidget::QWidget;
  void setSnapshot(QImage image, QRect where) {
    snapshot_ = std::move(image);
    where_ = where;
    update();
  }
  std::function<void()> on_resize;

 protected:
  void paintEvent(QPaintEvent* /*event*/) override {
    if (snapshot_.isNull()) return;
    QPainter painter(this);
    painter.drawImage(where_, snapshot_);
  }
  void resizeEvent(QResizeEvent* event) override {
    QWidget::resizeEvent(event);
    if (on_resize) on_resize();
  }

 private:
  QImage snapshot_;
  QRect where_;
};

WorkspacePanel::WorkspacePanel(DeviceSession& session, QWidget* parent)
    : QWidget(parent), session_(session) {
  auto* layout = new QHBoxLayout(this);
  frame_ = new AnalysisPanelFrame(vm_.runner(), this);
  layout->addWidget(frame_);
  buildSettings();

  QWidget* views_area = frame_->viewsArea();
  auto* right = new QVBoxLayout(views_area);
  right->setContentsMargins(0, 0, 0, 0);
  coverage_ = new QLabel(views_area);
  coverage_->setWordWrap(true);
  QFont bold = coverage_->font();
  bold.setBold(true);
  coverage_->setFont(bold);
  right->addWidget(coverage_);
  auto* grid = new QGridLayout;
  const std::array<Plane, 3> planes{Plane::XY, Plane::YZ, Plane::ZX};
  for (std::size_t i = 0; i < 3; ++i) {
    views_[i] = new GridMapView(views_area);
    views_[i]->setEmptyText(QStringLiteral("No result yet: press Run."));
    views_[i]->setTitle(QStringLiteral("Projection on %1").arg(planeName(planes[i])));
  }
  // 3D slot: only with a working OpenGL; Data Visualization must not be touched otherwise.
  QWidget* slot = nullptr;
#ifdef HAPTICON_HAVE_DATAVIS
  if (openGlAvailable()) {
    auto* scatter = new Q3DScatter;
    scatter->setOptimizationHints(QAbstract3DGraph::OptimizationStatic);
    scatter->setShadowQuality(QAbstract3DGraph::ShadowQualityNone);
    scatter->axisX()->setTitle(QStringLiteral("x [mm]"));
    scatter->axisY()->setTitle(QStringLiteral("z [mm]"));
    scatter->axisZ()->setTitle(QStringLiteral("y [mm]"));
    for (QValue3DAxis* a : {scatter->axisX(), scatter->axisY(), scatter->axisZ()}) {
      a->setTitleVisible(true);
      a->setLabelFormat(QStringLiteral("%.0f"));
    }
    // Axis labels are textures scaled with the font: a large font keeps them readable at the
    // slot's size; no label boxes.
    Q3DTheme* theme = scatter->activeTheme();
    QFont font = theme->font();
    font.setPointSize(44);
    theme->setFont(font);
    theme->setLabelBackgroundEnabled(false);
    scatter->scene()->activeCamera()->setCameraPreset(Q3DCamera::CameraPresetIsometricLeftHigh);
    // One series per class of the colour quantity (a series has one colour in Qt 6.4).
    for (int k = 0; k < kCloudClasses; ++k) {
      auto* series = new QScatter3DSeries;
      series->setMesh(QAbstract3DSeries::MeshPoint);
      series->setItemSize(0.05f);
      series->setBaseColor(colourRamp((double(k) + 0.5) / double(kCloudClasses)));
      scatter->addSeries(series);
    }
    slot3d_ = new Graph3dSlot(views_area);
    slot = slot3d_;
    auto* row = new QHBoxLayout(slot);
    row->setContentsMargins(0, 0, 0, 0);
    view3d_ = QWidget::createWindowContainer(scatter, slot);
    view3d_->setMinimumSize(260, 220);
    legend3d_ = new QLabel(slot);
    legend3d_->setTextFormat(Qt::RichText);
    legend3d_->setAlignment(Qt::AlignLeft | Qt::AlignVCenter);
    // A fixed width, so that new legend text never moves the graph under its snapshot.
    const QFontMetrics fm(legend3d_->font());
    legend3d_->setFixedWidth(fm.horizontalAdvance(QStringLiteral("MMM 000.00 \u2013 000.00")));
    row->addWidget(view3d_, 1);
    row->addWidget(legend3d_);
    graph_ = scatter;
    has3d_ = true;
    snapshot_timer_ = new QTimer(this);
    snapshot_timer_->setSingleShot(true);
    snapshot_timer_->setInterval(kSnapshotDelayMs);
    connect(snapshot_timer_, &QTimer::timeout, this, [this] { renderSnapshot(); });
    slot3d_->on_resize = [this] { snapshot_timer_->start(); };
    Q3DCamera* camera = scatter->scene()->activeCamera();
    for (auto signal : {&Q3DCamera::xRotationChanged, &Q3DCamera::yRotationChanged}) {
      connect(camera, signal, snapshot_timer_, qOverload<>(&QTimer::start));
    }
    connect(camera, &Q3DCamera::zoomLevelChanged, snapshot_timer_, qOverload<>(&QTimer::start));
  }
#endif
  if (!has3d_) {
    auto* notice = new QLabel(QString::fromLatin1(kNo3dNotice), views_area);
    notice->setAlignment(Qt::AlignCenter);
    notice->setWordWrap(true);
    notice->setFrameShape(QFrame::StyledPanel);
    notice->setMinimumSize(260, 120);
    view3d_ = notice;
    slot = notice;
  }
  grid->addWidget(slot, 0, 0);
  grid->addWidget(views_[0], 0, 1);
  grid->addWidget(views_[1], 1, 0);
  grid->addWidget(views_[2], 1, 1);
  for (int i = 0; i < 2; ++i) {
    grid->setColumnStretch(i, 1);
    grid->setRowStretch(i, 1);
  }
  right->addLayout(grid, 1);

  connect(&vm_, &WorkspaceViewModel::resultChanged, this, [this] {
    stale_ = false;
    refreshViews();
    refresh3d();
  });
  connect(&vm_.runner(), &AnalysisRunner::busyChanged, this,
          [this](bool busy) { setPanelBusy(this, busy); });
  connect(frame_->runBar(), &AnalysisRunBar::runRequested, this, [this] { startRun(); });
  connect(&session_, &DeviceSession::modelChanged, this, [this] {
    if (!vm_.result()) return;
    stale_ = true;
    frame_->runBar()->setStatus(
        QStringLiteral("The device description changed: the views show the "
                       "previous device; press Run to update."));
  });
  refreshViews();
}

AnalysisRunBar* WorkspacePanel::runBar() const {
  return frame_->runBar();
}

QWidget* WorkspacePanel::viewsArea() const {
  return frame_->viewsArea();
}

void WorkspacePanel::buildSettings() {
  auto* settings = new QGroupBox(QStringLiteral("Monte Carlo (joint space, uniform)"));
  auto* form = new QFormLayout(settings);
  const core::WorkspaceSettings& s = vm_.settings();
  const auto run = AnalysisPanelFrame::addRunFields(form, QStringLiteral("Samples"), 1000, 100'000,
                                                    s.samples, s.seed, s.threads);
  samples_ = run.samples;
  seed_ = run.seed;
  threads_ = run.threads;
  cond_ = AnalysisPanelFrame::addCondField(form, s.cond_max);
  voxel_ = new QDoubleSpinBox(settings);
  voxel_->setRange(0.5, 50.0);
  voxel_->setDecimals(1);
  voxel_->setSuffix(QStringLiteral(" mm"));
  voxel_->setValue(s.voxel * 1000.0);
  form->addRow(QStringLiteral("Voxel edge"), voxel_);
  frame_->addSettings(settings);

  auto* display = new QGroupBox(QStringLiteral("Display"));
  auto* dform = new QFormLayout(display);
  point_box_ = new QComboBox(display);
  point_box_->addItem(QStringLiteral("platform centre"));
  point_box_->addItem(QStringLiteral("handle point"));
  colour_box_ = new QComboBox(display);
  colour_box_->addItem(QStringLiteral("condition number cond(J_d)"));
  colour_box_->addItem(QStringLiteral("wrist range (handle) [\u00b0]"));
  colour_box_->setToolTip(QStringLiteral(
      "Wrist range: at each handle position, the smallest of the reached q4, q5, q6 ranges (the "
      "rotation reachable about every wrist axis), mean over the projected cells."));
  dform->addRow(QStringLiteral("Points"), point_box_);
  dform->addRow(QStringLiteral("Colour by"), colour_box_);
  frame_->addControl(display);
  connect(point_box_, &QComboBox::currentIndexChanged, this, [this] {
    refreshViews();
    refresh3d();
  });
  connect(colour_box_, &QComboBox::currentIndexChanged, this, [this] {
    refreshViews();
    refresh3d();
  });

  frame_->addExport(QStringLiteral("Samples CSV\u2026"), QStringLiteral("Export samples"),
                    QStringLiteral("workspace.csv"), QStringLiteral("CSV (*.csv)"),
                    [this](const QString& path) { return vm_.exportCsv(path); });
  frame_->addExport(QStringLiteral("Views PNG\u2026"), QStringLiteral("Export views"),
                    QStringLiteral("workspace.png"), QStringLiteral("PNG (*.png)"),
                    [this](const QString& path) { return exportPng(path); });
  summary_ = frame_->addSummary();
}

CloudPoint WorkspacePanel::point() const {
  return point_box_->currentIndex() == 1 ? CloudPoint::Handle : CloudPoint::Platform;
}

ColourQuantity WorkspacePanel::quantity() const {
  return colour_box_->currentIndex() == 1 ? ColourQuantity::Orientation : ColourQuantity::Condition;
}

bool WorkspacePanel::startRun() {
  core::WorkspaceSettings& s = vm_.settings();
  s.samples = std::uint64_t(samples_->value());
  s.seed = std::uint64_t(seed_->value());
  s.threads = unsigned(threads_->value());
  s.cond_max = cond_->value();
  s.voxel = voxel_->value() / 1000.0;
  return vm_.run(session_.model());
}

void WorkspacePanel::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  if (!auto_started_ && !vm_.result() && !vm_.busy()) {
    auto_started_ = true;
    startRun();
  }
}

void WorkspacePanel::refreshViews() {
  // Orientation is mapped over the handle position only.
  const ColourQuantity q = quantity();
  const CloudPoint p = q == ColourQuantity::Orientation ? CloudPoint::Handle : point();
  const std::array<Plane, 3> planes{Plane::XY, Plane::YZ, Plane::ZX};
  const QString what = p == CloudPoint::Handle ? QStringLiteral("handle points")
                                               : QStringLiteral("platform centres");
  for (std::size_t i = 0; i < 3; ++i) {
    views_[i]->setTitle(QStringLiteral("%1 projected on %2").arg(what, planeName(planes[i])));
    views_[i]->setImage(vm_.projection(planes[i], p, q));
    views_[i]->setOutlines(vm_.requiredOutline(planes[i], p));
  }
  coverage_->setText(vm_.result() ? vm_.coverageText(p) : QString());
  summary_->setText(vm_.summaryText(p));
}

void WorkspacePanel::refresh3d() {
#ifdef HAPTICON_HAVE_DATAVIS
  if (!has3d_ || graph_ == nullptr) return;
  auto* scatter = static_cast<Q3DScatter*>(graph_);
  const WorkspaceViewModel::CloudClasses classes =
      vm_.cloudClasses(point(), quantity(), kMax3dPoints, kCloudClasses);
  const QList<QScatter3DSeries*> series = scatter->seriesList();
  const double width = (classes.hi - classes.lo) / double(kCloudClasses);
  QString legend =
      QStringLiteral("<b>%1</b><table cellspacing=\"1\">").arg(classes.value_title.toHtmlEscaped());
  for (int k = 0; k < kCloudClasses && k < int(series.size()); ++k) {
    auto* array = new QScatterDataArray;
    if (std::size_t(k) < classes.points.size()) {
      const auto& pts = classes.points[std::size_t(k)];
      array->reserve(qsizetype(pts.size()));
      // Data Visualization's Y axis is vertical: show z up, x and y across.
      for (const auto& pt : pts)
        array->append(QScatterDataItem(QVector3D(pt[0], pt[2], pt[1])));
    }
    const double a = classes.lo + width * double(k);
    const double b = classes.lo + width * double(k + 1);
    const QString range = QStringLiteral("%1 \u2013 %2").arg(a, 0, 'f', 2).arg(b, 0, 'f', 2);
    series[k]->setName(range);
    series[k]->dataProxy()->resetArray(array);
  }
  for (int k = kCloudClasses - 1; k >= 0; --k) {
    const double a = classes.lo + width * double(k);
    const double b = classes.lo + width * double(k + 1);
    legend += QStringLiteral(
                  "<tr><td style=\"background-color:%1\">&nbsp;&nbsp;&nbsp;</td>"
                  "<td>%2 \u2013 %3</td></tr>")
                  .arg(colourRamp((double(k) + 0.5) / double(kCloudClasses)).name())
                  .arg(a, 0, 'f', 2)
                  .arg(b, 0, 'f', 2);
  }
  legend += QStringLiteral("</table>");
  legend3d_->setText(classes.total() > 0 ? legend : QString());
  renderSnapshot();
#endif
}

void WorkspacePanel::renderSnapshot() {
#ifdef HAPTICON_HAVE_DATAVIS
  if (!has3d_ || graph_ == nullptr || view3d_->width() <= 0 || view3d_->height() <= 0) return;
  slot3d_->layout()->activate();  // the container's geometry as it will be painted
  auto* scatter = static_cast<Q3DScatter*>(graph_);
  QImage image = scatter->renderToImage(0, view3d_->size() * view3d_->devicePixelRatio());
  image.setDevicePixelRatio(view3d_->devicePixelRatio());
  slot3d_->setSnapshot(std::move(image), view3d_->geometry());
#endif
}

int WorkspacePanel::shown3dPoints() const {
#ifdef HAPTICON_HAVE_DATAVIS
  if (has3d_ && graph_ != nullptr) {
    const auto* scatter = static_cast<const Q3DScatter*>(graph_);
    int n = 0;
    for (const QScatter3DSeries* series : scatter->seriesList())
      n += int(series->dataProxy()->itemCount());
    return n;
  }
#endif
  return 0;
}

QString WorkspacePanel::exportPng(const QString& path) {
  renderSnapshot();  // the 3D slot paints it where QWidget::grab leaves the GL window blank
  return frame_->saveViewsPng(path);
}

}  // namespace hapticon::ui
