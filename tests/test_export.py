"""`exoctl export RUN --mcap`: read back with the mcap reader, counts and values equal log.h5."""

import numpy as np
import pytest

from cli_process import exoctl
from exoctl import _core, scenarios


@pytest.fixture(scope="module")
def run_with_fault(tmp_path_factory):
    """A short supervised L-Exos run with an injected sensor fault: the supervisor's level and
    active faults change during it. Started on the surface (engage=model-gravity): the model-free
    start's 4.5 s would add 15,000 steps of messages that check nothing more."""
    out = tmp_path_factory.mktemp("export") / "run"
    result = exoctl(
        "run",
        "lexos-force-position",
        "--out",
        str(out),
        "--quiet",
        "--set",
        "task.repetitions=1",
        "--set",
        "task.move_time_s=0.5",
        "--set",
        "task.hold_s=0.1",
        "--set",
        "task.settle_s=0.2",
        "--set",
        "controller.engage=model-gravity",
        "--fault",
        "sensor-nan@0.3",
    )
    assert result.returncode == 0, result.stderr
    return out


def read_mcap(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    messages = {}
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            messages.setdefault(channel.topic, []).append((schema.name, message, decoded))
    return messages


def test_mcap_equals_log_h5(run_with_fault):
    result = exoctl("export", str(run_with_fault), "--mcap")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"wrote {run_with_fault / 'log.mcap'}"
    log = scenarios.load_run_logs(run_with_fault)["run"]
    messages = read_mcap(run_with_fault / "log.mcap")
    steps = len(log.time)
    time_ns = np.rint(log.time * 1e9).astype(np.int64)
    channels = set(log.channels) - {
        "time",
        "q",
        "dq",
        "q_measured",
        "dq_measured",
        "tau_command",
        "tau_applied",
    }
    assert all(len(v) == steps for v in messages.values())

    def check_times(topic):
        for k, (_, message, decoded) in enumerate(messages[topic]):
            assert message.log_time == message.publish_time == time_ns[k]
            if hasattr(decoded, "header"):
                assert (
                    decoded.header.stamp.sec * 1_000_000_000 + decoded.header.stamp.nanosec
                    == time_ns[k]
                )

    joints = [str(n) for n in log.attributes["joint_names"]]
    assert joints == ["q1", "q2", "q3", "q4", "q5"]
    for topic, position, velocity in (
        ("/joint_states", "q", "dq"),
        ("/joint_states_measured", "q_measured", "dq_measured"),
    ):
        check_times(topic)
        assert {m[0] for m in messages[topic]} == {"sensor_msgs/msg/JointState"}
        assert all(list(d.name) == joints for _, _, d in messages[topic])
        np.testing.assert_array_equal([d.position for _, _, d in messages[topic]], log[position])
        np.testing.assert_array_equal([d.velocity for _, _, d in messages[topic]], log[velocity])
    actuated = [str(n) for n in log.attributes["actuated_joint_names"]]
    assert actuated == ["q1", "q2", "q3", "q4"]
    for topic, channel in (("/torque/command", "tau_command"), ("/torque/applied", "tau_applied")):
        check_times(topic)
        assert all(list(d.name) == actuated and len(d.position) == 0 for _, _, d in messages[topic])
        np.testing.assert_array_equal([d.effort for _, _, d in messages[topic]], log[channel])
    sensor_topics = {name for name in channels if name.startswith(("sensors/", "couplings/"))}
    assert "sensors/handle_sensor/wrench_measured" in sensor_topics
    for name in sensor_topics:
        topic = f"/{name}"
        check_times(topic)
        frame = "base" if name.startswith("couplings/") else name.split("/")[1]
        assert all(
            s == "geometry_msgs/msg/WrenchStamped" and d.header.frame_id == frame
            for s, _, d in messages[topic]
        )
        wrench = [
            [
                d.wrench.force.x,
                d.wrench.force.y,
                d.wrench.force.z,
                d.wrench.torque.x,
                d.wrench.torque.y,
                d.wrench.torque.z,
            ]
            for _, _, d in messages[topic]
        ]
        np.testing.assert_array_equal(wrench, log[name])
    np.testing.assert_array_equal(
        [d.data for _, _, d in messages["/supervisor/level"]], log["supervisor/level"]
    )
    active = [d.data for _, _, d in messages["/supervisor/active"]]
    expected = [
        ",".join(k for b, k in enumerate(_core.FAULT_KINDS) if int(mask) & (1 << b))
        for mask in log["supervisor/active"]
    ]
    assert active == expected
    # The injected NaN reading is seen as a non-finite sensor value, after a clean start.
    assert active[0] == "" and "sensor_non_finite" in set(active)
    assert max(log["supervisor/level"]) > 0
    others = channels - sensor_topics - {"supervisor/level", "supervisor/active"}
    assert "supervisor/tau_controller" in others
    for name in others:
        data = log[name] if log[name].ndim == 2 else log[name][:, None]
        assert all(
            d.layout.dim[0].label == log.channels[name].unit for _, _, d in messages[f"/{name}"]
        )
        np.testing.assert_array_equal([d.data for _, _, d in messages[f"/{name}"]], data)
    topics = {
        "/joint_states",
        "/joint_states_measured",
        "/torque/command",
        "/torque/applied",
        "/supervisor/level",
        "/supervisor/active",
    } | {f"/{n}" for n in sensor_topics | others}
    assert set(messages) == topics


def test_export_needs_a_run_folder_and_a_format(tmp_path):
    result = exoctl("export", str(tmp_path), "--mcap")
    assert result.returncode == 2
    assert result.stderr.strip() == f"exoctl: error: {tmp_path}: not a run folder (no log.h5)"
    result = exoctl("export", str(tmp_path))
    assert (
        result.returncode == 2 and result.stderr.strip() == "exoctl: error: choose a format: --mcap"
    )
    assert not list(tmp_path.iterdir())
