// SPDX-License-Identifier: MIT
#pragma once
// ReplayDevice: the "replay" backend. It plays a recording (the `simulate` CSV format, or the
// recorder's own CSV: docs/recording.md) into the engine as if it were a device: every read()
// hands out the next row's measured angles qm1..qm7 and motor torques tau1..tau7, at the
// recording's own time and rate. The row's torque is the estimators' torque input
// (DeviceSample::tau, held over [t, t + T) as `hapticon-cli estimate` reads it), so a free-run
// replay gives `estimate`'s estimates sample for sample. The ground truth columns (q, qd, qdd,
// text), when all present, come with every sample as in simulation.
//
// The whole file is loaded and checked in the constructor (never on the real-time path): the
// columns t, qm1..qm7, tau1..tau7 must be present, the times strictly increasing at a constant
// rate (every step within 1 % of the mean step, which gives rateHz()) and every value used
// finite. A bad file throws core::RecordingCsvError naming the file, the line, the column and
// what was expected; nothing is half-loaded.
//
// Force output is impossible (forceRefusal()); write() accepts only zero torque. Without loop
// the end of the recording holds the engine (DeviceSample::hold) and finished() turns true;
// with loop the first row follows the last and the engine restarts its estimators
// (DeviceSample::restart). A seek restarts them too. Speed scales the engine's wall-clock pace
// (timeScale()); in free run the replay goes as fast as the engine can.
//
// Threads: as DeviceIo. The controls (setPaused, seek, setSpeed, setLoop) and the view
// (position, paused, finished, speed, loop) may be used from any thread: they are atomics, read
// by the worker at the next read().

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hapticon/core/engine/device_io.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::device {

inline constexpr double kReplayMinSpeed = 0.1;
inline constexpr double kReplayMaxSpeed = 10.0;

struct ReplayOptions {
  std::string input;   // the recording (CSV)
  double speed = 1.0;  // wall-clock pace [kReplayMinSpeed, kReplayMaxSpeed]
  bool loop = false;   // start over at the end instead of finishing
};

class ReplayDevice final : public core::DeviceIo {
 public:
  // Loads and checks the recording. Throws core::RecordingCsvError for a bad file,
  // std::invalid_argument for a speed out of range or an empty input.
  ReplayDevice(const core::DeviceModel& model, ReplayOptions options);

  std::string_view name() const override { return "replay"; }
  double rateHz() const override { return rate_hz_; }
  bool simulated() const override { return true; }
  double timeScale() const override { return speed_.load(std::memory_order_relaxed); }
  const char* forceRefusal() const override;
  bool finished() const override { return finished_.load(std::memory_order_acquire); }

  core::IoResult configure() override;  // rewinds to the first row
  core::IoResult activate() override;
  core::IoResult deactivate() override;
  core::IoResult read(core::DeviceSample& sample) override;
  core::IoResult write(const core::Vec7& tau) override;  // zero only
  core::IoResult shutdown() override;

  // Controls (any thread; effective at the next read).
  void setPaused(bool paused);
  // Continues from the row at `t` [s] of recording time (clamped to the recording; the engine
  // restarts its estimators there). Also leaves the end of the recording.
  void seek(double t);
  void setSpeed(double speed);  // clamped to [kReplayMinSpeed, kReplayMaxSpeed]
  void setLoop(bool loop);

  // View (any thread).
  bool paused() const { return paused_.load(std::memory_order_relaxed); }
  bool loop() const { return loop_.load(std::memory_order_relaxed); }
  double speed() const { return speed_.load(std::memory_order_relaxed); }
  // Time of the row last handed out [s] (the first row's before any).
  double position() const { return position_t_.load(std::memory_order_relaxed); }
  std::uint64_t loops() const { return loops_.load(std::memory_order_relaxed); }
  // Reads answered "hold" because the replay is paused, since construction: the engine's cycles
  // that found it paused (a test waits on these, not on a time, to see that a pause holds).
  std::uint64_t pausedReads() const { return paused_reads_.load(std::memory_order_acquire); }
  double startTime() const { return rows_.front().t; }
  double endTime() const { return rows_.back().t; }
  std::size_t rows() const { return rows_.size(); }
  bool hasTruth() const { return has_truth_; }
  const std::string& input() const { return options_.input; }

 private:
  struct Row {
    double t = 0.0;
    core::Vec7 qm = core::Vec7::Zero();
    core::Vec7 tau = core::Vec7::Zero();
    core::Vec7 q = core::Vec7::Zero();
    core::Vec7 qd = core::Vec7::Zero();
    core::Vec7 qdd = core::Vec7::Zero();
    core::Vec6 text = core::Vec6::Zero();
  };

  ReplayOptions options_;
  std::vector<Row> rows_;
  double rate_hz_ = 0.0;
  bool has_truth_ = false;
  bool configured_ = false;
  bool active_ = false;
  std::size_t next_ = 0;  // worker: the row the next read hands out

  std::atomic<bool> paused_{false};
  std::atomic<bool> loop_{false};
  std::atomic<double> speed_{1.0};
  std::atomic<std::int64_t> seek_row_{-1};  // -1: no seek pending
  std::atomic<bool> finished_{false};
  std::atomic<double> position_t_{0.0};
  std::atomic<std::uint64_t> loops_{0};
  std::atomic<std::uint64_t> paused_reads_{0};
};

// Registers "replay" in the core backend registry. Options: "input" (the CSV, required),
// "speed" (0.1 to 10, default 1), "loop" ("0"/"1"). DeviceBackendConfig::rate_hz is ignored:
// the recording sets the rate.
void registerReplayBackend();

}  // namespace hapticon::device
