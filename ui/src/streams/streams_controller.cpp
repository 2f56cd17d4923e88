// SPDX-License-Identifier: MIT
#include "hapticon/ui/streams/streams_controller.hpp"

#include <cmath>

#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::ui {

namespace {
constexpr const char* kControllerName = "streamsController";
constexpr int kRefreshMs = 200;
}  // namespace

StreamsController::StreamsController(EngineController& controller, QObject* parent)
    : QObject(parent), controller_(controller) {
  setObjectName(QString::fromLatin1(kControllerName));
  timer_.setInterval(kRefreshMs);
  connect(&timer_, &QTimer::timeout, this, &StreamsController::refresh);
  connect(&controller_, &EngineController::engineChanged, this,
          &StreamsController::onEngineChanged);
  onEngineChanged();
}

StreamsController::~StreamsController() = default;

QString StreamsController::openStream(StreamRow& row) {
  try {
    const int id = streamer_->addStream(row.endpoint, row.rate_hz);
    ids_.push_back(id);
    row.active = true;
  } catch (const std::exception& e) {
    ids_.push_back(-1);
    row.active = false;
    return QString::fromUtf8(e.what());
  }
  return {};
}

QString StreamsController::addStream(const QString& spec, double rate_hz, bool allow_remote) {
  if (!(std::isfinite(rate_hz) && rate_hz >= 0.0)) {
    return QStringLiteral("rate: expected 0 (every cycle) or a positive rate in Hz");
  }
  StreamRow row;
  try {
    row.endpoint = stream::parseEndpoint(spec.toStdString(), allow_remote);
  } catch (const stream::EndpointError& e) {
    return QString::fromUtf8(e.what());
  }
  for (const StreamRow& r : rows_) {
    if (r.endpoint.address == row.endpoint.address && r.endpoint.port == row.endpoint.port) {
      return QStringLiteral("%1: already streaming to that address and port")
          .arg(QString::fromStdString(row.endpoint.toString()));
    }
  }
  row.rate_hz = rate_hz;
  row.counters.endpoint = row.endpoint;
  row.counters.rate_hz = rate_hz;
  if (streamer_) {
    const QString error = openStream(row);
    if (!error.isEmpty()) {
      ids_.pop_back();
      return error;
    }
  } else {
    ids_.push_back(-1);
  }
  rows_.push_back(row);
  refresh();
  return {};
}

bool StreamsController::removeStream(int index) {
  if (index < 0 || index >= static_cast<int>(rows_.size())) return false;
  const auto i = static_cast<std::size_t>(index);
  if (streamer_ && ids_[i] >= 0) streamer_->removeStream(ids_[i]);
  rows_.erase(rows_.begin() + index);
  ids_.erase(ids_.begin() + index);
  emit streamsChanged();
  return true;
}

bool StreamsController::anyRemote() const {
  for (const StreamRow& r : rows_) {
    if (!r.endpoint.loopback) return true;
  }
  return false;
}

QString StreamsController::schedulerText() const {
  return streamer_ ? QString::fromStdString(streamer_->scheduler()) : QString();
}

void StreamsController::refresh() {
  if (streamer_) {
    const std::vector<stream::StreamStatus> live = streamer_->streams();
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      for (const stream::StreamStatus& s : live) {
        if (s.id == ids_[i]) rows_[i].counters = s;
      }
    }
  }
  emit streamsChanged();
}

void StreamsController::onEngineChanged() {
  if (streamer_) {
    streamer_->stop();
    refresh();  // the last counters stay on show
    streamer_.reset();
  }
  timer_.stop();
  ids_.assign(rows_.size(), -1);
  for (StreamRow& r : rows_)
    r.active = false;
  problem_.clear();
  core::Engine* engine = controller_.engine();
  if (engine != nullptr) {
    auto sub = engine->subscribe();
    if (!sub) {
      problem_ = QStringLiteral("the engine has no telemetry subscription left for the streams");
    } else {
      streamer_ = std::make_unique<stream::StateStreamer>(std::move(sub));
      ids_.clear();
      for (StreamRow& r : rows_) {
        r.counters = stream::StreamStatus{};
        r.counters.endpoint = r.endpoint;
        r.counters.rate_hz = r.rate_hz;
        const QString error = openStream(r);
        if (!error.isEmpty()) r.counters.last_error = error.toStdString();
      }
      timer_.start();
    }
  }
  emit streamsChanged();
}

StreamsController& streamsController(EngineController& controller) {
  auto* c = controller.findChild<StreamsController*>(QString::fromLatin1(kControllerName),
                                                     Qt::FindDirectChildrenOnly);
  if (c == nullptr) c = new StreamsController(controller, &controller);
  return *c;
}

}  // namespace hapticon::ui
