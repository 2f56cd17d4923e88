// SPDX-License-Identifier: MIT
#include "hapticon/ui/tuning/tuning_preset_box.hpp"

#include <QComboBox>
#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QPushButton>
#include <QStandardPaths>
#include <algorithm>

#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/tuning/tuning_session.hpp"
#include "tuning/tuning_detail.hpp"

namespace hapticon::ui {

TuningPresetBox::TuningPresetBox(EngineController& controller, TuningSession& session,
                                 QWidget* parent)
    : QGroupBox(QStringLiteral("Presets"), parent), controller_(controller), session_(session) {
  auto* h = new QHBoxLayout(this);
  preset_box_ = new QComboBox;
  preset_box_->setObjectName(QStringLiteral("tuningPresets"));
  preset_box_->setToolTip(QStringLiteral(
      "Built-in presets (device-default: from the device description; paper: the paper's "
      "section 4 values) and the preset files loaded"));
  auto* apply = new QPushButton(QStringLiteral("Apply"));
  apply->setObjectName(QStringLiteral("tuningPresetApply"));
  apply->setToolTip(
      QStringLiteral("Set the preset's values on every running estimator it "
                     "names (one undo step)"));
  auto* load = new QPushButton(QStringLiteral("Load\u2026"));
  load->setObjectName(QStringLiteral("tuningPresetLoad"));
  auto* save = new QPushButton(QStringLiteral("Save\u2026"));
  save->setObjectName(QStringLiteral("tuningPresetSave"));
  save->setToolTip(QStringLiteral("Save the running estimators' values as a preset file"));
  h->addWidget(preset_box_, 1);
  h->addWidget(apply);
  h->addWidget(load);
  h->addWidget(save);
  connect(apply, &QPushButton::clicked, this, [this] {
    const int i = preset_box_->currentIndex();
    if (i >= 0 && i < int(presets_.size())) applyPreset(presets_[std::size_t(i)]);
  });
  connect(load, &QPushButton::clicked, this, [this] {
    const QString dir = defaultPresetDirectory();
    QDir().mkpath(dir);
    const QString path =
        QFileDialog::getOpenFileName(this, QStringLiteral("Load estimator preset"), dir,
                                     QStringLiteral("Estimator presets (*.json);;All files (*)"));
    if (!path.isEmpty()) loadPresetFile(path);
  });
  connect(save, &QPushButton::clicked, this, [this] {
    const QString dir = defaultPresetDirectory();
    QDir().mkpath(dir);
    const QString path = QFileDialog::getSaveFileName(this, QStringLiteral("Save estimator preset"),
                                                      dir + QStringLiteral("/my-tuning.json"),
                                                      QStringLiteral("Estimator presets (*.json)"));
    if (!path.isEmpty()) savePresetFile(path, QFileInfo(path).completeBaseName());
  });
}

QString TuningPresetBox::fail(const QString& error) {
  emit message(error, true);
  return error;
}

QString TuningPresetBox::defaultPresetDirectory() {
  return QStandardPaths::writableLocation(QStandardPaths::AppDataLocation) +
         QStringLiteral("/presets");
}

void TuningPresetBox::setChoiceEnabled(bool on) {
  preset_box_->setEnabled(on);
}

void TuningPresetBox::refreshList() {
  const QString current = preset_box_->currentText();
  std::vector<core::EstimatorPreset> loaded;
  for (std::size_t i = 0; i < presets_.size(); ++i) {
    if (i >= core::estimatorPresetNames().size()) loaded.push_back(presets_[i]);
  }
  const core::Engine* e = controller_.engine();
  presets_ = core::estimatorPresets(e != nullptr ? e->model() : controller_.session().model(),
                                    detail::engineRate(controller_));
  for (auto& p : loaded)
    presets_.push_back(std::move(p));
  preset_box_->clear();
  for (const core::EstimatorPreset& p : presets_) {
    preset_box_->addItem(QString::fromStdString(p.name));
    preset_box_->setItemData(preset_box_->count() - 1, QString::fromStdString(p.description),
                             Qt::ToolTipRole);
  }
  const int i = preset_box_->findText(current);
  if (i >= 0) preset_box_->setCurrentIndex(i);
}

QString TuningPresetBox::applyPreset(const core::EstimatorPreset& preset) {
  std::vector<TuningChange> changes;
  int matched = 0;
  for (int s : session_.activeSlots()) {
    const TuningSession::Slot* sl = session_.slot(s);
    auto it = preset.values.find(sl->estimator);
    if (it == preset.values.end()) continue;
    ++matched;
    for (const auto& [key, value] : it->second) {
      if (session_.info(s, key) == nullptr) {
        QStringList known;
        for (const core::ParameterInfo& p : sl->schema)
          known << QString::fromStdString(p.key);
        const QString error =
            QStringLiteral("preset '%1': estimator '%2' has no parameter '%3' (known: %4)")
                .arg(QString::fromStdString(preset.name), QString::fromStdString(sl->estimator),
                     QString::fromStdString(key), known.join(QStringLiteral(", ")));
        return fail(error);
      }
      changes.push_back(TuningChange{s, sl->estimator, key, 0.0, value});
    }
  }
  if (matched == 0) {
    QStringList names;
    for (const auto& [n, v] : preset.values)
      names << QString::fromStdString(n);
    const QString error = QStringLiteral("preset '%1' has values for %2, none of which is running")
                              .arg(QString::fromStdString(preset.name),
                                   names.isEmpty() ? QStringLiteral("no estimator")
                                                   : names.join(QStringLiteral(", ")));
    return fail(error);
  }
  const QString error = session_.setValues(
      QStringLiteral("preset %1").arg(QString::fromStdString(preset.name)), std::move(changes));
  if (!error.isEmpty()) {
    emit message(QStringLiteral("preset '%1': %2").arg(QString::fromStdString(preset.name), error),
                 true);
    return error;
  }
  emit message(QStringLiteral("preset '%1' applied").arg(QString::fromStdString(preset.name)),
               false);
  return {};
}

QString TuningPresetBox::loadPresetFile(const QString& path) {
  core::EstimatorPreset preset;
  try {
    preset = core::loadPreset(path.toStdString());
  } catch (const std::exception& e) {
    return fail(QString::fromUtf8(e.what()));
  }
  if (preset.name.empty()) preset.name = QFileInfo(path).completeBaseName().toStdString();
  const QString error = applyPreset(preset);
  if (!error.isEmpty()) return error;
  auto same = std::find_if(presets_.begin() + std::ptrdiff_t(core::estimatorPresetNames().size()),
                           presets_.end(),
                           [&](const core::EstimatorPreset& p) { return p.name == preset.name; });
  if (same != presets_.end()) {
    *same = preset;
  } else {
    presets_.push_back(preset);
    preset_box_->addItem(QString::fromStdString(preset.name));
  }
  preset_box_->setCurrentText(QString::fromStdString(preset.name));
  emit message(QStringLiteral("preset '%1' loaded from %2 and applied")
                   .arg(QString::fromStdString(preset.name), path),
               false);
  return {};
}

QString TuningPresetBox::savePresetFile(const QString& path, const QString& name) {
  core::EstimatorPreset preset;
  preset.name = name.toStdString();
  preset.description = "saved from the console's Tuning panel";
  const std::vector<int> active = session_.activeSlots();
  if (active.empty()) {
    return fail(QStringLiteral("no estimator running: nothing to save"));
  }
  // The primary first: if a comparison runs the same estimator, the primary's values win.
  for (auto it = active.rbegin(); it != active.rend(); ++it) {
    const TuningSession::Slot* sl = session_.slot(*it);
    auto& values = preset.values[sl->estimator];
    for (std::size_t i = 0; i < sl->schema.size(); ++i)
      values[sl->schema[i].key] = sl->values[i];
  }
  try {
    core::savePreset(preset, path.toStdString());
  } catch (const std::exception& e) {
    return fail(QString::fromUtf8(e.what()));
  }
  emit message(QStringLiteral("preset '%1' saved to %2").arg(name, path), false);
  return {};
}

}  // namespace hapticon::ui
