// SPDX-License-Identifier: MIT
#pragma once
// SelfTuner: the self-tuning of a Kalman filter (docs/estimators.md, "Self-tuning"). The owning
// estimator records every sample into a window of kWindowS seconds; when the window is full it is
// handed over (a buffer swap, no copy, no allocation) as a search job: the auto-tune's multi-step
// prediction-error search (autotune.hpp) of the estimator's unpinned adaptive parameters on that
// window, started from the values in force. The result is applied kDelayS after the window
// closed: the search runs either synchronously on the owner's thread (offline: deterministic) or
// on another thread (the engine's tuning thread), and as long as it is done by then both give
// the same estimates.
//
// Threads: record()/due() on the owning thread (real-time safe); run() on the owner (synchronous)
// or on one other thread (asynchronous); the job's buffers change hands through one atomic
// state, so neither side ever waits for the other.

#include <atomic>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core::detail {

class SelfTuner {
 public:
  static constexpr double kWindowS = 2.0;  // samples per search [s]
  static constexpr double kDelayS = 1.0;   // from a window's end to its result's use [s]

  // `schema`: the owner's parameter schema (copied); `rate_hz` its sample rate.
  SelfTuner(std::string estimator, const DeviceModel& model, double rate_hz,
            std::vector<ParameterInfo> schema);

  // Owner, every step with adaptation on and not held. `values` and `pinned` are the owner's
  // (one per schema entry). Real-time safe.
  void record(const EstimatorInput& in, const std::vector<double>& values,
              const std::vector<char>& pinned);
  // Owner, every step: when a finished search's due time has come, writes its values into
  // `values` (skipping keys pinned since) and returns true (the owner re-applies its
  // parameters). With `discard`, drops a finished result instead (adaptation off or held).
  bool due(double t, std::vector<double>& values, const std::vector<char>& pinned, bool discard);
  // Starts a new window (after a reset of the owner).
  void restartWindow() { fill_count_ = 0; }

  // Runs the posted search, if any; true if it ran one. Allocates.
  bool run();
  // Offline: the first (wide) search on `samples`, now, written into `values` (pinned keys
  // kept); later windows search narrowly. False when the search failed. Allocates.
  bool searchNow(std::span<const EstimatorInput> samples, std::vector<double>& values,
                 const std::vector<char>& pinned);

  void setAsync(bool async) { async_ = async; }
  bool async() const { return async_; }
  std::uint32_t tunes() const { return tunes_; }
  std::uint32_t late() const { return late_; }
  std::uint32_t skipped() const { return skipped_; }
  double lastTuneT() const { return last_tune_t_; }
  double searchCpuS() const { return search_cpu_ns_.load(std::memory_order_relaxed) * 1e-9; }

 private:
  enum State : int { kIdle, kPosted, kRunning, kDone };
  struct Job {
    std::vector<EstimatorInput> samples;
    std::vector<double> start;  // owner's values when posted
    std::vector<char> pinned;   // owner's pins when posted
    bool wide = true;           // the first search: wide grid
    double due_t = 0.0;
    double end_t = 0.0;          // time of the window's last sample
    std::vector<double> result;  // per schema entry; NaN: not changed
    bool ok = false;
  };
  void search(Job& job);

  std::string estimator_;
  DeviceModel model_;
  double rate_hz_;
  std::vector<ParameterInfo> schema_;
  std::size_t window_;
  bool async_ = false;
  std::atomic<int> state_{kIdle};
  Job jobs_[2];
  int fill_ = 0;  // index of the job whose samples the owner fills
  std::size_t fill_count_ = 0;
  int posted_ = 0;  // searches posted so far
  std::uint32_t tunes_ = 0, late_ = 0, skipped_ = 0;
  double last_tune_t_ = -1.0;
  std::atomic<std::int64_t> search_cpu_ns_{0};
};

}  // namespace hapticon::core::detail
