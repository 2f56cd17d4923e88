// SPDX-License-Identifier: MIT
#include "hapticon/device/can/can_channel.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace hapticon::device {

namespace {

double monotonicSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string errnoText(int e) {
  return std::string(std::strerror(e));
}

void setNonBlocking(int fd) {
  const int fl = fcntl(fd, F_GETFL, 0);
  if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0) {
    throw CanError("fcntl(O_NONBLOCK) failed: " + errnoText(errno));
  }
}

sockaddr_un unixAddress(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    throw CanError("unix:" + path + ": expected a socket path of 1 to " +
                   std::to_string(sizeof(addr.sun_path) - 1) + " characters");
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return addr;
}

// Wire records are the kernel's structs, also over AF_UNIX.
void toWire(const CanFrame& f, canfd_frame& w, std::size_t& size) {
  std::memset(&w, 0, sizeof(w));
  canid_t id = f.id & (f.extended() ? CAN_EFF_MASK : CAN_SFF_MASK);
  if (f.error()) id = (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  if (f.extended()) id |= CAN_EFF_FLAG;
  if ((f.flags & CanFrame::kRtr) != 0) id |= CAN_RTR_FLAG;
  w.can_id = id;
  w.len = f.len;
  if (f.fd()) {
    w.flags = static_cast<__u8>(CANFD_FDF | (((f.flags & CanFrame::kBrs) != 0) ? CANFD_BRS : 0));
    size = CANFD_MTU;
  } else {
    size = CAN_MTU;
  }
  std::memcpy(w.data, f.data.data(), std::min<std::size_t>(f.len, 64));
}

// false: malformed.
bool fromWire(const canfd_frame& w, std::size_t size, CanFrame& f) {
  const bool is_fd = size == CANFD_MTU;
  if (size != CAN_MTU && !is_fd) return false;
  if (!is_fd && w.len > CAN_MAX_DLEN) return false;
  if (is_fd && !validFdLength(w.len)) return false;
  CanFrame out;
  const canid_t id = w.can_id;
  if ((id & CAN_ERR_FLAG) != 0) {
    out.flags |= CanFrame::kError;
    out.id = id & CAN_ERR_MASK;
  } else if ((id & CAN_EFF_FLAG) != 0) {
    out.flags |= CanFrame::kExtended;
    out.id = id & CAN_EFF_MASK;
  } else {
    out.id = id & CAN_SFF_MASK;
  }
  if ((id & CAN_RTR_FLAG) != 0) out.flags |= CanFrame::kRtr;
  if (is_fd) {
    out.flags |= CanFrame::kFd;
    if ((w.flags & CANFD_BRS) != 0) out.flags |= CanFrame::kBrs;
  }
  out.len = w.len;
  std::memcpy(out.data.data(), w.data, w.len);
  f = out;
  return true;
}

std::string noKernelCanMessage(const std::string& ifname, int e) {
  return ifname + ": this kernel has no SocketCAN support (socket(PF_CAN, SOCK_RAW, CAN_RAW) " +
         "failed: " + errnoText(e) +
         "); load the can and can_raw modules, or on machines without kernel CAN use a " +
         "unix:PATH endpoint served by `hapticon-devsim --listen unix:PATH`";
}

}  // namespace

CanFrame makeFrame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  std::size_t n = 0;
  for (std::uint8_t b : bytes) {
    if (n == 8) break;
    f.data[n++] = b;
  }
  f.len = static_cast<std::uint8_t>(n);
  return f;
}

bool validFdLength(std::size_t len) {
  return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 ||
         len == 64;
}

CanChannel::CanChannel(int fd, std::string name, ChannelKind kind, bool fd_frames)
    : fd_(fd), name_(std::move(name)), kind_(kind), fd_frames_(fd_frames) {}

CanChannel::~CanChannel() {
  if (fd_ >= 0) ::close(fd_);
}

std::unique_ptr<CanChannel> CanChannel::fromFd(int fd, std::string name, ChannelKind kind) {
  if (fd < 0) throw CanError(name + ": invalid file descriptor");
  setNonBlocking(fd);
  // Over AF_UNIX either record size is accepted, so FD frames are always possible.
  return std::unique_ptr<CanChannel>(
      new CanChannel(fd, std::move(name), kind, kind == ChannelKind::UnixSeqpacket));
}

std::unique_ptr<CanChannel> CanChannel::open(const std::string& spec, const ChannelOptions& opts) {
  if (spec.rfind("unix:", 0) == 0) {
    const std::string path = spec.substr(5);
    const sockaddr_un addr = unixAddress(path);
    const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (fd < 0)
      throw CanError(spec + ": socket(AF_UNIX, SOCK_SEQPACKET) failed: " + errnoText(errno));
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
      const int e = errno;
      ::close(fd);
      throw CanError(spec + ": cannot connect (" + errnoText(e) +
                     "); is `hapticon-devsim --listen " + spec + "` running?");
    }
    return fromFd(fd, spec, ChannelKind::UnixSeqpacket);
  }
  if (spec.empty() || spec.size() >= IFNAMSIZ) {
    throw CanError("CAN endpoint '" + spec +
                   "': expected a SocketCAN interface name (e.g. can0, vcan0) or unix:PATH");
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) throw CanError(noKernelCanMessage(spec, errno));
  auto fail = [&](const std::string& what) {
    const int e = errno;
    ::close(fd);
    throw CanError(spec + ": " + what + ": " + errnoText(e));
  };
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, spec.c_str(), spec.size() + 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) != 0) {
    if (errno == ENODEV) {
      ::close(fd);
      throw CanError(spec + ": no such CAN interface (create it with `ip link add dev " + spec +
                     " type vcan` or bring up the adapter; or use unix:PATH)");
    }
    fail("SIOCGIFINDEX failed");
  }
  bool fd_frames = false;
  if (opts.fd_frames) {
    const int on = 1;
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) != 0) {
      fail("the interface does not allow CAN FD frames (CAN_RAW_FD_FRAMES)");
    }
    fd_frames = true;
  }
  if (!opts.filters.empty()) {
    std::vector<can_filter> filters;
    for (const auto& [id, mask] : opts.filters)
      filters.push_back({id, mask});
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
      fail("CAN_RAW_FILTER failed");
    }
  }
  const can_err_mask_t err_mask = CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_TX_TIMEOUT |
                                  CAN_ERR_RESTARTED | CAN_ERR_BUSERROR | CAN_ERR_ACK;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) != 0) {
    fail("CAN_RAW_ERR_FILTER failed");
  }
  const int on = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof(on)) != 0) fail("SO_TIMESTAMP failed");
  if (::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on)) != 0) fail("SO_RXQ_OVFL failed");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) fail("bind failed");
  setNonBlocking(fd);
  return std::unique_ptr<CanChannel>(new CanChannel(fd, spec, ChannelKind::SocketCan, fd_frames));
}

bool CanChannel::send(const CanFrame& f) noexcept {
  if (closed()) {
    counters_.tx_dropped.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  if (f.fd() && !fd_frames_) {
    counters_.io_errors.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  canfd_frame w;
  std::size_t size = 0;
  toWire(f, w, size);
  const ssize_t n = ::send(fd_, &w, size, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(size)) {
    counters_.tx_frames.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN)) {
    counters_.tx_dropped.fetch_add(1, std::memory_order_relaxed);
  } else if (n < 0 && (errno == EPIPE || errno == ECONNRESET || errno == ENOTCONN)) {
    closed_.store(true, std::memory_order_release);
    counters_.io_errors.fetch_add(1, std::memory_order_relaxed);
  } else {
    counters_.io_errors.fetch_add(1, std::memory_order_relaxed);
  }
  return false;
}

CanChannel::Rx CanChannel::receive(CanFrame& f, double& t) noexcept {
  if (closed()) return Rx::Closed;
  // One byte more than the largest record, so an oversized message shows as malformed rather
  // than being cut to a valid size.
  alignas(canfd_frame) unsigned char buf[sizeof(canfd_frame) + 1];
  alignas(cmsghdr) unsigned char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(__u32))];
  iovec iov{buf, sizeof(buf)};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof(control);
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return Rx::Empty;
    if (errno == ECONNRESET || errno == ENOTCONN) {
      closed_.store(true, std::memory_order_release);
      return Rx::Closed;
    }
    counters_.io_errors.fetch_add(1, std::memory_order_relaxed);
    return Rx::Error;
  }
  if (n == 0 && kind_ == ChannelKind::UnixSeqpacket) {
    // SOCK_SEQPACKET: a zero-length read is the peer's orderly shutdown.
    closed_.store(true, std::memory_order_release);
    return Rx::Closed;
  }
  t = monotonicSeconds();
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SO_TIMESTAMP) {
      timeval tv{};
      std::memcpy(&tv, CMSG_DATA(c), sizeof(tv));
      t = static_cast<double>(tv.tv_sec) + 1e-6 * static_cast<double>(tv.tv_usec);
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      __u32 drops = 0;
      std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
      if (drops != last_overflow_) {
        counters_.rx_overflow.fetch_add(drops - last_overflow_, std::memory_order_relaxed);
        last_overflow_ = drops;
      }
    }
  }
  canfd_frame w;
  std::memset(&w, 0, sizeof(w));
  const auto size = static_cast<std::size_t>(n);
  if ((msg.msg_flags & MSG_TRUNC) != 0 || size > sizeof(w)) {
    counters_.malformed.fetch_add(1, std::memory_order_relaxed);
    return Rx::Malformed;
  }
  std::memcpy(&w, buf, size);
  if (!fromWire(w, size, f)) {
    counters_.malformed.fetch_add(1, std::memory_order_relaxed);
    return Rx::Malformed;
  }
  counters_.rx_frames.fetch_add(1, std::memory_order_relaxed);
  if (f.error()) counters_.rx_errors.fetch_add(1, std::memory_order_relaxed);
  return Rx::Frame;
}

bool CanChannel::waitReadable(double timeout_s) noexcept {
  if (closed()) return true;
  pollfd p{fd_, POLLIN, 0};
  timespec ts{};
  const double clamped = std::max(0.0, timeout_s);
  ts.tv_sec = static_cast<time_t>(clamped);
  ts.tv_nsec = static_cast<long>((clamped - static_cast<double>(ts.tv_sec)) * 1e9);
  const int r = ::ppoll(&p, 1, &ts, nullptr);
  if (r > 0 && (p.revents & (POLLHUP | POLLERR)) != 0 && (p.revents & POLLIN) == 0) {
    closed_.store(true, std::memory_order_release);
  }
  return r > 0;
}

CanCountersSnapshot CanChannel::snapshot() const noexcept {
  CanCountersSnapshot s;
  s.rx_frames = counters_.rx_frames.load(std::memory_order_relaxed);
  s.tx_frames = counters_.tx_frames.load(std::memory_order_relaxed);
  s.rx_errors = counters_.rx_errors.load(std::memory_order_relaxed);
  s.malformed = counters_.malformed.load(std::memory_order_relaxed);
  s.tx_dropped = counters_.tx_dropped.load(std::memory_order_relaxed);
  s.rx_overflow = counters_.rx_overflow.load(std::memory_order_relaxed);
  s.io_errors = counters_.io_errors.load(std::memory_order_relaxed);
  return s;
}

UnixCanListener::UnixCanListener(const std::string& path) : path_(path) {
  const sockaddr_un addr = unixAddress(path);
  fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw CanError("unix:" + path + ": socket failed: " + errnoText(errno));
  ::unlink(path.c_str());
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0 ||
      ::listen(fd_, 4) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw CanError("unix:" + path + ": cannot listen: " + errnoText(e));
  }
}

UnixCanListener::~UnixCanListener() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
}

std::unique_ptr<CanChannel> UnixCanListener::accept(double timeout_s) {
  pollfd p{fd_, POLLIN, 0};
  const int ms = static_cast<int>(std::lround(std::max(0.0, timeout_s) * 1000.0));
  if (::poll(&p, 1, ms) <= 0) return nullptr;
  const int c = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (c < 0) return nullptr;
  return CanChannel::fromFd(c, "unix:" + path_, ChannelKind::UnixSeqpacket);
}

std::pair<std::unique_ptr<CanChannel>, std::unique_ptr<CanChannel>> makeChannelPair(
    const std::string& name) {
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) != 0) {
    throw CanError(name + ": socketpair(AF_UNIX, SOCK_SEQPACKET) failed: " + errnoText(errno));
  }
  return {CanChannel::fromFd(sv[0], name + "/a", ChannelKind::UnixSeqpacket),
          CanChannel::fromFd(sv[1], name + "/b", ChannelKind::UnixSeqpacket)};
}

std::vector<CanInterfaceInfo> listCanInterfaces() {
  std::vector<CanInterfaceInfo> out;
  const int s = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (struct if_nameindex* list = ::if_nameindex()) {
    for (struct if_nameindex* p = list; p->if_index != 0 && p->if_name != nullptr; ++p) {
      bool is_can = false;
      ifreq ifr{};
      std::strncpy(ifr.ifr_name, p->if_name, IFNAMSIZ - 1);
      if (s >= 0 && ::ioctl(s, SIOCGIFHWADDR, &ifr) == 0) {
        is_can = ifr.ifr_hwaddr.sa_family == ARPHRD_CAN;
      } else {
        std::ifstream type("/sys/class/net/" + std::string(p->if_name) + "/type");
        int v = 0;
        is_can = (type >> v) && v == ARPHRD_CAN;
      }
      if (!is_can) continue;
      CanInterfaceInfo info;
      info.name = p->if_name;
      info.index = static_cast<int>(p->if_index);
      if (s >= 0 && ::ioctl(s, SIOCGIFFLAGS, &ifr) == 0) info.up = (ifr.ifr_flags & IFF_UP) != 0;
      if (s >= 0 && ::ioctl(s, SIOCGIFMTU, &ifr) == 0) info.mtu = ifr.ifr_mtu;
      out.push_back(info);
    }
    ::if_freenameindex(list);
  }
  if (s >= 0) ::close(s);
  std::sort(out.begin(), out.end(),
            [](const CanInterfaceInfo& a, const CanInterfaceInfo& b) { return a.name < b.name; });
  return out;
}

}  // namespace hapticon::device
