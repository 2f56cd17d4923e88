// SPDX-License-Identifier: MIT
#include "hapticon/ui/streams/commands_controller.hpp"

#include "hapticon/stream/state_packet.hpp"
#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::ui {

namespace {
constexpr const char* kControllerName = "commandsController";
constexpr int kRefreshMs = 200;
}  // namespace

CommandsController::CommandsController(EngineController& controller, QObject* parent)
    : QObject(parent), controller_(controller) {
  setObjectName(QString::fromLatin1(kControllerName));
  timer_.setInterval(kRefreshMs);
  connect(&timer_, &QTimer::timeout, this, &CommandsController::refresh);
  // The receiver's thread posts into the controller's arbiter: stop it while that still exists.
  connect(&controller_, &EngineController::closing, this, &CommandsController::stop);
  connect(&controller_, &EngineController::engineChanged, this, &CommandsController::refresh);
  timer_.start();
}

CommandsController::~CommandsController() {
  stop();
}

QString CommandsController::listen(const QString& spec, bool allow_remote) {
  stream::Endpoint at;
  try {
    at = stream::parseEndpoint(spec.trimmed().toStdString(), allow_remote);
  } catch (const stream::EndpointError& e) {
    return QString::fromUtf8(e.what());
  }
  stop();
  stream::CommandArbiter& arbiter = controller_.commands();
  const int source = arbiter.addSource("udp " + at.toString());
  std::unique_ptr<stream::CommandReceiver> receiver;
  try {
    receiver = std::make_unique<stream::CommandReceiver>(at, arbiter.sinkFor(source));
  } catch (const std::exception& e) {
    arbiter.removeSource(source);
    refresh();
    return QString::fromUtf8(e.what());
  }
  at.port = receiver->localPort();
  endpoint_ = at;
  source_ = source;
  receiver_ = std::move(receiver);
  receiver_->start();
  refresh();
  return {};
}

void CommandsController::stop() {
  if (!receiver_) return;
  receiver_->stop();
  receiver_status_ = receiver_->status();  // the last counters stay on show
  receiver_.reset();
  controller_.commands().removeSource(source_);
  source_ = 0;
  refresh();
}

bool CommandsController::connected() const {
  return controller_.engine() != nullptr;
}

bool CommandsController::forceEnabled() const {
  return connected() && controller_.status().force_enabled;
}

void CommandsController::refresh() {
  if (receiver_) receiver_status_ = receiver_->status();
  sources_ = controller_.commands().sources(stream::monotonicSeconds());
  if (connected() && controller_.hasLatest()) {
    engine_side_ = controller_.latest().external;
  } else {
    engine_side_.reset();
  }
  emit commandsChanged();
}

CommandsController& commandsController(EngineController& controller) {
  auto* c = controller.findChild<CommandsController*>(QString::fromLatin1(kControllerName),
                                                      Qt::FindDirectChildrenOnly);
  if (c == nullptr) c = new CommandsController(controller, &controller);
  return *c;
}

}  // namespace hapticon::ui
