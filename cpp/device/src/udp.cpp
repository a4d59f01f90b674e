#include "exoctl/device/udp.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>
#include <string>
#include <system_error>

namespace exoctl::device {

namespace {

sockaddr_in ipv4(const std::string& ip, std::uint16_t port) {
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  if (::inet_pton(AF_INET, ip.c_str(), &address.sin_addr) != 1) {
    throw std::invalid_argument("'" + ip + "' is not an IPv4 address (such as 127.0.0.1)");
  }
  return address;
}

[[noreturn]] void fail(const char* what) {
  throw std::system_error(errno, std::generic_category(), what);
}

}  // namespace

UdpSocket::UdpSocket(std::uint16_t port, const std::string& ip) {
  sockaddr_in address = ipv4(ip, port);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail("UDP socket");
  socklen_t length = sizeof address;
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
      ::getsockname(fd_, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    const int error = errno;
    ::close(fd_);
    errno = error;
    fail(("binding UDP " + ip + ":" + std::to_string(port)).c_str());
  }
  port_ = ntohs(address.sin_port);
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpSocket::connect(std::uint16_t peer_port, const std::string& ip) {
  const sockaddr_in peer = ipv4(ip, peer_port);
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 0)
    fail("connecting the UDP socket");
}

void UdpSocket::disconnect() {
  sockaddr_in address{};
  socklen_t length = sizeof address;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&address), &length) != 0)
    fail("reading the UDP socket's address");
  sockaddr none{};
  none.sa_family = AF_UNSPEC;
  if (::connect(fd_, &none, sizeof none) != 0) fail("disconnecting the UDP socket");
  // Linux unbinds a port the system chose (bind to port 0) on a disconnect: bind it again.
  sockaddr_in now{};
  length = sizeof now;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&now), &length) != 0)
    fail("reading the UDP socket's address");
  if (now.sin_port != address.sin_port &&
      ::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    fail(("binding UDP port " + std::to_string(port_) + " again").c_str());
  }
}

UdpSocket::Receive UdpSocket::receive_from(std::uint8_t* buffer, std::size_t capacity,
                                           std::size_t& size, std::string& ip,
                                           std::uint16_t& port) {
  sockaddr_in sender{};
  socklen_t length = sizeof sender;
  const ssize_t got = ::recvfrom(fd_, buffer, capacity, MSG_DONTWAIT | MSG_TRUNC,
                                 reinterpret_cast<sockaddr*>(&sender), &length);
  if (got < 0) return errno == EAGAIN || errno == EWOULDBLOCK ? Receive::none : Receive::error;
  char text[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &sender.sin_addr, text, sizeof text);
  ip = text;
  port = ntohs(sender.sin_port);
  size = static_cast<std::size_t>(got);
  return size > capacity ? Receive::oversize : Receive::datagram;
}

bool UdpSocket::send(const std::uint8_t* data, std::size_t size) noexcept {
  return ::send(fd_, data, size, MSG_DONTWAIT | MSG_NOSIGNAL) == static_cast<ssize_t>(size);
}

UdpSocket::Receive UdpSocket::receive(std::uint8_t* buffer, std::size_t capacity,
                                      std::size_t& size) noexcept {
  // MSG_TRUNC: the datagram's whole length, to tell an oversize one from a fitting one.
  const ssize_t length = ::recv(fd_, buffer, capacity, MSG_DONTWAIT | MSG_TRUNC);
  if (length < 0) return errno == EAGAIN || errno == EWOULDBLOCK ? Receive::none : Receive::error;
  size = static_cast<std::size_t>(length);
  return size > capacity ? Receive::oversize : Receive::datagram;
}

bool UdpSocket::wait_readable(const timespec& deadline) noexcept {
  pollfd entry{fd_, POLLIN, 0};
  for (;;) {
    const timespec now = monotonic_now();
    timespec left{0, 0};
    if (after(deadline, now)) {
      left.tv_sec = deadline.tv_sec - now.tv_sec;
      left.tv_nsec = deadline.tv_nsec - now.tv_nsec;
      if (left.tv_nsec < 0) --left.tv_sec, left.tv_nsec += 1000000000L;
    }
    const int ready = ::ppoll(&entry, 1, &left, nullptr);
    if (ready >= 0) return ready > 0;
    if (errno != EINTR) return false;
  }
}

StateReceiver::StateReceiver(UdpSocket& socket, const Shape& shape, LinkMonitor& monitor)
    : socket_(socket),
      shape_(shape),
      monitor_(monitor),
      buffer_(state_bytes(shape)),
      incoming_(make_state(shape)),
      state_(make_state(shape)) {}

void StateReceiver::take(std::size_t size, bool oversize) noexcept {
  if (oversize || decode_state(buffer_.data(), size, shape_, incoming_) != DecodeError::none) {
    monitor_.on_corrupt();
    return;
  }
  const std::uint32_t sequence = incoming_.sequence;
  // Fresh when ahead of the last fresh one (LinkMonitor's rule); late when its cycle has passed.
  // The first fresh state pairs its sequence with its cycle, for the whole run: a state read in a
  // cycle before its own (the controller's cycle woke late) is fresh and on time, and it does not
  // move the pairing, or every later state would seem late.
  const bool ahead = has_state_ && static_cast<std::int32_t>(sequence - state_.sequence) > 0;
  const bool late = ahead && static_cast<std::int32_t>(sequence - (sequence_offset_ + cycle_)) < 0;
  if (monitor_.on_state(sequence, late) != LinkMonitor::Arrival::fresh) return;
  if (!has_state_) sequence_offset_ = sequence - cycle_;
  state_ = incoming_;  // same sizes: a copy, no allocation
  has_state_ = true;
}

std::uint32_t StateReceiver::read_cycle(const timespec& deadline) noexcept {
  // In hand: the newest fresh state is this cycle's or a later one's (read in a burst by an
  // earlier cycle that woke late). A late state is used too, but the cycle's own may still come;
  // a cycle with its state in hand does not wait, or cycles catching up would never catch up.
  bool in_hand = false;
  for (;;) {
    std::size_t size = 0;
    for (;;) {
      const UdpSocket::Receive got = socket_.receive(buffer_.data(), buffer_.size(), size);
      if (got == UdpSocket::Receive::none) break;
      if (got == UdpSocket::Receive::error)
        break;  // e.g. an ICMP "port unreachable": reported once
      take(size, got == UdpSocket::Receive::oversize);
    }
    in_hand = has_state_ && static_cast<std::int32_t>(due_cycle() - cycle_) >= 0;
    if (in_hand || !socket_.wait_readable(deadline)) break;
  }
  ++cycle_;
  return monitor_.end_cycle(in_hand);
}

timespec add_ns(timespec t, std::int64_t ns) noexcept {
  t.tv_sec += static_cast<time_t>(ns / 1000000000L);
  t.tv_nsec += static_cast<long>(ns % 1000000000L);
  if (t.tv_nsec >= 1000000000L) ++t.tv_sec, t.tv_nsec -= 1000000000L;
  if (t.tv_nsec < 0) --t.tv_sec, t.tv_nsec += 1000000000L;
  return t;
}

timespec monotonic_now() noexcept {
  timespec t;
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return t;
}

timespec thread_cpu_now() noexcept {
  timespec t;
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t;
}

bool after(const timespec& a, const timespec& b) noexcept {
  return a.tv_sec != b.tv_sec ? a.tv_sec > b.tv_sec : a.tv_nsec > b.tv_nsec;
}

std::int64_t ns_between(const timespec& from, const timespec& to) noexcept {
  return (static_cast<std::int64_t>(to.tv_sec) - from.tv_sec) * 1000000000 +
         (to.tv_nsec - from.tv_nsec);
}

void sleep_until(const timespec& deadline) noexcept {
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
}

}  // namespace exoctl::device
