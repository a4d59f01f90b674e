#pragma once
// ATI Net F/T force/torque sensors over RDT (Raw Data Transfer, ATI manual 9620-05-NET FT;
// REFERENCE.md "ATI Net F/T"), behind the runner's Link seam: a sensor link fills its sensor's
// force and torque in the Measurement and leaves the rest alone.
//
//   RDT          UDP, port 49152 on the box, every field big-endian:
//                  request  u16 0x1234 | u16 command | u32 sample count (0: until stopped)
//                  record   u32 rdt_sequence | u32 ft_sequence | u32 status | i32 Fx Fy Fz Tx Ty Tz
//                force = counts / counts_per_force, torque = counts / counts_per_torque.
//   NetFtLink    one UDP socket per sensor, connected to its box. handshake() sends the start
//                request (0x0002, continuous) and waits for the first record; with `tare` the
//                first record's wrench is the bias, subtracted from every later one (a software
//                bias on the client, as ATI's 0x0042 does on the box). Each cycle takes every
//                record waiting and uses the newest (lockstep: waits for the cycle's record, which
//                the device sim sends once per SYNC). The box's frame is rotated and moved into the
//                model's sensor site: F_site = R F_box, T_site = R T_box + p x (R F_box), with R,
//                p the box frame's pose in the site frame.
//                Detected in the cycle they are read in (each recorded as a SensorEvent with its
//                cycle): a status word other than 0 (the wrench is NaN that cycle: the supervisor's
//                sensor_non_finite, a safe stop), a gap in rdt_sequence (counted lost; the newest
//                record is used), a cycle without a record (silent: the runner's stale-sample
//                count, the supervisor's sensor_stale, and after tolerance_cycles a lost link).
//   NetFtBox     the box's side, for the device sim: answers the start and stop requests and
//                streams one record per call of send().
// Every call after the handshake is noexcept and allocation-free.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "exoctl/device/link.hpp"
#include "exoctl/device/udp.hpp"

namespace exoctl::device::netft {

constexpr std::uint16_t kDefaultPort = 49152;
constexpr std::uint16_t kRequestHeader = 0x1234;
constexpr std::uint16_t kStopStreaming = 0x0000, kStartStreaming = 0x0002;
constexpr std::size_t kRequestBytes = 8, kRecordBytes = 36;

struct Record {
  std::uint32_t rdt_sequence = 0, ft_sequence = 0, status = 0;
  std::array<std::int32_t, 6> counts{};  ///< Fx Fy Fz Tx Ty Tz
};

void encode_request(std::uint16_t command, std::uint32_t samples, std::uint8_t* out) noexcept;
/// false for what is not a request (size, header).
bool decode_request(const std::uint8_t* data, std::size_t size, std::uint16_t& command) noexcept;
void encode_record(const Record& record, std::uint8_t* out) noexcept;
/// false for what is not a record (size).
bool decode_record(const std::uint8_t* data, std::size_t size, Record& record) noexcept;

/// A sensor as the hardware file's [[sensors]] entry says.
struct SensorConfig {
  std::string name;              ///< the model's sensor
  int sensor = 0;                ///< its index in the Measurement
  std::string ip = "127.0.0.1";  ///< the box
  std::uint16_t port = kDefaultPort;
  double counts_per_force = 1e6;                           ///< counts per N
  double counts_per_torque = 1e6;                          ///< counts per N m
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< box frame in the site frame
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      ///< box origin in the site frame, m
  bool tare = false;          ///< the first record's wrench is the bias
  int tolerance_cycles = 10;  ///< silent cycles in a row before the link is lost
};

/// Counts <-> the site frame's wrench (the one place the sensor's units and pose are applied).
struct SensorUnits {
  explicit SensorUnits(const SensorConfig& c) : config(c) {}
  /// The site frame's force and torque of `counts`.
  void wrench(const std::array<std::int32_t, 6>& counts, Eigen::Vector3d& force,
              Eigen::Vector3d& torque) const noexcept;
  /// The counts the box reads for a site-frame wrench (rounded, clamped to int32).
  std::array<std::int32_t, 6> counts(const Eigen::Vector3d& force,
                                     const Eigen::Vector3d& torque) const noexcept;
  SensorConfig config;
};

enum class SensorEventKind : std::uint8_t { status_error, sequence_gap, silent };
const char* sensor_event_name(SensorEventKind kind) noexcept;
struct SensorEvent {
  std::uint64_t cycle = 0;
  SensorEventKind kind = SensorEventKind::status_error;
  std::uint32_t code = 0;  ///< status word; the records missed; 0
};

class NetFtLink final : public Link {
 public:
  NetFtLink(const SensorConfig& config, const Shape& shape);
  /// Starts the stream; std::runtime_error (one line naming the sensor and its address) when no
  /// record comes within `timeout_s`.
  Description handshake(const Description& expected, double timeout_s) override;
  bool first_state(TimeSource& time, double timeout_s, timespec& arrived) noexcept override;
  std::uint32_t read_cycle(const CycleTimes& cycle, Measurement& measurement) noexcept override;
  bool has_state() const noexcept override { return has_state_; }
  std::uint32_t due_cycle() const noexcept override { return static_cast<std::uint32_t>(cycle_); }
  bool link_down() const noexcept override { return monitor_.link_down(); }
  /// Sends nothing (the stream needs no command); true.
  bool send(const CommandPacket&) noexcept override { return true; }
  const LinkCounters& counters() const noexcept override { return monitor_.counters(); }
  LinkStatus status() const noexcept override;
  /// Stops the box's stream (the destructor's).
  void stop() noexcept;
  ~NetFtLink() override { stop(); }

  const SensorConfig& config() const noexcept { return units_.config; }
  const Record& record() const noexcept { return record_; }
  std::vector<SensorEvent> events() const;
  static constexpr std::size_t kMaxEvents = 256;

 private:
  // Takes every waiting record; true when a fresh one came.
  bool drain() noexcept;
  void note(SensorEventKind kind, std::uint32_t code) noexcept;

  UdpSocket socket_;
  SensorUnits units_;
  Shape shape_;
  LinkMonitor monitor_;
  Record record_, incoming_;
  Eigen::Vector3d bias_force_ = Eigen::Vector3d::Zero(), bias_torque_ = Eigen::Vector3d::Zero();
  std::vector<SensorEvent> events_;  // reserved kMaxEvents
  std::uint64_t cycle_ = 0;
  bool has_state_ = false, streaming_ = false;
};

/// The box's side (the device sim's): one socket, one client at a time.
class NetFtBox {
 public:
  NetFtBox(const SensorConfig& config, std::uint16_t port, const std::string& ip);
  std::uint16_t port() const noexcept { return socket_.port(); }
  /// Answers waiting requests (start: stream to the sender; stop: no more records); true when a
  /// stream started (the caller sends its first record at once, as a box does).
  bool poll();
  bool streaming() const noexcept { return streaming_; }
  /// One record of the site-frame wrench, with `status`; `saturate`: every axis at the int32
  /// limit of its sign (a saturated gauge). Counts the F/T sample even when not streaming.
  void send(const Eigen::Vector3d& force, const Eigen::Vector3d& torque, std::uint32_t status,
            bool saturate, bool mute);
  UdpSocket& socket() noexcept { return socket_; }
  std::uint64_t records_sent() const noexcept { return records_sent_; }

 private:
  UdpSocket socket_;
  SensorUnits units_;
  bool streaming_ = false;
  std::uint32_t rdt_sequence_ = 0, ft_sequence_ = 0;
  std::uint64_t records_sent_ = 0;
};

}  // namespace exoctl::device::netft
