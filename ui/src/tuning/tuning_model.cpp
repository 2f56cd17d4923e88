// SPDX-License-Identifier: MIT
#include "hapticon/ui/tuning/tuning_model.hpp"

#include <QLocale>
#include <algorithm>
#include <cmath>

namespace hapticon::ui {

bool isSwitchParameter(const core::ParameterInfo& p) {
  return p.unit == "0/1";
}

bool usesLogSlider(const core::ParameterInfo& p) {
  return p.log_scale && p.min_value > 0.0 && p.max_value > p.min_value;
}

int sliderPosition(const core::ParameterInfo& p, double value, int steps) {
  if (!(p.max_value > p.min_value) || !std::isfinite(value)) return 0;
  const double v = std::clamp(value, p.min_value, p.max_value);
  double f;
  if (usesLogSlider(p)) {
    f = std::log(v / p.min_value) / std::log(p.max_value / p.min_value);
  } else {
    f = (v - p.min_value) / (p.max_value - p.min_value);
  }
  return std::clamp(static_cast<int>(std::lround(f * steps)), 0, steps);
}

double sliderValue(const core::ParameterInfo& p, int position, int steps) {
  const double f = std::clamp(double(position) / double(std::max(steps, 1)), 0.0, 1.0);
  if (position <= 0) return p.min_value;
  if (position >= steps) return p.max_value;
  if (usesLogSlider(p)) return p.min_value * std::pow(p.max_value / p.min_value, f);
  return p.min_value + f * (p.max_value - p.min_value);
}

QString formatParameterValue(double value) {
  if (value == 0.0) return QStringLiteral("0");
  const double a = std::abs(value);
  if (a >= 1e-3 && a < 1e4) {
    QString s = QString::number(value, 'g', 4);
    return s;
  }
  return QString::number(value, 'e', 3);
}

bool parseParameterValue(const core::ParameterInfo& p, const QString& text, double& value,
                         QString& error) {
  const QString t = text.trimmed();
  const QString range = QStringLiteral("%1 to %2 %3")
                            .arg(formatParameterValue(p.min_value),
                                 formatParameterValue(p.max_value), QString::fromStdString(p.unit));
  bool ok = false;
  QLocale c = QLocale::c();
  c.setNumberOptions(QLocale::RejectGroupSeparator);
  const double v = c.toDouble(t, &ok);
  if (!ok || !std::isfinite(v)) {
    error =
        QStringLiteral("%1: '%2' is not a number (expected a value from %3, e.g. %4)")
            .arg(QString::fromStdString(p.key), t, range, formatParameterValue(p.default_value));
    return false;
  }
  if (v < p.min_value || v > p.max_value) {
    error = QStringLiteral("%1: %2 is out of range (expected %3)")
                .arg(QString::fromStdString(p.key), formatParameterValue(v), range);
    return false;
  }
  if (isSwitchParameter(p) && v != 0.0 && v != 1.0) {
    error = QStringLiteral("%1: expected 0 or 1, got %2")
                .arg(QString::fromStdString(p.key), formatParameterValue(v));
    return false;
  }
  value = v;
  return true;
}

namespace {

void column(const TelemetryHistory& h, SignalId id, std::uint64_t a, std::uint64_t b,
            std::vector<double>& out) {
  out.clear();
  out.reserve(static_cast<std::size_t>(b - a));
  h.forEach(id, a, b, [&out](double, float v) { out.push_back(static_cast<double>(v)); });
}

}  // namespace

core::WindowScore scoreSlot(const TelemetryHistory& history, int slot,
                            const std::vector<int>& joints, double window_s, double rate_hz,
                            const core::WindowScoreOptions& options) {
  core::EstimatorWindow w;
  w.dt = rate_hz > 0.0 ? 1.0 / rate_hz : 1e-3;
  if (history.empty() || !history.has({Quantity::EstimateQ, 0, slot})) {
    return core::scoreEstimatorWindow(w, options);
  }
  const double t1 = history.newestTime();
  const auto [a, b] = history.range(t1 - window_s, t1);
  for (int j : joints) {
    core::JointWindow jw;
    column(history, {Quantity::EstimateQ, j, slot}, a, b, jw.q);
    column(history, {Quantity::EstimateQd, j, slot}, a, b, jw.qd);
    column(history, {Quantity::EstimateQdd, j, slot}, a, b, jw.qdd);
    column(history, {Quantity::TrueQ, j, -1}, a, b, jw.true_q);
    column(history, {Quantity::TrueQd, j, -1}, a, b, jw.true_qd);
    column(history, {Quantity::TrueQdd, j, -1}, a, b, jw.true_qdd);
    w.joints.push_back(std::move(jw));
  }
  column(history, {Quantity::Nis, 0, slot}, a, b, w.nis);
  w.innovation.resize(static_cast<std::size_t>(componentCount(Quantity::Innovation)));
  for (int c = 0; c < componentCount(Quantity::Innovation); ++c)
    column(history, {Quantity::Innovation, c, slot}, a, b, w.innovation[std::size_t(c)]);
  return core::scoreEstimatorWindow(w, options);
}

std::vector<core::EstimatorInput> autotuneInput(const TelemetryHistory& history, double seconds) {
  std::vector<core::EstimatorInput> in;
  if (history.empty()) return in;
  const double t1 = history.newestTime();
  const auto [a, b] = history.range(t1 - seconds, t1);
  in.reserve(static_cast<std::size_t>(b - a));
  for (std::uint64_t s = a; s < b; ++s) {
    core::EstimatorInput x;
    x.t = history.time(s);
    for (int j = 0; j < core::kAllJoints; ++j) {
      x.q_meas(j) = static_cast<double>(history.value({Quantity::MeasuredQ, j, -1}, s));
      // What the estimators stepped on (the device's torque, else the engine's last command).
      x.tau_m(j) = static_cast<double>(history.value({Quantity::TorqueInput, j, -1}, s));
    }
    in.push_back(x);
  }
  return in;
}

}  // namespace hapticon::ui
