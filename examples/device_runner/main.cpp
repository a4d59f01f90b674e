// A lab's own program on its target PC, without Python: its own controller (here a joint-space
// PD hold of the posture the device reports first) in exoctl's real-time runner, against a device
// speaking the protocol (docs/device-protocol.md), e.g. `exoctl device sim lexos-force-position`.
//
//   device_runner IP PORT ROBOT JOINTS ACTUATORS SENSORS PERIOD_S SECONDS [PRIORITY [CPU]]
//   device_runner 127.0.0.1 5000 l-exos 5 4 1 0.0003 2
//
// The actuators drive the first ACTUATORS joints. Prints what the runner measured.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <exoctl/device/runner.hpp>
#include <exoctl/device/udp.hpp>
#include <memory>
#include <string>
#include <vector>

namespace {

class PdHold : public exoctl::Controller {
 public:
  void reset(const exoctl::Measurement& m) override { q_hold_ = m.q; }
  void compute(const exoctl::Measurement& m, Eigen::Ref<Eigen::VectorXd> tau) noexcept override {
    for (Eigen::Index a = 0; a < tau.size(); ++a)
      tau[a] = 20.0 * (q_hold_[a] - m.q[a]) - 1.0 * m.dq[a];
  }
  void declare_channels(exoctl::LogLayout&, const std::string&) const override {}

 private:
  Eigen::VectorXd q_hold_;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 9) {
    std::fprintf(
        stderr,
        "usage: %s IP PORT ROBOT JOINTS ACTUATORS SENSORS PERIOD_S SECONDS [PRIORITY [CPU]]\n",
        argv[0]);
    return 2;
  }
  try {
    using namespace exoctl::device;
    const int joints = std::stoi(argv[4]), actuators = std::stoi(argv[5]),
              sensors = std::stoi(argv[6]);
    RunnerParams params;
    params.period = std::stod(argv[7]);
    if (argc > 9) params.realtime.priority = std::stoi(argv[9]);
    if (argc > 10) params.realtime.cpu = std::stoi(argv[10]);
    std::vector<int> actuated(static_cast<std::size_t>(actuators));
    for (int a = 0; a < actuators; ++a) actuated[static_cast<std::size_t>(a)] = a;
    std::vector<std::string> sensor_names;
    for (int s = 0; s < sensors; ++s) sensor_names.push_back("sensor" + std::to_string(s));
    const Description expected = describe(argv[3], joints, actuators, sensors,
                                          static_cast<std::uint32_t>(params.period * 1e9 + 0.5));
    UdpLinkParams link;
    link.ip = argv[1];
    link.port = static_cast<std::uint16_t>(std::stoi(argv[2]));
    link.tolerance_cycles = link_tolerance_cycles(params);
    std::vector<std::unique_ptr<Link>> links;
    links.push_back(std::make_unique<UdpLink>(link, Shape{joints, actuators, sensors}));
    DeviceRunner runner(std::move(links), expected, actuated, sensor_names, params);
    PdHold controller;
    std::atomic<bool> stop{false};
    const auto cycles = static_cast<std::size_t>(std::stod(argv[8]) / params.period + 0.5);
    const RunnerResult result = runner.run(controller, cycles, stop);
    if (!result.realtime.warning.empty())
      std::fprintf(stderr, "warning: %s\n", result.realtime.warning.c_str());
    int latency = -1, misses = -1;
    for (const auto& channel : runner.channels(controller)) {
      if (channel.name == "loop/wakeup_latency_us") latency = channel.offset;
      if (channel.name == "loop/deadline_miss") misses = channel.offset;
    }
    const auto& log = runner.log();
    std::printf(
        "cycles %zu, deadline misses %.0f, wake-up latency max %.1f us, states received %llu, lost "
        "%llu, "
        "late %llu, link lost %s, real-time %s\n",
        result.cycles, log.col(misses).sum(), log.col(latency).maxCoeff(),
        static_cast<unsigned long long>(runner.link().received),
        static_cast<unsigned long long>(runner.link().lost),
        static_cast<unsigned long long>(runner.link().late), result.link_lost ? "yes" : "no",
        result.realtime.realtime ? "yes" : "no");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "device_runner: %s\n", e.what());
    return 2;
  }
}
