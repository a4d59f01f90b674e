// Writes fuzz_protocol's seed corpus: the packets of a session with each shipped robot, encoded
// by the protocol's own encoder (hello, welcome, the refusal a wrong robot gets, a state of the
// arm at rest in a posture, a torque command and a hold), in the input layout of
// protocol_input.hpp. Built by `make sanitize`; run from the repository:
//   build/sanitize/protocol_seeds benchmarks/fuzz/corpus/protocol
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "exoctl/device/protocol.hpp"
#include "protocol_input.hpp"

namespace {

using namespace exoctl::device;

struct Robot {
  const char* name;
  Shape shape;
  std::uint32_t period_ns;
};

// Joints (model nv), actuators and force sensors of the shipped MJCF models
// (src/exoctl/models/data), and their scenarios' control periods.
constexpr Robot kRobots[] = {{"l-exos", {5, 4, 1}, kExpectedPeriodNs},
                             {"exo-ul7", {7, 7, 3}, 1000000}};

void write(const std::string& folder, const std::string& name, const Shape& shape,
           const std::vector<std::uint8_t>& packet, std::size_t size) {
  std::ofstream out(folder + "/" + name, std::ios::binary);
  const char prefix[kProtocolInputPrefix] = {static_cast<char>(shape.joints),
                                             static_cast<char>(shape.actuators),
                                             static_cast<char>(shape.sensors), 0};
  out.write(prefix, sizeof prefix);
  out.write(reinterpret_cast<const char*>(packet.data()), static_cast<std::streamsize>(size));
  if (!out) {
    std::fprintf(stderr, "protocol_seeds: cannot write %s/%s\n", folder.c_str(), name.c_str());
    std::exit(2);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: protocol_seeds FOLDER\n");
    return 2;
  }
  const std::string folder = argv[1];
  std::vector<std::uint8_t> packet(4096);
  for (const Robot& robot : kRobots) {
    const Shape& shape = robot.shape;
    const std::string stem = robot.name;
    const Description description =
        describe(robot.name, shape.joints, shape.actuators, shape.sensors, robot.period_ns);
    write(folder, stem + "-hello", shape, packet,
          encode_description(PacketType::hello, 0, description, packet.data()));
    write(folder, stem + "-welcome", shape, packet,
          encode_description(PacketType::welcome, 0, description, packet.data()));
    const Description other = describe(stem == "l-exos" ? "exo-ul7" : "l-exos", shape.joints,
                                       shape.actuators, shape.sensors, robot.period_ns);
    write(folder, stem + "-refuse", shape, packet,
          encode_refuse(0, mismatch(description, other).c_str(), packet.data()));

    StatePacket state = make_state(shape);
    state.sequence = 1000;
    state.time = 1000 * robot.period_ns * 1e-9;
    state.command_sequence = 999;
    for (Eigen::Index j = 0; j < shape.joints; ++j)
      state.q[j] = 0.1 * static_cast<double>(j + 1);  // rad
    state.dq.setConstant(1e-3);                       // rad/s: at rest, encoder noise
    for (Eigen::Index i = 0; i < shape.sensors; ++i)
      state.wrench.col(i) << 0.5, -1.2, 9.8, 0.02, -0.01, 0.0;
    state.tau_applied.setConstant(1.5);  // N m, holding the arm against gravity
    write(folder, stem + "-state", shape, packet, encode_state(state, shape, packet.data()));
    state.status = kStatusWatchdogHold | kStatusDriveFault;
    write(folder, stem + "-state-faulted", shape, packet,
          encode_state(state, shape, packet.data()));

    CommandPacket command = make_command(shape);
    command.sequence = 1001;
    command.state_sequence = 1000;
    command.tau.setConstant(1.5);
    write(folder, stem + "-command", shape, packet, encode_command(command, shape, packet.data()));
    command.mode = CommandMode::hold;
    command.tau.setZero();
    write(folder, stem + "-command-hold", shape, packet,
          encode_command(command, shape, packet.data()));
  }
  return 0;
}
