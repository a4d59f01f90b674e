#include "exoctl/device/udp.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <string>
#include <system_error>

#include "exoctl/params.hpp"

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

bool StateReceiver::take(std::size_t size, bool oversize) noexcept {
  PacketType type;
  std::uint32_t tick = 0;
  if (!oversize && peek_type(buffer_.data(), size, type) == DecodeError::none &&
      type == PacketType::tick && decode_tick(buffer_.data(), size, tick) == DecodeError::none) {
    return true;
  }
  if (oversize || decode_state(buffer_.data(), size, shape_, incoming_) != DecodeError::none) {
    monitor_.on_corrupt();
    return false;
  }
  const std::uint32_t sequence = incoming_.sequence;
  // Fresh when ahead of the last fresh one (LinkMonitor's rule); late when its cycle has passed.
  // The first fresh state pairs its sequence with its cycle, for the whole run: a state read in a
  // cycle before its own (the controller's cycle woke late) is fresh and on time, and it does not
  // move the pairing, or every later state would seem late.
  const bool ahead = has_state_ && static_cast<std::int32_t>(sequence - state_.sequence) > 0;
  const bool late = ahead && static_cast<std::int32_t>(sequence - (sequence_offset_ + cycle_)) < 0;
  if (monitor_.on_state(sequence, late) != LinkMonitor::Arrival::fresh) return false;
  if (!has_state_) sequence_offset_ = sequence - cycle_;
  state_ = incoming_;  // same sizes: a copy, no allocation
  has_state_ = true;
  return false;
}

std::uint32_t StateReceiver::end_cycle() noexcept {
  // In hand: the newest fresh state is this cycle's or a later one's (read in a burst by an
  // earlier cycle that woke late).
  const bool hand = in_hand();
  ++cycle_;
  return monitor_.end_cycle(hand);
}

std::uint32_t StateReceiver::read_cycle(const timespec& deadline) noexcept {
  // A late state is used too, but the cycle's own may still come; a cycle with its state in hand
  // does not wait, or cycles catching up would never catch up.
  for (;;) {
    std::size_t size = 0;
    for (;;) {
      const UdpSocket::Receive got = socket_.receive(buffer_.data(), buffer_.size(), size);
      if (got == UdpSocket::Receive::none) break;
      if (got == UdpSocket::Receive::error)
        break;  // e.g. an ICMP "port unreachable": reported once
      take(size, got == UdpSocket::Receive::oversize);
    }
    if (in_hand() || !socket_.wait_readable(deadline)) break;
  }
  return end_cycle();
}

bool StateReceiver::read_until_tick(const timespec& give_up, std::uint32_t& events) noexcept {
  // The device sends every packet of its period, then the tick: what came before the tick is the
  // cycle's, whatever the two processes' timing.
  bool ticked = false;
  while (!ticked) {
    std::size_t size = 0;
    const UdpSocket::Receive got = socket_.receive(buffer_.data(), buffer_.size(), size);
    if (got == UdpSocket::Receive::datagram || got == UdpSocket::Receive::oversize) {
      ticked = take(size, got == UdpSocket::Receive::oversize);
    } else if (!socket_.wait_readable(give_up)) {
      break;
    }
  }
  events = end_cycle();
  return ticked;
}

UdpLink::UdpLink(const UdpLinkParams& p, const Shape& shape)
    : p_(p),
      shape_(shape),
      socket_(0, p.ip == "127.0.0.1" ? "127.0.0.1" : "0.0.0.0"),
      monitor_(p.tolerance_cycles),
      receiver_(socket_, shape_, monitor_),
      command_bytes_(command_bytes(shape_)) {
  params::require(p_.give_up > 0, "the lockstep give-up time must be > 0 s");
  socket_.connect(p_.port, p_.ip);
}

Description UdpLink::handshake(const Description& expected, double timeout_s) {
  std::vector<std::uint8_t> packet(std::max(description_bytes(), refuse_bytes()) + 64);
  const std::size_t hello = encode_description(PacketType::hello, 0, expected, packet.data());
  std::vector<std::uint8_t> hello_bytes(packet.begin(), packet.begin() + static_cast<long>(hello));
  const timespec give_up = add_ns(monotonic_now(), static_cast<std::int64_t>(timeout_s * 1e9));
  const std::string where = p_.ip + ":" + std::to_string(p_.port);
  while (after(give_up, monotonic_now())) {
    socket_.send(hello_bytes.data(), hello_bytes.size());  // again every 100 ms: UDP may lose it
    const timespec retry = add_ns(monotonic_now(), 100000000);
    while (socket_.wait_readable(after(retry, give_up) ? give_up : retry)) {
      std::size_t size = 0;
      if (socket_.receive(packet.data(), packet.size(), size) != UdpSocket::Receive::datagram)
        continue;
      PacketType type;
      if (peek_type(packet.data(), size, type) != DecodeError::none) continue;
      if (type == PacketType::refuse) {
        char reason[kReasonBytes];
        if (decode_refuse(packet.data(), size, reason) == DecodeError::none) {
          throw std::runtime_error("the device at " + where + " refused: " + std::string(reason));
        }
      }
      std::uint32_t sequence = 0;
      Description device;
      if (type == PacketType::welcome &&
          decode_description(packet.data(), size, PacketType::welcome, sequence, device) ==
              DecodeError::none) {
        const std::string differs = mismatch(expected, device);
        if (!differs.empty()) throw std::runtime_error("device at " + where + ": " + differs);
        lockstep_ = device.flags & kLockstep;
        return device;
      }
    }
  }
  throw std::runtime_error("no device answered at udp://" + where + " within " +
                           params::number(timeout_s) + " s");
}

bool UdpLink::first_state(TimeSource& time, double timeout_s, timespec& arrived) noexcept {
  // Paced: the states that waited since the welcome are old. In lockstep none is sent before the
  // device's first period, which waits for its command: nothing to drop.
  if (!lockstep_) {
    std::uint8_t* scratch = command_bytes_.data();
    for (std::size_t size = 0;
         socket_.receive(scratch, command_bytes_.size(), size) != UdpSocket::Receive::none;) {
    }
  }
  if (!socket_.wait_readable(add_ns(monotonic_now(), static_cast<std::int64_t>(timeout_s * 1e9)))) {
    return false;
  }
  arrived = time.now();
  return true;
}

std::uint32_t UdpLink::read_cycle(const CycleTimes& cycle, Measurement& m) noexcept {
  std::uint32_t events = 0;
  if (!cycle.bounded) {
    if (gone_ ||
        !receiver_.read_until_tick(
            add_ns(monotonic_now(), static_cast<std::int64_t>(p_.give_up * 1e9)), events)) {
      gone_ = true;
      if (events == 0)
        events = kLinkSilent;  // a cycle after the device went: closed without reading
    }
  } else {
    events = receiver_.read_cycle(cycle.deadline);
  }
  if (!(events & kLinkSilent)) {
    const StatePacket& state = receiver_.state();
    m.time = state.time;
    m.q = state.q;
    m.dq = state.dq;
    m.force = state.wrench.topRows<3>();
    m.torque = state.wrench.bottomRows<3>();
    m.tau_applied = state.tau_applied;
  }
  return gone_ ? events | kLinkDown : events;
}

bool UdpLink::send(const CommandPacket& command) noexcept {
  const std::size_t bytes = encode_command(command, shape_, command_bytes_.data());
  return socket_.send(command_bytes_.data(), bytes);
}

LinkStatus UdpLink::status() const noexcept {
  const StatePacket& state = receiver_.state();
  return {state.sequence, state.status, state.round_trip};
}

}  // namespace exoctl::device
