// SPDX-License-Identifier: MIT
#pragma once
// CanopenDevice: the "canopen" device backend. The console is the CANopen master of one CiA 402
// drive per joint in cyclic synchronous torque mode (docs: docs/canopen.md), on one or
// several CAN buses (the description's CAN mapping, can_mapping.hpp).
//
// configure() (control thread, blocking, not real-time): checks the bus load against the
// mapping's limit (refused with the figure), opens the channels, resets communication (NMT 0x82)
// and waits for every boot-up, then per drive by expedited SDO: checks the device type (CiA
// 402), the rated torque 0x6076 and the encoder resolution 0x608F against the mapping, writes
// the mode 0x6060 = 10 (CST, read back from 0x6061), the max torque 0x6072, the SYNC period
// 0x1006 and the cycle time 0x60C2, the heartbeat producer 0x1017, remaps every PDO (COB-ID
// invalid -> sub0 = 0 -> entries -> sub0 = n -> transmission type -> COB-ID valid; unused PDOs
// left invalid), takes the drive to "switched on" by controlword (fault reset first if it is in
// fault), and finally starts the nodes (NMT 0x01).
//
// One cycle (real-time: no allocation, no lock; the only blocking is a bounded wait for the
// drives' answer to this cycle's SYNC):
//   read():  handle frames received since the last cycle (heartbeats, EMCY, error frames) ->
//            SYNC on every bus -> wait until every drive's synchronous TPDOs are in (at most the
//            TPDO wait budget) -> positions, statuswords, fault conditions -> sample;
//   write(): controlword per drive (the CiA 402 sequencer while enabling) and target torque in
//            per-mille of the rated torque -> RPDOs. Synchronous RPDOs take effect at the next
//            SYNC: the torque written in cycle k acts from cycle k+1 (one cycle of latency).
// Missed samples: a drive whose TPDOs are not all in within the wait budget is a late sample,
// not a fault: read() returns NoData (reason "TPDO late"), the engine runs that cycle on its
// prediction; TPDOs of a missed SYNC that come in before the next SYNC are handed to the engine
// as DeviceSample's late sample, at that cycle's time. More than max_missed consecutive misses
// of one drive latch "TPDO missing"; missTolerance() tells the engine the same count.
// Faults (latched, with a reason): TPDO missing or of the wrong length, heartbeat lost (older
// than the consumer timeout), an EMCY with a non-zero code, bus-off, a drive leaving Operation
// enabled (or its node leaving operational), the connection lost (emulator gone). From the cycle
// a fault is seen, the torques sent are zero and write() returns Failed with the reason, so the
// engine's supervisor trips in that same cycle. read() returns NoData while positions are
// missing. Recovery is explicit: recover() (called by DeviceLifecycle::reset()) is refused while
// the cause persists, else it starts the fault reset (rising edge of controlword bit 7) and the
// re-enable sequence; torques stay zero until every drive is back in Operation enabled. The
// engine's disable + enable drives does the same.
//
// Threads: the DeviceIo methods as documented in core/engine/device_io.hpp. The view API below
// (pollStatus, frameLog, lastErrorDetail, busLoads, quickStop) may be called from any thread:
// status snapshots and frames travel through lock-free SPSC rings (one consumer each: the UI);
// lastErrorDetail() and busLoads() return copies taken under a mutex the cycle never takes.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "hapticon/core/engine/device_io.hpp"
#include "hapticon/core/util/spsc_ring.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_protocol.hpp"
#include "hapticon/device/canopen/latest_value.hpp"

namespace hapticon::device {

inline constexpr int kMaxCanBuses = 4;

struct CanopenOptions {
  double rate_hz = 1000.0;  // loop and SYNC rate [Hz]
  // Lock-step: time is SYNC count / rate (heartbeat ages too) and the TPDO wait budget is long,
  // so runs against the emulator are deterministic; else wall-clock time (real hardware).
  bool lockstep = false;
  double tpdo_wait_s = -1.0;           // wait budget for the TPDOs of a SYNC [s]; < 0: 0.6 period
                                       // (lock-step: 0.3 s)
  double boot_timeout_s = 2.0;         // wait for boot-up messages at configure [s]
  int enable_timeout_cycles = 200;     // cycles allowed to reach Operation enabled
  std::vector<std::string> endpoints;  // per bus, overriding the mapping's interface names
  // Opens a bus's channel (tests hand in socketpair ends); default CanChannel::open.
  std::function<std::unique_ptr<CanChannel>(std::size_t bus, const std::string& spec)> open;
  double load_limit = -1.0;  // worst-case load fraction; < 0: the mapping's
  // Missed-sample tolerance: consecutive SYNCs a drive may leave unanswered within the wait
  // budget (late samples: read() returns NoData, the engine runs on its prediction) before the
  // fault "TPDO missing" latches. < 0: the count within kDefaultMissSpan (2 at 1 kHz, 4 at
  // 2 kHz); 0: the first miss faults.
  int max_missed = -1;
};

// The time span the default missed-sample tolerance covers [s]: floor(span x rate) SYNCs.
inline constexpr double kDefaultMissSpan = 0.002;
// The tolerance CanopenOptions::max_missed resolves to at rate_hz [Hz].
int resolveMaxMissed(int max_missed, double rate_hz);

// One drive as the console shows it.
struct DriveStatusView {
  int joint = -1;  // 0-based
  int node_id = 0;
  int bus = 0;
  canopen::NmtState nmt = canopen::NmtState::Unknown;
  canopen::DriveState state = canopen::DriveState::Unknown;
  std::uint16_t statusword = 0;
  std::uint16_t controlword = 0;
  std::uint16_t last_emcy_code = 0;
  std::uint8_t last_emcy_register = 0;
  const char* last_emcy_text = "";  // canopen::emcyText (a literal)
  std::uint64_t emcy_count = 0;
  double heartbeat_age_s = 0.0;  // since the last heartbeat [s]
  double torque_nm = 0.0;        // torque actual 0x6077 when mapped, else the torque commanded
  double torque_cmd_nm = 0.0;    // last commanded [N·m]
  double position_rad = 0.0;
  std::int32_t position_inc = 0;
  std::uint64_t missed_tpdos = 0;  // SYNCs whose TPDOs were not all in within the wait budget
  std::uint64_t late_tpdos = 0;    // of which came in before the next SYNC (used, at their time)
  int missed_run = 0;              // consecutive missed SYNCs now
  int longest_gap = 0;             // longest run of consecutive missed SYNCs [cycles]
  double longest_gap_s = 0.0;      // the same [s] (x period)
};

struct BusStatusView {
  std::array<char, 48> interface_name{};
  CanCountersSnapshot counters;
  double load_unstuffed = 0.0;  // fraction of the bus per cycle, from the mapping
  double load_worst = 0.0;
  bool bus_off = false;
  bool connected = false;
};

struct CanopenStatus {
  std::uint64_t cycle = 0;
  double t = 0.0;  // device time [s]
  bool configured = false;
  bool enabled = false;   // drives commanded to Operation enabled
  bool enabling = false;  // sequencer running
  bool fault = false;
  const char* fault_reason = "";  // literal
  std::array<char, 192> fault_detail{};
  std::uint64_t fault_cycle = 0;
  int max_missed = 0;  // the missed-sample tolerance (CanopenOptions::max_missed, resolved)
  int drive_count = 0;
  std::array<DriveStatusView, core::kAllJoints> drives{};  // by joint
  int bus_count = 0;
  std::array<BusStatusView, kMaxCanBuses> buses{};
};

// Per-cycle cost of the protocol layer (thread CPU time of read() + write() without the wait
// for the TPDOs, and the wait itself), 1 µs bins.
struct ProtocolStats {
  std::uint64_t cycles = 0;
  double cpu_p50_us = 0.0, cpu_p99_us = 0.0, cpu_max_us = 0.0;
  double wait_p50_us = 0.0, wait_p99_us = 0.0, wait_max_us = 0.0;
  std::uint64_t late_cycles = 0;   // cycles whose TPDOs were not all in within the budget
  std::uint64_t late_samples = 0;  // cycles that handed the engine a late sample
  int max_missed = 0;              // the missed-sample tolerance in force
};

class CanopenDevice final : public core::DeviceIo {
 public:
  using FrameRing = core::SpscRing<TimedFrame, 8192>;

  // Throws std::invalid_argument for more buses than kMaxCanBuses, a rate that is not positive
  // or endpoints that do not match the buses.
  CanopenDevice(const core::DeviceModel& model, CanopenMapping mapping, CanopenOptions options);
  ~CanopenDevice() override;

  std::string_view name() const override { return "canopen"; }
  double rateHz() const override { return options_.rate_hz; }
  bool simulated() const override { return false; }

  core::IoResult configure() override;
  core::IoResult activate() override;
  core::IoResult deactivate() override;
  core::IoResult read(core::DeviceSample& sample) override;
  core::IoResult write(const core::Vec7& tau) override;
  core::IoResult shutdown() override;
  core::IoResult recover() override;
  int missTolerance() const override { return max_missed_; }

  // View API (any thread).
  // Newest status snapshot (published every 10 cycles, on every fault and transition); false if
  // nothing new since the last call.
  bool pollStatus(CanopenStatus& out);
  // Protocol-layer cost since configure (call while the engine is stopped).
  ProtocolStats protocolStats() const;
  FrameRing& frameLog() { return *frames_; }
  std::string lastErrorDetail() const;
  std::vector<BusLoad> busLoads() const { return loads_; }
  const CanopenMapping& mapping() const { return mapping_; }
  // Per-bus counters (atomics; zero before configure).
  std::vector<CanCountersSnapshot> counters() const;
  // Asks for a quick stop of every drive at the next cycle (a latched fault "quick stop").
  void quickStop() { quick_stop_.store(true, std::memory_order_release); }

 private:
  struct Node;
  struct Bus;
  void setDetail(const std::string& text);
  void handleFrame(Bus& bus, const CanFrame& f, double t);
  void drain(Bus& bus);
  void latch(const char* reason, int node_index);
  void publish();
  std::uint16_t sequence(Node& n);
  void sendRpdos(Bus& bus, Node& n, bool force_event);
  void logFrame(const Bus& bus, const CanFrame& f, double t, bool tx);
  bool sendFrame(Bus& bus, const CanFrame& f);
  double now() const;
  const char* persistingCause() const;

  // Set-up helpers (control thread; throw detail::SetupError).
  void setupNode(Bus& bus, Node& n);
  std::uint32_t sdoRead(Bus& bus, Node& n, std::uint16_t index, std::uint8_t sub);
  void sdoWrite(Bus& bus, Node& n, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                int size);
  bool sdoExchange(Bus& bus, Node& n, const CanFrame& request, CanFrame& reply);
  void configurePdo(Bus& bus, Node& n, bool tpdo, int number, const PdoSpec* spec);

  const core::DeviceModel* model_;
  CanopenMapping mapping_;
  CanopenOptions options_;
  double period_;
  double wait_budget_;
  int max_missed_ = 2;
  std::vector<BusLoad> loads_;
  std::vector<std::unique_ptr<Bus>> buses_;
  std::vector<Node*> by_joint_;  // joint -> node
  std::unique_ptr<FrameRing> frames_;
  std::unique_ptr<LatestValue<CanopenStatus>> status_value_;
  static constexpr std::size_t kHistBins = 20000;  // 1 µs bins, last bin: >= 20 ms
  std::vector<std::uint32_t> cpu_hist_;
  std::vector<std::uint32_t> wait_hist_;
  double cpu_max_ = 0.0, wait_max_ = 0.0;
  double cycle_cpu_ = 0.0;  // CPU time of the current cycle so far [s]
  std::uint64_t stat_cycles_ = 0, late_cycles_ = 0;
  CanopenStatus status_;

  bool configured_ = false;
  bool target_enabled_ = false;
  bool enabling_ = false;
  std::uint64_t enable_deadline_ = 0;
  std::uint64_t cycle_ = 0;
  double t0_ = 0.0;
  double t_ = 0.0;
  const char* fault_reason_ = nullptr;  // latched (literal), nullptr when clear
  std::uint64_t fault_cycle_ = 0;
  std::array<char, 192> fault_detail_{};
  bool positions_missing_ = false;
  // The positions of the last cycle per joint (fresh, or completed by a late TPDO) [rad].
  core::Vec7 prev_q_ = core::Vec7::Zero();
  std::array<bool, core::kAllJoints> prev_valid_{};
  double prev_t_ = 0.0;  // that cycle's device time [s]
  std::uint64_t late_samples_ = 0;
  std::atomic<bool> quick_stop_{false};

  mutable std::mutex detail_mutex_;
  std::string detail_;
};

// Registers "canopen" in the core backend registry. Options (DeviceBackendConfig::options):
//   "can": comma-separated endpoints, one per bus of the mapping (e.g.
//   "unix:/tmp/hc0,unix:/tmp/hc1"); "mapping": a file holding a description with a "can" section,
//   or the "can" object itself
//              (default: the description's own section); "mapping_json": the "can" object's
//   JSON text itself (the console's form; not together with "mapping");
//   "lockstep": 0/1; "tpdo_wait_ms": the TPDO wait budget; "load_limit_percent"; "max_missed":
//   the missed-sample tolerance (CanopenOptions::max_missed).
// The creator throws std::invalid_argument with the figure when a bus is over the load limit.
void registerCanopenBackend();
// The mapping named by a file (a description with "can", or a bare "can" object). Throws
// core::DeviceModelError.
CanopenMapping loadCanMappingFile(const std::string& path);

}  // namespace hapticon::device
