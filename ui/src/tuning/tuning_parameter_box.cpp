// SPDX-License-Identifier: MIT
#include "hapticon/ui/tuning/tuning_parameter_box.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSlider>
#include <QToolButton>
#include <QVBoxLayout>
#include <algorithm>

#include "hapticon/ui/tuning/tuning_model.hpp"
#include "hapticon/ui/tuning/tuning_session.hpp"
#include "tuning/tuning_detail.hpp"

namespace hapticon::ui {

TuningParameterBox::TuningParameterBox(TuningSession& session, QWidget* parent)
    : QGroupBox(QStringLiteral("Parameters"), parent), session_(session) {
  auto* v = new QVBoxLayout(this);
  auto* top = new QHBoxLayout;
  top->addWidget(new QLabel(QStringLiteral("Tune:")));
  tune_box_ = new QComboBox;
  tune_box_->setObjectName(QStringLiteral("tuningTuned"));
  tune_box_->setToolTip(QStringLiteral("The running estimator whose parameters are shown"));
  top->addWidget(tune_box_, 1);
  v->addLayout(top);
  param_grid_ = new QGridLayout;
  param_grid_->setHorizontalSpacing(6);
  param_grid_->setColumnStretch(1, 1);
  v->addLayout(param_grid_);
  auto* buttons = new QHBoxLayout;
  undo_button_ = new QPushButton(QStringLiteral("Undo"));
  undo_button_->setObjectName(QStringLiteral("tuningUndo"));
  redo_button_ = new QPushButton(QStringLiteral("Redo"));
  redo_button_->setObjectName(QStringLiteral("tuningRedo"));
  reset_filter_button_ = new QPushButton(QStringLiteral("Reset filter"));
  reset_filter_button_->setObjectName(QStringLiteral("tuningResetFilter"));
  reset_filter_button_->setToolTip(QStringLiteral(
      "Restart the tuned estimator from the current position, keeping its values (parameter "
      "changes alone never reset it)"));
  buttons->addWidget(undo_button_);
  buttons->addWidget(redo_button_);
  buttons->addStretch(1);
  buttons->addWidget(reset_filter_button_);
  v->addLayout(buttons);

  QUndoStack& stack = session_.undoStack();
  undo_button_->setEnabled(false);
  redo_button_->setEnabled(false);
  connect(&stack, &QUndoStack::canUndoChanged, undo_button_, &QWidget::setEnabled);
  connect(&stack, &QUndoStack::canRedoChanged, redo_button_, &QWidget::setEnabled);
  connect(&stack, &QUndoStack::undoTextChanged, this, [this](const QString& t) {
    undo_button_->setToolTip(t.isEmpty() ? QString() : QStringLiteral("Undo ") + t);
  });
  connect(&stack, &QUndoStack::redoTextChanged, this, [this](const QString& t) {
    redo_button_->setToolTip(t.isEmpty() ? QString() : QStringLiteral("Redo ") + t);
  });
  connect(undo_button_, &QPushButton::clicked, &stack, &QUndoStack::undo);
  connect(redo_button_, &QPushButton::clicked, &stack, &QUndoStack::redo);
  connect(reset_filter_button_, &QPushButton::clicked, this, [this] {
    const QString error = session_.resetFilter(tuned_slot_);
    if (!error.isEmpty()) emit message(error, true);
  });
  connect(tune_box_, &QComboBox::activated, this,
          [this](int) { setTunedSlot(tune_box_->currentData().toInt()); });
  connect(&session_, &TuningSession::valuesChanged, this, [this](int slot) {
    if (slot == tuned_slot_) syncValues();
  });
  connect(&session_, &TuningSession::liveValuesChanged, this, [this](int slot) {
    if (slot == tuned_slot_) followLiveValues();
  });
}

void TuningParameterBox::rebuildSlots(bool connected) {
  const std::vector<int> active = session_.activeSlots();
  if (std::find(active.begin(), active.end(), tuned_slot_) == active.end()) tuned_slot_ = -1;
  tune_box_->clear();
  for (int s : active) {
    tune_box_->addItem(detail::slotLabel(s, session_.slot(s)->estimator), s);
  }
  tune_box_->setCurrentIndex(std::max(0, tune_box_->findData(tuned_slot_)));
  tune_box_->setEnabled(connected);
  reset_filter_button_->setEnabled(connected);
}

void TuningParameterBox::setTunedSlot(int slot) {
  if (session_.slot(slot) == nullptr) return;
  tuned_slot_ = slot;
  const int i = tune_box_->findData(slot);
  if (i >= 0 && tune_box_->currentIndex() != i) tune_box_->setCurrentIndex(i);
  rebuildRows();
}

void TuningParameterBox::rebuildRows() {
  while (QLayoutItem* item = param_grid_->takeAt(0)) {
    delete item->widget();
    delete item;
  }
  rows_.clear();
  const TuningSession::Slot* s = session_.slot(tuned_slot_);
  if (s == nullptr) {
    param_grid_->addWidget(new QLabel(QStringLiteral("No estimator running.")), 0, 0, 1, 5);
    return;
  }
  auto* h0 = new QLabel(QStringLiteral("<small>parameter</small>"));
  auto* h1 = new QLabel(QStringLiteral("<small>value (logarithmic slider)</small>"));
  auto* h2 = new QLabel(QStringLiteral("<small>typed value</small>"));
  auto* h3 = new QLabel(QStringLiteral("<small>unit \u00b7 default</small>"));
  param_grid_->addWidget(h0, 0, 0);
  param_grid_->addWidget(h1, 0, 1);
  param_grid_->addWidget(h2, 0, 2);
  param_grid_->addWidget(h3, 0, 3, 1, 2);
  int r = 1;
  bool any_adaptive = false;
  for (const core::ParameterInfo& p : s->schema) {
    if (p.key == "adapt") continue;  // the Self-tuning box's check box
    Row row;
    row.info = p;
    const QString key = QString::fromStdString(p.key);
    const QString unit = QString::fromStdString(p.unit);
    QString tip = QString::fromStdString(p.description) +
                  QStringLiteral("\nrange %1 to %2 %3, default %4 %3")
                      .arg(formatParameterValue(p.min_value), formatParameterValue(p.max_value),
                           unit, formatParameterValue(p.default_value));
    if (p.resets_state) tip += QStringLiteral("\nChanging it restarts the filter.");
    auto* name = new QLabel(
        usesLogSlider(p) || isSwitchParameter(p) ? key : key + QStringLiteral(" (linear)"));
    name->setToolTip(tip);
    if (p.resets_state) name->setText(name->text() + QStringLiteral(" \u21bb"));
    param_grid_->addWidget(name, r, 0);
    if (isSwitchParameter(p)) {
      row.check = new QCheckBox(QStringLiteral("on"));
      row.check->setObjectName(QStringLiteral("tuningCheck_%1").arg(key));
      row.check->setToolTip(tip);
      param_grid_->addWidget(row.check, r, 1, 1, 2);
      const std::string k = p.key;
      connect(row.check, &QCheckBox::toggled, this, [this, k](bool on) {
        if (updating_) return;
        const QString error = session_.setParameter(tuned_slot_, k, on ? 1.0 : 0.0);
        if (!error.isEmpty()) emit message(error, true);
        syncValues();
      });
    } else {
      row.slider = new QSlider(Qt::Horizontal);
      row.slider->setObjectName(QStringLiteral("tuningSlider_%1").arg(key));
      row.slider->setRange(0, kTuningSliderSteps);
      row.slider->setPageStep(kTuningSliderSteps / 20);
      row.slider->setToolTip(tip);
      row.slider->setMinimumWidth(90);
      row.edit = new QLineEdit;
      row.edit->setObjectName(QStringLiteral("tuningEntry_%1").arg(key));
      row.edit->setToolTip(tip + QStringLiteral("\nType a value and press Enter."));
      row.edit->setFixedWidth(88);
      param_grid_->addWidget(row.slider, r, 1);
      param_grid_->addWidget(row.edit, r, 2);
      const std::string k = p.key;
      QSlider* slider = row.slider;
      connect(slider, &QSlider::sliderPressed, this, [this] { drag_ = session_.newDrag(); });
      connect(slider, &QSlider::sliderReleased, this, [this] { drag_ = 0; });
      connect(slider, &QSlider::valueChanged, this, [this, k, slider](int pos) {
        if (updating_) return;
        const core::ParameterInfo* info = session_.info(tuned_slot_, k);
        if (info == nullptr) return;
        const double v = sliderValue(*info, pos);
        const QString error =
            session_.setParameter(tuned_slot_, k, v, slider->isSliderDown() ? drag_ : 0);
        if (!error.isEmpty()) emit message(error, true);
        // The typed value follows the slider; the slider keeps its position.
        if (const Row* rw = this->row(k))
          rw->edit->setText(formatParameterValue(session_.value(tuned_slot_, k)));
      });
      connect(row.edit, &QLineEdit::editingFinished, this, [this, k] { commitEntry(k); });
    }
    auto* unit_label = new QLabel(QStringLiteral("%1 \u00b7 <span style='color:#666'>%2</span>")
                                      .arg(unit.isEmpty() ? QStringLiteral("\u2014") : unit,
                                           formatParameterValue(p.default_value)));
    unit_label->setToolTip(tip);
    param_grid_->addWidget(unit_label, r, 3);
    row.reset = new QPushButton(QStringLiteral("\u21ba"));
    row.reset->setObjectName(QStringLiteral("tuningDefault_%1").arg(key));
    row.reset->setToolTip(QStringLiteral("Reset %1 to its default, %2 %3")
                              .arg(key, formatParameterValue(p.default_value), unit));
    row.reset->setFixedWidth(28);
    param_grid_->addWidget(row.reset, r, 4);
    if (p.adaptive) {
      any_adaptive = true;
      row.pin = new QToolButton;
      row.pin->setObjectName(QStringLiteral("tuningPin_%1").arg(key));
      row.pin->setCheckable(true);
      row.pin->setFixedWidth(50);
      param_grid_->addWidget(row.pin, r, 5);
      const std::string pk = p.key;
      connect(row.pin, &QToolButton::clicked, this, [this, pk](bool pin) {
        if (updating_) return;
        // Pinning sets the value in force explicitly; releasing hands it back.
        const QString error = pin ? session_.pinParameter(tuned_slot_, pk)
                                  : session_.releaseParameter(tuned_slot_, pk);
        if (!error.isEmpty()) emit message(error, true);
        syncValues();
      });
    }
    const std::string k = p.key;
    const double def = p.default_value;
    connect(row.reset, &QPushButton::clicked, this, [this, k, def] {
      const QString error = session_.setParameter(tuned_slot_, k, def);
      if (!error.isEmpty()) emit message(error, true);
      syncValues();
    });
    rows_.push_back(row);
    ++r;
  }
  if (any_adaptive)
    param_grid_->addWidget(new QLabel(QStringLiteral("<small>state</small>")), 0, 5);
  syncValues();
}

void TuningParameterBox::syncValues() {
  updating_ = true;
  for (Row& r : rows_) {
    const double v = session_.value(tuned_slot_, r.info.key);
    if (r.check != nullptr) r.check->setChecked(v != 0.0);
    if (r.slider != nullptr && !r.slider->isSliderDown()) {
      r.slider->setValue(sliderPosition(r.info, v));
    }
    if (r.edit != nullptr) {
      r.edit->setText(formatParameterValue(v));
      r.edit->setStyleSheet(QString());
    }
    const bool is_default = v == r.info.default_value;
    r.reset->setEnabled(!is_default);
    syncPin(r);
  }
  updating_ = false;
}

void TuningParameterBox::followLiveValues() {
  updating_ = true;
  for (Row& r : rows_) {
    if (!r.info.adaptive) continue;
    const double v = session_.value(tuned_slot_, r.info.key);
    if (r.slider != nullptr && !r.slider->isSliderDown()) {
      r.slider->setValue(sliderPosition(r.info, v));
    }
    if (r.edit != nullptr && !r.edit->hasFocus()) r.edit->setText(formatParameterValue(v));
    r.reset->setEnabled(v != r.info.default_value);
    syncPin(r);
  }
  updating_ = false;
}

void TuningParameterBox::syncPin(Row& r) {
  if (r.pin == nullptr) return;
  const bool pinned = session_.pinned(tuned_slot_, r.info.key);
  const QString text = pinned ? QStringLiteral("pinned") : QStringLiteral("auto");
  r.pin->setChecked(pinned);
  if (r.pin->text() == text) return;  // followed at the telemetry's rate: restyle on change only
  const QString key = QString::fromStdString(r.info.key);
  r.pin->setText(text);
  r.pin->setStyleSheet(pinned ? QStringLiteral("QToolButton { color: #8a4b00; font-weight: bold; }")
                              : QStringLiteral("QToolButton { color: #2e7d32; }"));
  r.pin->setToolTip(
      pinned ? QStringLiteral("%1 is pinned: an explicit value (yours, a preset's or an "
                              "auto-tune's) holds it. Click to release it to the self-tuning.")
                   .arg(key)
             : QStringLiteral("%1 is adapting: the self-tuning sets it (the slider follows). "
                              "Click to pin the current value; moving the slider or typing a "
                              "value pins it too.")
                   .arg(key));
}

const TuningParameterBox::Row* TuningParameterBox::row(const std::string& key) const {
  for (const Row& r : rows_) {
    if (r.info.key == key) return &r;
  }
  return nullptr;
}

QToolButton* TuningParameterBox::pinButton(const std::string& key) const {
  const Row* r = row(key);
  return r != nullptr ? r->pin : nullptr;
}

QSlider* TuningParameterBox::slider(const std::string& key) const {
  const Row* r = row(key);
  return r != nullptr ? r->slider : nullptr;
}

QLineEdit* TuningParameterBox::entry(const std::string& key) const {
  const Row* r = row(key);
  return r != nullptr ? r->edit : nullptr;
}

QString TuningParameterBox::commitEntry(const std::string& key) {
  const Row* r = row(key);
  if (r == nullptr || r->edit == nullptr)
    return QStringLiteral("no entry for '%1'").arg(QString::fromStdString(key));
  if (updating_) return {};
  const auto refuse = [this, r](const QString& error) {
    r->edit->setStyleSheet(QStringLiteral("QLineEdit { border: 2px solid #c62828; }"));
    emit message(error, true);
    return error;
  };
  double v = 0.0;
  QString error;
  if (!parseParameterValue(r->info, r->edit->text(), v, error)) return refuse(error);
  error = session_.setParameter(tuned_slot_, key, v);
  if (!error.isEmpty()) return refuse(error);
  syncValues();
  return {};
}

}  // namespace hapticon::ui
