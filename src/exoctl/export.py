"""`exoctl export RUN --mcap`: a run's log.h5 as RUN/log.mcap with ROS 2 message schemas, which
Foxglove and rosbag2 open.

Topics (one message per control sample, log time = publish time = header stamp = simulated time;
a run with several methods puts each under /<method>):

  /joint_states                     sensor_msgs/JointState: q (rad), dq (rad/s) of every joint
  /joint_states_measured            sensor_msgs/JointState: q, dq_measured (what the controller saw)
  /torque/command, /torque/applied  sensor_msgs/JointState: effort (N m) of the actuated joints
  /sensors/<site>/wrench_measured   geometry_msgs/WrenchStamped, frame_id the sensor's site
  /sensors/<site>/wrench_true
  /couplings/<name>/wrench_on_robot geometry_msgs/WrenchStamped, frame_id "base"
  /supervisor/level                 std_msgs/UInt8 (0 running, 1 degraded, 2 safe stop, 3 e-stop)
  /supervisor/active                std_msgs/String: the fault kinds active, comma-separated
  /<channel>                        std_msgs/Float64MultiArray for every other channel (references,
                                    controller internals), its unit as the layout's label
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from exoctl.errors import ConfigError
from exoctl.files import replaced_atomically

# ROS 2 message definitions as rosbag2 stores them (the type, then each dependency after a line of
# 80 '='), from the ROS 2 interface packages.
_TIME = "int32 sec\nuint32 nanosec"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id"
_SEPARATOR = "\n" + "=" * 80 + "\n"
_HEADER_DEPENDENCIES = (
    f"{_SEPARATOR}MSG: std_msgs/Header\n{_HEADER}{_SEPARATOR}MSG: builtin_interfaces/Time\n{_TIME}"
)
_VECTOR3 = "float64 x\nfloat64 y\nfloat64 z"
MESSAGE_DEFINITIONS = {
    "sensor_msgs/msg/JointState": (
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] "
        "effort" + _HEADER_DEPENDENCIES
    ),
    "geometry_msgs/msg/WrenchStamped": (
        "std_msgs/Header header\ngeometry_msgs/Wrench wrench"
        + _HEADER_DEPENDENCIES
        + f"{_SEPARATOR}MSG: geometry_msgs/Wrench\ngeometry_msgs/Vector3 "
        "force\ngeometry_msgs/Vector3 torque"
        + f"{_SEPARATOR}MSG: geometry_msgs/Vector3\n{_VECTOR3}"
    ),
    "std_msgs/msg/UInt8": "uint8 data",
    "std_msgs/msg/String": "string data",
    "std_msgs/msg/Float64MultiArray": (
        "std_msgs/MultiArrayLayout layout\nfloat64[] data"
        + f"{_SEPARATOR}MSG: std_msgs/MultiArrayLayout\nstd_msgs/MultiArrayDimension[] dim\nuint32 "
        "data_offset"
        + f"{_SEPARATOR}MSG: std_msgs/MultiArrayDimension\nstring label\nuint32 size\nuint32 stride"
    ),
}


def write_mcap(folder: str | Path) -> Path:
    """Write ``folder/log.mcap`` from ``folder/log.h5`` atomically (a temporary file, then a
    rename); returns its path."""
    from mcap_ros2.writer import Writer

    from exoctl import _core
    from exoctl.scenarios import load_run_logs

    folder = Path(folder)
    logs = load_run_logs(folder)
    for label, log in logs.items():
        if "joint_names" not in log.attributes:
            raise ConfigError(
                f"{folder}/log.h5 ({label}): no joint names (written by an older exoctl); "
                "run the scenario again"
            )
    out = folder / "log.mcap"
    with replaced_atomically(out) as tmp, open(tmp, "wb") as stream:
        writer = Writer(stream)
        schemas = {
            name: writer.register_msgdef(name, text) for name, text in MESSAGE_DEFINITIONS.items()
        }
        for label, log in logs.items():
            prefix = "" if len(logs) == 1 else f"/{label}"
            _write_log(writer, schemas, prefix, log, list(_core.FAULT_KINDS))
        writer.finish()
    return out


def _write_log(writer, schemas, prefix, log, fault_kinds):
    joints = [str(name) for name in log.attributes["joint_names"]]
    actuated = [str(name) for name in log.attributes["actuated_joint_names"]]
    time_ns = np.rint(np.asarray(log.time) * 1e9).astype(np.int64)
    stamps = [{"sec": int(t // 1_000_000_000), "nanosec": int(t % 1_000_000_000)} for t in time_ns]

    def publish(topic, schema, messages):
        for k, message in enumerate(messages):
            writer.write_message(
                topic=prefix + topic,
                schema=schemas[schema],
                message=message,
                log_time=int(time_ns[k]),
                publish_time=int(time_ns[k]),
                sequence=k,
            )

    def header(k, frame=""):
        return {"stamp": stamps[k], "frame_id": frame}

    def joint_states(names, position=None, velocity=None, effort=None):
        for k in range(len(time_ns)):
            yield {
                "header": header(k),
                "name": names,
                "position": [] if position is None else position[k].tolist(),
                "velocity": [] if velocity is None else velocity[k].tolist(),
                "effort": [] if effort is None else effort[k].tolist(),
            }

    def wrenches(data, frame):
        for k in range(len(time_ns)):
            w = data[k]
            yield {
                "header": header(k, frame),
                "wrench": {
                    "force": {"x": w[0], "y": w[1], "z": w[2]},
                    "torque": {"x": w[3], "y": w[4], "z": w[5]},
                },
            }

    done = {"time"}
    publish(
        "/joint_states",
        "sensor_msgs/msg/JointState",
        joint_states(joints, _rows(log["q"]), _rows(log["dq"])),
    )
    publish(
        "/joint_states_measured",
        "sensor_msgs/msg/JointState",
        joint_states(joints, _rows(log["q_measured"]), _rows(log["dq_measured"])),
    )
    done |= {"q", "dq", "q_measured", "dq_measured"}
    for channel, topic in (("tau_command", "/torque/command"), ("tau_applied", "/torque/applied")):
        publish(
            topic, "sensor_msgs/msg/JointState", joint_states(actuated, effort=_rows(log[channel]))
        )
        done.add(channel)
    for name in log.channels:
        parts = name.split("/")
        if parts[0] == "sensors" and len(parts) == 3:
            publish(f"/{name}", "geometry_msgs/msg/WrenchStamped", wrenches(log[name], parts[1]))
            done.add(name)
        elif parts[0] == "couplings" and len(parts) == 3:
            publish(f"/{name}", "geometry_msgs/msg/WrenchStamped", wrenches(log[name], "base"))
            done.add(name)
    if "supervisor/level" in log:
        publish(
            "/supervisor/level",
            "std_msgs/msg/UInt8",
            ({"data": int(v)} for v in log["supervisor/level"]),
        )
        publish(
            "/supervisor/active",
            "std_msgs/msg/String",
            (
                {"data": ",".join(_fault_names(int(mask), fault_kinds))}
                for mask in log["supervisor/active"]
            ),
        )
        done |= {"supervisor/level", "supervisor/active"}
    for name, channel in log.channels.items():
        if name in done:
            continue
        rows = _rows(channel.data)
        publish(
            f"/{name}",
            "std_msgs/msg/Float64MultiArray",
            (
                {
                    "layout": {
                        "dim": [{"label": channel.unit, "size": row.size, "stride": row.size}],
                        "data_offset": 0,
                    },
                    "data": row.tolist(),
                }
                for row in rows
            ),
        )


def _rows(data) -> np.ndarray:
    """Samples as rows: a one-wide channel is stored as a vector."""
    data = np.asarray(data, dtype=float)
    return data[:, None] if data.ndim == 1 else data


def _fault_names(mask: int, fault_kinds: list[str]) -> list[str]:
    return [kind for bit, kind in enumerate(fault_kinds) if mask & (1 << bit)]
