// SPDX-License-Identifier: MIT
#pragma once
// Recorder: writes the engine's telemetry to a CSV file on its own thread, consuming its own
// telemetry subscription (so recording never touches the real-time thread).
//
// Columns, in order (the conventions of `hapticon-cli simulate`, then extras):
//   t, qm1..qm7 (measured [rad], the description's encoder zeros removed), tau1..tau7 (motor
//   torque held over [t, t + 1/rate) [N·m]: the torque written in that cycle, on a replay the
//   recorded torque; TelemetrySample::tau_motor), so that `estimate` and the replay backend
//   read the file as they read a `simulate` file,
//   [ground truth, when RecorderOptions::ground_truth: q1..q7 [rad], qd1..qd7 [rad/s],
//    qdd1..qdd7 [rad/s²], text1..text6 (external torque on joints 1-6 [N·m])],
//   period_us, compute_us (cycle timing [µs]), state (DeviceState as an integer),
//   fault (FaultCode as an integer), force (0/1),
//   [primary estimate, when RecorderOptions::estimator_columns: est_q1..7, est_qd1..7,
//    est_qdd1..7, est_innov1..6 (innovation over its standard deviation, 0 without one),
//    est_nis (normalised innovation squared, 0 without one), est_restarts (divergence-guard
//    restarts so far), est_restart_reason (the last one's RestartReason as an integer, 0 none)].
// Numbers are written in the shortest form that reads back to the same double.
//
// Durability: complete lines are collected in memory and handed to the kernel with write(2)
// (whole lines only, never a partial one) at least every flush_interval (<= 1 s) and at stop().
// So a crash of the process loses at most flush_interval of data and the file is always a valid
// CSV: the header and complete rows.
//
// Threads: construct, stop() and the accessors from a control thread; the recorder's own thread
// does the rest.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hapticon/core/engine/telemetry.hpp"

namespace hapticon::core {

struct RecorderOptions {
  bool ground_truth = true;        // truth columns (leave off for a real device)
  bool estimator_columns = true;   // primary estimate columns
  double flush_interval_s = 0.25;  // (0, 1] [s]
  double poll_interval_s = 0.005;  // how often the thread drains the ring [s]
};

class Recorder {
 public:
  // Opens (truncates) `path`, writes the header and starts the thread. Throws
  // std::invalid_argument for bad options or a null subscription, std::runtime_error naming the
  // file when it cannot be opened.
  Recorder(std::unique_ptr<TelemetrySubscription> subscription, const std::string& path,
           RecorderOptions options = {});
  ~Recorder();  // stop()
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Drains what is queued, writes it, closes the file. Idempotent.
  void stop();

  static std::vector<std::string> columns(const RecorderOptions& options);

  const std::string& path() const { return path_; }
  std::uint64_t rowsWritten() const { return rows_written_.load(); }  // handed to the kernel
  std::uint64_t flushes() const { return flushes_.load(); }
  std::uint64_t dropped() const { return subscription_->dropped(); }  // samples lost by lagging
  // Empty unless a write failed (then recording stopped).
  std::string error() const;

 private:
  void threadMain();
  void appendRow(const TelemetrySample& s);
  bool flushBuffer();

  std::unique_ptr<TelemetrySubscription> subscription_;
  std::string path_;
  RecorderOptions options_;
  int fd_ = -1;
  std::string buffer_;  // complete lines only
  std::uint64_t rows_buffered_ = 0;
  std::atomic<std::uint64_t> rows_written_{0};
  std::atomic<std::uint64_t> flushes_{0};

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::string error_;
  std::thread thread_;
};

}  // namespace hapticon::core
