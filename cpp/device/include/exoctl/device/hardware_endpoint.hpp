#pragma once
// The device sim on a lab's hardware (exoctl device sim SCENARIO --hardware FILE): a plant served
// as the hardware file's CiA 402 drives on a CAN-over-UDP bus (canopen_drive.hpp's DriveServer,
// with the plant outside it) and its force sensors as ATI Net F/T boxes (netft.hpp's NetFtBox),
// as a Controller the simulation calls once per control period.
//
//   compute(k)  the plant's period k: serves every frame (SDO, NMT) until a SYNC; before the
//               plant starts, a SYNC is answered with the TPDOs of the first measurement and the
//               plant does not move (the bring-up: the plant's clock starts at the first SYNC
//               after every drive reported Operation Enabled, as the UDP device's starts at its
//               welcome). At period k's SYNC: each drive's TPDOs (the measurement's q, dq and
//               applied torque), each streaming box's record, then the RPDOs: the period's torque
//               is in when every operational drive's RPDO came, or at the next SYNC (a lost
//               RPDO: the last target is held), or after give_up s (the master is gone).
//               Per drive: Operation Enabled and cst: the target torque; quick stop active: the
//               drive's own braking, tau = -hold_damping dq [E] (0x605A's slow-down ramp, as the
//               UDP device's hold); any other state (fault, disabled): 0, the power stage off.
//               Each streaming box sends its record at every SYNC, the bring-up's too.
//   faults      (HardwareFault, at the plant's period round(time / period)) drive_fault: the
//               drive faults (its statusword's fault bit and an EMCY 0x5400); heartbeat_loss: its
//               heartbeats stop; netft_stream_stop: the box sends no record (for `duration`);
//               netft_status: records carry status 0x8000_0000 (for `duration`); netft_saturation:
//               every count at the int32 limit of its sign (for `duration`).
//   frame loss  `loss`: each PDO, EMCY or heartbeat the drives send is dropped with this
//               probability once the plant runs (one seeded generator), as a bus's lost frames;
//               `drop_at` / `drop_duration`: every one of them is dropped in that window of the
//               plant's time (the bus silent: a cable pulled). A SYNC's answer that lost a TPDO
//               ends with the loss report (canopen.hpp's kLockstepLoss, never dropped), so that a
//               lockstep master misses the TPDO in its own cycle. Each dropped TPDO is recorded
//               with its period (dropped_tpdos()).

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "exoctl/device/can.hpp"
#include "exoctl/device/canopen_drive.hpp"
#include "exoctl/device/netft.hpp"
#include "exoctl/step.hpp"

namespace exoctl::device {

struct HardwareFault {
  enum class Kind : std::uint8_t {
    drive_fault,
    heartbeat_loss,
    netft_stream_stop,
    netft_status,
    netft_saturation,
  };
  Kind kind = Kind::drive_fault;
  double time = 0;          ///< s, the plant's time
  int index = 0;            ///< node id (drives), sensor index (Net F/T)
  double duration = 1e300;  ///< s (Net F/T faults)
};
const char* hardware_fault_name(HardwareFault::Kind kind) noexcept;

struct HardwareEndpointParams {
  double period = 1e-3;                      ///< s, the SYNC period = the control period
  std::vector<canopen::ServedDrive> drives;  ///< config.joint_index / actuator set
  std::vector<netft::SensorConfig> sensors;  ///< one box each, in the Measurement's order
  Eigen::VectorXd hold_damping;              ///< per actuator, N m s/rad (quick stop)
  std::vector<HardwareFault> faults;
  double loss = 0;  ///< probability per PDO or heartbeat frame, once the plant runs
  std::uint64_t seed = 0;
  double drop_at = -1;       ///< s, the plant's time the bus falls silent (< 0: never)
  double drop_duration = 0;  ///< s
  double give_up =
      kLockstepGiveUp;  ///< s without the period's RPDOs or SYNC before the master is gone
};

/// A TPDO the device sim dropped: the plant's period (the master's run cycle) and its COB-ID.
struct DroppedTpdo {
  std::uint64_t period = 0;
  std::uint32_t cob_id = 0;
};

/// A CanBus that drops what it sends with a probability, or all of it while silent, once armed
/// (frame loss). SDO answers are never dropped: a lost one is an SDO timeout, which the master
/// refuses.
class LossyCanBus final : public CanBus {
 public:
  static constexpr std::size_t kMaxRecorded = 4096;
  LossyCanBus(CanBus& inner, double loss, std::uint64_t seed)
      : inner_(inner), loss_(loss), rng_(seed) {
    recorded_.reserve(kMaxRecorded);
  }
  bool send(const CanFrame& frame) noexcept override;
  bool receive(CanFrame& frame) noexcept override { return inner_.receive(frame); }
  bool wait_readable(const timespec& deadline) noexcept override {
    return inner_.wait_readable(deadline);
  }
  void arm() noexcept { armed_ = true; }
  /// The answer to the SYNC of `period` starts; `silent`: all of it is dropped.
  void begin_answer(std::uint64_t period, bool silent) noexcept {
    period_ = period;
    silent_ = silent;
    tpdos_dropped_in_answer_ = 0;
  }
  std::uint32_t tpdos_dropped_in_answer() const noexcept { return tpdos_dropped_in_answer_; }
  std::uint64_t dropped() const noexcept { return dropped_; }
  /// The dropped TPDOs, in order (the first kMaxRecorded).
  const std::vector<DroppedTpdo>& dropped_tpdos() const noexcept { return recorded_; }

 private:
  CanBus& inner_;
  double loss_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  bool armed_ = false, silent_ = false;
  std::uint64_t dropped_ = 0, period_ = 0;
  std::uint32_t tpdos_dropped_in_answer_ = 0;
  std::vector<DroppedTpdo> recorded_;
};

struct HardwareEndpointCounters {
  std::uint64_t syncs = 0, periods = 0, rpdos_missed = 0, frames_dropped = 0, records_sent = 0;
  bool master_gone = false;
};

class HardwareEndpoint : public Controller {
 public:
  /// On `bus` (kept by the caller across sessions; it follows the next master that sends) and
  /// `boxes` (one per sensor, kept by the caller).
  HardwareEndpoint(UdpCanBus& bus, std::vector<netft::NetFtBox*> boxes, HardwareEndpointParams p);
  void reset(const Measurement& measurement) override;
  void compute(const Measurement& measurement, Eigen::Ref<Eigen::VectorXd> tau) noexcept override;
  /// device/enabled (drives in Operation Enabled), device/rpdos (RPDOs in for the period).
  void declare_channels(LogLayout& layout, const std::string& prefix) const override;
  void watch(const std::atomic<bool>& flag) noexcept { watched_ = &flag; }
  const HardwareEndpointCounters& counters() const noexcept { return counters_; }
  const std::vector<DroppedTpdo>& dropped_tpdos() const noexcept { return bus_.dropped_tpdos(); }

 private:
  // Serves frames until a SYNC (true) or `deadline` / a stop (false); unbounded: until a stop.
  bool until_sync(const timespec* deadline);
  void serve_boxes();
  void send_record(std::size_t s, double t);
  void take_sync(double t);
  bool fault_active(HardwareFault::Kind kind, int index, double t) const noexcept;
  void apply_faults(double t);

  UdpCanBus& udp_;
  LossyCanBus bus_;
  std::vector<netft::NetFtBox*> boxes_;
  HardwareEndpointParams p_;
  std::unique_ptr<canopen::DriveServer> server_;
  std::vector<std::uint8_t> fault_done_;
  const Measurement* measurement_ = nullptr;  // this period's, for a stream that starts
  bool started_ = false, all_enabled_ = false, sync_pending_ = false;
  const std::atomic<bool>* watched_ = nullptr;
  HardwareEndpointCounters counters_;
  double enabled_ = 0, rpdos_ = 0;
};

}  // namespace exoctl::device
