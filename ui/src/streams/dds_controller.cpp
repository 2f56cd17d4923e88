// SPDX-License-Identifier: MIT
#include "hapticon/ui/streams/dds_controller.hpp"

#include <cmath>

#include "hapticon/stream/state_packet.hpp"
#include "hapticon/ui/session/engine_controller.hpp"

#ifdef HAPTICON_WITH_DDS
#include "hapticon/dds/dds_command.hpp"
#include "hapticon/dds/dds_domain.hpp"
#include "hapticon/dds/dds_publisher.hpp"
#include "hapticon/dds/topics.hpp"
#endif

namespace hapticon::ui {

namespace {
constexpr const char* kControllerName = "ddsController";
constexpr int kRefreshMs = 200;
}  // namespace

#ifdef HAPTICON_WITH_DDS
struct DdsController::Impl {
  std::shared_ptr<dds::DdsDomain> domain;  // held while either runs
  std::unique_ptr<dds::DdsStatePublisher> publisher;
  std::unique_ptr<dds::DdsCommandReceiver> receiver;
};
#else
struct DdsController::Impl {};
#endif

DdsController::DdsController(EngineController& controller, QObject* parent)
    : QObject(parent), controller_(controller), impl_(std::make_unique<Impl>()) {
  setObjectName(QString::fromLatin1(kControllerName));
  timer_.setInterval(kRefreshMs);
  connect(&timer_, &QTimer::timeout, this, &DdsController::refresh);
  // The receiver's thread posts into the controller's arbiter, and the publisher reads one of
  // the engine's subscriptions: stop both while those still exist.
  connect(&controller_, &EngineController::closing, this, [this] {
    stopCommands();
    stopPublisher();
    publish_on_ = false;
    updateTimer();
  });
  connect(&controller_, &EngineController::engineChanged, this, &DdsController::onEngineChanged);
}

DdsController::~DdsController() {
  stopCommands();
  stopPublisher();
}

bool DdsController::built() {
#ifdef HAPTICON_WITH_DDS
  return true;
#else
  return false;
#endif
}

QString DdsController::topicsText() {
#ifdef HAPTICON_WITH_DDS
  // rt/hapticon/pose, twist, accel, joint_states, state: the prefix once.
  const auto tail = [](const char* topic) {
    const QString t = QString::fromLatin1(topic);
    return t.mid(t.lastIndexOf(QLatin1Char('/')) + 1);
  };
  return QStringLiteral("%1, %2, %3, %4, %5")
      .arg(QString::fromLatin1(dds::kPoseTopic), tail(dds::kTwistTopic), tail(dds::kAccelTopic),
           tail(dds::kJointStatesTopic), tail(dds::kStateTopic));
#else
  return {};
#endif
}

QString DdsController::setDomain(int domain) {
  if (!built()) return QString::fromLatin1(kNotBuilt);
#ifdef HAPTICON_WITH_DDS
  if (domain < 0 || domain > dds::kMaxDomain) {
    return QStringLiteral("domain: expected 0..%1, got %2").arg(dds::kMaxDomain).arg(domain);
  }
#endif
  if (domain == domain_) return {};
  if (publish_on_ || takingCommands()) {
    return QStringLiteral(
        "domain: untick \"Publish state\" and \"Take wrench commands\" "
        "before changing the domain");
  }
  domain_ = domain;
  emit ddsChanged();
  return {};
}

bool DdsController::publisherActive() const {
#ifdef HAPTICON_WITH_DDS
  return impl_->publisher != nullptr;
#else
  return false;
#endif
}

bool DdsController::takingCommands() const {
#ifdef HAPTICON_WITH_DDS
  return impl_->receiver != nullptr;
#else
  return false;
#endif
}

#ifdef HAPTICON_WITH_DDS
namespace {
// The process's domain `id` with the loopback configuration; throws dds::DdsError.
std::shared_ptr<dds::DdsDomain> openLoopback(int id) {
  dds::DdsOptions options;
  options.domain = id;
  return dds::DdsDomain::open(options);
}
}  // namespace
#endif

QString DdsController::startPublisher() {
#ifdef HAPTICON_WITH_DDS
  core::Engine* engine = controller_.engine();
  if (engine == nullptr) return {};  // starts on the next connection
  auto sub = engine->subscribe();
  if (!sub) {
    problem_ = QStringLiteral("the engine has no telemetry subscription left for DDS");
    return problem_;
  }
  try {
    if (!impl_->domain) impl_->domain = openLoopback(domain_);
    dds::DdsPublisherOptions options;
    options.rate_hz = rate_hz_;
    impl_->publisher =
        std::make_unique<dds::DdsStatePublisher>(impl_->domain, std::move(sub), options);
  } catch (const std::exception& e) {
    problem_ = QString::fromUtf8(e.what());
    return problem_;
  }
  publish_view_ = DdsPublishView{};
  publish_view_.rate_hz = rate_hz_;
  return {};
#else
  return QString::fromLatin1(kNotBuilt);
#endif
}

void DdsController::stopPublisher() {
#ifdef HAPTICON_WITH_DDS
  if (impl_->publisher) {
    impl_->publisher->stop();
    refresh();  // the last counters stay on show
    impl_->publisher.reset();
  }
  if (!impl_->receiver) impl_->domain.reset();
#endif
}

QString DdsController::setPublishing(bool on, double rate_hz) {
  if (!built()) return QString::fromLatin1(kNotBuilt);
  if (!(std::isfinite(rate_hz) && rate_hz >= 0.0)) {
    return QStringLiteral("rate: expected 0 (every cycle) or a positive rate in Hz");
  }
  stopPublisher();
  problem_.clear();
  publish_on_ = false;
  rate_hz_ = rate_hz;
  QString error;
  if (on) {
    error = startPublisher();
    publish_on_ = error.isEmpty();
    if (!publish_on_) problem_.clear();  // said as the answer; nothing runs
  }
  updateTimer();
  refresh();
  return error;
}

QString DdsController::setCommands(bool on) {
  if (!built()) return QString::fromLatin1(kNotBuilt);
  stopCommands();
  if (!on) {
    updateTimer();
    refresh();
    return {};
  }
#ifdef HAPTICON_WITH_DDS
  stream::CommandArbiter& arbiter = controller_.commands();
  const int source = arbiter.addSource(kSourceName);
  try {
    if (!impl_->domain) impl_->domain = openLoopback(domain_);
    impl_->receiver =
        std::make_unique<dds::DdsCommandReceiver>(impl_->domain, arbiter.sinkFor(source));
  } catch (const std::exception& e) {
    arbiter.removeSource(source);
    if (!impl_->publisher) impl_->domain.reset();
    updateTimer();
    refresh();
    return QString::fromUtf8(e.what());
  }
  source_ = source;
  impl_->receiver->start();
#endif
  updateTimer();
  refresh();
  return {};
}

void DdsController::stopCommands() {
#ifdef HAPTICON_WITH_DDS
  if (!impl_->receiver) return;
  impl_->receiver->stop();
  receiver_status_ = impl_->receiver->status();  // the last counters stay on show
  writers_ = 0;
  impl_->receiver.reset();
  controller_.commands().removeSource(source_);
  source_ = 0;
  if (!impl_->publisher) impl_->domain.reset();
#endif
}

void DdsController::updateTimer() {
  if (publisherActive() || takingCommands()) {
    if (!timer_.isActive()) timer_.start();
  } else {
    timer_.stop();
  }
}

void DdsController::refresh() {
#ifdef HAPTICON_WITH_DDS
  if (impl_->publisher) {
    const dds::DdsPublisherStatus s = impl_->publisher->status();
    publish_view_.domain = s.domain;
    publish_view_.rate_hz = s.rate_hz;
    publish_view_.published = s.published;
    publish_view_.failed = s.failed;
    publish_view_.skipped = s.skipped;
    publish_view_.superseded = s.superseded;
    publish_view_.stale = s.stale;
    publish_view_.dropped = s.dropped;
    publish_view_.last_error = s.last_error;
    publish_view_.scheduler = s.scheduler;
    publish_view_.readers = impl_->publisher->matchedReaders();
  }
  if (impl_->receiver) {
    receiver_status_ = impl_->receiver->status();
    writers_ = impl_->receiver->matchedWriters();
  }
#endif
  emit ddsChanged();
}

void DdsController::onEngineChanged() {
  stopPublisher();
  problem_.clear();
  if (publish_on_) startPublisher();
  updateTimer();
  emit ddsChanged();
}

DdsController& ddsController(EngineController& controller) {
  auto* c = controller.findChild<DdsController*>(QString::fromLatin1(kControllerName),
                                                 Qt::FindDirectChildrenOnly);
  if (c == nullptr) c = new DdsController(controller, &controller);
  return *c;
}

}  // namespace hapticon::ui
