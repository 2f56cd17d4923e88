// SPDX-License-Identifier: MIT
#include "hapticon/ui/tuning/tuning_session.hpp"

#include <QUndoCommand>
#include <cmath>
#include <algorithm>
#include <limits>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/tuning/tuning_model.hpp"

namespace hapticon::ui {

namespace {

constexpr int kDragMergeId = 0x54554e45;  // "TUNE"

QString slotName(int slot) {
  return slot < 0 ? QStringLiteral("primary") : QStringLiteral("comparison %1").arg(slot + 1);
}

// One undo step of tuning changes. The first redo() (by QUndoStack::push) applies them.
class ParameterChangeCommand : public QUndoCommand {
 public:
  ParameterChangeCommand(TuningSession& session, const QString& text,
                         std::vector<TuningChange> changes, std::uint64_t drag)
      : QUndoCommand(text), session_(session), changes_(std::move(changes)), drag_(drag) {}

  int id() const override { return drag_ != 0 ? kDragMergeId : -1; }
  bool mergeWith(const QUndoCommand* other) override {
    const auto* o = static_cast<const ParameterChangeCommand*>(other);
    if (o->drag_ != drag_ || o->changes_.size() != 1 || changes_.size() != 1) return false;
    const TuningChange& a = changes_.front();
    const TuningChange& b = o->changes_.front();
    if (a.slot != b.slot || a.key != b.key || a.estimator != b.estimator) return false;
    changes_.front().after = b.after;
    setText(o->text());
    return true;
  }
  void redo() override { session_.apply(changes_, true); }
  void undo() override { session_.apply(changes_, false); }

 private:
  TuningSession& session_;
  std::vector<TuningChange> changes_;
  std::uint64_t drag_;
};

}  // namespace

TuningSession::TuningSession(EngineController& controller, QObject* parent)
    : QObject(parent), controller_(controller) {
  slots_.resize(static_cast<std::size_t>(core::kMaxComparisonEstimators + 1));
  connect(&controller_, &EngineController::engineChanged, this, [this] {
    pending_.clear();
    undo_.clear();
    acked_cycle_ = 0;
    for (Slot& s : slots_)
      s = Slot{};  // a new engine: nothing of the old one's pins carries over
    reload();
  });
  connect(&controller_, &EngineController::telemetryUpdated, this, [this] {
    pollAcks();
    followTelemetry();
  });
  reload();
}

TuningSession::~TuningSession() = default;

bool TuningSession::connected() const {
  return controller_.engine() != nullptr;
}

const TuningSession::Slot* TuningSession::slot(int s) const {
  if (s < -1 || s >= core::kMaxComparisonEstimators) return nullptr;
  const Slot& sl = slots_[static_cast<std::size_t>(s + 1)];
  return sl.estimator.empty() ? nullptr : &sl;
}

TuningSession::Slot* TuningSession::mutableSlot(int s) {
  return const_cast<Slot*>(std::as_const(*this).slot(s));
}

std::vector<int> TuningSession::activeSlots() const {
  std::vector<int> out;
  for (int s = -1; s < core::kMaxComparisonEstimators; ++s) {
    if (slot(s) != nullptr) out.push_back(s);
  }
  return out;
}

int TuningSession::comparisonSlotOf(const std::string& name) const {
  for (int s = 0; s < core::kMaxComparisonEstimators; ++s) {
    const Slot* sl = slot(s);
    if (sl != nullptr && sl->estimator == name) return s;
  }
  return -2;
}

const core::ParameterInfo* TuningSession::info(int s, const std::string& key) const {
  const Slot* sl = slot(s);
  if (sl == nullptr) return nullptr;
  for (const core::ParameterInfo& p : sl->schema) {
    if (p.key == key) return &p;
  }
  return nullptr;
}

bool TuningSession::pinned(int s, const std::string& key) const {
  const Slot* sl = slot(s);
  if (sl == nullptr) return false;
  for (std::size_t i = 0; i < sl->schema.size(); ++i) {
    if (sl->schema[i].key == key) return sl->pinned[i] != 0;
  }
  return false;
}

double TuningSession::value(int s, const std::string& key) const {
  const Slot* sl = slot(s);
  if (sl == nullptr) return std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < sl->schema.size(); ++i) {
    if (sl->schema[i].key == key) return sl->values[i];
  }
  return std::numeric_limits<double>::quiet_NaN();
}

void TuningSession::reload() {
  // The pins of a slot still running the same estimator are kept: the engine has no read-back
  // of a comparison's pins, and a restarted filter keeps them (build()).
  const std::vector<Slot> before = slots_;
  for (Slot& s : slots_)
    s = Slot{};
  self_tune_ = core::SelfTuneTelemetry{};
  core::Engine* e = controller_.engine();
  if (e != nullptr) {
    const core::EstimatorTable table = e->estimatorTable();
    primary_epoch_ = table.epoch;
    for (int s = -1; s < core::kMaxComparisonEstimators; ++s) {
      const std::string& name =
          s < 0 ? table.primary : table.comparison[static_cast<std::size_t>(s)];
      if (name.empty()) continue;
      Slot& sl = slots_[static_cast<std::size_t>(s + 1)];
      sl.estimator = name;
      sl.schema = e->estimatorParameters(s);
      sl.values = e->estimatorParameterValues(s);
      if (sl.values.size() != sl.schema.size()) sl.values.assign(sl.schema.size(), 0.0);
      sl.pinned.assign(sl.schema.size(), 0);
      const Slot& old = before[static_cast<std::size_t>(s + 1)];
      if (old.estimator == name && old.pinned.size() == sl.pinned.size()) sl.pinned = old.pinned;
    }
  }
  emit slotsChanged();
}

QString TuningSession::post(int s, const std::string& key, double v) {
  core::Engine* e = controller_.engine();
  if (e == nullptr) return QStringLiteral("not connected: connect a device first");
  const core::CommandTicket t = e->setEstimatorParameter(s, key, v);
  if (!t.posted()) return QString::fromStdString(t.error);
  pending_.push_back(
      {t.seq, QStringLiteral("%1 %2").arg(slotName(s), QString::fromStdString(key))});
  Slot* sl = mutableSlot(s);
  for (std::size_t i = 0; i < sl->schema.size(); ++i) {
    if (sl->schema[i].key != key) continue;
    sl->values[i] = v;
    if (sl->schema[i].adaptive) sl->pinned[i] = 1;  // as the engine's estimator does
  }
  return {};
}

void TuningSession::followTelemetry() {
  if (!controller_.hasLatest() || !pending_.empty()) return;
  const core::TelemetrySample& sample = controller_.latest();
  // Samples of an older estimator table, or from before the newest acked command took effect,
  // would undo what the operator just did.
  if (sample.estimator_epoch != primary_epoch_ || sample.cycle < acked_cycle_) return;
  Slot* sl = mutableSlot(-1);
  if (sl == nullptr) return;
  self_tune_ = sample.self_tune;
  const core::SelfTuneTelemetry& t = sample.self_tune;
  bool changed = false;
  const std::size_t n = std::min<std::size_t>(t.value_count, sl->schema.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!sl->schema[i].adaptive) continue;
    const char pin = (t.pinned_mask >> i) & 1u ? 1 : 0;
    changed = changed || pin != sl->pinned[i];
    sl->pinned[i] = pin;
    // Compared in the telemetry's precision, so an unchanged value keeps its exact double.
    if (!pin && static_cast<float>(sl->values[i]) != t.values[i]) {
      sl->values[i] = static_cast<double>(t.values[i]);
      changed = true;
    }
  }
  if (changed) emit liveValuesChanged(-1);
  emit selfTuneUpdated();
}

QString TuningSession::releaseParameter(int s, const std::string& key) {
  core::Engine* e = controller_.engine();
  if (e == nullptr) return QStringLiteral("not connected: connect a device first");
  Slot* sl = mutableSlot(s);
  if (sl == nullptr) return QStringLiteral("estimator slot %1 is not in use").arg(slotName(s));
  const core::CommandTicket t = e->releaseEstimatorParameter(s, key);
  if (!t.posted()) return QString::fromStdString(t.error);
  pending_.push_back({t.seq, QStringLiteral("release of %1 %2")
                                 .arg(slotName(s), key.empty() ? QStringLiteral("all keys")
                                                               : QString::fromStdString(key))});
  for (std::size_t i = 0; i < sl->schema.size(); ++i) {
    if (key.empty() || sl->schema[i].key == key) sl->pinned[i] = 0;
  }
  emit valuesChanged(s);
  return {};
}

QString TuningSession::pinParameter(int s, const std::string& key) {
  const core::ParameterInfo* p = info(s, key);
  if (p == nullptr || !p->adaptive) {
    return QStringLiteral("%1 has no adaptive parameter '%2'")
        .arg(slotName(s), QString::fromStdString(key));
  }
  const QString error = post(s, key, value(s, key));
  if (error.isEmpty()) emit valuesChanged(s);
  return error;
}

QString TuningSession::setAdaptWithForce(bool allow) {
  core::Engine* e = controller_.engine();
  if (e == nullptr) return QStringLiteral("not connected: connect a device first");
  const core::CommandTicket t = e->setAdaptWithForce(allow);
  if (!t.posted()) return QString::fromStdString(t.error);
  pending_.push_back({t.seq, QStringLiteral("adapt during force output")});
  self_tune_.adapt_with_force = allow;
  emit selfTuneUpdated();
  return {};
}

QString TuningSession::setParameter(int s, const std::string& key, double v, std::uint64_t drag) {
  const Slot* sl = slot(s);
  if (sl == nullptr) return QStringLiteral("estimator slot %1 is not in use").arg(slotName(s));
  const core::ParameterInfo* p = info(s, key);
  if (p == nullptr) {
    return QStringLiteral("estimator '%1' has no parameter '%2'")
        .arg(QString::fromStdString(sl->estimator), QString::fromStdString(key));
  }
  if (!std::isfinite(v) || v < p->min_value || v > p->max_value) {
    return QStringLiteral("%1 = %2 %3 is out of range (expected %4 to %5)")
        .arg(QString::fromStdString(key), formatParameterValue(v), QString::fromStdString(p->unit),
             formatParameterValue(p->min_value), formatParameterValue(p->max_value));
  }
  const double before = value(s, key);
  if (before == v) return {};
  const std::string estimator = sl->estimator;
  // Post first, so a refusal leaves no undo step behind.
  const QString error = post(s, key, v);
  if (!error.isEmpty()) return error;
  auto* cmd =
      new ParameterChangeCommand(*this,
                                 QStringLiteral("%1 %2 = %3")
                                     .arg(QString::fromStdString(estimator),
                                          QString::fromStdString(key), formatParameterValue(v)),
                                 {TuningChange{s, estimator, key, before, v}}, drag);
  // push() calls redo(), which posts the same value again: harmless, but avoid the duplicate.
  applying_ = true;
  undo_.push(cmd);
  applying_ = false;
  emit valuesChanged(s);
  return {};
}

QString TuningSession::setValues(const QString& text, std::vector<TuningChange> changes) {
  std::vector<TuningChange> kept;
  for (TuningChange& c : changes) {
    const Slot* sl = slot(c.slot);
    if (sl == nullptr || sl->estimator != c.estimator) {
      return QStringLiteral("%1 is not running '%2'")
          .arg(slotName(c.slot), QString::fromStdString(c.estimator));
    }
    const core::ParameterInfo* p = info(c.slot, c.key);
    if (p == nullptr) {
      return QStringLiteral("estimator '%1' has no parameter '%2'")
          .arg(QString::fromStdString(c.estimator), QString::fromStdString(c.key));
    }
    if (!std::isfinite(c.after) || c.after < p->min_value || c.after > p->max_value) {
      return QStringLiteral(
                 "estimator '%1' parameter '%2' = %3 %4 is out of range (expected %5 "
                 "to %6)")
          .arg(QString::fromStdString(c.estimator), QString::fromStdString(c.key),
               formatParameterValue(c.after), QString::fromStdString(p->unit),
               formatParameterValue(p->min_value), formatParameterValue(p->max_value));
    }
    c.before = value(c.slot, c.key);
    if (c.before != c.after) kept.push_back(c);
  }
  if (kept.empty()) return {};
  if (!connected()) return QStringLiteral("not connected: connect a device first");
  undo_.push(new ParameterChangeCommand(*this, text, std::move(kept), 0));
  return {};
}

void TuningSession::apply(const std::vector<TuningChange>& changes, bool forward) {
  if (applying_) return;
  std::vector<int> touched;
  for (const TuningChange& c : changes) {
    const Slot* sl = slot(c.slot);
    if (sl == nullptr || sl->estimator != c.estimator) {
      emit message(QStringLiteral("skipped %1 %2: %3 no longer runs it")
                       .arg(QString::fromStdString(c.estimator), QString::fromStdString(c.key),
                            slotName(c.slot)),
                   true);
      continue;
    }
    const QString error = post(c.slot, c.key, forward ? c.after : c.before);
    if (!error.isEmpty()) {
      emit message(error, true);
      continue;
    }
    if (std::find(touched.begin(), touched.end(), c.slot) == touched.end())
      touched.push_back(c.slot);
  }
  for (int s : touched)
    emit valuesChanged(s);
}

std::unique_ptr<core::Estimator> TuningSession::build(const std::string& name,
                                                      const Slot* values_from,
                                                      QString& error) const {
  core::Engine* e = controller_.engine();
  if (e == nullptr) {
    error = QStringLiteral("not connected: connect a device first");
    return nullptr;
  }
  try {
    std::unique_ptr<core::Estimator> est =
        core::makeEstimator(name, e->model(), e->options().rate_hz);
    if (values_from != nullptr) {
      // The same values, and the same pins: a key that was adapting keeps adapting.
      for (std::size_t i = 0; i < values_from->schema.size(); ++i) {
        est->setParameter(values_from->schema[i].key, values_from->values[i]);
        if (values_from->schema[i].adaptive && !values_from->pinned[i])
          est->releaseParameter(values_from->schema[i].key);
      }
    }
    return est;
  } catch (const std::exception& ex) {
    error = QString::fromUtf8(ex.what());
    return nullptr;
  }
}

QString TuningSession::setPrimaryEstimator(const std::string& name) {
  QString error;
  std::unique_ptr<core::Estimator> est = build(name, nullptr, error);
  if (!est) return error;
  const core::CommandTicket t = controller_.engine()->setPrimaryEstimator(std::move(est));
  if (!t.posted()) return QString::fromStdString(t.error);
  pending_.push_back(
      {t.seq, QStringLiteral("primary estimator %1").arg(QString::fromStdString(name))});
  reload();
  return {};
}

QString TuningSession::setComparison(const std::string& name, bool on) {
  core::Engine* e = controller_.engine();
  if (e == nullptr) return QStringLiteral("not connected: connect a device first");
  const int existing = comparisonSlotOf(name);
  if (!on) {
    if (existing < 0) return {};
    const core::CommandTicket t = e->setComparisonEstimator(existing, nullptr);
    if (!t.posted()) return QString::fromStdString(t.error);
    reload();
    return {};
  }
  if (existing >= 0) return {};
  int free = -1;
  for (int s = 0; s < core::kMaxComparisonEstimators && free < 0; ++s) {
    if (slot(s) == nullptr) free = s;
  }
  if (free < 0) {
    return QStringLiteral("all %1 comparison slots are in use; stop one first")
        .arg(core::kMaxComparisonEstimators);
  }
  QString error;
  std::unique_ptr<core::Estimator> est = build(name, nullptr, error);
  if (!est) return error;
  const core::CommandTicket t = e->setComparisonEstimator(free, std::move(est));
  if (!t.posted()) return QString::fromStdString(t.error);
  pending_.push_back(
      {t.seq, QStringLiteral("comparison estimator %1").arg(QString::fromStdString(name))});
  reload();
  return {};
}

QString TuningSession::resetFilter(int s) {
  const Slot* sl = slot(s);
  if (sl == nullptr) return QStringLiteral("estimator slot %1 is not in use").arg(slotName(s));
  QString error;
  std::unique_ptr<core::Estimator> est = build(sl->estimator, sl, error);
  if (!est) return error;
  core::Engine* e = controller_.engine();
  const core::CommandTicket t =
      s < 0 ? e->setPrimaryEstimator(std::move(est)) : e->setComparisonEstimator(s, std::move(est));
  if (!t.posted()) return QString::fromStdString(t.error);
  pending_.push_back({t.seq, QStringLiteral("reset of %1").arg(slotName(s))});
  emit message(QStringLiteral("%1 filter (%2) restarted with its current values")
                   .arg(slotName(s), QString::fromStdString(sl->estimator)),
               false);
  return {};
}

void TuningSession::pollAcks() {
  core::Engine* e = controller_.engine();
  if (e == nullptr || pending_.empty()) return;
  // The engine keeps the acks of its last 256 commands: older ones will never be answered.
  constexpr std::size_t kAckLog = 256;
  if (pending_.size() > kAckLog)
    pending_.erase(pending_.begin(), pending_.end() - std::ptrdiff_t(kAckLog));
  for (auto it = pending_.begin(); it != pending_.end();) {
    const std::optional<core::CommandAck> ack = e->commandResult(it->seq);
    if (!ack) {
      ++it;
      continue;
    }
    acked_cycle_ = std::max(acked_cycle_, ack->cycle);
    if (!ack->ok) {
      emit message(
          QStringLiteral("the engine refused %1: %2")
              .arg(it->what, QString::fromUtf8(ack->text().data(), qsizetype(ack->text().size()))),
          true);
    }
    it = pending_.erase(it);
  }
}

}  // namespace hapticon::ui
