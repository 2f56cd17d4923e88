// SPDX-License-Identifier: MIT
#pragma once
// Test doubles for the engine tests: a scripted device whose measurements the test sets
// directly, and small estimators with known outputs.

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "hapticon/core/engine/device_io.hpp"
#include "hapticon/core/estimation/estimator.hpp"

namespace hapticon::test {

// A device the test drives: q is whatever the test sets; time advances one period per read
// unless the test freezes it; every write is recorded (pre-allocated log, no allocation).
class ScriptedDevice final : public core::DeviceIo {
 public:
  struct Script {
    core::Vec7 q = core::Vec7::Zero();
    bool freeze_time = false;  // sample time does not advance (stale)
    core::IoStatus read_status = core::IoStatus::Ok;
    bool fail_configure = false;
    bool fail_write = false;
  };

  explicit ScriptedDevice(double rate_hz, Script* script, bool simulated = true)
      : rate_(rate_hz), script_(script), simulated_(simulated) {
    writes.reserve(1 << 16);
  }

  std::string_view name() const override { return "scripted"; }
  double rateHz() const override { return rate_; }
  bool simulated() const override { return simulated_; }

  core::IoResult configure() override {
    ++configures;
    if (script_->fail_configure) return {core::IoStatus::Failed, "scripted: configure failed"};
    t_ = 0.0;
    first_ = true;
    return core::IoResult::success();
  }
  core::IoResult activate() override {
    ++activates;
    return core::IoResult::success();
  }
  core::IoResult deactivate() override {
    ++deactivates;
    return core::IoResult::success();
  }
  core::IoResult shutdown() override {
    ++shutdowns;
    return core::IoResult::success();
  }
  core::IoResult read(core::DeviceSample& s) override {
    ++reads;
    if (!first_ && !script_->freeze_time) t_ += 1.0 / rate_;
    first_ = false;
    if (script_->read_status != core::IoStatus::Ok) return {script_->read_status, "scripted: read"};
    s.t = t_;
    s.q = script_->q;
    s.valid.fill(true);
    s.has_truth = false;
    return core::IoResult::success();
  }
  core::IoResult write(const core::Vec7& tau) override {
    if (script_->fail_write) return {core::IoStatus::Failed, "scripted: write failed"};
    if (writes.size() < writes.capacity()) writes.push_back({reads, tau});
    return core::IoResult::success();
  }

  struct Write {
    int read_index;  // number of reads before this write (the cycle it belongs to, 1-based)
    core::Vec7 tau;
  };
  std::vector<Write> writes;
  int configures = 0, activates = 0, deactivates = 0, shutdowns = 0, reads = 0;

 private:
  double rate_;
  Script* script_;
  bool simulated_;
  double t_ = 0.0;
  bool first_ = true;
};

// q_hat = q_meas, q_dot by backward difference, q_ddot by second difference. One parameter,
// "gain" in [0.1, 10] (scales nothing; it exists so the mailbox has something to set).
class DifferenceEstimator final : public core::Estimator {
 public:
  explicit DifferenceEstimator(double rate_hz, int* deleted = nullptr,
                               std::string_view name = "test-diff")
      : dt_(1.0 / rate_hz), deleted_(deleted), name_(name) {
    core::ParameterInfo p;
    p.key = "gain";
    p.unit = "1";
    p.description = "test parameter";
    p.default_value = 1.0;
    p.min_value = 0.1;
    p.max_value = 10.0;
    params_.push_back(p);
  }
  ~DifferenceEstimator() override {
    if (deleted_ != nullptr) ++*deleted_;
  }
  std::string_view name() const override { return name_; }
  const std::vector<core::ParameterInfo>& parameters() const override { return params_; }
  double parameterAt(std::size_t index) const noexcept override {
    return index == 0 ? gain_ : std::nan("");
  }
  bool setParameterAt(std::size_t index, double value) noexcept override {
    if (parameterRefusal(index, value) != nullptr) return false;
    gain_ = value;
    return true;
  }
  void reset(const core::Vec7& q0) override {
    prev_ = q0;
    prev_qd_.setZero();
    n_ = 0;
    ++resets;
  }
  void step(const core::EstimatorInput& in, core::EstimatorOutput& out) override {
    out.q = in.q_meas;
    out.qd = n_ > 0 ? core::Vec7((in.q_meas - prev_) / dt_) : core::Vec7::Zero();
    out.qdd = n_ > 1 ? core::Vec7((out.qd - prev_qd_) / dt_) : core::Vec7::Zero();
    out.valid = true;
    prev_ = in.q_meas;
    prev_qd_ = out.qd;
    last_tau = in.tau_m;
    ++n_;
    ++steps;
  }

  int steps = 0;
  int resets = 0;
  core::Vec7 last_tau = core::Vec7::Zero();

 private:
  double dt_;
  int* deleted_;
  std::string name_;
  std::vector<core::ParameterInfo> params_;
  double gain_ = 1.0;
  core::Vec7 prev_ = core::Vec7::Zero();
  core::Vec7 prev_qd_ = core::Vec7::Zero();
  int n_ = 0;
};

// Outputs fixed (q, qd, qdd) whatever it measures.
class FixedEstimator final : public core::Estimator {
 public:
  FixedEstimator(const core::Vec7& q, const core::Vec7& qd, const core::Vec7& qdd)
      : q_(q), qd_(qd), qdd_(qdd) {}
  std::string_view name() const override { return "test-fixed"; }
  const std::vector<core::ParameterInfo>& parameters() const override { return params_; }
  double parameterAt(std::size_t) const noexcept override { return std::nan(""); }
  bool setParameterAt(std::size_t, double) noexcept override { return false; }
  void reset(const core::Vec7&) override {}
  void step(const core::EstimatorInput&, core::EstimatorOutput& out) override {
    out.q = q_;
    out.qd = qd_;
    out.qdd = qdd_;
    out.valid = true;
  }

 private:
  core::Vec7 q_, qd_, qdd_;
  std::vector<core::ParameterInfo> params_;
};

}  // namespace hapticon::test
