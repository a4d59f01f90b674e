#pragma once
// CiA 402 drives served on a CAN bus: the device side of canopen.hpp, written from CiA 301/402
// (REFERENCE.md), for tests against other masters (python canopen's BaseNode402) and for
// exoctl's own master without hardware. Each drive has:
//   object dictionary    0x1000, 0x1006, 0x1008 (name, segmented), 0x1017, 0x1018, RPDO and TPDO
//                        1-4 communication and mapping, 0x6040, 0x6041, 0x6060, 0x6061, 0x6064,
//                        0x606C, 0x6071, 0x6072, 0x6076, 0x6077, 0x607A, 0x6502; another object
//                        is aborted 0x06020000, another sub-index 0x06090011, a write to a
//                        read-only one 0x06010002
//   SDO server           expedited and segmented, both directions
//   NMT slave            boot-up (0x700+n, 0) on reset node / communication; PDOs only while
//                        operational
//   power state machine  CiA 402 transitions from 0x6040 (by SDO at once, by RPDO at the next
//                        SYNC): shutdown, switch on, enable operation, disable voltage, quick
//                        stop, fault reset (bit 7)
//   modes                0x6060 shows on 0x6061 at once when 0x6502 has it (cst, csp, and the
//                        profile modes, which hold the joint), else 0x6061 keeps the last
//   PDOs                 as mapped (any of the 402 objects above, 8 to 32 bits), transmission
//                        type 1..240: every n-th SYNC
//   plant                per drive a rigid joint [E]: J ddq = tau - b dq, semi-implicit Euler
//                        over one SYNC period (0x1006) per SYNC; cst: tau = the target torque
//                        while operation is enabled; csp: q = the target position
//   heartbeat            every 0x1017 ms of SYNC time (counted in SYNCs)
// Faults: fault(i) sets the fault bit and sends EMCY 0x5400 (power section); mute_heartbeat(i)
// stops its heartbeat (both at the next SYNC).
// The SYNC order: RPDOs latched since the last SYNC applied, TPDOs sampled and sent, plant step.
// With an external plant (the device sim's: hardware_endpoint.hpp) the caller sets each drive's
// state before a SYNC (set_state), an RPDO takes effect when it arrives (so the torque answering
// SYNC k acts over period k, as in the in-process run; a real drive applies it at SYNC k + 1, one
// period later), and a SYNC steps nothing.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "exoctl/device/can.hpp"
#include "exoctl/device/canopen.hpp"

namespace exoctl::device::canopen {

struct ServedDrive {
  DriveConfig config;                ///< node, units (counts_per_rev, gear, rated torque, ...)
  double inertia = 0.05;             ///< kg m^2 at the joint [E]
  double damping = 0.5;              ///< N m s/rad at the joint [E]
  std::uint32_t supported = 0x3A5;   ///< 0x6502: pp, pv, tq, hm, csp, cst
  std::uint32_t vendor_id = 0xE0C7;  ///< 0x1018:01 [E] (not a registered CiA vendor id)
  std::uint32_t product_code = 402;
};

class DriveServer {
 public:
  DriveServer(std::unique_ptr<CanBus> bus, std::vector<ServedDrive> drives, double period_s);
  /// On a bus the caller keeps (the device sim's, across its sessions), with an external plant.
  DriveServer(CanBus& bus, std::vector<ServedDrive> drives, double period_s);
  enum class Frame { other, sync, rpdo };
  /// Handles one frame (external plant: the caller reads the bus).
  Frame take(const CanFrame& frame);
  /// External plant: drive i's joint angle, rad, velocity, rad/s, and applied torque, N m.
  void set_state(std::size_t i, double q, double dq, double tau) noexcept;
  /// Drive i's torque target at the joint, N m (cst, clamped to 0x6072).
  double target_torque(std::size_t i) const;
  PowerState power_state(std::size_t i) const { return decode_statusword(drives_[i].statusword); }
  bool operational(std::size_t i) const { return drives_[i].operational; }
  /// Whether drive i's RPDO came since the last SYNC.
  bool rpdo_since_sync(std::size_t i) const { return drives_[i].rpdo_since_sync; }
  const DriveConfig& config(std::size_t i) const { return drives_[i].served.config; }
  /// The SYNC count starts again (external plant: heartbeats timed from the plant's period 0).
  void restart_sync_count() noexcept { syncs_.store(0); }
  /// Answers every frame until stop() or `syncs` SYNCs were served (0: until stop()).
  void serve(std::uint64_t syncs = 0);
  void stop() noexcept { stop_.store(true); }
  /// Drive i faults at the next SYNC: the fault bit in that SYNC's TPDOs, and one EMCY before
  /// them. Thread-safe (a request the serving thread carries out); drives 0..63.
  void fault(std::size_t i) noexcept { fault_requests_.fetch_or(1ull << i); }
  /// Drive i sends no heartbeat from the next SYNC on. Thread-safe, drives 0..63.
  void mute_heartbeat(std::size_t i) noexcept { mute_requests_.fetch_or(1ull << i); }
  std::uint64_t syncs() const noexcept { return syncs_.load(); }
  std::size_t size() const noexcept { return drives_.size(); }
  /// Drive i's joint angle, rad, velocity, rad/s, statusword, mode display.
  double position(std::size_t i) const { return drives_[i].q; }
  double velocity(std::size_t i) const { return drives_[i].dq; }
  std::uint16_t statusword(std::size_t i) const { return drives_[i].statusword; }
  std::int8_t mode(std::size_t i) const { return drives_[i].mode_display; }
  CanBus& bus() noexcept { return *bus_; }

 private:
  struct Entry {
    std::uint32_t value = 0;
    std::uint8_t bytes = 4;
    bool writable = true;
  };
  struct Drive {
    explicit Drive(const ServedDrive& s) : served(s), units(s.config) {}
    ServedDrive served;
    DriveUnits units;
    std::map<std::uint32_t, Entry> od;  // (index << 8 | sub)
    std::uint16_t statusword = 0x0240, controlword = 0;
    std::int8_t mode = 0, mode_display = 0;
    bool operational = false, heartbeat_muted = false, rpdo_since_sync = false;
    double q = 0, dq = 0, tau = 0;
    std::vector<std::uint8_t> upload, download;  // a segmented transfer's bytes
    std::size_t upload_at = 0;
    std::uint32_t segmented_key = 0, download_size = 0;
    std::uint8_t toggle = 0;
    std::vector<CanFrame> pending_rpdos;    // since the last SYNC
    std::vector<std::uint32_t> tpdo_syncs;  // per TPDO, SYNCs since it was sent
  };
  void handle(const CanFrame& f);
  void sdo(Drive& d, const CanFrame& f);
  void sync();
  void power(Drive& d, std::uint16_t controlword);
  std::uint32_t read(Drive& d, std::uint32_t key, std::uint32_t& abort) const;
  std::uint32_t write(Drive& d, std::uint32_t key, std::uint32_t value);  // the abort code, 0 ok
  void reply(std::uint32_t id, const std::uint8_t* data, std::uint8_t len);
  void apply_rpdo(Drive& d, const CanFrame& f);

  std::unique_ptr<CanBus> owned_bus_;
  CanBus* bus_;
  bool external_ = false;
  std::vector<Drive> drives_;
  double default_period_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> syncs_{0};
  std::atomic<std::uint64_t> fault_requests_{0}, mute_requests_{0};  // bit i: drive i
};

}  // namespace exoctl::device::canopen
