// SPDX-License-Identifier: MIT
#pragma once
// DriveEmulator: the device's servo drives as CANopen (CiA 301 + CiA 402) slaves, one per joint,
// on one channel per bus, backed by the plant simulator (through SimDevice: the same plant,
// scenario and encoder model as the in-process simulated device, on the same seed; optionally
// of an as-built unit, EmulatorOptions::plant_model). Per node:
// an object dictionary for the objects the master uses (0x1000, 0x1001, 0x1006, 0x1017,
// 0x1400-0x1403, 0x1600-0x1603, 0x1800-0x1803, 0x1A00-0x1A03, 0x6040, 0x6041, 0x6060, 0x6061,
// 0x6064, 0x606C, 0x6071, 0x6072, 0x6076, 0x6077, 0x608F, 0x60C2), NMT with boot-up, a heartbeat
// producer, an expedited SDO server with abort codes (and the PDO remapping rules of CiA 301:
// mapping only while the PDO is invalid and sub0 = 0), PDOs on SYNC (synchronous RPDOs are
// applied at the next SYNC: one cycle of latency), the CiA 402 state machine and EMCY.
//
// Timing of a SYNC k (the first SYNC of round k on any bus advances the plant): the plant steps
// from t_{k-1} to t_k with the torques latched at SYNC k-1, positions are sampled at t_k; then
// each node applies its pending synchronous RPDO (controlword transition, target torque latched
// for the next step) and sends its synchronous TPDOs (position at t_k, the statusword after the
// transition). Heartbeats: in lock-step mode every heartbeat period's worth of SYNCs (time =
// SYNC count x 0x1006), else by the wall clock.
//
// Fault injection (tests and `hapticon-devsim` flags) by joint (0-based) or bus.
//
// Threads: poll()/run() on one thread (the emulator's). start()/stop() on a control thread.
// The injection and observation methods may be called from any thread (they take the
// emulator's mutex; the emulator is the device side, not the console's real-time path).

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_protocol.hpp"

namespace hapticon::device {

class SimDevice;

struct EmulatorOptions {
  std::string scenario = "static";   // core::scenarioNames()
  std::uint64_t seed = 1;            // plant, encoder and frame-drop randomness
  double rate_hz = 1000.0;           // plant step per SYNC = 1/rate until 0x1006 is written
  bool lockstep = true;              // heartbeats by SYNC count (deterministic) vs wall clock
  double drop_fraction = 0.0;        // fraction of transmitted frames dropped [0, 1]
  double delay_s = 0.0;              // delay before answering a SYNC [s] (wall clock)
  int plant_substeps = 0;            // RK4 sub-steps per control step (0: the scenario's own)
  bool scenario_controller = false;  // SimDeviceOptions::scenario_controller
  // The unit the plant and its encoders follow (SimDeviceOptions::plant_model: an as-built
  // description, offsets included); unset: the description the emulator was built with. The
  // drives report the unit's readings (true angle + its encoder zero offsets) in increments,
  // through the mapping's scaling; the master and the engine never see the unit.
  std::shared_ptr<const core::DeviceModel> plant_model;
  // Drives that stay powered across masters (as real ones): a new connection neither restarts
  // the nodes nor the plant (no power-on boot-up; the master's NMT reset brings them back), and
  // a master that vanishes (its channel closes, e.g. killed) is a communication loss: torque
  // off at once, an enabled drive (or one in quick stop) goes to fault (EMCY 0x8130 queued for
  // the next master), the nodes to pre-operational. false: every connection is a power-on.
  bool persist = false;
};

// What one emulated drive shows (tests, the devsim's status line).
struct EmulatedDriveStatus {
  int joint = 0;
  int node_id = 0;
  canopen::NmtState nmt = canopen::NmtState::Unknown;
  canopen::DriveState state = canopen::DriveState::NotReadyToSwitchOn;
  std::uint8_t mode = 0;             // 0x6060
  std::int16_t target_permille = 0;  // latched target torque
  double applied_torque = 0.0;       // [N·m] acting on the plant over the current step
  std::uint64_t syncs = 0;
  bool heartbeat_stopped = false;
};

class DriveEmulator {
 public:
  // Throws std::invalid_argument for a bad scenario or options.
  DriveEmulator(const core::DeviceModel& model, CanopenMapping mapping, EmulatorOptions options);
  ~DriveEmulator();
  DriveEmulator(const DriveEmulator&) = delete;
  DriveEmulator& operator=(const DriveEmulator&) = delete;

  // Attaches the channel of bus `bus` (index in the mapping) and sends the boot-up of its nodes
  // (a power-on). A re-attached bus restarts its nodes (and, when every bus is new, the plant);
  // with EmulatorOptions::persist only the first attach of a bus is a power-on.
  void attach(std::size_t bus, std::unique_ptr<CanChannel> channel);
  // Handles every pending frame, waiting up to timeout_s [s] for the first one. Returns false
  // once every attached channel is closed.
  bool poll(double timeout_s);
  // Runs poll() on an own thread until stop() (or until every channel closes).
  void start();
  void stop();
  // Closes every channel (the emulator "dies": the master sees the connection lost).
  void disconnectAll();

  // Fault injection.
  void setHeartbeatStopped(int joint, bool stopped);
  void raiseEmcy(int joint, std::uint16_t code, bool enter_fault = true);
  void setBusOff(int bus, bool off);             // error frame to the master, then silence
  void leaveOperationEnabled(int joint);         // the drive drops to switch on disabled
  void dropTpdos(int joint, int count);          // the next `count` sync TPDOs are not sent
  void corruptTpdoLength(int joint, int count);  // the next `count` sync TPDOs 1 byte short
  void setDropFraction(double fraction);
  void setDelay(double seconds);

  // Observation.
  std::vector<EmulatedDriveStatus> status() const;
  std::uint64_t syncCount() const;
  // SDO requests handled since construction (a master's set-up under way).
  std::uint64_t sdoRequests() const { return sdo_requests_.load(); }
  const CanopenMapping& mapping() const { return mapping_; }

 private:
  struct Node;
  struct Bus;
  void handleFrame(Bus& bus, const CanFrame& f);
  void handleNmt(Bus& bus, const CanFrame& f);
  void handleSync(Bus& bus);
  void handleSdo(Bus& bus, Node& n, const CanFrame& f);
  void handleRpdo(Bus& bus, Node& n, int number, const CanFrame& f);
  // Applies the entries of RPDO `number` (1..4) as mapped, from its data bytes.
  void applyRpdo(Node& n, int number, const std::uint8_t* data);
  void applyControlword(Node& n, std::uint16_t cw);
  void sendTpdo(Bus& bus, Node& n, int number, bool sync_event);
  void sendHeartbeat(Bus& bus, Node& n);
  void resetNode(Bus& bus, Node& n, bool communication_only);
  bool transmit(Bus& bus, const CanFrame& f);
  std::uint32_t readObject(const Node& n, std::uint16_t index, std::uint8_t sub, int& size,
                           std::uint32_t& abort) const;
  std::uint32_t writeObject(Node& n, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                            int size);
  void stepPlant();
  void masterLost(Bus& bus);
  Node* findNode(int joint);

  const core::DeviceModel* model_;
  CanopenMapping mapping_;
  EmulatorOptions options_;
  std::unique_ptr<SimDevice> sim_;
  std::vector<std::unique_ptr<Bus>> buses_;
  mutable std::mutex mutex_;
  std::mt19937_64 rng_;
  std::uint64_t plant_round_ = 0;  // SYNC rounds the plant has advanced to
  std::vector<double> q_meas_;     // measured positions at the current round [rad]
  bool plant_started_ = false;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> sdo_requests_{0};
};

}  // namespace hapticon::device
