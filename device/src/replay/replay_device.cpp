// SPDX-License-Identifier: MIT
#include "hapticon/device/replay/replay_device.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/recording/recording_csv.hpp"

namespace hapticon::device {

using core::IoResult;
using core::IoStatus;
using core::Vec7;

namespace {

constexpr const char* kNoForce = "replay: force output is impossible on a recording";

void checkSpeed(double speed) {
  if (!(speed >= kReplayMinSpeed && speed <= kReplayMaxSpeed)) {
    throw std::invalid_argument("replay device: speed " + std::to_string(speed) +
                                " out of range (expected 0.1 to 10)");
  }
}

}  // namespace

ReplayDevice::ReplayDevice(const core::DeviceModel& model, ReplayOptions options)
    : options_(std::move(options)) {
  (void)model;  // the recording holds angles with the description's zeros already removed
  if (options_.input.empty()) {
    throw std::invalid_argument("replay device: option input (the recording CSV) is required");
  }
  checkSpeed(options_.speed);
  // Everything is read and checked before anything is kept: a bad file leaves nothing behind.
  const core::Recording rec = core::Recording::read(options_.input, core::recordingInputColumns());
  const double rate = core::recordingRate(rec);
  // The engine runs at the recording's rate: one it cannot run at is the file's fault.
  if (!(rate >= core::kMinEngineRate && rate <= core::kMaxEngineRate)) {
    char text[160];
    std::snprintf(text, sizeof text,
                  "the t column's sample rate is %.6g Hz (expected %g to %g Hz, the rates the "
                  "engine runs at)",
                  rate, core::kMinEngineRate, core::kMaxEngineRate);
    throw core::RecordingCsvError(options_.input, 0, 0, text);
  }
  const bool truth = rec.hasTruth();
  std::vector<std::string> used = core::recordingInputColumns();
  if (truth) {
    for (std::string& c : core::truthCsvColumns())
      used.push_back(std::move(c));
  }
  core::requireFinite(rec, used);

  std::vector<Row> rows(rec.rows());
  const std::vector<double>& t = rec.values("t");
  for (std::size_t k = 0; k < rows.size(); ++k) {
    Row& r = rows[k];
    r.t = t[k];
    r.qm = rec.joints7(k, "qm");
    r.tau = rec.joints7(k, "tau");
    if (truth) {
      r.q = rec.joints7(k, "q");
      r.qd = rec.joints7(k, "qd");
      r.qdd = rec.joints7(k, "qdd");
      r.text = rec.joints6(k, "text");
    }
  }
  rows_ = std::move(rows);
  rate_hz_ = rate;
  has_truth_ = truth;
  speed_.store(options_.speed);
  loop_.store(options_.loop);
  position_t_.store(rows_.front().t);
}

const char* ReplayDevice::forceRefusal() const {
  return kNoForce;
}

IoResult ReplayDevice::configure() {
  next_ = 0;
  seek_row_.store(-1);
  finished_.store(false, std::memory_order_release);
  loops_.store(0);
  position_t_.store(rows_.front().t);
  active_ = false;
  configured_ = true;
  return IoResult::success();
}

IoResult ReplayDevice::activate() {
  if (!configured_) return {IoStatus::NotReady, "replay: activate before configure"};
  active_ = true;
  return IoResult::success();
}

IoResult ReplayDevice::deactivate() {
  active_ = false;
  return IoResult::success();
}

IoResult ReplayDevice::shutdown() {
  active_ = false;
  configured_ = false;
  return IoResult::success();
}

IoResult ReplayDevice::write(const Vec7& tau) {
  if (!active_) return {IoStatus::NotReady, "replay: write while not enabled"};
  if (!tau.allFinite() || (tau.array() != 0.0).any()) return {IoStatus::InvalidArgument, kNoForce};
  return IoResult::success();
}

IoResult ReplayDevice::read(core::DeviceSample& sample) {
  if (!configured_) return {IoStatus::NotReady, "replay: read before configure"};
  if (paused_.load(std::memory_order_relaxed)) {  // a pending seek waits for play
    sample.hold = true;
    paused_reads_.fetch_add(1, std::memory_order_release);
    return IoResult::success();
  }
  bool restart = false;
  const std::int64_t seek = seek_row_.exchange(-1, std::memory_order_acq_rel);
  if (seek >= 0) {
    next_ = std::min(static_cast<std::size_t>(seek), rows_.size() - 1);
    finished_.store(false, std::memory_order_release);
    restart = true;
  }
  if (next_ >= rows_.size()) {
    if (!loop_.load(std::memory_order_relaxed)) {
      finished_.store(true, std::memory_order_release);
      sample.hold = true;
      return IoResult::success();
    }
    next_ = 0;
    restart = true;
    finished_.store(false, std::memory_order_release);  // loop turned on at the end
    loops_.fetch_add(1, std::memory_order_relaxed);
  }
  const Row& r = rows_[next_++];
  sample.t = r.t;
  sample.q = r.qm;
  sample.valid.fill(true);
  sample.has_tau = true;
  sample.tau = r.tau;
  sample.recorded = true;
  sample.restart = restart;
  sample.has_truth = has_truth_;
  if (has_truth_) {
    sample.truth = core::PlantTruth{};
    sample.truth.state.t = r.t;
    sample.truth.state.q = r.q;
    sample.truth.state.qd = r.qd;
    sample.truth.qdd = r.qdd;
    sample.truth.tau_ext = r.text;
  }
  position_t_.store(r.t, std::memory_order_relaxed);
  return IoResult::success();
}

void ReplayDevice::setPaused(bool paused) {
  paused_.store(paused, std::memory_order_relaxed);
}

void ReplayDevice::seek(double t) {
  const double t0 = rows_.front().t;
  const double rel = std::isfinite(t) ? (t - t0) * rate_hz_ : 0.0;
  const auto last = static_cast<double>(rows_.size() - 1);
  const auto row = static_cast<std::int64_t>(std::llround(std::clamp(rel, 0.0, last)));
  position_t_.store(rows_[static_cast<std::size_t>(row)].t, std::memory_order_relaxed);
  seek_row_.store(row, std::memory_order_release);
}

void ReplayDevice::setSpeed(double speed) {
  if (!std::isfinite(speed)) return;
  speed_.store(std::clamp(speed, kReplayMinSpeed, kReplayMaxSpeed), std::memory_order_relaxed);
}

void ReplayDevice::setLoop(bool loop) {
  loop_.store(loop, std::memory_order_relaxed);
}

void registerReplayBackend() {
  core::registerDeviceBackend(
      "replay", [](const core::DeviceModel& model, const core::DeviceBackendConfig& config) {
        ReplayOptions o;
        for (const auto& [key, value] : config.options) {
          if (key == "input") {
            o.input = value;
          } else if (key == "speed") {
            double v = 0.0;
            const auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
            if (ec != std::errc() || ptr != value.data() + value.size()) {
              throw std::invalid_argument("replay device: option speed='" + value +
                                          "' is not a number (expected 0.1 to 10)");
            }
            o.speed = v;
          } else if (key == "loop") {
            if (value != "0" && value != "1") {
              throw std::invalid_argument("replay device: option loop='" + value +
                                          "' (expected 0 or 1)");
            }
            o.loop = value == "1";
          } else {
            throw std::invalid_argument("replay device: unknown option '" + key +
                                        "' (known: input, loop, speed)");
          }
        }
        return std::make_unique<ReplayDevice>(model, o);
      });
}

}  // namespace hapticon::device
