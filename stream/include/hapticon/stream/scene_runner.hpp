// SPDX-License-Identifier: MIT
#pragma once
// SceneRunner: renders the haptic test scene (core/haptics/haptic_scene.hpp) through the
// external wrench command path, as any client of the command port would. A thread of its own
// reads a telemetry subscription, evaluates the scene at the handle (TelemetrySample's
// handle_position and the linear part of handle_twist: the primary estimate's kinematics) and
// posts an ExternalWrenchCommand (sender 1, increasing seq, t_send = CLOCK_MONOTONIC) to a sink:
// in the console controller.commands().sinkFor(id) (stream/command_arbiter.hpp), in the CLI an
// arbiter into the engine. The engine then caps, rate-limits and times the command out as any
// other (external_wrench.hpp).
//
// Each cycle it posts only when the newest sample has a valid primary estimate and handle
// kinematics, the device is enabled with force output on and no program runs; otherwise it
// posts nothing (a command already held times out and fades in the engine). When the scene is
// switched off (or the runner stops) it posts one zero command, so the force ramps down at the
// engine's rate limit at once, and calls `release` (the arbiter's slot is free for other
// sources).
//
// Relative scenes (HapticScene::relative) are placed at the handle's position at the first valid
// sample after start or resetOrigin(); the origin stays while parameters change.
//
// Latency: the thread wakes just after the engine's next publication, predicted as in
// StateStreamer (state_streamer.hpp). The command computed from sample k reaches the engine's
// slot during cycle k's tail and is taken at the start of cycle k + 1, so the scene sees one
// cycle of delay more than the engine's own control law. For every command the engine takes,
// the runner measures from the source sample's t_mono to the torque written with it
// (ExternalWrenchTelemetry::t_written) and counts the cycles in between.
//
// Threads: construct, setScene(), resetOrigin(), stop() from one control thread (the GUI's, the
// CLI's); status() from one thread (the same). The sink and `release` run on the runner's
// thread. Per cycle the runner neither allocates nor locks (the sink may: the arbiter takes a
// short mutex).

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "hapticon/core/engine/external_wrench.hpp"
#include "hapticon/core/engine/telemetry.hpp"
#include "hapticon/core/engine/timing_histogram.hpp"
#include "hapticon/core/haptics/haptic_scene.hpp"
#include "hapticon/core/util/latest_value.hpp"

namespace hapticon::stream {

struct SceneRunnerOptions {
  double poll_interval_s = 200e-6;  // (0, 0.1] [s]
  int rt_priority = 0;              // 0: normal scheduling; 1..99: SCHED_FIFO when permitted
};

inline constexpr int kSceneDelayBins = 5;  // commands by delay: 0, 1, 2, 3, >= 4 cycles

struct SceneRunnerStatus {
  core::HapticScene scene;  // in force, absolute (origin added) once placed
  bool placed = false;      // a relative scene has its origin (or the scene is absolute)
  core::Vec3 origin = core::Vec3::Zero();  // [m]
  std::uint64_t samples = 0;               // telemetry samples seen
  std::uint64_t evaluated = 0;  // cycles the scene was evaluated (on, estimate and handle valid)
  std::uint64_t posted = 0;     // commands posted to the sink
  std::uint64_t skipped_invalid = 0;    // scene on, estimate or handle not valid
  std::uint64_t skipped_force_off = 0;  // scene on, force output off (or not enabled, program)
  std::uint64_t releases = 0;           // times the slot was given up
  std::uint64_t dropped = 0;            // samples lost by the runner lagging (its subscription)
  std::uint64_t wall_contact_cycles = 0;
  std::uint64_t sphere_contact_cycles = 0;
  std::uint64_t clamped_cycles = 0;
  // The last evaluation.
  bool handle_valid = false;
  core::Vec3 handle_position = core::Vec3::Zero();  // [m]
  core::Vec3 force = core::Vec3::Zero();            // [N]
  core::SceneContact contact;
  bool force_enabled = false;  // of the newest sample
  // Peaks since start (or resetPeaks()).
  double peak_force = 0.0;             // [N]
  double peak_wall_penetration = 0.0;  // [m]
  double peak_sphere_penetration = 0.0;
  // Latency from the source sample's t_mono to the torque written with its command.
  std::uint64_t latency_count = 0;
  core::Percentiles latency_us;
  std::array<std::uint64_t, kSceneDelayBins> delay_cycles{};
};

class SceneRunner {
 public:
  using Sink = std::function<void(const core::ExternalWrenchCommand&)>;
  using Release = std::function<void()>;

  // rate_hz: the engine's (the scene's limits, core::sceneLimits). Starts the thread with the
  // scene off. std::invalid_argument for a null subscription, sink or release, or bad options.
  SceneRunner(std::unique_ptr<core::TelemetrySubscription> subscription, double rate_hz, Sink sink,
              Release release, SceneRunnerOptions options = {});
  ~SceneRunner();  // stop()
  SceneRunner(const SceneRunner&) = delete;
  SceneRunner& operator=(const SceneRunner&) = delete;

  // Validates (core::SceneError, nothing changes) and hands the scene to the runner's thread,
  // which takes it at its next wake-up. Lock-free.
  void setScene(const core::HapticScene& scene);
  const core::SceneLimits& limits() const { return limits_; }
  // A relative scene is placed again at the next valid sample's handle position.
  void resetOrigin() { reset_origin_.store(true); }
  void resetPeaks() { reset_peaks_.store(true); }

  // Posts a last zero command and releases if it was posting, then ends the thread. Idempotent.
  void stop();
  SceneRunnerStatus status();
  std::string scheduler() const { return scheduler_; }

 private:
  struct Sent {
    std::uint64_t seq = 0;
    double t_send = 0.0;
    double t_mono = 0.0;  // of the source sample
    std::uint64_t cycle = 0;
  };
  static constexpr std::size_t kSentRing = 64;

  void threadMain();
  void onSample(const core::TelemetrySample& s);
  void evaluate(const core::TelemetrySample& s);
  void giveUp();
  void post(const core::Vec6& w, const core::TelemetrySample& s);

  std::unique_ptr<core::TelemetrySubscription> subscription_;
  core::SceneLimits limits_;
  Sink sink_;
  Release release_;
  SceneRunnerOptions options_;
  core::LatestValue<core::HapticScene> scene_in_;
  core::LatestValue<SceneRunnerStatus> status_out_;
  SceneRunnerStatus status_;  // reader's copy
  core::TimingHistogram latency_;
  std::atomic<bool> reset_origin_{false};
  std::atomic<bool> reset_peaks_{false};
  std::atomic<bool> stop_{false};
  std::atomic<bool> started_{false};
  std::string scheduler_;
  // Runner thread only.
  core::HapticScene scene_;   // as given
  core::HapticScene placed_;  // absolute
  SceneRunnerStatus st_;
  core::TelemetrySample last_;
  bool have_last_ = false;
  bool posting_ = false;  // posted since the last release
  std::uint64_t seq_ = 0;
  std::array<Sent, kSentRing> sent_{};
  std::thread thread_;
};

}  // namespace hapticon::stream
