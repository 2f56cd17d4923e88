// SPDX-License-Identifier: MIT
#pragma once
// DeviceIo: the backend interface of a haptic device (after ros2_control's hardware component).
// A backend implements configure / activate / deactivate / read / write / shutdown and returns
// status values; it owns no state machine. DeviceLifecycle (device_lifecycle.hpp) owns the
// lifecycle and is the only caller of these methods, so every backend behaves the same.
//
// Threads: a backend is used by one thread at a time. configure() and shutdown() run on a
// control thread while the engine is stopped; activate(), deactivate(), read(), write() and
// completeTruth() run on the engine's worker thread (or on the control thread while the engine
// is stopped). read(), write() and completeTruth() are real-time safe: no allocation, no lock,
// no exception, no blocking I/O beyond the device's own transfer.
//
// Backends are created by name through a small registry (deviceBackendNames / makeDeviceBackend);
// the device layer registers "sim", "canopen" and "replay" with registerDeviceBackend().

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

enum class IoStatus : std::uint8_t {
  Ok,
  NoData,           // read: no new sample this cycle (missing)
  NotReady,         // called in a state where the call is not possible (e.g. write before activate)
  InvalidArgument,  // configuration or argument rejected
  Failed,           // the device or its transport reported an error
};
std::string_view toString(IoStatus s);

// A status and a short reason. `reason` always points to a string literal (static storage), so
// results can be copied and stored on the real-time path without allocation.
struct IoResult {
  IoStatus status = IoStatus::Ok;
  const char* reason = "ok";

  bool ok() const { return status == IoStatus::Ok; }
  static constexpr IoResult success() { return {IoStatus::Ok, "ok"}; }
};

// One sample from the device at the device's time t [s] (monotonic, the device's own clock or
// the simulated time).
struct DeviceSample {
  double t = 0.0;
  Vec7 q = Vec7::Zero();                 // measured joint positions [rad]
  std::array<bool, kAllJoints> valid{};  // per-joint validity flag from the backend
  bool has_truth = false;                // ground truth present (simulated device, recording)
  PlantTruth truth;                      // ground truth at t (state; see completeTruth)
  // A late sample: the positions of an earlier cycle that missed its own read() (it came in
  // after that cycle's wait budget), at its own time late_t [s] < t. The engine feeds it to the
  // estimators before this cycle's sample (or instead of it, when this read is NoData too).
  bool has_late = false;
  double late_t = 0.0;
  Vec7 late_q = Vec7::Zero();  // [rad], every joint valid
  // The motor torque the estimators take for this sample [N·m] (EstimatorInput::tau_m, which
  // they hold over [t, t + 1/rate) to predict the next sample). A recording knows it exactly:
  // its row's tau (the `simulate` and recorder convention, as `hapticon-cli estimate` reads it).
  // A live device cannot know it when it samples, since that torque is computed from this
  // sample, and gives the newest torque it knows, the one acting up to t: sim the engine's
  // torque it applied over the last step, CANopen the drives' torque actual (0x6077) when the
  // mapping carries it. has_tau false: the engine uses its own last command.
  bool has_tau = false;
  Vec7 tau = Vec7::Zero();
  // The sample comes from a recording (replay): q has the description's encoder zeros removed
  // already (the engine does not subtract them again), and tau is the recorded torque held over
  // [t, t + 1/rate), which the engine publishes as the motor torque (TelemetrySample::tau_motor).
  bool recorded = false;
  // Set by the engine to false before each read(); a backend sets them for this sample only.
  // hold: no sample is due this cycle and none is missing (a replay paused or at its end): the
  // engine skips the cycle (no estimate, check, write or telemetry), so a pause is no fault.
  bool hold = false;
  // restart: the device's time starts over at this sample (a replay's loop or seek): the engine
  // restarts its estimators and the supervisor forgets the previous sample.
  bool restart = false;
};

class DeviceIo {
 public:
  virtual ~DeviceIo() = default;
  DeviceIo(const DeviceIo&) = delete;
  DeviceIo& operator=(const DeviceIo&) = delete;

  // Registry key, e.g. "sim".
  virtual std::string_view name() const = 0;
  // Control rate the backend runs at [Hz] (a simulated device steps 1/rate per read).
  virtual double rateHz() const = 0;
  // True when the backend's time advances one period per read() whatever the wall clock does
  // (a simulated device): the engine may then run it faster than real time.
  virtual bool simulated() const = 0;
  // Wall-clock pace relative to the device's time (a replay's speed: 2 plays twice as fast).
  // The real-time worker waits period / timeScale() between cycles; read on the worker once per
  // cycle, so it must be real-time safe (an atomic). Default 1.
  virtual double timeScale() const { return 1.0; }
  // Why force output is impossible on this device (a static string), or nullptr when it is
  // possible (default). The engine refuses to enable force with this reason.
  virtual const char* forceRefusal() const { return nullptr; }
  // True once the device has no more samples (a replay at its end without loop). The worker
  // stops when EngineOptions::stop_at_device_end asks it to. Real-time safe. Default false.
  virtual bool finished() const { return false; }

  // Opens the device and prepares it (disconnected -> configured).
  virtual IoResult configure() = 0;
  // Enables the drives so write() takes effect (configured -> enabled).
  virtual IoResult activate() = 0;
  // Disables the drives; torques stop (enabled -> configured).
  virtual IoResult deactivate() = 0;
  // Reads the newest sample. NoData when there is none this cycle.
  virtual IoResult read(DeviceSample& sample) = 0;
  // Commands motor torques [N·m] (7 joints), held until the next write.
  virtual IoResult write(const Vec7& tau) = 0;
  // Closes the device (any state -> disconnected).
  virtual IoResult shutdown() = 0;
  // Called by DeviceLifecycle::reset() (fault -> enabled) before the state changes: a backend
  // whose drives latch faults refuses while the cause persists, else clears them (e.g. a CiA 402
  // fault reset and re-enable, which may complete over the next cycles). Real-time safe.
  // Default: nothing to clear.
  virtual IoResult recover() { return IoResult::success(); }
  // Consecutive missing samples (reads that are NoData or flag a joint invalid) the backend
  // tolerates as late samples; it faults on the next one, and so does the engine's watchdog
  // (one count for both). < 0: no count of its own (SafetyLimits::watchdog_cycles decides).
  // Read once, by the engine's constructor (control thread).
  virtual int missTolerance() const { return -1; }
  // Why a calibration (a program that identifies the device from its own motion) cannot be
  // valid on this device (a static string), or nullptr when it can (default): e.g. a
  // simulated hand moving the handle. The calibration refuses to start with this reason.
  virtual const char* calibrationRefusal() const { return nullptr; }
  // Called by the engine's worker when a torque program starts (true) and ends (false): while
  // one drives the device, nothing else may add torque (a simulator's scenario controller
  // pauses). Real-time safe. Default: nothing to do.
  virtual void programDrives(bool on) { (void)on; }
  // Simulated backends: completes the ground truth of the last sample (acceleration, external
  // torque and wrench) for the torque tau [N·m] just written. Default: nothing to add.
  virtual void completeTruth(const Vec7& tau, PlantTruth& truth) {
    (void)tau;
    (void)truth;
  }

 protected:
  DeviceIo() = default;
};

// Settings for creating a backend by name. Keys a backend does not know are an error.
struct DeviceBackendConfig {
  double rate_hz = 1000.0;
  std::uint64_t seed = 1;
  std::map<std::string, std::string> options;  // e.g. {"scenario": "operator"}
};

using DeviceBackendFactory =
    std::function<std::unique_ptr<DeviceIo>(const DeviceModel&, const DeviceBackendConfig&)>;

// Registers a backend creator under `name` (replacing any earlier one). Thread-safe.
void registerDeviceBackend(const std::string& name, DeviceBackendFactory factory);
// Registered names, sorted.
std::vector<std::string> deviceBackendNames();
// Creates a backend; throws std::invalid_argument naming the unknown backend and the known ones
// (or whatever the backend's creator throws for a bad configuration).
std::unique_ptr<DeviceIo> makeDeviceBackend(std::string_view name, const DeviceModel& model,
                                            const DeviceBackendConfig& config);

}  // namespace hapticon::core
