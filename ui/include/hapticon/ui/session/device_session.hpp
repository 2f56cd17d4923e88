// SPDX-License-Identifier: MIT
#pragma once
// DeviceSession: the device description the console is working with, shared by every panel.
// Loading is a plain function (tested without Qt widgets); the session only holds the result and
// tells panels when it changes. The real-time engine (a later issue) hangs off this session.
//
// Threads: GUI thread only.

#include <QObject>
#include <QString>
#include <optional>
#include <string>

#include "hapticon/core/model/device_model.hpp"

namespace hapticon::ui {

// Result of loading a description file: the model, or the loader's message
// (core::DeviceModelError::what(), which names the file, the field and what was expected).
struct LoadResult {
  std::optional<core::DeviceModel> model;
  std::string error;  // empty on success
  bool ok() const { return model.has_value(); }
};

// Loads and validates a description file with core::loadDeviceModel. Never throws.
LoadResult loadDeviceDescription(const std::string& path);

class DeviceSession : public QObject {
  Q_OBJECT

 public:
  explicit DeviceSession(core::DeviceModel model, QObject* parent = nullptr);

  const core::DeviceModel& model() const { return model_; }
  // File the model came from, or "built-in reference" when it has none.
  QString sourceText() const;

  // Loads `path`. On success replaces the model, emits modelChanged() and returns an empty
  // string; on failure keeps the current model and returns the error message.
  QString load(const QString& path);
  // Replaces the model (emits modelChanged()).
  void setModel(core::DeviceModel model);

 signals:
  void modelChanged();

 private:
  core::DeviceModel model_;
};

}  // namespace hapticon::ui
