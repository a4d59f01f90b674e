// The ATI Net F/T RDT client (netft.hpp) against exoctl's box on the loopback: the bytes of the
// request and the record as ATI's manual lays them out (REFERENCE.md: big-endian, 8 and 36
// bytes), the units and the frame's pose, tare, and each fault detected in the cycle it is read
// in; the cycle allocates nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <thread>

#include "exoctl/device/netft.hpp"
#include "no_malloc.hpp"

using namespace exoctl;
using namespace exoctl::device;
using namespace exoctl::device::netft;

TEST(NetFt, RequestAndRecordAreBigEndianAsTheManualSays) {
  std::uint8_t request[kRequestBytes];
  encode_request(kStartStreaming, 0, request);
  const std::uint8_t expected_request[] = {0x12, 0x34, 0x00, 0x02, 0, 0, 0, 0};
  EXPECT_TRUE(std::equal(request, request + 8, expected_request));
  Record r;
  r.rdt_sequence = 0x01020304;
  r.ft_sequence = 5;
  r.status = 0x80000000u;
  r.counts = {-1, 2, 3, 4, 5, 0x7FFFFFFF};
  std::uint8_t out[kRecordBytes];
  encode_record(r, out);
  EXPECT_EQ(out[0], 0x01);
  EXPECT_EQ(out[3], 0x04);
  EXPECT_EQ(out[7], 0x05);
  EXPECT_EQ(out[8], 0x80);
  for (int i = 12; i < 16; ++i) EXPECT_EQ(out[i], 0xFF);  // -1
  EXPECT_EQ(out[19], 0x02);
  EXPECT_EQ(out[32], 0x7F);
  Record back;
  ASSERT_TRUE(decode_record(out, sizeof out, back));
  EXPECT_EQ(back.counts, r.counts);
  EXPECT_FALSE(decode_record(out, sizeof out - 1, back));
}

namespace {

Measurement one_sensor() { return Measurement(1, 1, 1); }

CycleTimes lockstep_cycle() {
  CycleTimes c;
  c.bounded = false;
  return c;
}

}  // namespace

TEST(NetFt, TheLinkReadsTheBoxTaresAndSeesEachFaultInItsCycle) {
  SensorConfig config;
  config.name = "cuff";
  config.counts_per_force = 1000;
  config.counts_per_torque = 2000;
  config.tare = true;
  NetFtBox box(config, 0, "127.0.0.1");
  config.port = box.port();
  const Shape shape{1, 1, 1};
  NetFtLink link(config, shape);
  // The box answers the start request with a record (what the device sim does on poll()).
  const Eigen::Vector3d bias(0.5, -0.25, 1.0), zero = Eigen::Vector3d::Zero();
  Description expected;
  std::thread answer([&] {
    for (int i = 0; i < 200 && !box.streaming(); ++i) {
      if (box.poll()) box.send(bias, zero, 0, false, false);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  link.handshake(expected, 2.0);
  answer.join();
  Measurement m = one_sensor();
  // A wrench of whole counts: after the tare, exactly the difference.
  box.send(bias + Eigen::Vector3d(1.0, 2.0, -3.0), Eigen::Vector3d(0.5, 0, 0), 0, false, false);
  EXPECT_EQ(link.read_cycle(lockstep_cycle(), m) & kLinkSilent, 0u);
  EXPECT_DOUBLE_EQ(m.force(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(m.force(2, 0), -3.0);
  EXPECT_DOUBLE_EQ(m.torque(0, 0), 0.5);
  // A status error: NaN that cycle. A silent cycle: recorded. A skipped record: a gap.
  box.send(bias, zero, 0x80000000u, false, false);
  link.read_cycle(lockstep_cycle(), m);
  EXPECT_TRUE(std::isnan(m.force(0, 0)));
  link.read_cycle(lockstep_cycle(), m);
  box.send(bias, zero, 0, false, true);  // muted: the F/T sample counts, no record
  box.send(bias, zero, 0, false, false);
  link.read_cycle(lockstep_cycle(), m);
  const auto events = link.events();
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, SensorEventKind::status_error);
  EXPECT_EQ(events[0].cycle, 1u);
  EXPECT_EQ(events[1].kind, SensorEventKind::silent);
  EXPECT_EQ(events[1].cycle, 2u);
  EXPECT_EQ(link.counters().lost, 0u);  // rdt_sequence counts records sent: none skipped
  // Each cycle takes the newest record, allocation-free.
  exoctl::testing::NoMallocScope scope;
  for (int k = 0; k < 100; ++k) {
    box.send(bias, zero, 0, false, false);
    box.send(bias + Eigen::Vector3d(0.001 * k, 0, 0), zero, 0, false, false);
    link.read_cycle(lockstep_cycle(), m);
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_NEAR(m.force(0, 0), 0.099, 1e-12);
}
