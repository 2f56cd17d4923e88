// SPDX-License-Identifier: MIT
#include "hapticon/stream/scene_runner.hpp"

#include <cmath>
#include <stdexcept>

#include "hapticon/stream/pacing.hpp"
#include "hapticon/stream/state_packet.hpp"

namespace hapticon::stream {

SceneRunner::SceneRunner(std::unique_ptr<core::TelemetrySubscription> subscription, double rate_hz,
                         Sink sink, Release release, SceneRunnerOptions options)
    : subscription_(std::move(subscription)),
      limits_(core::sceneLimits(rate_hz)),
      sink_(std::move(sink)),
      release_(std::move(release)),
      options_(options) {
  if (!subscription_)
    throw std::invalid_argument("scene runner: expected a telemetry subscription");
  if (!sink_ || !release_)
    throw std::invalid_argument("scene runner: expected a sink and a release");
  if (!(options_.poll_interval_s > 0.0 && options_.poll_interval_s <= 0.1)) {
    throw std::invalid_argument("scene runner: poll_interval_s must be in (0, 0.1] s, got " +
                                std::to_string(options_.poll_interval_s));
  }
  if (options_.rt_priority < 0 || options_.rt_priority > 99) {
    throw std::invalid_argument("scene runner: rt_priority must be 0 (normal) or 1 to 99, got " +
                                std::to_string(options_.rt_priority));
  }
  scene_.wall.enabled = scene_.sphere.enabled = scene_.spring.enabled = false;
  placed_ = scene_;
  st_.scene = scene_;
  status_ = st_;
  thread_ = std::thread([this] { threadMain(); });
  while (!started_.load())
    std::this_thread::yield();
}

SceneRunner::~SceneRunner() {
  stop();
}

void SceneRunner::setScene(const core::HapticScene& scene) {
  core::validate(scene, limits_);
  scene_in_.publish(scene);
}

void SceneRunner::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

SceneRunnerStatus SceneRunner::status() {
  status_out_.take(status_);
  SceneRunnerStatus out = status_;
  out.latency_us = latency_.percentiles();
  out.latency_count = out.latency_us.count;
  out.dropped = subscription_->dropped();
  return out;
}

void SceneRunner::giveUp() {
  if (!posting_) return;
  // A zero command first: the engine ramps the force down at its rate limit now rather than
  // holding the last one until it times out.
  if (have_last_) post(core::Vec6::Zero(), last_);
  release_();
  posting_ = false;
  ++st_.releases;
}

void SceneRunner::post(const core::Vec6& w, const core::TelemetrySample& s) {
  core::ExternalWrenchCommand cmd;
  cmd.sender = 1;
  cmd.seq = ++seq_;
  cmd.t_send = monotonicSeconds();
  cmd.wrench = w;
  Sent& slot = sent_[seq_ % kSentRing];
  slot.seq = seq_;
  slot.t_send = cmd.t_send;
  slot.t_mono = s.t_mono;
  slot.cycle = s.cycle;
  sink_(cmd);
  ++st_.posted;
}

void SceneRunner::onSample(const core::TelemetrySample& s) {
  ++st_.samples;
  // One of our commands taken by the engine in this cycle: its latency and delay.
  const core::ExternalWrenchTelemetry& e = s.external;
  if (e.fresh && e.seq != 0) {
    const Sent& slot = sent_[e.seq % kSentRing];
    if (slot.seq == e.seq && slot.t_send == e.t_send && e.t_written > 0.0) {
      latency_.add(e.t_written - slot.t_mono);
      const std::uint64_t d = s.cycle >= slot.cycle ? s.cycle - slot.cycle : 0;
      ++st_.delay_cycles[static_cast<std::size_t>(
          d < std::uint64_t(kSceneDelayBins - 1) ? d : std::uint64_t(kSceneDelayBins - 1))];
    }
  }
}

void SceneRunner::evaluate(const core::TelemetrySample& s) {
  st_.force_enabled = s.force_enabled;
  st_.handle_valid = s.primary.valid && s.handle_valid;
  if (!scene_.anyEnabled()) {
    giveUp();
    st_.force.setZero();
    st_.contact = core::SceneContact{};
    return;
  }
  if (!st_.handle_valid) {
    ++st_.skipped_invalid;
    return;
  }
  const core::Vec3 p = s.handle_position;
  st_.handle_position = p;
  if (!st_.placed) {
    st_.origin = scene_.relative ? p : core::Vec3::Zero();
    placed_ = scene_.relative ? scene_.shifted(st_.origin) : scene_;
    st_.placed = true;
    st_.scene = placed_;
  }
  const core::Vec3 v = s.handle_twist.head<3>();
  core::SceneContact c;
  const core::Vec6 w = core::wrench(placed_, p, v, &c);
  ++st_.evaluated;
  st_.force = w.head<3>();
  st_.contact = c;
  if (c.wall) ++st_.wall_contact_cycles;
  if (c.sphere) ++st_.sphere_contact_cycles;
  if (c.clamped) ++st_.clamped_cycles;
  st_.peak_force = std::max(st_.peak_force, st_.force.norm());
  st_.peak_wall_penetration = std::max(st_.peak_wall_penetration, c.wall_penetration);
  st_.peak_sphere_penetration = std::max(st_.peak_sphere_penetration, c.sphere_penetration);
  const bool allowed = s.state == core::DeviceState::Enabled && s.force_enabled &&
                       !s.program_active && s.fault == core::FaultCode::None;
  if (!allowed) {
    ++st_.skipped_force_off;
    if (posting_) {
      release_();  // the engine drops the held command itself when force goes off
      posting_ = false;
      ++st_.releases;
    }
    return;
  }
  post(w, s);
  posting_ = true;
}

void SceneRunner::threadMain() {
  scheduler_ = setForwardingThreadScheduling(options_.rt_priority);
  started_.store(true);

  // Wake-up as StateStreamer's: at the predicted next publication (pacing.hpp).
  PublicationWait wait(options_.poll_interval_s);
  for (;;) {
    const bool stopping = stop_.load();
    if (scene_in_.take(scene_)) {
      // New parameters keep the origin of a relative scene; switching a relative scene to an
      // absolute one (or back) places it again.
      if (st_.placed) {
        placed_ = scene_.relative ? scene_.shifted(st_.origin) : scene_;
        st_.scene = placed_;
      }
    }
    if (reset_origin_.exchange(false)) st_.placed = false;
    if (reset_peaks_.exchange(false)) {
      st_.peak_force = st_.peak_wall_penetration = st_.peak_sphere_penetration = 0.0;
    }
    if (!st_.placed) st_.scene = scene_;
    const std::size_t n = subscription_->drain([&](const core::TelemetrySample& s) {
      onSample(s);
      wait.observe(s);
      last_ = s;
      have_last_ = true;
    });
    if (n > 0) evaluate(last_);
    if (stopping) {
      giveUp();
      status_out_.publish(st_);
      return;
    }
    status_out_.publish(st_);
    wait.sleep(n);
  }
}

}  // namespace hapticon::stream
