// SPDX-License-Identifier: MIT
#include "hapticon/ui/haptics/haptics_controller.hpp"

#include "hapticon/stream/state_packet.hpp"
#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::ui {

namespace {
constexpr const char* kControllerName = "hapticsController";
constexpr int kRefreshMs = 100;

core::HapticScene allOff() {
  core::HapticScene s;
  s.wall.enabled = s.sphere.enabled = s.spring.enabled = false;
  return s;
}
}  // namespace

HapticsController::HapticsController(EngineController& controller, QObject* parent)
    : QObject(parent),
      controller_(controller),
      scene_(allOff()),
      limits_(core::sceneLimits(1000.0)) {
  setObjectName(QString::fromLatin1(kControllerName));
  source_ = controller_.commands().addSource("scene");
  timer_.setInterval(kRefreshMs);
  connect(&timer_, &QTimer::timeout, this, &HapticsController::refresh);
  connect(&controller_, &EngineController::engineChanged, this,
          &HapticsController::onEngineChanged);
  onEngineChanged();
}

HapticsController::~HapticsController() {
  runner_.reset();
}

QString HapticsController::setScene(const core::HapticScene& scene) {
  try {
    core::validate(scene, limits_);
    if (runner_) runner_->setScene(scene);
  } catch (const core::SceneError& e) {
    return QString::fromUtf8(e.what());
  }
  scene_ = scene;
  if (!scene_.anyEnabled()) {
    stopRunner();
  } else if (!runner_) {
    startRunner();
  }
  refresh();
  return {};
}

void HapticsController::placeAtHandle() {
  if (runner_) runner_->resetOrigin();
}

void HapticsController::startRunner() {
  problem_.clear();
  core::Engine* engine = controller_.engine();
  if (engine == nullptr || !scene_.anyEnabled()) return;
  auto sub = engine->subscribe();
  if (!sub) {
    problem_ = QStringLiteral("the engine has no telemetry subscription left for the scene");
    return;
  }
  stream::CommandArbiter* arbiter = &controller_.commands();
  const int source = source_;
  runner_ = std::make_unique<stream::SceneRunner>(std::move(sub), engine->options().rate_hz,
                                                  arbiter->sinkFor(source),
                                                  [arbiter, source] { arbiter->release(source); });
  runner_->setScene(scene_);
  timer_.start();
}

void HapticsController::stopRunner() {
  if (!runner_) return;
  runner_->stop();
  status_ = runner_->status();
  runner_.reset();
  timer_.stop();
}

void HapticsController::onEngineChanged() {
  stopRunner();
  problem_.clear();
  core::Engine* engine = controller_.engine();
  if (engine != nullptr) {
    limits_ = core::sceneLimits(engine->options().rate_hz);
    QString refused;
    try {
      core::validate(scene_, limits_);
    } catch (const core::SceneError& e) {
      // Tuned for a faster loop: everything off rather than an unsafe scene.
      scene_ = allOff();
      refused = QStringLiteral("scene switched off for %1 Hz: %2")
                    .arg(limits_.rate_hz, 0, 'f', 0)
                    .arg(QString::fromUtf8(e.what()));
    }
    startRunner();
    if (!refused.isEmpty()) problem_ = refused;
  }
  emit changed();
}

void HapticsController::refresh() {
  if (runner_) status_ = runner_->status();
  emit changed();
}

QString HapticsController::ownerName() const {
  for (const stream::CommandSourceStatus& s :
       controller_.commands().sources(stream::monotonicSeconds())) {
    if (s.owner) return QString::fromStdString(s.name);
  }
  return {};
}

bool HapticsController::sceneOwnsSlot() const {
  return controller_.commands().owner(stream::monotonicSeconds()) == source_;
}

HapticsController& hapticsController(EngineController& controller) {
  auto* c = controller.findChild<HapticsController*>(QString::fromLatin1(kControllerName),
                                                     Qt::FindDirectChildrenOnly);
  if (c == nullptr) c = new HapticsController(controller, &controller);
  return *c;
}

}  // namespace hapticon::ui
