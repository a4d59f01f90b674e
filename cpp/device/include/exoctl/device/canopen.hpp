#pragma once
// A small CiA 402 master (CANopen, CiA 301 + CiA 402), behind the runner's Link seam.
// docs/canopen.md is the user's reference; REFERENCE.md ("CiA 402") has the objects.
//
//   SdoClient    expedited and segmented upload and download, one transfer at a time, with a
//                timeout; an abort is one line naming the node, the object and the abort code's
//                meaning (SdoError). Start-up only: it allocates and throws.
//   DriveUnits   the one place where the drive's units become the joint's (from the hardware
//                file): increments <-> rad, increments/s <-> rad/s, per mille of the motor's rated
//                torque (0x6076) <-> N m at the joint, with the gear ratio, direction and zero.
//   CanopenLink  the drives as a Link (link.hpp). handshake() is the bring-up:
//                  NMT reset communication -> each drive's boot-up (missing: refused)
//                  -> 0x1000 device type, 0x1018 identity, 0x6076 rated torque against the file
//                  -> 0x6502 supported modes has the drive's mode
//                  -> PDOs written by SDO and read back: RPDO1 = 0x6040 + 0x6071 (cst) or
//                     0x607A (csp), TPDO1 = 0x6041 + 0x6064, TPDO2 = 0x606C + 0x6077, all on
//                     every SYNC (transmission type 1)
//                  -> 0x1006 the SYNC period, 0x1017 the heartbeat, 0x6072 the torque limit
//                  -> 0x6060 the mode, confirmed on 0x6061
//                  -> NMT start, then the power state machine over the PDOs (fault reset,
//                     shutdown, switch on, enable operation) until every drive is in Operation
//                     Enabled
//                Any refusal is one std::runtime_error line naming the node and the object.
//                Then each cycle:
//                  read_cycle  late frames of the last period are drained (a TPDO there is late:
//                              counted, not used), SYNC is sent, the TPDOs of every drive are read
//                              until the deadline (lockstep: until all are in, or the device sim's
//                              loss report, kLockstepLoss, says some never will) with EMCY and
//                              heartbeats on the way; the Measurement's q, dq and tau_applied
//                  send        one RPDO per drive: enable operation with the target (cst: the
//                              command's torque; csp: the drive's position target), or quick stop
//                Reactions (each within the cycle it is seen in, recorded as a BusEvent with the
//                node and the CiA code): the statusword's fault bit, an EMCY with a non-zero
//                error code, a heartbeat older than its consumer time, a drive that left
//                Operation Enabled: the link latches a fault, link_down() is true (the runner
//                holds and its supervisor stops), and every drive is sent quick stop (0x0002)
//                from then on. Quick stop rather than a braking stop computed by the controller:
//                it is the drive's own reaction (0x605A), so it runs without this process and
//                with an axis the controller no longer controls. A missed TPDO is counted and the
//                last value held; more than tolerance_cycles in a row is a lost link.
// Every call after the handshake is noexcept and allocation-free.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "exoctl/device/can.hpp"
#include "exoctl/device/clock.hpp"
#include "exoctl/device/link.hpp"
#include "exoctl/device/link_monitor.hpp"

namespace exoctl::device::canopen {

// Function codes (COB-ID = code + node) and objects (REFERENCE.md).
constexpr std::uint32_t kNmt = 0x000, kSync = 0x080, kEmcy = 0x080, kTpdo1 = 0x180, kTpdo2 = 0x280,
                        kRpdo1 = 0x200, kSdoTx = 0x580, kSdoRx = 0x600, kHeartbeat = 0x700;
constexpr std::uint8_t kNmtStart = 0x01, kNmtStop = 0x02, kNmtPreOperational = 0x80,
                       kNmtResetCommunication = 0x82;
constexpr std::uint8_t kModeCsp = 8, kModeCst = 10;
// The device sim's loss report, lockstep only: its answer to a SYNC dropped a TPDO (--link-loss),
// sent after the rest of that answer (data[0]: the TPDOs dropped), so that a master waiting for
// every TPDO misses the lost one in its own cycle instead of waiting until the give-up. Sent only
// when a TPDO was dropped: a cycle's report can never arrive in the next, which ends at its last
// TPDO otherwise. A COB-ID CiA 301 restricts (0x780-0x7FF): no CANopen device sends it; a paced
// master ignores it (its cycle ends at the deadline, as on a real bus).
constexpr std::uint32_t kLockstepLoss = 0x7FF;

enum Controlword : std::uint16_t {
  kDisableVoltage = 0x0000,
  kQuickStop = 0x0002,
  kShutdown = 0x0006,
  kSwitchOn = 0x0007,
  kEnableOperation = 0x000F,
  kFaultReset = 0x0080,
};

enum class PowerState {
  not_ready,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
  unknown,
};
/// The statusword's state (CiA 402's masks 0x4F / 0x6F).
PowerState decode_statusword(std::uint16_t statusword) noexcept;
const char* power_state_name(PowerState state) noexcept;

/// The meaning of an SDO abort code (CiA 301 Table 22), "unknown abort code" otherwise.
const char* sdo_abort_name(std::uint32_t code) noexcept;

class SdoError : public std::runtime_error {
 public:
  SdoError(const std::string& what, std::uint32_t code) : std::runtime_error(what), code(code) {}
  std::uint32_t code;  ///< the abort code, 0 for a timeout or a protocol error
};

/// A drive, as the hardware file says (exoctl.hardware checks the bounds; the constructor of
/// CanopenLink checks what the master needs).
struct DriveConfig {
  std::string joint;
  int node = 1;                     ///< 1..127
  int mode = kModeCst;              ///< 10 cst, 8 csp
  int joint_index = 0;              ///< its joint in the Measurement's q and dq
  int actuator = -1;                ///< its entry of the command's tau (cst), -1: none
  double gear_ratio = 1;            ///< motor revolutions per joint revolution
  double counts_per_rev = 4096;     ///< encoder increments per motor revolution
  double rated_torque = 1;          ///< N m, the motor's (0x6076, in mN m)
  int direction = 1;                ///< +1 or -1: the joint's positive sense on the motor
  double zero_offset = 0;           ///< rad, the joint's angle at position increment 0
  double torque_limit = 1;          ///< N m at the joint, |tau| clamped to it
  double position_min = -3.14159;   ///< rad (csp targets clamped to it)
  double position_max = 3.14159;    ///< rad
  double heartbeat_period = 0.1;    ///< s, the drive's producer time (0x1017)
  double heartbeat_timeout = 0.25;  ///< s, the consumer time: a silence longer is a fault
  std::uint32_t device_type = 0;    ///< 0x1000 expected; 0: the low 16 bits must be 402
  std::uint32_t vendor_id = 0;      ///< 0x1018:01 expected, 0: not checked
  std::uint32_t product_code = 0;   ///< 0x1018:02 expected, 0: not checked
};

/// The master's start-up refusals of what a drive answered, one object each: why the drive is not
/// the one `d` describes ("0x1000 device type is ..., the file says ..."), "" when it is.
/// CanopenLink's bring-up refuses with them; exoctl device check judges its lines with them.
std::string device_type_refusal(const DriveConfig& d, std::uint32_t device_type);
/// 0x1018:01 vendor id and :02 product code, each checked when the file gives it (non-zero).
std::string identity_refusal(const DriveConfig& d, std::uint32_t vendor_id,
                             std::uint32_t product_code);
/// 0x6076 motor rated torque, mN m.
std::string rated_torque_refusal(const DriveConfig& d, std::uint32_t rated_torque_mnm);
/// 0x6502 supported drive modes: the drive's mode among them.
std::string modes_refusal(const DriveConfig& d, std::uint32_t supported_modes);

struct BusConfig {
  double sync_period = 1e-3;    ///< s, the control period
  double sdo_timeout = 0.1;     ///< s for one SDO answer
  double boot_timeout = 2.0;    ///< s for the boot-ups after reset communication
  double enable_timeout = 1.0;  ///< s for every drive to reach Operation Enabled
  double tpdo_window = 0.5;     ///< fraction of the period the cycle waits for the TPDOs (paced)
  int tolerance_cycles = 10;    ///< cycles in a row without a drive's TPDOs before the link is lost
  double give_up = kLockstepGiveUp;  ///< s without the TPDOs in lockstep before the bus is gone
  bool lockstep = false;  ///< every cycle waits for all TPDOs or the device sim's loss report
};

/// Units of one drive (the only conversion between the drive's and the joint's units).
struct DriveUnits {
  explicit DriveUnits(const DriveConfig& d);
  double position(std::int32_t increments) const noexcept;    ///< rad
  double velocity(std::int32_t increments_s) const noexcept;  ///< rad/s
  double torque(std::int16_t per_mille) const noexcept;       ///< N m at the joint
  /// Per mille of the rated torque for `tau` N m at the joint, clamped to the torque limit.
  std::int16_t torque_target(double tau) const noexcept;
  /// Increments for `q` rad, clamped to the position limits.
  std::int32_t position_target(double q) const noexcept;
  /// 0x6072's per mille for the torque limit.
  std::uint16_t max_torque_per_mille() const noexcept;

  double rad_per_increment, nm_per_per_mille, zero, torque_limit, position_min, position_max;
};

class SdoClient {
 public:
  /// Frames that are not the transfer's answer go to `other` (heartbeats, EMCY at start-up).
  SdoClient(CanBus& bus, double timeout_s, std::function<void(const CanFrame&)> other);
  std::vector<std::uint8_t> upload(int node, std::uint16_t index, std::uint8_t sub);
  void download(int node, std::uint16_t index, std::uint8_t sub, const std::uint8_t* data,
                std::size_t size);
  std::uint32_t upload_u32(int node, std::uint16_t index, std::uint8_t sub);
  void download_u32(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                    std::size_t bytes = 4);

 private:
  CanFrame exchange(int node, const CanFrame& request, std::uint16_t index, std::uint8_t sub,
                    const char* what);
  CanBus& bus_;
  double timeout_s_;
  std::function<void(const CanFrame&)> other_;
};

/// Kinds of BusEvent.
enum class BusEventKind : std::uint8_t {
  drive_fault,        ///< statusword bit 3; code: the statusword
  emcy,               ///< code: the EMCY error code, register in the high byte of `detail`
  heartbeat_timeout,  ///< code: the last NMT state heard
  left_operation,     ///< code: the statusword
  missed_tpdo,        ///< code: the COB-ID that did not come
  late_tpdo,          ///< code: the COB-ID that came after its cycle
};
const char* bus_event_name(BusEventKind kind) noexcept;

struct BusEvent {
  std::uint64_t cycle = 0;
  int node = 0;
  BusEventKind kind = BusEventKind::drive_fault;
  std::uint32_t code = 0;
};

struct BusCounters {
  std::uint64_t syncs = 0, frames_sent = 0, frames_received = 0, tpdos_missed = 0, tpdos_late = 0,
                emcy = 0, heartbeat_timeouts = 0, events_dropped = 0;
};

/// One drive's last TPDO values, raw.
struct DriveReading {
  std::uint16_t statusword = 0;
  std::int32_t position = 0, velocity = 0;
  std::int16_t torque = 0;
};

class CanopenLink final : public Link {
 public:
  /// The drives on `bus`; std::invalid_argument on a drive the master cannot serve (one line).
  CanopenLink(std::unique_ptr<CanBus> bus, const BusConfig& bus_config,
              std::vector<DriveConfig> drives, const Shape& shape);

  /// The bring-up; std::runtime_error (one line naming the node and the object) on a refusal.
  /// The description is `expected` once its period is the SYNC period and its actuators are the
  /// cst drives.
  Description handshake(const Description& expected, double timeout_s) override;
  /// The bring-up without the power state machine: handshake()'s checks and PDO configuration,
  /// then NMT start, and the drives stay disabled: read_cycle() and send() then carry controlword
  /// 0 (disable voltage) and zero targets, and a drive outside Operation Enabled is expected (a
  /// fault, an EMCY, a heartbeat timeout are still recorded). exoctl device check's communication
  /// test. std::runtime_error as handshake().
  void bring_up_disabled() { bring_up(false); }
  bool first_state(TimeSource& time, double timeout_s, timespec& arrived) noexcept override;
  std::uint32_t read_cycle(const CycleTimes& cycle, Measurement& measurement) noexcept override;
  bool has_state() const noexcept override { return has_state_; }
  /// The cycle the newest TPDOs answer: read_cycle() calls since the bring-up, less one.
  std::uint32_t due_cycle() const noexcept override {
    return static_cast<std::uint32_t>(cycle_ - first_cycle_ - 1);
  }
  bool time_master() const noexcept override { return true; }
  double state_window() const noexcept override { return config_.tpdo_window; }
  bool link_down() const noexcept override { return monitor_.link_down() || gone_ || faulted_; }
  bool send(const CommandPacket& command) noexcept override;
  const LinkCounters& counters() const noexcept override { return monitor_.counters(); }
  LinkStatus status() const noexcept override;

  /// A csp drive's target, rad (its position at enable until set).
  void set_position_target(std::size_t drive, double q) noexcept;
  /// The SDO client, for start-up tools (and tests) after or before the bring-up.
  SdoClient& sdo() noexcept { return sdo_; }
  const BusCounters& bus_counters() const noexcept { return bus_counters_; }
  /// The events recorded so far (in order, up to kMaxEvents).
  std::vector<BusEvent> events() const;
  const DriveReading& reading(std::size_t drive) const noexcept { return readings_[drive]; }
  const std::vector<DriveConfig>& drives() const noexcept { return drives_; }
  /// Whether a reaction latched (a fault, an EMCY, a heartbeat timeout, a drive leaving
  /// Operation Enabled), and the first one.
  bool faulted() const noexcept { return faulted_; }
  /// The runner's cycle an event's `cycle` is in (0: the first after the bring-up).
  std::int64_t run_cycle(std::uint64_t cycle) const noexcept {
    return static_cast<std::int64_t>(cycle) - static_cast<std::int64_t>(first_cycle_) - 1;
  }
  static constexpr std::size_t kMaxEvents = 256;

 private:
  void bring_up(bool enable_drives);
  void configure(std::size_t i);
  void enable();
  // Every frame that is not an SDO answer.
  void dispatch(const CanFrame& frame) noexcept;
  void record(int node, BusEventKind kind, std::uint32_t code) noexcept;
  void send_sync() noexcept;
  // Every drive's RPDO1; false when the bus did not take one.
  bool send_rpdos(bool quick_stop, const CommandPacket* command) noexcept;
  // Waits for every drive's TPDOs until `deadline` (bounded) or give_up; true when all came.
  bool collect(const timespec& deadline) noexcept;
  bool all_in() const noexcept;
  void nmt(std::uint8_t command, int node) noexcept;
  void check() noexcept;

  std::unique_ptr<CanBus> bus_;
  BusConfig config_;
  std::vector<DriveConfig> drives_;
  std::vector<DriveUnits> units_;
  Shape shape_;
  SdoClient sdo_;
  LinkMonitor monitor_;
  std::array<int, 128> drive_of_node_{};  // -1: not ours
  std::vector<DriveReading> readings_;
  std::vector<std::uint8_t> tpdo_in_;    // bits: 1 TPDO1, 2 TPDO2, this cycle
  std::vector<std::uint8_t> nmt_state_;  // last heartbeat's state byte, 0xFF: none yet
  // The cycle the last heartbeat was read in: heartbeats are timed in SYNC periods, the bus's
  // time, so a lockstep run (the device steps per SYNC) times them as the device sends them.
  std::vector<std::uint64_t> heartbeat_cycle_;
  std::vector<std::uint64_t> heartbeat_timeout_cycles_;
  std::vector<std::uint8_t> booted_;
  std::vector<std::uint8_t> reported_;  // bits: 1 fault, 2 left operation, 4 heartbeat: recorded
  std::vector<std::uint16_t> controlword_;  // the power state machine's, at start-up
  std::vector<double> position_target_;     // rad, csp drives
  std::vector<BusEvent> events_;            // reserved kMaxEvents
  std::size_t event_count_ = 0;
  BusCounters bus_counters_;
  std::uint64_t cycle_ = 0;
  std::uint64_t first_cycle_ = 0;  // the last SYNC of the bring-up
  bool has_state_ = false, gone_ = false, faulted_ = false, running_ = false;
  bool collecting_ = false;     // a TPDO now belongs to this cycle's SYNC (else it is late)
  bool loss_reported_ = false;  // lockstep: the device sim reported this SYNC's lost TPDOs
  // Quick stop was sent, or the drives were left disabled: outside Operation Enabled is expected.
  bool quick_stopped_ = false;
};

}  // namespace exoctl::device::canopen
