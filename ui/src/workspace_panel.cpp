#include "hapticon/ui/workspace_panel.hpp"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QMessageBox>
#include <QPixmap>
#include <QPushButton>
#include <QScrollArea>
#include <QSpinBox>
#include <QVBoxLayout>
#include <limits>

#ifdef HAPTICON_HAVE_DATAVIS
#include <Q3DScatter>
#include <QScatter3DSeries>
#include <QScatterDataProxy>
#include <QValue3DAxis>
#endif

#include "hapticon/ui/analysis_plots.hpp"
#include "hapticon/ui/analysis_run_bar.hpp"
#include "hapticon/ui/device_session.hpp"
#include "hapticon/ui/panel_busy.hpp"
#include "hapticon/ui/style.hpp"

namespace hapticon::ui {

namespace {
constexpr int kLeftWidth = 330;
constexpr std::size_t kMax3dPoints = 100'000;
}  // namespace

WorkspacePanel::WorkspacePanel(DeviceSession& session, QWidget* parent)
    : QWidget(parent), session_(session) {
  auto* layout = new QHBoxLayout(this);
  auto* scroll = new QScrollArea(this);
  scroll->setWidget(buildSettings());
  scroll->setWidgetResizable(true);
  scroll->setFixedWidth(kLeftWidth + 20);
  scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  layout->addWidget(scroll);

  views_area_ = new QWidget(this);
  auto* right = new QVBoxLayout(views_area_);
  right->setContentsMargins(0, 0, 0, 0);
  coverage_ = new QLabel(views_area_);
  coverage_->setWordWrap(true);
  QFont bold = coverage_->font();
  bold.setBold(true);
  coverage_->setFont(bold);
  right->addWidget(coverage_);
  auto* grid = new QGridLayout;
  const std::array<Plane, 3> planes{Plane::XY, Plane::YZ, Plane::ZX};
  for (std::size_t i = 0; i < 3; ++i) {
    views_[i] = new GridMapView(views_area_);
    views_[i]->setEmptyText(QStringLiteral("No result yet: press Run."));
    views_[i]->setTitle(QStringLiteral("Projection on %1").arg(planeName(planes[i])));
  }
  // 3D slot: only with a working OpenGL; Data Visualization must not be touched otherwise.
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
    }
    auto* series = new QScatter3DSeries;
    series->setMesh(QAbstract3DSeries::MeshPoint);
    series->setItemSize(0.05f);
    series->setBaseColor(palette::kUpperArm);
    scatter->addSeries(series);
    view3d_ = QWidget::createWindowContainer(scatter, views_area_);
    view3d_->setMinimumSize(260, 220);
    graph_ = scatter;
    has3d_ = true;
  }
#endif
  if (!has3d_) {
    auto* notice = new QLabel(QString::fromLatin1(kNo3dNotice), views_area_);
    notice->setAlignment(Qt::AlignCenter);
    notice->setWordWrap(true);
    notice->setFrameShape(QFrame::StyledPanel);
    notice->setMinimumSize(260, 120);
    view3d_ = notice;
  }
  grid->addWidget(view3d_, 0, 0);
  grid->addWidget(views_[0], 0, 1);
  grid->addWidget(views_[1], 1, 0);
  grid->addWidget(views_[2], 1, 1);
  right->addLayout(grid, 1);
  layout->addWidget(views_area_, 1);

  connect(&vm_, &WorkspaceViewModel::resultChanged, this, [this] {
    stale_ = false;
    refreshViews();
    refresh3d();
  });
  connect(&vm_.runner(), &AnalysisRunner::busyChanged, this,
          [this](bool busy) { setPanelBusy(this, busy); });
  connect(run_bar_, &AnalysisRunBar::runRequested, this, [this] { startRun(); });
  connect(&session_, &DeviceSession::modelChanged, this, [this] {
    if (!vm_.result()) return;
    stale_ = true;
    run_bar_->setStatus(
        QStringLiteral("The device description changed: the views show the "
                       "previous device; press Run to update."));
  });
  refreshViews();
}

QWidget* WorkspacePanel::buildSettings() {
  auto* box = new QWidget;
  box->setMaximumWidth(kLeftWidth);
  auto* v = new QVBoxLayout(box);
  auto* settings = new QGroupBox(QStringLiteral("Monte Carlo (joint space, uniform)"), box);
  auto* form = new QFormLayout(settings);
  const core::WorkspaceSettings& s = vm_.settings();
  samples_ = new QSpinBox(settings);
  samples_->setRange(1000, std::numeric_limits<int>::max());
  samples_->setSingleStep(100'000);
  samples_->setGroupSeparatorShown(true);
  samples_->setValue(int(s.samples));
  seed_ = new QSpinBox(settings);
  seed_->setRange(0, std::numeric_limits<int>::max());
  seed_->setValue(int(s.seed));
  threads_ = new QSpinBox(settings);
  threads_->setRange(0, 256);
  threads_->setSpecialValueText(QStringLiteral("all cores"));
  threads_->setValue(int(s.threads));
  cond_ = new QDoubleSpinBox(settings);
  cond_->setRange(1.01, 1e6);
  cond_->setDecimals(2);
  cond_->setValue(s.cond_max);
  voxel_ = new QDoubleSpinBox(settings);
  voxel_->setRange(0.5, 50.0);
  voxel_->setDecimals(1);
  voxel_->setSuffix(QStringLiteral(" mm"));
  voxel_->setValue(s.voxel * 1000.0);
  form->addRow(QStringLiteral("Samples"), samples_);
  form->addRow(QStringLiteral("Seed"), seed_);
  form->addRow(QStringLiteral("Threads"), threads_);
  form->addRow(QStringLiteral("Max cond(J_d)"), cond_);
  form->addRow(QStringLiteral("Voxel edge"), voxel_);
  v->addWidget(settings);

  run_bar_ = new AnalysisRunBar(vm_.runner(), box);
  v->addWidget(run_bar_);

  auto* display = new QGroupBox(QStringLiteral("Display"), box);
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
  v->addWidget(display);
  connect(point_box_, &QComboBox::currentIndexChanged, this, [this] {
    refreshViews();
    refresh3d();
  });
  connect(colour_box_, &QComboBox::currentIndexChanged, this, [this] { refreshViews(); });

  auto* exports = new QGroupBox(QStringLiteral("Export"), box);
  auto* eh = new QHBoxLayout(exports);
  auto* csv = new QPushButton(QStringLiteral("Samples CSV\u2026"), exports);
  auto* png = new QPushButton(QStringLiteral("Views PNG\u2026"), exports);
  eh->addWidget(csv);
  eh->addWidget(png);
  v->addWidget(exports);
  connect(csv, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, QStringLiteral("Export samples"),
                                                      QStringLiteral("workspace.csv"),
                                                      QStringLiteral("CSV (*.csv)"));
    if (path.isEmpty()) return;
    const QString error = vm_.exportCsv(path);
    if (!error.isEmpty()) QMessageBox::warning(this, QStringLiteral("Export failed"), error);
  });
  connect(png, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, QStringLiteral("Export views"),
                                                      QStringLiteral("workspace.png"),
                                                      QStringLiteral("PNG (*.png)"));
    if (path.isEmpty()) return;
    const QString error = exportPng(path);
    if (!error.isEmpty()) QMessageBox::warning(this, QStringLiteral("Export failed"), error);
  });

  summary_ = new QLabel(box);
  summary_->setWordWrap(true);
  summary_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  v->addWidget(summary_);
  v->addStretch(1);
  return box;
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
  const auto points = vm_.cloudPoints(point(), kMax3dPoints);
  auto* array = new QScatterDataArray;
  array->reserve(qsizetype(points.size()));
  // Data Visualization's Y axis is vertical: show z up, x and y across.
  for (const auto& pt : points)
    array->append(QScatterDataItem(QVector3D(pt[0], pt[2], pt[1])));
  scatter->seriesList().at(0)->dataProxy()->resetArray(array);
#endif
}

int WorkspacePanel::shown3dPoints() const {
#ifdef HAPTICON_HAVE_DATAVIS
  if (has3d_ && graph_ != nullptr) {
    const auto* scatter = static_cast<const Q3DScatter*>(graph_);
    return int(scatter->seriesList().at(0)->dataProxy()->itemCount());
  }
#endif
  return 0;
}

QString WorkspacePanel::exportPng(const QString& path) {
  QPixmap pixmap = views_area_->grab();
  if (pixmap.isNull()) return QStringLiteral("could not render the views");
  if (!pixmap.save(path, "PNG")) return QStringLiteral("cannot write '%1'").arg(path);
  return {};
}

}  // namespace hapticon::ui
