// SPDX-License-Identifier: MIT
#pragma once
// SimDevice: the simulated device, a complete DeviceIo backend ("sim"). It runs the plant
// simulator, a Scenario's world (the external wrench at the handle) and the encoder model in
// lock-step with the engine: every read() advances the plant by one control period 1/rate with
// the torque of the last write() (zero-order hold; zero while not active), then measures. So the
// torque written in cycle k acts over [t_k, t_k+1] and the sample of cycle k+1 shows its effect.
// The first read after configure() returns the initial state at t = 0. Ground truth comes with
// every sample; completeTruth() adds the forward-dynamics acceleration at the written torque.
//
// Fault injection (tests): inject() makes the next `cycles` reads carry a fault: NaN or Inf on
// a joint, an offset (jump) on a joint, a missing sample (read returns NoData), a stale sample
// (the previous sample again, time not advancing), or a joint flagged invalid. The plant keeps
// moving underneath, as a real device would.
//
// Threads: as DeviceIo. inject() may be called from any thread (it posts through atomics and
// takes effect at the next read).

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "hapticon/core/engine/device_io.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"

namespace hapticon::device {

struct SimDeviceOptions {
  std::string scenario = "static";  // core::scenarioNames()
  std::uint64_t seed = 1;           // scenario and encoder noise
  double rate_hz = 1000.0;          // control rate [Hz]: one plant step of 1/rate per read
  // Plant options (integrator sub-steps, friction, end stops); unset: the scenario's own, with
  // its sub-step length (its sub-steps per 1 ms) kept at the device's rate.
  std::optional<core::PlantOptions> plant;
  // Adds the scenario's own controller torque (its holding impedance, the operator scenario's
  // rendered floor) to the engine's torque at the plant, as a second controller sharing the
  // drives would. The ground truth's tau_ext then includes it (joints 1-6), so the recorded
  // truth still satisfies B q_ddot + C q_dot + G = tau + tau_ext. It pauses while a torque
  // program (the calibration) drives the device, as a second controller must.
  bool scenario_controller = false;
  // The unit the plant and its encoders follow (an "as-built" description: its offsets, masses,
  // gravity, springs, friction); unset: the engine's description. The engine, the estimators and
  // the scenario controller never see it.
  std::shared_ptr<const core::DeviceModel> plant_model;
};

enum class SimFault : std::uint8_t { None, NaN, Inf, Jump, Missing, Stale, InvalidJoint };

class SimDevice final : public core::DeviceIo {
 public:
  // Throws std::invalid_argument for an unknown scenario or a rate that is not positive.
  SimDevice(const core::DeviceModel& model, SimDeviceOptions options);
  ~SimDevice() override;

  std::string_view name() const override { return "sim"; }
  double rateHz() const override { return options_.rate_hz; }
  bool simulated() const override { return true; }

  core::IoResult configure() override;
  core::IoResult activate() override;
  core::IoResult deactivate() override;
  core::IoResult read(core::DeviceSample& sample) override;
  core::IoResult write(const core::Vec7& tau) override;
  core::IoResult shutdown() override;
  void completeTruth(const core::Vec7& tau, core::PlantTruth& truth) override;
  // A scenario that is not hands-off (a hand, a push) spoils a calibration.
  const char* calibrationRefusal() const override;
  // The scenario controller's torque is not applied while a program drives the device (it
  // would add a second holding torque on top of the program's).
  void programDrives(bool on) override { program_drives_ = on; }

  // Makes the next `cycles` reads faulty. joint: 0-based (ignored for Missing/Stale);
  // magnitude: the jump offset [rad] for Jump.
  void inject(SimFault fault, int joint = 0, double magnitude = 0.0, int cycles = 1);

  const SimDeviceOptions& options() const { return options_; }
  // The plant's true state (worker thread or while stopped).
  const core::PlantState& plantState() const;
  // Torque applied to the plant over the current step [N·m] (engine + scenario controller).
  const core::Vec7& appliedTorque() const { return applied_; }

 private:
  core::PlantOptions plantOptions(const core::Scenario& scenario) const;

  const core::DeviceModel* model_;  // the description the engine runs
  SimDeviceOptions options_;
  const core::DeviceModel* plant_model_;  // the unit simulated (options_.plant_model or model_)
  double dt_;
  std::unique_ptr<core::Scenario> scenario_;
  std::unique_ptr<core::PlantSimulator> plant_;
  std::unique_ptr<core::EncoderModel> encoder_;
  bool configured_ = false;
  bool active_ = false;
  bool first_read_ = true;
  bool program_drives_ = false;  // worker thread (programDrives)
  core::Vec7 written_ = core::Vec7::Zero();
  core::Vec7 applied_ = core::Vec7::Zero();
  core::Vec7 holder_ = core::Vec7::Zero();  // scenario controller torque of the current step
  core::DeviceSample last_;

  std::atomic<SimFault> inject_kind_{SimFault::None};
  std::atomic<int> inject_joint_{0};
  std::atomic<double> inject_magnitude_{0.0};
  std::atomic<int> inject_cycles_{0};
};

// Registers "sim" in the core backend registry. Options: "scenario" (name), "substeps" (RK4
// sub-steps per control step), "scenario_controller" ("0"/"1"); DeviceBackendConfig::seed and
// rate_hz are used.
void registerSimBackend();

}  // namespace hapticon::device
