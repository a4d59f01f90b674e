// Bindings of the device runtime (exoctl._core.device): the real-time runner, the device side of
// the protocol (the simulation served as a device) and the socket both use.
//
// A run or a wait releases the GIL and catches SIGINT and SIGTERM for its duration (the previous
// handlers come back after): a signal sets the stop flag the loop polls, and the call returns;
// stop_requested() then tells Python that it was a stop, not the end.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <csignal>

#include "exoctl/device/endpoint.hpp"
#include "exoctl/device/runner.hpp"
#include "exoctl/device/udp.hpp"
#include "exoctl/models/robot_model.hpp"
#include "expose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::bindings {

nb::list fault_records(const SafetyState& state);

namespace {

std::atomic<bool> stop_flag{false};

}  // namespace

const std::atomic<bool>& device_stop_flag() { return stop_flag; }

namespace {

void request_stop(int) { stop_flag.store(true); }

// SIGINT and SIGTERM set stop_flag while it lives.
class CatchStopSignals {
 public:
  CatchStopSignals() {
    stop_flag.store(false);
    struct sigaction action {};
    action.sa_handler = request_stop;
    sigemptyset(&action.sa_mask);
    ::sigaction(SIGINT, &action, &previous_int_);
    ::sigaction(SIGTERM, &action, &previous_term_);
  }
  ~CatchStopSignals() {
    ::sigaction(SIGINT, &previous_int_, nullptr);
    ::sigaction(SIGTERM, &previous_term_, nullptr);
  }

 private:
  struct sigaction previous_int_ {
  }, previous_term_{};
};

nb::dict endpoint_counters(const device::EndpointCounters& c) {
  nb::dict d;
  d["states_sent"] = c.states_sent;
  d["states_dropped"] = c.states_dropped;
  d["states_duplicated"] = c.states_duplicated;
  d["states_held_back"] = c.states_held_back;
  d["states_corrupted"] = c.states_corrupted;
  d["commands"] = c.commands;
  d["late_commands"] = c.late_commands;
  d["corrupt_commands"] = c.corrupt_commands;
  d["pacing_misses"] = c.pacing_misses;
  d["pacing_late_max_s"] = c.pacing_late_max;
  d["watchdog_cycles"] = c.watchdog_cycles;
  d["watchdog_since_s"] = c.watchdog_since < 0 ? nb::none() : nb::cast(c.watchdog_since);
  return d;
}

template <typename Loop>
std::vector<std::tuple<std::string, int, int, std::string, std::string>> channel_tuples(
    const Loop& loop, const Controller& c) {
  std::vector<std::tuple<std::string, int, int, std::string, std::string>> out;
  for (const auto& ch : loop.channels(c))
    out.emplace_back(ch.name, ch.offset, ch.width, ch.unit, ch.frame);
  return out;
}

}  // namespace

void expose_device(nb::module_& parent) {
  nb::module_ m = parent.def_submodule(
      "device", "The device runtime: real-time runner, protocol, device side.");
  using namespace exoctl::device;
  m.attr("PROTOCOL_VERSION") = kProtocolVersion;
  m.def(
      "stop_requested", [] { return stop_flag.load(); },
      "Whether the last run or wait ended on SIGINT/SIGTERM.");

  nb::class_<UdpSocket>(m, "UdpSocket")
      .def(nb::init<std::uint16_t, const std::string&>(), "port"_a = 0, "ip"_a = "127.0.0.1",
           "Binds ip:port (port 0: the system picks one).")
      .def_prop_ro("port", &UdpSocket::port);

  nb::class_<Description>(m, "Description")
      .def(nb::init<>())
      .def_prop_ro("robot", [](const Description& d) { return std::string(d.robot.data()); })
      .def_rw("joints", &Description::joints)
      .def_rw("actuators", &Description::actuators)
      .def_rw("sensors", &Description::sensors)
      .def_rw("period_ns", &Description::period_ns)
      .def_rw("flags", &Description::flags)
      .def_prop_rw(
          "settings",
          [](const Description& d) {
            return std::vector<std::uint32_t>(d.settings.begin(), d.settings.end());
          },
          [](Description& d, const std::vector<std::uint32_t>& hashes) {
            if (hashes.size() != d.settings.size()) {
              throw nb::value_error(("settings needs " + std::to_string(d.settings.size()) +
                                     " hashes, got " + std::to_string(hashes.size()))
                                        .c_str());
            }
            std::copy(hashes.begin(), hashes.end(), d.settings.begin());
          },
          "CRC-32 of the scenario's sections SETTINGS_SECTIONS, in order (0: not checked)");
  m.attr("LOCKSTEP") = static_cast<int>(kLockstep);
  {
    nb::dict bits;  // a cycle's link events (link/events in the log)
    bits["lost"] = static_cast<int>(kLinkLost);
    bits["late"] = static_cast<int>(kLinkLate);
    bits["duplicated"] = static_cast<int>(kLinkDuplicated);
    bits["reordered"] = static_cast<int>(kLinkReordered);
    bits["corrupt"] = static_cast<int>(kLinkCorrupt);
    bits["silent"] = static_cast<int>(kLinkSilent);
    bits["down"] = static_cast<int>(kLinkDown);
    m.attr("LINK_EVENTS") = bits;
  }
  {
    nb::list names;
    for (const char* name : kSettingsSectionNames) names.append(name);
    m.attr("SETTINGS_SECTIONS") = nb::tuple(names);
  }
  m.def("describe", &describe, "robot"_a, "joints"_a, "actuators"_a, "sensors"_a, "period_ns"_a);

  bind_params<LinkFaults>(m, "LinkFaults");
  bind_params<EndpointParams>(m, "EndpointParams");
  nb::class_<DeviceEndpoint, Controller>(m, "DeviceEndpoint")
      .def(
          "__init__",
          [](DeviceEndpoint* self, UdpSocket& socket, EndpointParams params) {
            new (self) DeviceEndpoint(socket, std::move(params));
            self->watch(stop_flag);
          },
          "socket"_a, "params"_a, nb::keep_alive<1, 2>())
      .def(
          "accept",
          [](DeviceEndpoint& e) {
            nb::gil_scoped_release release;
            CatchStopSignals signals;
            return e.accept(stop_flag);
          },
          "Waits for a controller's hello (welcome or refuse); False when stopped by a signal.")
      .def_prop_ro("peer", &DeviceEndpoint::peer)
      .def("stop", &DeviceEndpoint::stop)
      .def("counters", [](const DeviceEndpoint& e) { return endpoint_counters(e.counters()); });
  // A simulation run serving the endpoint: stops pacing on SIGINT/SIGTERM (see the header).
  m.def(
      "catching_stop_signals",
      [](nb::callable run) {
        CatchStopSignals signals;
        return run();
      },
      "run"_a, "Calls run() with SIGINT/SIGTERM setting the stop flag instead of raising.");

  bind_params<RealTimeParams>(m, "RealTimeParams");
  m.def(
      "enter_realtime", [](const RealTimeParams& p) { return enter_realtime(p).warning; },
      "params"_a,
      "Memory locked, the calling thread pinned and SCHED_FIFO, as `params` asks; returns what was "
      "refused, as one line (empty: all granted).");
  nb::class_<IdlePoller>(
      m, "IdlePoller",
      "Keeps one CPU out of idle until stop(): a SCHED_IDLE thread spinning on it.")
      .def(nb::init<int>(), "cpu"_a)
      .def_prop_ro("warning", &IdlePoller::warning, "what was refused, one line; empty: it polls")
      .def("stop", &IdlePoller::stop, nb::call_guard<nb::gil_scoped_release>());
  bind_params<RunnerParams>(m, "RunnerParams")
      .def("link_tolerance_cycles", [](const RunnerParams& p) { return link_tolerance_cycles(p); });
  nb::class_<RunnerResult>(m, "RunnerResult")
      .def_ro("cycles", &RunnerResult::cycles)
      .def_ro("stopped", &RunnerResult::stopped)
      .def_ro("link_lost", &RunnerResult::link_lost)
      .def_ro("link_lost_time", &RunnerResult::link_lost_time)
      .def_ro("ring_overflows", &RunnerResult::ring_overflows)
      .def_ro("sent", &RunnerResult::sent)
      .def_prop_ro("realtime", [](const RunnerResult& r) { return r.realtime.realtime; })
      .def_prop_ro("pinned", [](const RunnerResult& r) { return r.realtime.pinned; })
      .def_prop_ro("memory_locked", [](const RunnerResult& r) { return r.realtime.memory_locked; })
      .def_prop_ro("warning", [](const RunnerResult& r) { return r.realtime.warning; });
  nb::class_<DeviceRunner>(m, "DeviceRunner")
      .def(
          "__init__",
          [](DeviceRunner* self, const std::string& ip, std::uint16_t port, Description expected,
             std::vector<int> actuated, std::vector<std::string> sensor_names,
             RunnerParams params) {
            nb::gil_scoped_release release;
            UdpLinkParams link;
            link.ip = ip;
            link.port = port;
            link.tolerance_cycles = link_tolerance_cycles(params);
            link.give_up = params.handshake_timeout;
            std::vector<std::unique_ptr<Link>> links;
            links.push_back(std::make_unique<UdpLink>(
                link, Shape{expected.joints, expected.actuators, expected.sensors}));
            new (self) DeviceRunner(std::move(links), expected, std::move(actuated),
                                    std::move(sensor_names), std::move(params));
          },
          "ip"_a, "port"_a, "expected"_a, "actuated"_a, "sensor_names"_a, "params"_a,
          "Connects and runs the handshake; RuntimeError (one line) on a refusal, a mismatch or "
          "silence.")
      .def(
          "set_supervisor",
          [](DeviceRunner& r, const SafetySupervisor& supervisor, const std::string& mjcf_path,
             std::vector<std::string> sensor_frames) {
            r.set_supervisor(supervisor, models::load_robot_model(mjcf_path),
                             std::move(sensor_frames));
          },
          "supervisor"_a, "mjcf_path"_a, "sensor_frames"_a)
      .def(
          "run",
          [](DeviceRunner& r, Controller& controller, std::size_t cycles) {
            nb::gil_scoped_release release;
            CatchStopSignals signals;
            return r.run(controller, cycles, stop_flag);
          },
          "controller"_a, "cycles"_a)
      .def("log", [](const DeviceRunner& r) { return Eigen::MatrixXd(r.log()); })
      .def("channels", &channel_tuples<DeviceRunner>, "controller"_a)
      .def("link", [](const DeviceRunner& r) { return fields_as_dict(r.link()); })
      .def("safety_faults", [](const DeviceRunner& r) {
        const SafetyState* state = r.safety_state();
        return state ? fault_records(*state) : nb::list();
      });
}

}  // namespace exoctl::bindings
