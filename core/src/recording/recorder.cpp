// SPDX-License-Identifier: MIT
#include "hapticon/core/recording/recorder.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace hapticon::core {

namespace {

void addNumbered(std::vector<std::string>& cols, const char* prefix, int n) {
  for (int i = 1; i <= n; ++i)
    cols.push_back(prefix + std::to_string(i));
}

void appendNumber(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, r.ptr);
}

template <typename Derived>
void appendVector(std::string& out, const Eigen::MatrixBase<Derived>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    out.push_back(',');
    appendNumber(out, v(i));
  }
}

}  // namespace

std::vector<std::string> Recorder::columns(const RecorderOptions& options) {
  std::vector<std::string> cols{"t"};
  addNumbered(cols, "qm", kAllJoints);
  addNumbered(cols, "tau", kAllJoints);
  if (options.ground_truth) {
    addNumbered(cols, "q", kAllJoints);
    addNumbered(cols, "qd", kAllJoints);
    addNumbered(cols, "qdd", kAllJoints);
    addNumbered(cols, "text", kModelJoints);
  }
  for (const char* c : {"period_us", "compute_us", "state", "fault", "force"})
    cols.emplace_back(c);
  if (options.estimator_columns) {
    addNumbered(cols, "est_q", kAllJoints);
    addNumbered(cols, "est_qd", kAllJoints);
    addNumbered(cols, "est_qdd", kAllJoints);
    // After the estimate: its normalised innovations, NIS and divergence-guard restarts.
    addNumbered(cols, "est_innov", kModelJoints);
    for (const char* c : {"est_nis", "est_restarts", "est_restart_reason"})
      cols.emplace_back(c);
  }
  return cols;
}

Recorder::Recorder(std::unique_ptr<TelemetrySubscription> subscription, const std::string& path,
                   RecorderOptions options)
    : subscription_(std::move(subscription)), path_(path), options_(options) {
  if (!subscription_) throw std::invalid_argument("recorder: expected a telemetry subscription");
  if (!(options_.flush_interval_s > 0.0 && options_.flush_interval_s <= 1.0)) {
    throw std::invalid_argument("recorder: flush_interval_s must be in (0, 1] s, got " +
                                std::to_string(options_.flush_interval_s));
  }
  if (!(options_.poll_interval_s > 0.0 && options_.poll_interval_s <= options_.flush_interval_s)) {
    throw std::invalid_argument("recorder: poll_interval_s must be in (0, flush_interval_s] s");
  }
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error("recorder: cannot open '" + path_ +
                             "' for writing: " + std::strerror(errno));
  }
  buffer_.reserve(1 << 20);
  const std::vector<std::string> cols = columns(options_);
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (i) buffer_.push_back(',');
    buffer_ += cols[i];
  }
  buffer_.push_back('\n');
  if (!flushBuffer()) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("recorder: cannot write '" + path_ + "': " + error_);
  }
  thread_ = std::thread([this] { threadMain(); });
}

Recorder::~Recorder() {
  stop();
}

void Recorder::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

std::string Recorder::error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

void Recorder::appendRow(const TelemetrySample& s) {
  std::string& b = buffer_;
  appendNumber(b, s.t);
  appendVector(b, s.q_meas);
  appendVector(b, s.tau_motor);
  if (options_.ground_truth) {
    appendVector(b, s.true_q);
    appendVector(b, s.true_qd);
    appendVector(b, s.true_qdd);
    appendVector(b, s.true_tau_ext);
  }
  b.push_back(',');
  appendNumber(b, s.period * 1e6);
  b.push_back(',');
  appendNumber(b, s.compute * 1e6);
  b.push_back(',');
  appendNumber(b, static_cast<int>(s.state));
  b.push_back(',');
  appendNumber(b, static_cast<int>(s.fault));
  b.push_back(',');
  b.push_back(s.force_enabled ? '1' : '0');
  if (options_.estimator_columns) {
    appendVector(b, s.primary.q);
    appendVector(b, s.primary.qd);
    appendVector(b, s.primary.qdd);
    const bool innov = s.primary.has_innovation;
    appendVector(b, innov ? Vec6(s.primary.innovation_norm) : Vec6::Zero().eval());
    b.push_back(',');
    appendNumber(b, innov && std::isfinite(s.primary.nis) ? s.primary.nis : 0.0);
    b.push_back(',');
    appendNumber(b, static_cast<double>(s.primary.restarts));
    b.push_back(',');
    appendNumber(b, static_cast<int>(s.primary.last_restart));
  }
  b.push_back('\n');
  ++rows_buffered_;
}

bool Recorder::flushBuffer() {
  std::size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      std::lock_guard lock(mutex_);
      error_ = std::string("write failed: ") + std::strerror(errno);
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  buffer_.clear();
  rows_written_.fetch_add(rows_buffered_);
  rows_buffered_ = 0;
  flushes_.fetch_add(1);
  return true;
}

void Recorder::threadMain() {
  using Clock = std::chrono::steady_clock;
  const auto poll = std::chrono::duration<double>(options_.poll_interval_s);
  const auto flush_every = std::chrono::duration<double>(options_.flush_interval_s);
  auto last_flush = Clock::now();
  bool failed = false;
  for (;;) {
    bool stopping = false;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, poll, [this] { return stop_; });
      stopping = stop_;
    }
    if (!failed) {
      subscription_->drain([this](const TelemetrySample& s) { appendRow(s); });
      if (stopping || Clock::now() - last_flush >= flush_every || buffer_.size() > (1u << 20)) {
        if (!buffer_.empty()) failed = !flushBuffer();
        last_flush = Clock::now();
      }
    } else {
      subscription_->drain([](const TelemetrySample&) {});
    }
    if (stopping) return;
  }
}

}  // namespace hapticon::core
