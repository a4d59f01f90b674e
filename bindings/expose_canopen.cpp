// Bindings of the CiA 402 master (exoctl._core.device.canopen, cpp/device canopen.hpp): the
// hardware file's structs, and a CanopenLink driven from Python for start-up tools and the tests
// against the python `canopen` library (tests/test_canopen.py). Every call that waits on the bus
// releases the GIL: the other side may be Python threads (python-can's notifier).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/unique_ptr.h>
#include <nanobind/stl/vector.h>

#include "exoctl/device/canopen.hpp"
#include "exoctl/device/canopen_drive.hpp"
#include "exoctl/device/hardware_endpoint.hpp"
#include "exoctl/device/netft.hpp"
#include "exoctl/device/runner.hpp"
#include "expose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::bindings {

void expose_hardware(nb::module_& device, nb::module_& m);
const std::atomic<bool>& device_stop_flag();  // expose_device.cpp: SIGINT/SIGTERM

namespace {

using namespace exoctl::device;
using namespace exoctl::device::canopen;

// A CanopenLink with its bus, and a Measurement and command of its robot's shape.
struct PyCanopenLink {
  PyCanopenLink(std::unique_ptr<CanBus> bus, const BusConfig& config,
                std::vector<DriveConfig> drives, Eigen::Index joints, Eigen::Index actuators)
      : period(config.sync_period),
        shape{joints, actuators, 0},
        measurement(joints, 0, actuators),
        command(make_command(shape)) {
    udp = dynamic_cast<UdpCanBus*>(bus.get());
    link = std::make_unique<CanopenLink>(std::move(bus), config, std::move(drives), shape);
  }
  double period;
  Shape shape;
  Measurement measurement;
  CommandPacket command;
  UdpCanBus* udp = nullptr;
  std::unique_ptr<CanopenLink> link;
  std::uint64_t k = 0;
};

// A Net F/T link and a Measurement with its sensor's column (exoctl device check).
struct PyNetFtLink {
  PyNetFtLink(const netft::SensorConfig& config, Eigen::Index sensors)
      : shape{0, 0, sensors},
        measurement(0, sensors, 0),
        link(std::make_unique<netft::NetFtLink>(config, shape)) {}
  Shape shape;
  Measurement measurement;
  std::unique_ptr<netft::NetFtLink> link;
};

std::unique_ptr<CanBus> make_bus(const std::string& interface, const std::string& gateway_ip,
                                 std::uint16_t gateway_port, std::uint16_t local_port,
                                 const std::string& channel) {
  if (interface == "udp") return std::make_unique<UdpCanBus>(gateway_ip, gateway_port, local_port);
  if (interface == "socketcan") return std::make_unique<SocketCanBus>(channel);
  throw std::invalid_argument("bus interface '" + interface + "': expected udp or socketcan");
}

HardwareFault::Kind fault_kind(const std::string& name) {
  for (int k = 0; k <= static_cast<int>(HardwareFault::Kind::netft_saturation); ++k) {
    const auto kind = static_cast<HardwareFault::Kind>(k);
    if (name == hardware_fault_name(kind)) return kind;
  }
  throw nb::value_error(("no hardware fault kind '" + name + "'").c_str());
}

// The events; `run_cycles`: each cycle as the runner's (0: the first after the bring-up), else the
// bus's SYNC count.
nb::list bus_events(const CanopenLink& link, bool run_cycles) {
  nb::list out;
  for (const BusEvent& e : link.events()) {
    nb::dict d;
    d["cycle"] = run_cycles ? link.run_cycle(e.cycle) : static_cast<std::int64_t>(e.cycle);
    d["node"] = e.node;
    d["kind"] = bus_event_name(e.kind);
    d["code"] = e.code;
    out.append(d);
  }
  return out;
}

}  // namespace

void expose_canopen(nb::module_& parent) {
  nb::module_ device = nb::borrow<nb::module_>(parent.attr("device"));
  nb::module_ m = device.def_submodule("canopen", "The CiA 402 master over CANopen.");
  bind_params<BusConfig>(m, "BusConfig");
  bind_params<DriveConfig>(m, "DriveConfig");
  m.def("sdo_abort_name", &sdo_abort_name, "code"_a);
  m.def("device_type_refusal", &device_type_refusal, "drive"_a, "device_type"_a,
        "Why 0x1000 is not the drive's the file says (the master's refusal), '' when it is.");
  m.def("identity_refusal", &identity_refusal, "drive"_a, "vendor_id"_a, "product_code"_a,
        "Why 0x1018:01/:02 are not the file's (each checked when the file gives it), or ''.");
  m.def("rated_torque_refusal", &rated_torque_refusal, "drive"_a, "rated_torque_mnm"_a,
        "Why 0x6076 (mN m) is not the file's rated torque, or ''.");
  m.def("modes_refusal", &modes_refusal, "drive"_a, "supported_modes"_a,
        "Why 0x6502 lacks the drive's mode, or ''.");
  m.def(
      "power_state", [](std::uint16_t sw) { return power_state_name(decode_statusword(sw)); },
      "statusword"_a, "The CiA 402 state of a statusword.");
  m.def(
      "encode_can_datagram",
      [](std::uint32_t id, nb::bytes data) {
        CanFrame f;
        f.id = id;
        f.len = static_cast<std::uint8_t>(std::min<std::size_t>(data.size(), 8));
        std::memcpy(f.data, data.c_str(), f.len);
        std::uint8_t out[kCanDatagramBytes];
        encode_can_datagram(f, out);
        return nb::bytes(reinterpret_cast<const char*>(out), sizeof out);
      },
      "id"_a, "data"_a, "One CAN frame as the UDP framing's datagram (can.hpp).");

  nb::class_<PyCanopenLink>(m, "CanopenLink")
      .def(
          "__init__",
          [](PyCanopenLink* self, const std::string& interface, const std::string& gateway_ip,
             std::uint16_t gateway_port, std::uint16_t local_port, const std::string& channel,
             const BusConfig& config, std::vector<DriveConfig> drives, Eigen::Index joints,
             Eigen::Index actuators) {
            new (self)
                PyCanopenLink(make_bus(interface, gateway_ip, gateway_port, local_port, channel),
                              config, std::move(drives), joints, actuators);
          },
          "interface"_a, "gateway_ip"_a = "127.0.0.1", "gateway_port"_a = 0, "local_port"_a = 0,
          "channel"_a = "can0", nb::kw_only(), "config"_a, "drives"_a, "joints"_a, "actuators"_a)
      .def_prop_ro("port", [](const PyCanopenLink& l) -> int { return l.udp ? l.udp->port() : -1; })
      .def(
          "handshake",
          [](PyCanopenLink& l, const std::string& robot, std::uint32_t period_ns) {
            const Description expected =
                describe(robot, l.shape.joints, l.shape.actuators, 0, period_ns);
            nb::gil_scoped_release release;
            l.link->handshake(expected, 0);
          },
          "robot"_a, "period_ns"_a,
          "The bring-up; RuntimeError (one line naming the node and the object) on a refusal.")
      .def(
          "bring_up_disabled",
          [](PyCanopenLink& l) {
            nb::gil_scoped_release release;
            l.link->bring_up_disabled();
          },
          "The bring-up with the drives left disabled (exoctl device check); RuntimeError as "
          "handshake.")
      .def(
          "cycles",
          [](PyCanopenLink& l, const Eigen::MatrixXd& tau, bool hold, bool paced,
             std::vector<PyNetFtLink*> sensors) {
            // One cycle per row of tau (SYNC, the TPDOs, then each sensor link's newest record,
            // the RPDOs with that row): in lockstep (every TPDO awaited), or paced on the wall
            // clock by a SyncClock (a benchmark's).
            if (tau.cols() != l.shape.actuators)
              throw nb::value_error("tau needs one column per actuator");
            const Eigen::Index n = tau.rows();
            const auto m = static_cast<Eigen::Index>(sensors.size());
            Eigen::MatrixXd q(n, l.shape.joints), dq(n, l.shape.joints),
                applied(n, l.shape.actuators), events(n, 1), timing(n, 3), sensor_events(n, m),
                sensor_status(n, m), sensor_peak(n, m);
            {
              nb::gil_scoped_release release;
              MonotonicTime time;
              SyncClock clock(time, std::llround(l.period * 1e9), l.link->state_window());
              clock.start(time.now());
              for (Eigen::Index i = 0; i < n; ++i) {
                CycleTimes c;
                if (paced) {
                  c = clock.begin(static_cast<std::size_t>(i));
                } else {
                  c.k = l.k;
                  c.bounded = false;
                  c.woke = time.now();
                }
                ++l.k;
                events(i, 0) = l.link->read_cycle(c, l.measurement);
                for (Eigen::Index j = 0; j < m; ++j) {
                  PyNetFtLink& s = *sensors[static_cast<std::size_t>(j)];
                  CycleTimes now;  // what came with the SYNC's answer, without waiting
                  now.bounded = false;
                  sensor_events(i, j) = s.link->read_cycle(now, s.measurement);
                  const netft::Record& r = s.link->record();
                  sensor_status(i, j) = r.status;
                  double peak = 0;
                  for (const std::int32_t count : r.counts)
                    peak = std::max(peak, std::abs(static_cast<double>(count)));
                  sensor_peak(i, j) = peak;
                }
                const timespec in = time.now();
                q.row(i) = l.measurement.q.transpose();
                dq.row(i) = l.measurement.dq.transpose();
                applied.row(i) = l.measurement.tau_applied.transpose();
                l.command.tau = tau.row(i).transpose();
                l.command.mode = hold ? CommandMode::hold : CommandMode::torque;
                l.link->send(l.command);
                const timespec sent = time.now();
                timing(i, 0) = static_cast<double>(ns_between(c.scheduled, c.woke)) * 1e-3;
                timing(i, 1) = static_cast<double>(ns_between(c.woke, in)) * 1e-3;
                timing(i, 2) = static_cast<double>(ns_between(in, sent)) * 1e-3;
              }
            }
            nb::dict d;
            d["q"] = q;
            d["dq"] = dq;
            d["tau_applied"] = applied;
            d["events"] = events;
            d["timing_us"] = timing;  // wake-up latency, SYNC to every TPDO in, RPDOs encoded+sent
            d["sensor_events"] = sensor_events;     // LinkEvent bits, per sensor
            d["sensor_status"] = sensor_status;     // the newest record's status word
            d["sensor_peak_counts"] = sensor_peak;  // its largest |count|
            return d;
          },
          "tau"_a, "hold"_a = false, "paced"_a = false, "sensors"_a = std::vector<PyNetFtLink*>{})
      .def(
          "set_position_target",
          [](PyCanopenLink& l, std::size_t drive, double q) {
            l.link->set_position_target(drive, q);
          },
          "drive"_a, "q"_a)
      .def(
          "sdo_upload",
          [](PyCanopenLink& l, int node, std::uint16_t index, std::uint8_t sub) {
            std::vector<std::uint8_t> data;
            {
              nb::gil_scoped_release release;
              data = l.link->sdo().upload(node, index, sub);
            }
            return nb::bytes(reinterpret_cast<const char*>(data.data()), data.size());
          },
          "node"_a, "index"_a, "sub"_a)
      .def(
          "sdo_download",
          [](PyCanopenLink& l, int node, std::uint16_t index, std::uint8_t sub, nb::bytes data) {
            std::vector<std::uint8_t> bytes(data.c_str(), data.c_str() + data.size());
            nb::gil_scoped_release release;
            l.link->sdo().download(node, index, sub, bytes.data(), bytes.size());
          },
          "node"_a, "index"_a, "sub"_a, "data"_a)
      .def("link_down", [](const PyCanopenLink& l) { return l.link->link_down(); })
      .def("events", [](const PyCanopenLink& l) { return bus_events(*l.link, false); })
      .def("bus_counters",
           [](const PyCanopenLink& l) { return fields_as_dict(l.link->bus_counters()); });

  nb::class_<DriveServer>(m, "DriveServer")
      .def(
          "__init__",
          [](DriveServer* self, std::uint16_t gateway_port, std::vector<DriveConfig> drives,
             double period, double inertia, double damping) {
            std::vector<ServedDrive> served;
            for (const DriveConfig& c : drives) {
              ServedDrive s;
              s.config = c;
              s.inertia = inertia;
              s.damping = damping;
              served.push_back(s);
            }
            new (self) DriveServer(std::make_unique<UdpCanBus>("127.0.0.1", gateway_port, 0),
                                   std::move(served), period);
          },
          "gateway_port"_a, "drives"_a, "period"_a, "inertia"_a = 0.05, "damping"_a = 0.5,
          "CiA 402 drives (canopen_drive.hpp) on a CAN-over-UDP bus on 127.0.0.1 (port 0).")
      .def_prop_ro("port",
                   [](DriveServer& s) -> int { return static_cast<UdpCanBus&>(s.bus()).port(); })
      .def(
          "connect",
          [](DriveServer& s, std::uint16_t port) {
            static_cast<UdpCanBus&>(s.bus()).connect("127.0.0.1", port);
          },
          "port"_a)
      .def(
          "serve",
          [](DriveServer& s, std::uint64_t syncs) {
            nb::gil_scoped_release release;
            s.serve(syncs);
          },
          "syncs"_a = 0, "Answers every frame until stop() (or `syncs` SYNCs); releases the GIL.")
      .def("stop", &DriveServer::stop)
      .def(
          "fault",
          [](DriveServer& s, std::size_t i) {
            if (i >= s.size()) throw nb::index_error("no such drive");
            s.fault(i);
          },
          "drive"_a)
      .def(
          "mute_heartbeat",
          [](DriveServer& s, std::size_t i) {
            if (i >= s.size()) throw nb::index_error("no such drive");
            s.mute_heartbeat(i);
          },
          "drive"_a)
      .def_prop_ro("syncs", &DriveServer::syncs)
      .def("position", &DriveServer::position, "drive"_a)
      .def("velocity", &DriveServer::velocity, "drive"_a)
      .def("statusword", &DriveServer::statusword, "drive"_a)
      .def("mode", &DriveServer::mode, "drive"_a);
  m.def("connect_link", [](PyCanopenLink& l, std::uint16_t port) {
    if (l.udp) l.udp->connect("127.0.0.1", port);
  });

  expose_hardware(device, m);
}

void expose_hardware(nb::module_& device, nb::module_& m) {
  // The device sim on a hardware file, and the runner over its drives and sensors.
  namespace netft = exoctl::device::netft;
  bind_params<netft::SensorConfig>(m, "SensorConfig");
  {
    nb::list names;
    for (int k = 0; k <= static_cast<int>(HardwareFault::Kind::netft_saturation); ++k)
      names.append(hardware_fault_name(static_cast<HardwareFault::Kind>(k)));
    m.attr("HARDWARE_FAULT_KINDS") = nb::tuple(names);
  }
  nb::class_<UdpCanBus>(m, "CanGateway")
      .def(
          "__init__",
          [](UdpCanBus* self, const std::string& ip, std::uint16_t port) {
            new (self) UdpCanBus(ip, 0, port);
          },
          "ip"_a, "port"_a, "The device sim's end of a CAN-over-UDP bus, bound at ip:port.")
      .def_prop_ro("port", &UdpCanBus::port);
  nb::class_<netft::NetFtBox>(m, "NetFtBox")
      .def(nb::init<const netft::SensorConfig&, std::uint16_t, const std::string&>(), "config"_a,
           "port"_a, "ip"_a)
      .def_prop_ro("port", &netft::NetFtBox::port)
      .def("poll", &netft::NetFtBox::poll)
      .def(
          "send",
          [](netft::NetFtBox& b, const Eigen::Vector3d& f, const Eigen::Vector3d& t,
             std::uint32_t status, bool saturate) { b.send(f, t, status, saturate, false); },
          "force"_a, "torque"_a, "status"_a = 0, "saturate"_a = false);
  nb::class_<PyNetFtLink>(m, "NetFtLink")
      .def(nb::init<const netft::SensorConfig&, Eigen::Index>(), "config"_a, "sensors"_a,
           "An ATI Net F/T RDT client (netft.hpp) for sensor config.sensor of `sensors`.")
      .def(
          "handshake",
          [](PyNetFtLink& s, double timeout_s) {
            nb::gil_scoped_release release;
            s.link->handshake(Description{}, timeout_s);
          },
          "timeout_s"_a,
          "Starts the stream; RuntimeError (one line naming the sensor) without a record.")
      .def("stop", [](PyNetFtLink& s) { s.link->stop(); })
      .def("counters", [](const PyNetFtLink& s) { return fields_as_dict(s.link->counters()); });
  nb::class_<HardwareEndpoint, Controller>(m, "HardwareEndpoint")
      .def(
          "__init__",
          [](HardwareEndpoint* self, UdpCanBus& bus, std::vector<netft::NetFtBox*> boxes,
             double period, std::vector<DriveConfig> drives,
             std::vector<netft::SensorConfig> sensors, Eigen::VectorXd hold_damping,
             std::vector<std::tuple<std::string, double, int, double>> faults, double loss,
             std::uint64_t seed, double give_up, double drop_at, double drop_duration) {
            HardwareEndpointParams p;
            p.period = period;
            for (const DriveConfig& c : drives) {
              ServedDrive s;
              s.config = c;
              p.drives.push_back(s);
            }
            p.sensors = std::move(sensors);
            p.hold_damping = std::move(hold_damping);
            for (const auto& [kind, time, index, duration] : faults)
              p.faults.push_back({fault_kind(kind), time, index, duration});
            p.loss = loss;
            p.seed = seed;
            p.give_up = give_up;
            p.drop_at = drop_at;
            p.drop_duration = drop_duration;
            new (self) HardwareEndpoint(bus, std::move(boxes), std::move(p));
            self->watch(device_stop_flag());
          },
          "bus"_a, "boxes"_a, "period"_a, "drives"_a, "sensors"_a, "hold_damping"_a, "faults"_a,
          "loss"_a = 0.0, "seed"_a = 0, "give_up"_a = kLockstepGiveUp, "drop_at"_a = -1.0,
          "drop_duration"_a = 0.0, nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>())
      .def("counters", [](const HardwareEndpoint& e) { return fields_as_dict(e.counters()); })
      .def(
          "dropped_tpdos",
          [](const HardwareEndpoint& e) {
            nb::list out;
            for (const DroppedTpdo& d : e.dropped_tpdos())
              out.append(nb::make_tuple(d.period, d.cob_id));
            return out;
          },
          "The TPDOs dropped, (period, COB-ID) in order.");

  m.def(
      "hardware_runner",
      [](const std::string& gateway_ip, std::uint16_t gateway_port, std::uint16_t local_port,
         const BusConfig& config, std::vector<DriveConfig> drives,
         std::vector<netft::SensorConfig> sensors, Description expected, std::vector<int> actuated,
         std::vector<std::string> sensor_names, RunnerParams params) {
        const Shape shape{expected.joints, expected.actuators, expected.sensors};
        std::vector<std::unique_ptr<Link>> links;
        links.push_back(std::make_unique<CanopenLink>(
            std::make_unique<UdpCanBus>(gateway_ip, gateway_port, local_port), config,
            std::move(drives), shape));
        for (netft::SensorConfig& s : sensors) {
          s.tolerance_cycles = link_tolerance_cycles(params);
          links.push_back(std::make_unique<netft::NetFtLink>(s, shape));
        }
        return std::make_unique<DeviceRunner>(std::move(links), expected, std::move(actuated),
                                              std::move(sensor_names), std::move(params));
      },
      "gateway_ip"_a, "gateway_port"_a, "local_port"_a, "config"_a, "drives"_a, "sensors"_a,
      "expected"_a, "actuated"_a, "sensor_names"_a, "params"_a,
      "A DeviceRunner over the CiA 402 master (the pacing link) and one Net F/T link per sensor.");
  m.def(
      "runner_bus",
      [](const DeviceRunner& r) {
        // The bus block of metrics.json: the master's counters and events, each sensor's.
        nb::dict out;
        const auto* bus = dynamic_cast<const CanopenLink*>(&r.link_at(0));
        if (bus == nullptr) return out;
        out["counters"] = fields_as_dict(bus->bus_counters());
        out["events"] = bus_events(*bus, true);
        nb::list sensors;
        for (std::size_t i = 1; i < r.link_count(); ++i) {
          const auto* s = dynamic_cast<const netft::NetFtLink*>(&r.link_at(i));
          if (s == nullptr) continue;
          nb::dict d;
          d["name"] = s->config().name;
          d["counters"] = fields_as_dict(s->counters());
          nb::list events;
          for (const netft::SensorEvent& e : s->events()) {
            nb::dict ev;
            ev["cycle"] = e.cycle;
            ev["kind"] = netft::sensor_event_name(e.kind);
            ev["code"] = e.code;
            events.append(ev);
          }
          d["events"] = events;
          sensors.append(d);
        }
        out["sensors"] = sensors;
        return out;
      },
      "runner"_a);
  (void)device;
}

}  // namespace exoctl::bindings
