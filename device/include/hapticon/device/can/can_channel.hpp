// SPDX-License-Identifier: MIT
#pragma once
// CAN transport: a channel over one file descriptor that reads and writes Linux `struct
// can_frame` (16 bytes) and, where the interface allows, `struct canfd_frame` (72 bytes) records.
//
// Endpoints ("specs"):
//   - "can0", "vcan0", ...: a SocketCAN raw socket (socket(PF_CAN, SOCK_RAW, CAN_RAW), bound to
//     the interface) with receive filters, error frames (bus-off, controller warnings), receive
//     timestamps (SO_TIMESTAMP) and the kernel's drop counter (SO_RXQ_OVFL);
//   - "unix:PATH": an AF_UNIX SOCK_SEQPACKET connection to PATH (one frame per message, the same
//     16/72-byte records), for machines without kernel CAN (tests, CI, the drive emulator);
//   - fromFd(): an fd the caller already has (e.g. one end of socketpair(AF_UNIX,
//     SOCK_SEQPACKET)).
// Every channel is non-blocking: send() never waits (a full queue, ENOBUFS or EAGAIN is counted
// as a drop and reported as false); receive() returns Empty when nothing is queued.
//
// Threads: a channel's send()/receive()/waitReadable() are called by one thread at a time (the
// engine's worker, or the emulator's thread); counters() may be read from any thread (atomics).
// open() and the listener run on a control thread.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace hapticon::device {

// A CAN frame, independent of the wire record.
struct CanFrame {
  static constexpr std::uint8_t kExtended = 0x01;  // 29-bit identifier
  static constexpr std::uint8_t kRtr = 0x02;       // remote request
  static constexpr std::uint8_t kError = 0x04;     // SocketCAN error frame (id = error class)
  static constexpr std::uint8_t kFd = 0x08;        // CAN FD frame
  static constexpr std::uint8_t kBrs = 0x10;       // CAN FD bit-rate switch

  std::uint32_t id = 0;    // identifier without flag bits (11 or 29 bits; error class bits)
  std::uint8_t len = 0;    // data length [bytes]: 0..8 classic, FD: 0..8,12,16,20,24,32,48,64
  std::uint8_t flags = 0;  // k* bits above
  std::array<std::uint8_t, 64> data{};

  bool extended() const { return (flags & kExtended) != 0; }
  bool error() const { return (flags & kError) != 0; }
  bool fd() const { return (flags & kFd) != 0; }
};

// Builds a classic data frame (len <= 8; excess bytes are cut).
CanFrame makeFrame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes);

// A frame with its time and bus, as logged.
struct TimedFrame {
  double t = 0.0;        // receive/send time [s], CLOCK_REALTIME for SocketCAN timestamps,
                         // else the channel's monotonic clock
  std::uint8_t bus = 0;  // bus index in the CAN mapping
  bool tx = false;       // sent by this side
  CanFrame frame;
};

// Valid CAN FD lengths.
bool validFdLength(std::size_t len);

class CanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Per-channel counters (monotonic since the channel was opened).
struct CanCounters {
  std::atomic<std::uint64_t> rx_frames{0};
  std::atomic<std::uint64_t> tx_frames{0};
  std::atomic<std::uint64_t> rx_errors{0};    // error frames received (SocketCAN error class)
  std::atomic<std::uint64_t> malformed{0};    // records of a wrong size or length (dropped)
  std::atomic<std::uint64_t> tx_dropped{0};   // ENOBUFS / EAGAIN / full queue: not sent
  std::atomic<std::uint64_t> rx_overflow{0};  // frames the kernel dropped (SO_RXQ_OVFL)
  std::atomic<std::uint64_t> io_errors{0};    // other send/receive errors
};

struct CanCountersSnapshot {
  std::uint64_t rx_frames = 0, tx_frames = 0, rx_errors = 0, malformed = 0, tx_dropped = 0,
                rx_overflow = 0, io_errors = 0;
};

enum class ChannelKind : std::uint8_t { SocketCan, UnixSeqpacket };

struct ChannelOptions {
  bool fd_frames = false;  // SocketCAN: enable CAN_RAW_FD_FRAMES (error if the interface cannot)
  // SocketCAN receive filters: (id, mask) pairs; empty = everything.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> filters;
};

class CanChannel {
 public:
  enum class Rx : std::uint8_t { Frame, Empty, Malformed, Closed, Error };

  // Opens an endpoint (see the top of this file). Throws CanError with a specific message: e.g.
  // "can0: this kernel has no SocketCAN support (socket(PF_CAN) failed: Address family not
  // supported by protocol); on machines without kernel CAN use a unix:PATH endpoint served by
  // hapticon-devsim --listen unix:PATH".
  static std::unique_ptr<CanChannel> open(const std::string& spec, const ChannelOptions& opts = {});
  // Takes ownership of a connected SOCK_SEQPACKET (or CAN_RAW) socket; made non-blocking.
  static std::unique_ptr<CanChannel> fromFd(int fd, std::string name, ChannelKind kind);

  ~CanChannel();
  CanChannel(const CanChannel&) = delete;
  CanChannel& operator=(const CanChannel&) = delete;

  // Non-blocking send; false when not sent (counted as tx_dropped or io_errors). A peer that is
  // gone (EPIPE, ECONNRESET) marks the channel closed().
  bool send(const CanFrame& f) noexcept;
  // Non-blocking receive of one record. t: timestamp [s] (SO_TIMESTAMP when available, else
  // CLOCK_MONOTONIC at receipt). Malformed records are counted and reported (frame untouched).
  Rx receive(CanFrame& f, double& t) noexcept;
  // Waits until a record is readable or timeout_s [s] passes (poll); false on timeout.
  bool waitReadable(double timeout_s) noexcept;

  bool closed() const noexcept { return closed_.load(std::memory_order_acquire); }
  int fd() const noexcept { return fd_; }
  const std::string& name() const noexcept { return name_; }
  ChannelKind kind() const noexcept { return kind_; }
  bool fdFrames() const noexcept { return fd_frames_; }
  const CanCounters& counters() const noexcept { return counters_; }
  CanCountersSnapshot snapshot() const noexcept;

 private:
  CanChannel(int fd, std::string name, ChannelKind kind, bool fd_frames);
  int fd_;
  std::string name_;
  ChannelKind kind_;
  bool fd_frames_;
  std::atomic<bool> closed_{false};
  std::uint32_t last_overflow_ = 0;
  CanCounters counters_;
};

// A listening AF_UNIX SOCK_SEQPACKET endpoint (the drive emulator's side of "unix:PATH").
class UnixCanListener {
 public:
  // Binds and listens at path (an existing socket file at path is replaced). Throws CanError.
  explicit UnixCanListener(const std::string& path);
  ~UnixCanListener();  // closes and unlinks
  UnixCanListener(const UnixCanListener&) = delete;
  UnixCanListener& operator=(const UnixCanListener&) = delete;
  // Waits up to timeout_s [s] for a connection; nullptr on timeout.
  std::unique_ptr<CanChannel> accept(double timeout_s);
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

// A connected pair of in-process channels (socketpair(AF_UNIX, SOCK_SEQPACKET)).
std::pair<std::unique_ptr<CanChannel>, std::unique_ptr<CanChannel>> makeChannelPair(
    const std::string& name);

// A network interface of type CAN (ARPHRD_CAN) found on this machine.
struct CanInterfaceInfo {
  std::string name;  // e.g. "can0", "vcan0"
  int index = 0;     // interface index
  bool up = false;   // IFF_UP
  int mtu = 0;       // 16 classic, 72 CAN FD capable
};
// Lists the SocketCAN interfaces (if_nameindex + SIOCGIFHWADDR, falling back to
// /sys/class/net/*/type == 280). Empty when the kernel has no CAN; never throws.
std::vector<CanInterfaceInfo> listCanInterfaces();

}  // namespace hapticon::device
