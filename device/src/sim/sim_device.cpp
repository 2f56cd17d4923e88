// SPDX-License-Identifier: MIT
#include "hapticon/device/sim/sim_device.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hapticon::device {

using core::IoResult;
using core::IoStatus;
using core::Vec7;

SimDevice::SimDevice(const core::DeviceModel& model, SimDeviceOptions options)
    : model_(&model),
      options_(std::move(options)),
      plant_model_(options_.plant_model ? options_.plant_model.get() : &model),
      dt_(0.0) {
  if (!(std::isfinite(options_.rate_hz) && options_.rate_hz > 0.0)) {
    throw std::invalid_argument("sim device: rate " + std::to_string(options_.rate_hz) +
                                " Hz is not a positive number");
  }
  if (options_.plant && options_.plant->substeps < 1) {
    throw std::invalid_argument("sim device: substeps must be >= 1, got " +
                                std::to_string(options_.plant->substeps));
  }
  dt_ = 1.0 / options_.rate_hz;
  scenario_ = core::makeScenario(options_.scenario, options_.seed);  // throws for unknown names
  plant_ = std::make_unique<core::PlantSimulator>(*plant_model_, plantOptions(*scenario_));
  encoder_ = std::make_unique<core::EncoderModel>(*plant_model_, options_.seed);
  last_.valid.fill(true);
}

SimDevice::~SimDevice() = default;

core::PlantOptions SimDevice::plantOptions(const core::Scenario& scenario) const {
  if (options_.plant) return *options_.plant;
  // The scenario's options are meant for 1 kHz; keep its sub-step rate at other rates
  // (e.g. 10 sub-steps at 1 kHz = 10 kHz: 3 sub-steps at 4 kHz, 20 at 500 Hz).
  core::PlantOptions p = scenario.plantOptions();
  p.substeps = core::substepsForRate(options_.rate_hz, p.substeps * 1000.0);
  return p;
}

IoResult SimDevice::configure() {
  // A fresh scenario and encoder each time, so every connection replays the same seeded run.
  scenario_ = core::makeScenario(options_.scenario, options_.seed);
  scenario_->setControlPeriod(dt_);
  plant_ = std::make_unique<core::PlantSimulator>(*plant_model_, plantOptions(*scenario_));
  encoder_ = std::make_unique<core::EncoderModel>(*plant_model_, options_.seed);
  scenario_->configureEncoder(*encoder_);
  plant_->reset(scenario_->initialState(*plant_model_));
  written_.setZero();
  applied_.setZero();
  holder_.setZero();
  first_read_ = true;
  active_ = false;
  configured_ = true;
  return IoResult::success();
}

IoResult SimDevice::activate() {
  if (!configured_) return {IoStatus::NotReady, "sim: activate before configure"};
  written_.setZero();
  active_ = true;
  return IoResult::success();
}

IoResult SimDevice::deactivate() {
  active_ = false;
  written_.setZero();
  return IoResult::success();
}

IoResult SimDevice::shutdown() {
  active_ = false;
  configured_ = false;
  written_.setZero();
  return IoResult::success();
}

IoResult SimDevice::write(const Vec7& tau) {
  if (!active_) return {IoStatus::NotReady, "sim: write while drives are disabled"};
  if (!tau.allFinite()) return {IoStatus::InvalidArgument, "sim: torque not finite"};
  written_ = tau;
  return IoResult::success();
}

IoResult SimDevice::read(core::DeviceSample& sample) {
  if (!configured_) return {IoStatus::NotReady, "sim: read before configure"};
  if (first_read_) {
    first_read_ = false;
  } else {
    applied_ = (active_ ? written_ : Vec7::Zero()) + holder_;
    plant_->step(applied_, dt_, scenario_.get());
  }
  const core::PlantState& st = plant_->state();
  const Vec7 q_meas = encoder_->measure(st.q);
  if (options_.scenario_controller) {
    // Evaluated every cycle (its filter keeps up) but not applied while a program drives.
    const Vec7 hold = scenario_->controllerTorque(*model_, st.t, q_meas);
    holder_ = program_drives_ ? Vec7::Zero() : hold;
  }

  SimFault fault = SimFault::None;
  int joint = 0;
  double magnitude = 0.0;
  if (inject_cycles_.load(std::memory_order_acquire) > 0) {
    fault = inject_kind_.load(std::memory_order_relaxed);
    joint = inject_joint_.load(std::memory_order_relaxed);
    magnitude = inject_magnitude_.load(std::memory_order_relaxed);
    inject_cycles_.fetch_sub(1, std::memory_order_acq_rel);
  }
  if (joint < 0 || joint >= core::kAllJoints) joint = 0;

  if (fault == SimFault::Missing) return {IoStatus::NoData, "sim: injected missing sample"};
  if (fault == SimFault::Stale) {
    sample = last_;
    sample.truth.state = st;
    return IoResult::success();
  }

  core::DeviceSample& s = last_;
  s.t = st.t;
  s.q = q_meas;
  s.valid.fill(true);
  s.has_truth = true;
  // The estimators' torque: the engine's torque applied over the step just taken (the scenario
  // controller's share is external torque to the engine, and the truth counts it so).
  s.has_tau = true;
  s.tau = active_ ? written_ : Vec7::Zero();
  s.truth = core::PlantTruth{};
  s.truth.state = st;
  sample = s;
  switch (fault) {
    case SimFault::NaN:
      sample.q(joint) = std::numeric_limits<double>::quiet_NaN();
      break;
    case SimFault::Inf:
      sample.q(joint) = std::numeric_limits<double>::infinity();
      break;
    case SimFault::Jump:
      sample.q(joint) += magnitude;
      break;
    case SimFault::InvalidJoint:
      sample.valid[static_cast<std::size_t>(joint)] = false;
      break;
    default:
      break;
  }
  return IoResult::success();
}

void SimDevice::completeTruth(const Vec7& tau, core::PlantTruth& truth) {
  truth = plant_->truth((active_ ? tau : Vec7::Zero()) + holder_, scenario_.get());
  truth.tau_ext += holder_.head<core::kModelJoints>();
}

const char* SimDevice::calibrationRefusal() const {
  if (scenario_->handsOff()) return nullptr;
  return "the simulated scenario moves the handle (a hand or a push), which spoils a "
         "calibration: connect the 'static' scenario";
}

void SimDevice::inject(SimFault fault, int joint, double magnitude, int cycles) {
  inject_kind_.store(fault, std::memory_order_relaxed);
  inject_joint_.store(joint, std::memory_order_relaxed);
  inject_magnitude_.store(magnitude, std::memory_order_relaxed);
  inject_cycles_.store(cycles, std::memory_order_release);
}

const core::PlantState& SimDevice::plantState() const {
  return plant_->state();
}

void registerSimBackend() {
  core::registerDeviceBackend(
      "sim", [](const core::DeviceModel& model, const core::DeviceBackendConfig& config) {
        SimDeviceOptions o;
        o.rate_hz = config.rate_hz;
        o.seed = config.seed;
        for (const auto& [key, value] : config.options) {
          if (key == "scenario") {
            o.scenario = value;
          } else if (key == "substeps") {
            int n = 0;
            const auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
            if (ec != std::errc() || ptr != value.data() + value.size() || n < 1) {
              throw std::invalid_argument("sim device: option substeps='" + value +
                                          "' is not a positive integer");
            }
            core::PlantOptions p = o.plant ? *o.plant : core::PlantOptions{};
            if (!o.plant) {
              // Start from the scenario's own options, changing only the sub-steps.
              p = core::makeScenario(o.scenario, o.seed)->plantOptions();
            }
            p.substeps = n;
            o.plant = p;
          } else if (key == "plant_device") {
            // Throws core::DeviceModelError naming the file, field and what was expected.
            o.plant_model = std::make_shared<const core::DeviceModel>(core::loadDeviceModel(value));
          } else if (key == "scenario_controller") {
            if (value != "0" && value != "1") {
              throw std::invalid_argument("sim device: option scenario_controller='" + value +
                                          "' (expected 0 or 1)");
            }
            o.scenario_controller = value == "1";
          } else {
            throw std::invalid_argument(
                "sim device: unknown option '" + key +
                "' (known: plant_device, scenario, scenario_controller, substeps)");
          }
        }
        return std::make_unique<SimDevice>(model, o);
      });
}

}  // namespace hapticon::device
