"""Hardware files (exoctl.hardware, `exoctl hardware describe`): validation at load, one line a
refusal, the shipped L-Exos and EXO-UL7 files, and their conversion for the C++ master."""

from __future__ import annotations

import json
import math

import pytest

from exoctl import hardware
from exoctl.cli import main
from exoctl.errors import ConfigError

MINIMAL = """
[bus]
interface = "udp"
gateway = "udp://127.0.0.1:4000"

[[drive]]
joint = "q1"
node = 3
"""


def write(tmp_path, text):
    path = tmp_path / "hw.toml"
    path.write_text(text)
    return str(path)


def test_shipped_files_load_with_their_drives():
    lexos = hardware.load("lexos")
    assert [d["joint"] for d in lexos["drive"]] == ["q1", "q2", "q3", "q4"]
    assert [d["node"] for d in lexos["drive"]] == [1, 2, 3, 4]
    ul7 = hardware.load("exoul7")
    assert len(ul7["drive"]) == 7
    assert all(d["mode"] == "cst" for d in ul7["drive"])
    assert ul7["bus"]["sync_period"] == 3e-3
    assert lexos["bus"]["sync_period"] == 2e-3


def test_bus_load_by_hand():
    # 7 cst drives at 1 Mbit/s, 3 ms: SYNC 0 bytes -> 47 + 8 = 55 bits (stuffing (34-1)//4 = 8);
    # RPDO 4 bytes -> 47 + 32 + (34 + 32 - 1)//4 = 95; TPDO 6 bytes -> 47 + 48 + 81//4 = 115.
    ul7 = hardware.load("exoul7")
    assert hardware.bus_load(ul7) == pytest.approx((55 + 7 * (95 + 2 * 115)) / 3000.0, rel=1e-15)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ("node = 3", "node = 3\ngear = 2"),
            "drive[0].gear: unknown key (known: joint, node, mode,",
        ),
        (("node = 3", "node = 128"), "drive[0].node = 128 is outside [1, 127]"),
        (("node = 3", 'node = 3\nmode = "csv"'), "drive[0].mode = 'csv': expected one of cst, csp"),
        (("node = 3", "node = 3\ndirection = 0"), "drive[0].direction = 0: expected 1 or -1"),
        (('joint = "q1"\n', ""), "drive[0].joint: required"),
        (("udp://127.0.0.1:4000", "127.0.0.1"), "bus.gateway = '127.0.0.1': expected udp://"),
        (("[bus]", "[bus]\nsync_period = 0.0001"), "bus.sync_period = 0.0001 is outside"),
        (("[bus]", "[buss]"), "unknown table 'buss' (known: bus, drive, sensors)"),
        (
            ("node = 3", "node = 3\nheartbeat_timeout = 0.05"),
            "heartbeat_timeout must exceed heartbeat_period",
        ),
    ],
)
def test_a_bad_key_or_value_is_one_line_naming_it(tmp_path, capsys, edit, message):
    path = write(tmp_path, MINIMAL.replace(*edit))
    with pytest.raises(ConfigError, match=None) as error:
        hardware.load(path)
    assert message in str(error.value)
    assert "\n" not in str(error.value)
    assert main(["hardware", "describe", path]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_two_drives_on_one_node_are_refused(tmp_path):
    text = MINIMAL + '\n[[drive]]\njoint = "q2"\nnode = 3\n'
    with pytest.raises(ConfigError, match=r"drive\[1\].node = 3: drive\[0\] has it too"):
        hardware.load(write(tmp_path, text))


def test_a_bus_too_slow_for_its_drives_is_refused(tmp_path):
    text = hardware.DATA.joinpath("exoul7.toml").read_text()
    text = text.replace("sync_period = 0.003", "sync_period = 0.001")
    # 2330 bits a 1 ms period at 1 Mbit/s (test_bus_load_by_hand)
    with pytest.raises(ConfigError, match=r"the drives' PDOs need 233% of 1000000 bit/s at a 1 ms"):
        hardware.load(write(tmp_path, text))


def test_describe_prints_every_key_with_unit_and_bounds(capsys):
    assert main(["hardware", "describe", "lexos", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    keys = [r["key"] for r in rows]
    for key in hardware.BUS:
        assert f"bus.{key}" in keys
    for i in range(4):
        for key in hardware.DRIVE:
            assert f"drive[{i}].{key}" in keys
    row = {r["key"]: r for r in rows}
    assert row["drive[2].torque_limit"]["value"] == 20.0
    assert row["drive[2].torque_limit"]["unit"] == "N m"
    assert row["drive[0].node"]["bounds"] == [1, 127]
    assert row["drive[1].rpdo1"]["value"] == "COB-ID 0x202: 0x6040:00/16 + 0x6071:00/16"
    assert row["drive[1].tpdo2"]["value"] == "COB-ID 0x282: 0x606C:00/32 + 0x6077:00/16"
    assert main(["hardware", "describe", "lexos"]) == 0
    text = capsys.readouterr().out
    assert "drive[3].position_max" in text and "2.2689" in text


def test_to_cpp_maps_joints_and_actuators():
    hw = hardware.load("lexos")
    bus, drives = hardware.to_cpp(hw, ["q1", "q2", "q3", "q4", "q5"], [0, 1, 2, 3])
    assert bus.sync_period == 2e-3
    assert [d.joint_index for d in drives] == [0, 1, 2, 3]
    assert [d.actuator for d in drives] == [0, 1, 2, 3]
    assert drives[3].position_max == 2.2689
    assert drives[0].mode == 10
    assert math.isclose(drives[0].rated_torque, 0.3)
    with pytest.raises(ConfigError, match="drive\\[0\\].joint = 'q1': the robot's joints are a, b"):
        hardware.to_cpp(hw, ["a", "b"], [0, 1])
