// The CiA 402 master (canopen.hpp) against drives emulated in this test on an in-memory bus: the
// bring-up's SDO writes and refusals, the cycle's frames and units, the reactions, and the cycle
// without allocation. The emulation is this test's own reading of CiA 301/402 (REFERENCE.md);
// tests/test_canopen.py checks the master against the python `canopen` library as well.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "exoctl/device/can.hpp"
#include "exoctl/device/canopen.hpp"
#include "exoctl/device/runner.hpp"
#include "no_malloc.hpp"

namespace exoctl::device::canopen {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A fixed ring of frames: pushing allocates nothing, so the cycle's malloc count is the master's.
struct FrameRing {
  std::array<CanFrame, 512> frames{};
  std::size_t head = 0, tail = 0;
  bool empty() const { return head == tail; }
  void push(const CanFrame& f) { frames[tail++ % frames.size()] = f; }
  CanFrame pop() { return frames[head++ % frames.size()]; }
};

struct FakeDrive {
  int node = 1;
  std::map<std::uint32_t, std::uint32_t> od;  // (index << 8 | sub) -> value
  std::uint16_t statusword = 0x0250;          // switch on disabled, remote
  std::uint16_t controlword = 0;
  bool operational = false, answers = true, heartbeats = true;
  std::int32_t position = 0, velocity = 0;
  std::int16_t target_torque = 0, torque_actual = 0;
  std::int32_t target_position = 0;
  std::uint32_t abort_on = 0, abort_code = 0;  // the object whose download is aborted
  std::uint64_t syncs = 0;
  int drop_tpdo1_at = -1;                   // the SYNC whose TPDO1 is not sent
  std::vector<std::uint16_t> controlwords;  // every RPDO's, reserved (no allocation in cycles)
  std::vector<std::int16_t> torques;
};

std::uint32_t key(std::uint16_t index, std::uint8_t sub) {
  return static_cast<std::uint32_t>(index) << 8 | sub;
}

class FakeBus final : public CanBus {
 public:
  std::vector<FakeDrive> drives;
  FrameRing to_master;
  int heartbeat_every = 100;  // SYNCs per heartbeat (0x1017 / the SYNC period)

  bool loss_report_on_sync = false;  // the device sim's lockstep loss report after each SYNC

  bool send(const CanFrame& f) noexcept override {
    ++counters_.sent;
    for (FakeDrive& d : drives) handle(d, f);
    if (f.id == 0x80 && loss_report_on_sync) reply(kLockstepLoss, {2});
    return true;
  }
  bool receive(CanFrame& f) noexcept override {
    if (to_master.empty()) return false;
    f = to_master.pop();
    ++counters_.received;
    return true;
  }
  bool wait_readable(const timespec&) noexcept override { return !to_master.empty(); }

  void reply(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
    CanFrame f;
    f.id = id;
    f.len = static_cast<std::uint8_t>(bytes.size());
    std::size_t i = 0;
    for (std::uint8_t b : bytes) f.data[i++] = b;
    to_master.push(f);
  }
  void emcy(int node, std::uint16_t code, std::uint8_t reg) {
    reply(0x80 + node, {static_cast<std::uint8_t>(code), static_cast<std::uint8_t>(code >> 8), reg,
                        0, 0, 0, 0, 0});
  }

 private:
  static void put(std::uint8_t* p, std::uint32_t v, int n) {
    for (int i = 0; i < n; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void handle(FakeDrive& d, const CanFrame& f) {
    if (!d.answers) return;
    if (f.id == 0 && (f.data[1] == 0 || f.data[1] == d.node)) {
      if (f.data[0] == kNmtResetCommunication) {
        d.operational = false;
        reply(0x700 + d.node, {0x00});
      } else if (f.data[0] == kNmtStart) {
        d.operational = true;
      }
    } else if (f.id == 0x600u + d.node) {
      sdo(d, f);
    } else if (f.id == 0x200u + d.node && d.operational) {
      d.controlword = static_cast<std::uint16_t>(f.data[0] | f.data[1] << 8);
      d.target_torque = static_cast<std::int16_t>(f.data[2] | f.data[3] << 8);
      if (d.controlwords.size() < d.controlwords.capacity()) {
        d.controlwords.push_back(d.controlword);
        d.torques.push_back(d.target_torque);
      }
      power(d);
    } else if (f.id == 0x80 && d.operational) {
      ++d.syncs;
      d.torque_actual = d.target_torque;
      CanFrame t;
      t.id = 0x180 + d.node;
      t.len = 6;
      put(t.data, d.statusword, 2);
      put(t.data + 2, static_cast<std::uint32_t>(d.position), 4);
      if (static_cast<int>(d.syncs) != d.drop_tpdo1_at) to_master.push(t);
      t.id = 0x280 + d.node;
      put(t.data, static_cast<std::uint32_t>(d.velocity), 4);
      put(t.data + 4, static_cast<std::uint16_t>(d.torque_actual), 2);
      to_master.push(t);
      if (d.heartbeats && d.syncs % heartbeat_every == 0) reply(0x700 + d.node, {0x05});
    }
  }
  void power(FakeDrive& d) {
    const std::uint16_t cw = d.controlword, state = d.statusword & 0x6F;
    if ((d.statusword & 0x4F) == 0x08) {
      if (cw & 0x80) d.statusword = 0x0250;
      return;
    }
    if ((cw & 0x0007) == 0x0006 && (state == 0x40 || (d.statusword & 0x4F) == 0x40))
      d.statusword = 0x0231;
    else if (cw == 0x0007 && state == 0x21)
      d.statusword = 0x0233;
    else if (cw == 0x000F && (state == 0x23 || state == 0x27))
      d.statusword = 0x0237;
    else if ((cw & 0x0006) == 0x0002 && state == 0x27)
      d.statusword = 0x0217;  // quick stop active
  }
  void sdo(FakeDrive& d, const CanFrame& f) {
    const std::uint16_t index = static_cast<std::uint16_t>(f.data[1] | f.data[2] << 8);
    const std::uint8_t sub = f.data[3];
    const std::uint8_t i0 = f.data[1], i1 = f.data[2];
    auto abort = [&](std::uint32_t code) {
      reply(
          0x580 + d.node,
          {0x80, i0, i1, sub, static_cast<std::uint8_t>(code), static_cast<std::uint8_t>(code >> 8),
           static_cast<std::uint8_t>(code >> 16), static_cast<std::uint8_t>(code >> 24)});
    };
    if (f.data[0] == 0x40) {
      auto it = d.od.find(key(index, sub));
      if (it == d.od.end()) return abort(0x06020000);
      const std::uint32_t v = it->second;
      reply(0x580 + d.node,
            {0x43, i0, i1, sub, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
             static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)});
    } else if ((f.data[0] & 0xE3) == 0x23) {
      if (key(index, sub) == d.abort_on) return abort(d.abort_code);
      const int n = 4 - ((f.data[0] >> 2) & 3);
      std::uint32_t v = 0;
      for (int i = 0; i < n; ++i) v |= static_cast<std::uint32_t>(f.data[4 + i]) << (8 * i);
      d.od[key(index, sub)] = v;
      if (index == 0x6060) d.od[key(0x6061, 0)] = v;
      reply(0x580 + d.node, {0x60, i0, i1, sub, 0, 0, 0, 0});
    } else {
      abort(0x05040001);
    }
  }
};

FakeDrive drive(int node) {
  FakeDrive d;
  d.node = node;
  d.od = {{key(0x1000, 0), 0x00020192},
          {key(0x1018, 1), 0xFB},
          {key(0x1018, 2), 0x60500000},
          {key(0x6076, 0), 300},
          {key(0x6502, 0), 0x3A5}};  // pp, pv, tq, hm, csp, cst
  return d;
}

DriveConfig config(int node, int joint) {
  DriveConfig c;
  c.joint = "q" + std::to_string(joint + 1);
  c.node = node;
  c.joint_index = joint;
  c.actuator = joint;
  c.gear_ratio = 100;
  c.counts_per_rev = 4096;
  c.rated_torque = 0.3;
  c.torque_limit = 20;
  c.heartbeat_period = 0.1;
  c.heartbeat_timeout = 0.25;
  return c;
}

struct Rig {
  FakeBus* bus = nullptr;
  std::unique_ptr<CanopenLink> link;
  Measurement m{2, 0, 2};
  CommandPacket command = make_command({2, 2, 0});
  std::uint64_t k = 0;

  explicit Rig(std::vector<FakeDrive> drives,
               std::vector<DriveConfig> configs = {config(1, 0), config(2, 1)}) {
    auto owned = std::make_unique<FakeBus>();
    owned->drives = std::move(drives);
    for (FakeDrive& d : owned->drives) {  // a copied vector keeps no capacity: reserved here
      d.controlwords.reserve(4096);
      d.torques.reserve(4096);
    }
    bus = owned.get();
    BusConfig b;
    b.sync_period = 1e-3;
    b.sdo_timeout = 0.05;
    b.boot_timeout = 0.05;
    b.enable_timeout = 0.1;
    b.lockstep = true;
    link = std::make_unique<CanopenLink>(std::move(owned), b, std::move(configs), Shape{2, 2, 0});
  }
  Description up() { return link->handshake(describe("lexos", 2, 2, 0, 1000000), 1.0); }
  std::uint32_t cycle() {
    CycleTimes c;
    c.k = k++;
    c.bounded = false;
    const std::uint32_t events = link->read_cycle(c, m);
    link->send(command);
    return events;
  }
};

std::string refusal(Rig& rig) {
  try {
    rig.up();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Canopen, StatuswordStates) {
  EXPECT_EQ(decode_statusword(0x0250), PowerState::switch_on_disabled);
  EXPECT_EQ(decode_statusword(0x0231), PowerState::ready_to_switch_on);
  EXPECT_EQ(decode_statusword(0x0233), PowerState::switched_on);
  EXPECT_EQ(decode_statusword(0x0237), PowerState::operation_enabled);
  EXPECT_EQ(decode_statusword(0x0217), PowerState::quick_stop_active);
  EXPECT_EQ(decode_statusword(0x0218), PowerState::fault);
  EXPECT_EQ(decode_statusword(0x021F), PowerState::fault_reaction_active);
  EXPECT_EQ(decode_statusword(0x0000), PowerState::not_ready);
  EXPECT_STREQ(sdo_abort_name(0x06020000), "object does not exist in the object dictionary");
}

TEST(Canopen, UnitsByHand) {
  DriveConfig c = config(1, 0);
  c.direction = -1;
  c.zero_offset = 0.1;
  const DriveUnits u(c);
  // A quarter of a joint revolution is 4096 * 100 / 4 increments, negative by the direction.
  EXPECT_DOUBLE_EQ(u.position(102400), 0.1 - kPi / 2);
  EXPECT_DOUBLE_EQ(u.velocity(409600), -2 * kPi);  // one joint revolution per second
  // 500 per mille of 0.3 N m at the motor, times 100, negative: -15 N m at the joint.
  EXPECT_DOUBLE_EQ(u.torque(500), -15.0);
  EXPECT_EQ(u.torque_target(-15.0), 500);
  EXPECT_EQ(u.torque_target(-25.0), 667);  // clamped to 20 N m: 20 / 0.03 = 666.7
  EXPECT_EQ(u.torque_target(NAN), 0);
  EXPECT_EQ(u.max_torque_per_mille(), 666);
  EXPECT_EQ(u.position_target(0.1 - kPi / 2), 102400);
  EXPECT_EQ(u.position_target(10.0), u.position_target(c.position_max));
}

TEST(Canopen, UdpFramingIsLinuxCanFrame) {
  CanFrame f;
  f.id = 0x181;
  f.len = 6;
  for (int i = 0; i < 6; ++i) f.data[i] = static_cast<std::uint8_t>(0x10 + i);
  std::uint8_t bytes[kCanDatagramBytes];
  encode_can_datagram(f, bytes);
  const std::uint8_t expected[16] = {0x81, 0x01, 0,    0,    6,    0,    0, 0,
                                     0x10, 0x11, 0x12, 0x13, 0x14, 0x15, 0, 0};
  EXPECT_EQ(std::vector<std::uint8_t>(bytes, bytes + 16),
            std::vector<std::uint8_t>(expected, expected + 16));
  CanFrame back;
  ASSERT_TRUE(decode_can_datagram(bytes, 16, back));
  EXPECT_EQ(back.id, 0x181u);
  EXPECT_EQ(back.len, 6);
  EXPECT_FALSE(decode_can_datagram(bytes, 15, back));
  bytes[3] = 0x80;  // an extended frame: not CANopen's
  EXPECT_FALSE(decode_can_datagram(bytes, 16, back));
}

TEST(Canopen, BringUpWritesAndReadsBackTheMapping) {
  Rig rig({drive(1), drive(2)});
  const Description d = rig.up();
  EXPECT_TRUE(d.flags & kLockstep);
  for (const FakeDrive& f : rig.bus->drives) {
    const auto& od = f.od;
    const std::uint32_t n = static_cast<std::uint32_t>(f.node);
    EXPECT_EQ(od.at(key(0x1600, 0)), 2u);
    EXPECT_EQ(od.at(key(0x1600, 1)), 0x60400010u);
    EXPECT_EQ(od.at(key(0x1600, 2)), 0x60710010u);
    EXPECT_EQ(od.at(key(0x1A00, 1)), 0x60410010u);
    EXPECT_EQ(od.at(key(0x1A00, 2)), 0x60640020u);
    EXPECT_EQ(od.at(key(0x1A01, 1)), 0x606C0020u);
    EXPECT_EQ(od.at(key(0x1A01, 2)), 0x60770010u);
    EXPECT_EQ(od.at(key(0x1400, 1)), 0x200 + n);
    EXPECT_EQ(od.at(key(0x1800, 1)), 0x180 + n);
    EXPECT_EQ(od.at(key(0x1801, 1)), 0x280 + n);
    EXPECT_EQ(od.at(key(0x1800, 2)), 1u);
    EXPECT_EQ(od.at(key(0x1006, 0)), 1000u);  // us
    EXPECT_EQ(od.at(key(0x1017, 0)), 100u);   // ms
    EXPECT_EQ(od.at(key(0x6072, 0)), 666u);   // 20 N m / (100 x 0.3 N m) per mille
    EXPECT_EQ(od.at(key(0x6060, 0)), 10u);
    EXPECT_EQ(f.statusword, 0x0237);  // operation enabled
    // The power-up's controlwords: shutdown, switch on, enable operation.
    ASSERT_GE(f.controlwords.size(), 3u);
    EXPECT_EQ(f.controlwords[0], 0x0006);
    EXPECT_EQ(f.controlwords[1], 0x0007);
    EXPECT_EQ(f.controlwords[2], 0x000F);
  }
}

TEST(Canopen, CycleCarriesTheUnitsBothWays) {
  Rig rig({drive(1), drive(2)});
  rig.up();
  rig.bus->drives[0].position = 102400;  // a quarter joint revolution
  rig.bus->drives[1].velocity = -409600;
  rig.command.tau << 15.0, -3.0;
  const std::size_t before = rig.bus->drives[0].torques.size();
  EXPECT_EQ(rig.cycle(), 0u);
  EXPECT_DOUBLE_EQ(rig.m.q[0], kPi / 2);
  EXPECT_DOUBLE_EQ(rig.m.dq[1], -2 * kPi);
  EXPECT_DOUBLE_EQ(rig.m.time, 0.0);
  // The torque commanded in cycle 0 arrives on the RPDO: 15 / (100 x 0.3 / 1000) = 500.
  EXPECT_EQ(rig.bus->drives[0].torques[before], 500);
  EXPECT_EQ(rig.bus->drives[1].torques[before], -100);
  EXPECT_EQ(rig.bus->drives[0].controlwords[before], 0x000F);
  rig.cycle();  // the drive echoes the last target as its torque actual
  EXPECT_DOUBLE_EQ(rig.m.tau_applied[0], 15.0);
  EXPECT_DOUBLE_EQ(rig.m.tau_applied[1], -3.0);
  EXPECT_DOUBLE_EQ(rig.m.time, 1e-3);
  EXPECT_FALSE(rig.link->link_down());
}

TEST(Canopen, CycleAllocatesNothing) {
  Rig rig({drive(1), drive(2)});
  rig.up();
  rig.command.tau << 1.0, 2.0;
  rig.cycle();
  testing::NoMallocScope scope;
  for (int i = 0; i < 200; ++i) rig.cycle();  // heartbeats included (every 100 SYNCs)
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(Canopen, DriveFaultIsSeenInItsCycleAndQuickStopsEveryDrive) {
  Rig rig({drive(1), drive(2)});
  rig.up();
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(rig.cycle() & kLinkDown);
  rig.bus->drives[1].statusword = 0x0218;  // fault, in the TPDO of the next SYNC
  const std::size_t before = rig.bus->drives[0].controlwords.size();
  EXPECT_TRUE(rig.cycle() & kLinkDown);
  const std::vector<BusEvent> events = rig.link->events();
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].node, 2);
  EXPECT_EQ(events[0].kind, BusEventKind::drive_fault);
  EXPECT_EQ(events[0].code, 0x0218u);
  EXPECT_EQ(events[1].kind, BusEventKind::left_operation);
  EXPECT_EQ(events[0].cycle, events[1].cycle);
  EXPECT_EQ(rig.bus->drives[0].controlwords[before], 0x0002);  // quick stop, the healthy drive too
  EXPECT_EQ(rig.bus->drives[0].torques[before], 0);
  EXPECT_EQ(rig.link->status().status, kStatusDriveFault);
}

TEST(Canopen, EmcyHeartbeatAndMissedTpdo) {
  Rig rig({drive(1), drive(2)});
  rig.up();
  rig.bus->drives[0].drop_tpdo1_at = static_cast<int>(rig.bus->drives[0].syncs) + 2;
  rig.cycle();
  EXPECT_TRUE(rig.cycle() & kLinkSilent);  // node 1's TPDO1 missing: counted, not a fault
  EXPECT_FALSE(rig.link->link_down());
  EXPECT_EQ(rig.link->bus_counters().tpdos_missed, 1u);
  ASSERT_EQ(rig.link->events().size(), 1u);
  EXPECT_EQ(rig.link->events()[0].kind, BusEventKind::missed_tpdo);
  EXPECT_EQ(rig.link->events()[0].code, 0x181u);
  // An EMCY between two cycles is read (and latched) in the next one.
  rig.bus->emcy(2, 0x2310, 0x03);  // current at the output too high
  EXPECT_TRUE(rig.cycle() & kLinkDown);
  ASSERT_EQ(rig.link->events().size(), 2u);
  EXPECT_EQ(rig.link->events()[1].kind, BusEventKind::emcy);
  EXPECT_EQ(rig.link->events()[1].node, 2);
  EXPECT_EQ(rig.link->events()[1].code, 0x032310u);
}

TEST(Canopen, ALockstepLossReportEndsTheCycleWithItsTpdosMissed) {
  // Both drives go silent after the bring-up. Without a report a lockstep master that hears no
  // TPDO takes the bus as gone; with the device sim's loss report after each SYNC, each cycle
  // misses both drives' TPDOs (recorded, last values held) and the bus is lost only after the
  // tolerance: more than tolerance_cycles (10) silent cycles in a row, in the 11th.
  Rig reported({drive(1), drive(2)});
  reported.up();
  reported.cycle();
  for (FakeDrive& d : reported.bus->drives) d.answers = false;
  reported.bus->loss_report_on_sync = true;
  for (int i = 0; i < 10; ++i) {
    const std::uint32_t events = reported.cycle();
    ASSERT_TRUE(events & kLinkSilent) << i;
    ASSERT_FALSE(events & kLinkDown) << i;
  }
  EXPECT_EQ(reported.link->bus_counters().tpdos_missed, 20u);
  EXPECT_TRUE(reported.cycle() & kLinkDown);
  EXPECT_EQ(reported.link->events()[0].kind, BusEventKind::missed_tpdo);
  EXPECT_EQ(reported.link->run_cycle(reported.link->events()[0].cycle), 1);

  Rig silent({drive(1), drive(2)});
  silent.up();
  silent.cycle();
  for (FakeDrive& d : silent.bus->drives) d.answers = false;
  EXPECT_TRUE(silent.cycle() & kLinkDown);  // gone: nothing heard, nothing reported
}

TEST(Canopen, ALossReportReadBeforeTheSyncIsIgnored) {
  // A report read before the SYNC (the last cycle's) does not end this cycle: with every TPDO
  // in, the cycle is whole.
  Rig rig({drive(1), drive(2)});
  rig.up();
  rig.bus->reply(kLockstepLoss, {1});
  EXPECT_FALSE(rig.cycle() & kLinkSilent);
  EXPECT_EQ(rig.link->bus_counters().tpdos_missed, 0u);
}

TEST(Canopen, HeartbeatTimeoutWithinItsConsumerTime) {
  Rig rig({drive(1), drive(2)});
  rig.up();
  rig.bus->drives[1].heartbeats = false;
  // The consumer time is 0.25 s = 250 SYNC periods from the bring-up's last SYNC (node 2 sends
  // none after it): cycle 250 is still within it, cycle 251 is not.
  for (int i = 0; i < 250; ++i) ASSERT_FALSE(rig.cycle() & kLinkDown) << i;
  EXPECT_TRUE(rig.cycle() & kLinkDown);
  const std::vector<BusEvent> events = rig.link->events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].node, 2);
  EXPECT_EQ(events[0].kind, BusEventKind::heartbeat_timeout);
}

TEST(Canopen, RefusalsNameTheNodeAndTheObject) {
  {
    Rig rig({drive(1)});  // node 2 is not on the bus
    EXPECT_EQ(refusal(rig),
              "node 2 ('q2'): no boot-up (0x702) within 0.05 s of NMT reset communication: is "
              "the drive on the bus?");
  }
  {
    FakeDrive d2 = drive(2);
    d2.od[key(0x1000, 0)] = 0x00020191;
    Rig rig({drive(1), d2});
    EXPECT_EQ(refusal(rig),
              "node 2 ('q2'): 0x1000 device type is 0x00020191, the file says a CiA 402 drive "
              "(0x....0192)");
  }
  {
    std::vector<DriveConfig> configs = {config(1, 0), config(2, 1)};
    configs[0].vendor_id = 0x9A;
    Rig rig({drive(1), drive(2)}, configs);
    EXPECT_EQ(refusal(rig),
              "node 1 ('q1'): 0x1018:01 vendor id is 0x000000FB, the file says "
              "0x0000009A");
  }
  {
    FakeDrive d1 = drive(1);
    d1.od[key(0x6502, 0)] = 0x00000085;  // pp, tq, csp: no cst
    Rig rig({d1, drive(2)});
    EXPECT_EQ(refusal(rig),
              "node 1 ('q1'): 0x6502 supported drive modes 0x00000085 lacks cst (10, bit 9)");
  }
  {
    FakeDrive d1 = drive(1);
    d1.abort_on = key(0x1600, 2);
    d1.abort_code = 0x06040041;
    Rig rig({d1, drive(2)});
    EXPECT_EQ(refusal(rig),
              "node 1: SDO download of 0x1600:02 aborted: 0x06040041 object cannot be mapped to "
              "the PDO");
  }
  {
    FakeDrive d2 = drive(2);
    d2.od[key(0x6076, 0)] = 250;
    Rig rig({drive(1), d2});
    EXPECT_EQ(refusal(rig),
              "node 2 ('q2'): 0x6076 motor rated torque is 250 mN m, the file says 300 mN m");
  }
}

// Time that moves only when the loop sleeps.
class FakeTime : public TimeSource {
 public:
  timespec now() noexcept override { return now_; }
  void sleep_until(const timespec& deadline) noexcept override {
    if (after(deadline, now_)) now_ = deadline;
  }

 private:
  timespec now_{1000, 0};
};

// tau = (1.5, -0.75) N m, and a fault on node 2 raised in cycle `fault_at`.
class Constant : public Controller {
 public:
  FakeBus* bus = nullptr;
  long fault_at = -1, k = 0;
  void reset(const Measurement&) override {}
  void compute(const Measurement&, Eigen::Ref<Eigen::VectorXd> tau) noexcept override {
    tau << 1.5, -0.75;
    if (k++ == fault_at) bus->drives[1].statusword = 0x0218;
  }
  void declare_channels(LogLayout&, const std::string&) const override {}
};

TEST(Canopen, TheRunnersLoopOnTheSyncClockDrivesTheBus) {
  auto owned = std::make_unique<FakeBus>();
  owned->drives = {drive(1), drive(2)};
  for (FakeDrive& d : owned->drives) {
    d.controlwords.reserve(4096);
    d.torques.reserve(4096);
  }
  FakeBus* bus = owned.get();
  BusConfig b;
  b.sync_period = 1e-3;
  b.sdo_timeout = 0.05;
  std::vector<std::unique_ptr<Link>> links;
  links.push_back(std::make_unique<CanopenLink>(
      std::move(owned), b, std::vector<DriveConfig>{config(1, 0), config(2, 1)}, Shape{2, 2, 0}));
  RunnerParams p;
  p.period = 1e-3;
  p.realtime.priority = 0;
  p.realtime.lock_memory = false;
  DeviceRunner runner(std::move(links), describe("lexos", 2, 2, 0, 1000000), {0, 1}, {}, p);
  Constant controller;
  controller.bus = bus;
  controller.fault_at = 30;
  FakeTime time;
  SyncClock clock(time, 1000000, b.tpdo_window);
  std::atomic<bool> stop{false};
  const RunnerResult result = runner.run(controller, 40, stop, clock);
  // The bring-up (in run()'s handshake) sent shutdown, switch on, enable operation, no torque.
  const std::size_t before = 3;
  EXPECT_EQ(bus->drives[1].controlwords[0], 0x0006);
  EXPECT_EQ(bus->drives[1].controlwords[2], 0x000F);
  EXPECT_EQ(bus->drives[0].torques[2], 0);
  EXPECT_EQ(result.cycles, 40u);
  EXPECT_EQ(result.sent, 40u);
  // 1.5 N m / (100 x 0.3 N m) per mille = 50; -0.75 N m: -25. The fault raised in cycle 30's
  // compute is in cycle 31's TPDO: from cycle 31 on, every drive gets quick stop and no torque.
  const std::vector<std::int16_t>& t0 = bus->drives[0].torques;
  const std::vector<std::uint16_t>& c1 = bus->drives[1].controlwords;
  ASSERT_EQ(t0.size() - before, 40u);
  for (std::size_t k = 0; k < 40; ++k) {
    EXPECT_EQ(t0[before + k], k < 31 ? 50 : 0) << k;
    EXPECT_EQ(bus->drives[1].torques[before + k], k < 31 ? -25 : 0) << k;
    EXPECT_EQ(c1[before + k], k < 31 ? 0x000F : 0x0002) << k;
  }
  EXPECT_TRUE(result.link_lost);
  EXPECT_DOUBLE_EQ(result.link_lost_time, 31e-3);  // the cycle's time on the SYNC clock
}

}  // namespace
}  // namespace exoctl::device::canopen
