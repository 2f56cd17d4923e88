// SPDX-License-Identifier: MIT
#include "hapticon/ui/session/device_session.hpp"

#include <exception>
#include <utility>

namespace hapticon::ui {

LoadResult loadDeviceDescription(const std::string& path) {
  LoadResult result;
  try {
    result.model = core::loadDeviceModel(path);
  } catch (const core::DeviceModelError& e) {
    result.error = e.what();
  } catch (const std::exception& e) {
    result.error = path + ": " + e.what();
  }
  return result;
}

DeviceSession::DeviceSession(core::DeviceModel model, QObject* parent)
    : QObject(parent), model_(std::move(model)) {}

QString DeviceSession::sourceText() const {
  return model_.source.empty() ? QStringLiteral("built-in reference")
                               : QString::fromStdString(model_.source);
}

QString DeviceSession::load(const QString& path) {
  LoadResult result = loadDeviceDescription(path.toStdString());
  if (!result.ok()) return QString::fromStdString(result.error);
  setModel(std::move(*result.model));
  return {};
}

void DeviceSession::setModel(core::DeviceModel model) {
  model_ = std::move(model);
  emit modelChanged();
}

}  // namespace hapticon::ui
