#include "exoctl/device/endpoint.hpp"

#include <stdexcept>

#include "exoctl/params.hpp"

namespace exoctl::device {

namespace {

enum Injected : std::uint32_t {
  kLost = 1,
  kDuplicated = 2,
  kHeldBack = 4,
  kCorrupt = 8,
  kSilent = 16
};

}  // namespace

DeviceEndpoint::DeviceEndpoint(UdpSocket& socket, EndpointParams params)
    : socket_(socket),
      p_(std::move(params)),
      shape_{p_.description.joints, p_.description.actuators, p_.description.sensors},
      rng_(p_.link.seed),
      state_(make_state(shape_)),
      incoming_(make_command(shape_)),
      state_bytes_(state_bytes(shape_)),
      held_bytes_(state_bytes(shape_)),
      command_bytes_(command_bytes(shape_)),
      tau_(Eigen::VectorXd::Zero(shape_.actuators)) {
  params::require(p_.description.period_ns > 0, "the device's period must be > 0");
  params::require(static_cast<Eigen::Index>(p_.actuated.size()) == shape_.actuators,
                  "one joint per actuator is needed");
  params::require(
      p_.hold_damping.size() == shape_.actuators && (p_.hold_damping.array() >= 0).all(),
      "hold_damping needs one value >= 0 per actuator");
  params::require(p_.watchdog > 0, "the watchdog time must be > 0 s");
  params::require(p_.command_window > 0 && p_.command_window < 1,
                  "command_window must be in (0, 1)");
  const LinkFaults& f = p_.link;
  for (double probability : {f.loss, f.duplicate, f.reorder, f.corrupt}) {
    params::require(probability >= 0 && probability <= 1,
                    "a link fault's probability must be in [0, 1]");
  }
  period_ns_ = p_.description.period_ns;
  params::require(
      f.delay >= 0 && f.delay * 1e9 < p_.command_window * static_cast<double>(period_ns_),
      "the link delay must be >= 0 and shorter than the device's command window (" +
          params::number(p_.command_window * static_cast<double>(period_ns_) * 1e-9) + " s)");
  params::require(f.drop_duration >= 0, "the silence's duration must be >= 0 s");
  lockstep_ = p_.description.flags & kLockstep;
  params::require(!lockstep_ || f.delay == 0, "a link delay has no meaning in lockstep");
  params::require(p_.give_up > 0, "the give-up time must be > 0 s");
}

bool DeviceEndpoint::accept(const std::atomic<bool>& stop) {
  socket_.disconnect();
  std::vector<std::uint8_t> packet(description_bytes() + 64),
      answer(std::max(description_bytes(), refuse_bytes()));
  while (!stop.load()) {
    if (!socket_.wait_readable(add_ns(monotonic_now(), 100000000))) continue;
    std::size_t size = 0;
    std::string ip;
    std::uint16_t port = 0;
    if (socket_.receive_from(packet.data(), packet.size(), size, ip, port) !=
        UdpSocket::Receive::datagram)
      continue;
    std::uint32_t sequence = 0;
    Description hello;
    if (decode_description(packet.data(), size, PacketType::hello, sequence, hello) !=
        DecodeError::none)
      continue;
    socket_.connect(port, ip);
    const std::string differs = mismatch(hello, p_.description);
    if (!differs.empty()) {
      socket_.send(answer.data(), encode_refuse(0, differs.c_str(), answer.data()));
      socket_.disconnect();
      continue;
    }
    socket_.send(answer.data(),
                 encode_description(PacketType::welcome, 0, p_.description, answer.data()));
    peer_ = ip + ":" + std::to_string(port);
    return true;
  }
  return false;
}

void DeviceEndpoint::reset(const Measurement&) {
  start_ = monotonic_now();
  last_command_ = start_;
  last_command_cycle_ = 0;
  cycle_ = 0;
  tau_.setZero();
  hold_mode_ = false;
  holding_back_ = false;
  counters_ = EndpointCounters{};
}

void DeviceEndpoint::send_state(const std::uint8_t* bytes, std::size_t size) noexcept {
  if (socket_.send(bytes, size)) ++counters_.states_sent;
}

int DeviceEndpoint::take_one(bool apply) noexcept {
  std::size_t size = 0;
  const UdpSocket::Receive got =
      socket_.receive(command_bytes_.data(), command_bytes_.size(), size);
  if (got == UdpSocket::Receive::none || got == UdpSocket::Receive::error) return -1;
  if (got == UdpSocket::Receive::oversize ||
      decode_command(command_bytes_.data(), size, shape_, incoming_) != DecodeError::none) {
    if (apply) ++counters_.corrupt_commands;
    return 0;
  }
  if (!apply) return 1;  // a silence: nothing heard
  ++counters_.commands;
  tau_ = incoming_.tau;
  hold_mode_ = incoming_.mode == CommandMode::hold;
  state_.command_sequence = incoming_.sequence;
  last_command_ = monotonic_now();
  last_command_cycle_ = cycle_ - 1;
  return 1;
}

bool DeviceEndpoint::take_commands(std::uint32_t sequence) noexcept {
  bool answered = false;
  for (int got; (got = take_one(true)) >= 0;) {
    if (got == 0) continue;
    if (incoming_.state_sequence == sequence)
      answered = true;
    else
      ++counters_.late_commands;
  }
  return answered;
}

bool DeviceEndpoint::await_command(std::uint32_t k, bool apply) noexcept {
  const timespec give_up = add_ns(monotonic_now(), static_cast<std::int64_t>(p_.give_up * 1e9));
  for (;;) {
    const int got = take_one(apply);
    if (got == 1 && incoming_.sequence == k) return true;
    if (got < 0 && !socket_.wait_readable(give_up)) {
      stopping_ = true;  // the controller is gone: the rest in hold, at the plant's speed
      return false;
    }
  }
}

std::int64_t DeviceEndpoint::since_command_ns(std::uint32_t k) const noexcept {
  return lockstep_ ? static_cast<std::int64_t>(k - last_command_cycle_) * period_ns_
                   : ns_between(last_command_, monotonic_now());
}

void DeviceEndpoint::compute(const Measurement& measurement,
                             Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  const std::uint32_t k = cycle_++;
  if (watched_ != nullptr && watched_->load(std::memory_order_relaxed)) stopping_ = true;
  const timespec scheduled = add_ns(start_, (static_cast<std::int64_t>(k) + 1) * period_ns_);
  const double device_time = static_cast<double>(k + 1) * static_cast<double>(period_ns_) * 1e-9;
  const LinkFaults& f = p_.link;
  const bool silent =
      f.drop_at >= 0 && device_time >= f.drop_at && device_time < f.drop_at + f.drop_duration;
  injected_ = silent ? double{kSilent} : 0.0;
  pacing_late_us_ = 0;
  if (!stopping_ && !lockstep_) {
    const std::int64_t late = ns_between(scheduled, monotonic_now());
    if (late > 0) {
      ++counters_.pacing_misses;
      pacing_late_us_ = static_cast<double>(late) * 1e-3;
      counters_.pacing_late_max =
          std::max(counters_.pacing_late_max, static_cast<double>(late) * 1e-9);
    }
    sleep_until(add_ns(scheduled, static_cast<std::int64_t>(f.delay * 1e9)));
  }
  state_.round_trip = round_trip_us_ * 1e-6;  // the last period's
  round_trip_us_ = NAN;
  std::uint8_t tick[kHeaderBytes + kCrcBytes];
  if (silent && lockstep_) {
    socket_.send(tick, encode_tick(k, tick));  // nothing said: the period ends
    if (!stopping_) await_command(k, false);   // nothing heard
  } else if (silent) {
    std::size_t size = 0;  // nothing heard, nothing said
    for (UdpSocket::Receive got = UdpSocket::Receive::datagram;
         got == UdpSocket::Receive::datagram || got == UdpSocket::Receive::oversize;) {
      got = socket_.receive(command_bytes_.data(), command_bytes_.size(), size);
    }
  } else {
    take_commands(k);  // those that came after the last window (late: state k is not sent yet)
    state_.sequence = k;
    state_.time = measurement.time;
    state_.q = measurement.q;
    state_.dq = measurement.dq;
    state_.wrench.topRows<3>() = measurement.force;
    state_.wrench.bottomRows<3>() = measurement.torque;
    state_.tau_applied = measurement.tau_applied;
    const std::size_t size = encode_state(state_, shape_, state_bytes_.data());
    const double draw = uniform_(rng_);
    if (draw < f.loss) {
      injected_ += kLost;
      ++counters_.states_dropped;
    } else {
      if (uniform_(rng_) < f.corrupt) {
        const auto bit =
            static_cast<std::size_t>(uniform_(rng_) * static_cast<double>(8 * size)) % (8 * size);
        state_bytes_[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
        injected_ += kCorrupt;
        ++counters_.states_corrupted;
      }
      const bool hold_back = !holding_back_ && uniform_(rng_) < f.reorder;
      if (hold_back) {
        std::copy(state_bytes_.begin(), state_bytes_.begin() + static_cast<long>(size),
                  held_bytes_.begin());
        holding_back_ = true;
        injected_ += kHeldBack;
        ++counters_.states_held_back;
      } else {
        send_state(state_bytes_.data(), size);
        if (uniform_(rng_) < f.duplicate) {
          send_state(state_bytes_.data(), size);
          injected_ += kDuplicated;
          ++counters_.states_duplicated;
        }
        if (holding_back_) {  // the one held back, after this newer one
          send_state(held_bytes_.data(), size);
          holding_back_ = false;
        }
      }
    }
    if (lockstep_) socket_.send(tick, encode_tick(k, tick));  // every packet of period k is out
    const timespec sent = monotonic_now();
    const timespec window = add_ns(
        scheduled, static_cast<std::int64_t>(p_.command_window * static_cast<double>(period_ns_)));
    if (lockstep_ && !stopping_ && await_command(k, true)) {
      round_trip_us_ = static_cast<double>(ns_between(sent, monotonic_now())) * 1e-3;
    }
    while (!stopping_ && !lockstep_) {
      if (take_commands(k)) {
        round_trip_us_ = static_cast<double>(ns_between(sent, monotonic_now())) * 1e-3;
        break;
      }
      if (!socket_.wait_readable(window)) break;
    }
  }
  const bool watchdog = since_command_ns(k) > static_cast<std::int64_t>(p_.watchdog * 1e9 + 0.5);
  const bool hold = watchdog || hold_mode_ || stopping_;
  state_.status = watchdog ? std::uint32_t{kStatusWatchdogHold} : 0u;
  status_ = state_.status;
  if (watchdog) {
    ++counters_.watchdog_cycles;
    if (counters_.watchdog_since < 0) counters_.watchdog_since = device_time;
  }
  for (Eigen::Index a = 0; a < shape_.actuators; ++a) {
    tau[a] = hold ? -p_.hold_damping[a] * measurement.dq[p_.actuated[static_cast<std::size_t>(a)]]
                  : tau_[a];
  }
}

void DeviceEndpoint::declare_channels(LogLayout& layout, const std::string&) const {
  auto scalar = [](const double& source) { return [&source](double* v) { *v = source; }; };
  layout.add("device/status", 1, "status word (bit 0 watchdog hold)", "", scalar(status_));
  layout.add("device/round_trip_us", 1, "us, state sent to its command received; NaN none", "",
             scalar(round_trip_us_));
  layout.add("device/pacing_late_us", 1, "us the period started after its send time", "",
             scalar(pacing_late_us_));
  layout.add("device/injected", 1, "bit 0 lost, 1 duplicated, 2 held back, 3 corrupt, 4 silent", "",
             scalar(injected_));
}

}  // namespace exoctl::device
