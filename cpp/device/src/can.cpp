#include "exoctl/device/can.hpp"

#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "byte_order.hpp"

// Linux's CAN socket API. The constants are the kernel's ABI (linux/can.h); the header may be
// missing on a build machine without kernel headers, so the few that are needed are stated here.
#if __has_include(<linux/can.h>)
#include <linux/can.h>
#include <linux/can/raw.h>
#define EXOCTL_HAVE_LINUX_CAN 1
#endif

namespace exoctl::device {

namespace {

bool poll_until(int fd, const timespec& deadline) noexcept {
  pollfd entry{fd, POLLIN, 0};
  for (;;) {
    const timespec now = monotonic_now();
    timespec left{0, 0};
    if (after(deadline, now)) {
      const std::int64_t ns = ns_between(now, deadline);
      left.tv_sec = static_cast<time_t>(ns / 1000000000);
      left.tv_nsec = static_cast<long>(ns % 1000000000);
    }
    const int ready = ::ppoll(&entry, 1, &left, nullptr);
    if (ready >= 0) return ready > 0;
    if (errno != EINTR) return false;
  }
}

}  // namespace

void encode_can_datagram(const CanFrame& frame, std::uint8_t* out) noexcept {
  std::memset(out, 0, kCanDatagramBytes);
  put_le(out, frame.id & 0x7FF, 4);
  out[4] = frame.len;
  std::memcpy(out + 8, frame.data, 8);
}

bool decode_can_datagram(const std::uint8_t* data, std::size_t size, CanFrame& frame) noexcept {
  if (size != kCanDatagramBytes) return false;
  const std::uint32_t id = get_le(data);
  if (id & (kCanExtendedFlag | kCanRemoteFlag | kCanErrorFlag) || id > 0x7FF || data[4] > 8)
    return false;
  frame.id = id;
  frame.len = data[4];
  std::memcpy(frame.data, data + 8, 8);
  return true;
}

UdpCanBus::UdpCanBus(const std::string& gateway_ip, std::uint16_t gateway_port,
                     std::uint16_t local_port)
    : socket_(local_port, gateway_ip == "127.0.0.1" ? "127.0.0.1" : "0.0.0.0") {
  if (gateway_port != 0) socket_.connect(gateway_port, gateway_ip);
}

bool UdpCanBus::send(const CanFrame& frame) noexcept {
  std::uint8_t bytes[kCanDatagramBytes];
  encode_can_datagram(frame, bytes);
  const bool ok = socket_.send(bytes, sizeof bytes);
  ++(ok ? counters_.sent : counters_.send_failed);
  return ok;
}

bool UdpCanBus::receive(CanFrame& frame) noexcept {
  std::uint8_t bytes[kCanDatagramBytes + 1];  // one more: a longer datagram is seen as longer
  for (;;) {
    std::size_t size = 0;
    UdpSocket::Receive got;
    if (following_) {
      // Not in a real-time cycle: the first datagram of a session, whose sender becomes the peer.
      std::string ip;
      std::uint16_t port = 0;
      got = socket_.receive_from(bytes, sizeof bytes, size, ip, port);
      if (got == UdpSocket::Receive::datagram) {
        socket_.connect(port, ip);
        following_ = false;
      }
    } else {
      got = socket_.receive(bytes, sizeof bytes, size);
    }
    if (got == UdpSocket::Receive::none) return false;
    if (got == UdpSocket::Receive::error) return false;  // e.g. the gateway's port closed
    if (got == UdpSocket::Receive::datagram && decode_can_datagram(bytes, size, frame)) {
      ++counters_.received;
      return true;
    }
    ++counters_.corrupt;
  }
}

#ifdef EXOCTL_HAVE_LINUX_CAN

SocketCanBus::SocketCanBus(const std::string& channel) {
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "CAN socket (AF_CAN)");
  ifreq request{};
  std::strncpy(request.ifr_name, channel.c_str(), IFNAMSIZ - 1);
  sockaddr_can address{};
  address.can_family = AF_CAN;
  if (::ioctl(fd_, SIOCGIFINDEX, &request) != 0 ||
      (address.can_ifindex = request.ifr_ifindex,
       ::bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0)) {
    const int error = errno;
    ::close(fd_);
    throw std::system_error(error, std::generic_category(), "CAN interface " + channel);
  }
}

bool SocketCanBus::send(const CanFrame& frame) noexcept {
  can_frame raw{};
  raw.can_id = frame.id & CAN_SFF_MASK;
  raw.can_dlc = frame.len;
  std::memcpy(raw.data, frame.data, 8);
  const bool ok = ::write(fd_, &raw, sizeof raw) == static_cast<ssize_t>(sizeof raw);
  ++(ok ? counters_.sent : counters_.send_failed);
  return ok;
}

bool SocketCanBus::receive(CanFrame& frame) noexcept {
  for (;;) {
    can_frame raw{};
    const ssize_t got = ::read(fd_, &raw, sizeof raw);
    if (got != static_cast<ssize_t>(sizeof raw)) return false;
    if (raw.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG) || raw.can_dlc > 8) {
      ++counters_.corrupt;
      continue;
    }
    frame.id = raw.can_id;
    frame.len = raw.can_dlc;
    std::memcpy(frame.data, raw.data, 8);
    ++counters_.received;
    return true;
  }
}

#else

SocketCanBus::SocketCanBus(const std::string& channel) {
  throw std::system_error(ENOSYS, std::generic_category(),
                          "CAN interface " + channel + ": built without linux/can.h");
}
bool SocketCanBus::send(const CanFrame&) noexcept { return false; }
bool SocketCanBus::receive(CanFrame&) noexcept { return false; }

#endif

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

bool SocketCanBus::wait_readable(const timespec& deadline) noexcept {
  return fd_ >= 0 && poll_until(fd_, deadline);
}

}  // namespace exoctl::device
