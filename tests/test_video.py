"""exoctl render / run --video: the replay, the video file, bad input; report.html's key results."""

import json
import shutil

import h5py
import mujoco
import numpy as np
import pytest

from browser import WINDOW, chromium
from cli_process import assert_one_line_error, exoctl, exoctl_in_process
from exoctl import scenarios, video
from exoctl.errors import ConfigError
from exoctl.scenarios import report
from exoctl.scenarios.kinds import KINDS

# Two methods of 0.15 s each (a 0.1 s move and a 0.05 s hold): the video plays them in a row.
SHORT_ADMITTANCE = [
    'task.methods=["pid-admittance", "position-hold"]',
    "task.targets_mm=[[30.0, 20.0, 20.0]]",
    "task.move_time_s=0.1",
    "task.hold_s=0.05",
]


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A short EXO-UL7 admittance run (two methods, voluntary human) with its video."""
    out = tmp_path_factory.mktemp("video") / "run"
    args = ["run", "exoul7-admittance", "--out", str(out), "--quiet", "--video"]
    for override in SHORT_ADMITTANCE:
        args += ["--set", override]
    result = exoctl(*args)
    assert result.returncode == 0, result.stderr
    return out


def test_the_replayed_scene_puts_the_robot_and_the_arm_where_the_simulation_had_them(short_run):
    # The end effector and the hand's grip, from the log's joint angles on the scene stored in the
    # log, equal the positions the simulation logged from its own state (task/position and
    # human/hand_position): the scene, the joint columns and the arm are the ones that ran.
    # Two things keep them from agreeing to the last bit: MuJoCo's XML writer keeps 6 significant
    # digits of the scene's numbers (the arm's lengths, the frame it hangs from): 0.2-0.4 um per
    # body over the chains, 2 um in all; and a row's positions are the physics' kinematics of the
    # last sub-step's start (mj_step1), one timestep before its joint angles (after mj_step2),
    # i.e. the distance the point moves in that timestep.
    logs = scenarios.load_run_logs(short_run)
    assert list(logs) == ["pid-admittance", "position-hold"]
    config = scenarios.load(str(short_run / "config.toml"))
    sub_step = config["plant"]["timestep_s"] / config["plant"]["control_period_s"]
    for label, log in logs.items():
        replay = video._replay(label, log, "log")
        data = mujoco.MjData(replay.model)
        logged = {
            "end_effector": log["task/position"],
            "human_hand_grip": log["human/hand_position"],
        }
        assert (
            np.ptp(logged["human_hand_grip"], axis=0).max() > 1e-3
        )  # the arm moved: human/q is used
        for row in range(0, len(log.time), 5):
            data.qpos[:] = replay.qpos[row]
            mujoco.mj_kinematics(replay.model, data)
            for name, position in logged.items():
                site = mujoco.mj_name2id(replay.model, mujoco.mjtObj.mjOBJ_SITE, name)
                lag = (
                    0.0
                    if row == 0
                    else sub_step * np.linalg.norm(position[row] - position[row - 1])
                )
                assert np.linalg.norm(data.site_xpos[site] - position[row]) <= 2e-6 + 1.5 * lag, (
                    label,
                    row,
                    name,
                )
        assert replay.cuff_names == ["forearm_cuff", "handle", "upper_arm_cuff"]
        np.testing.assert_array_equal(
            replay.cuff_forces[:, 1], log["couplings/handle/wrench_on_robot"][:, :3]
        )


def test_the_video_has_one_frame_per_twentieth_of_a_second_of_both_runs(short_run):
    import av

    metrics = json.loads((short_run / "metrics.json").read_text())
    assert metrics["duration_s"] == pytest.approx(0.3, abs=1e-9)
    with av.open(str(short_run / video.VIDEO_NAME)) as container:
        stream = container.streams.video[0]
        assert (stream.codec_context.name, container.format.name.split(",")[0]) == (
            "vp9",
            "matroska",
        )
        frames = [frame.to_ndarray(format="rgb24") for frame in container.decode(stream)]
    defaults = video.VideoOptions()
    assert len(frames) == round(0.3 * defaults.fps) == 6
    assert frames[0].shape == (defaults.height, defaults.width, 3)
    assert not np.array_equal(frames[0], frames[2])  # the arm moves between 0 s and 0.1 s
    assert not list(short_run.glob(".*.tmp"))


def test_frames_show_the_last_sample_at_or_before_their_time():
    # 150 + 150 samples of 1 ms at 20 frames/s: frames at 0, 50, 100 ms of each log; the frame at
    # 150 ms is the second log's first sample.
    assert video._frame_rows([150, 150], 0.001, 6, 20) == [[0, 50, 100], [0, 50, 100]]
    # 149 samples: the frame at 150 ms is past the first log.
    assert video._frame_rows([149, 150], 0.001, 6, 20) == [[0, 50, 100], [1, 51, 101]]
    # Frames past the end hold the last sample.
    assert video._frame_rows([10], 0.001, 3, 100) == [[0, 9, 9]]
    assert (
        video.frame_count(0.3, 20) == 6
        and video.frame_count(0.324, 20) == 6
        and video.frame_count(0.326, 20) == 7
    )
    assert video.frame_count(0.001, 20) == 1


@pytest.mark.parametrize(
    "width, height, fps, message",
    [
        (14, 240, 20, "width must be an even number of pixels in [16, 3840], got 14"),
        (17, 240, 20, "width must be an even number"),
        (3842, 240, 20, "width must be an even number of pixels in [16, 3840], got 3842"),
        (320, 2162, 20, "height must be an even number of pixels in [16, 2160], got 2162"),
        (320, 240, 0, "fps must be a whole number of frames per second in [1, 120], got 0"),
        (320, 240, 121, "got 121"),
    ],
)
def test_video_options_are_bounded(width, height, fps, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[")):
        video.VideoOptions(width, height, fps)
    for inside in ((16, 16, 1), (3840, 2160, 120)):
        video.VideoOptions(*inside)


def _copy_run(short_run, tmp_path):
    copy = tmp_path / "run"
    shutil.copytree(short_run, copy)
    (copy / video.VIDEO_NAME).write_bytes(b"previous")
    return copy


@pytest.mark.parametrize(
    "damage, message",
    [
        ("scene", "no simulated scene to replay (a device run's log"),
        ("human/q", "no channel 'human/q'"),
        ("q", "no channel 'q'"),
    ],
)
def test_a_log_that_cannot_be_replayed_is_one_line_and_keeps_the_video(
    short_run, tmp_path, damage, message
):
    copy = _copy_run(short_run, tmp_path)
    with h5py.File(copy / "log.h5", "a") as f:
        if damage == "scene":
            del f["position-hold"].attrs["scene_mjcf"]
        else:
            del f["position-hold"][damage]
    assert_one_line_error(
        exoctl_in_process("render", str(copy), "--width", "32", "--height", "24"), message
    )
    assert (copy / video.VIDEO_NAME).read_bytes() == b"previous"
    assert not list(copy.glob(".*.tmp"))


def test_render_refuses_what_is_not_a_run_and_bad_sizes(short_run, tmp_path):
    assert_one_line_error(
        exoctl_in_process("render", str(tmp_path)), "not a run folder (no config.toml)"
    )
    copy = _copy_run(short_run, tmp_path)
    assert_one_line_error(
        exoctl_in_process("render", str(copy), "--width", "33"), "width must be an even number"
    )
    assert (copy / video.VIDEO_NAME).read_bytes() == b"previous"
    with pytest.raises(ConfigError, match="--video: a device run cannot be rendered"):
        scenarios.run(
            scenarios.load("lexos-reaching"),
            tmp_path / "never",
            device=object(),
            video=video.VideoOptions(),
        )
    assert not (tmp_path / "never").exists()


def test_an_interrupted_render_leaves_the_previous_video(short_run, tmp_path, monkeypatch):
    copy = _copy_run(short_run, tmp_path)
    frames = []

    def frame_then_stop(self, replay, row, label):
        if len(frames) == 2:
            raise KeyboardInterrupt
        frames.append(row)
        return np.zeros((24, 32, 3), dtype=np.uint8)

    monkeypatch.setattr(video._Renderer, "frame", frame_then_stop)
    with pytest.raises(KeyboardInterrupt):
        scenarios.render_video(copy, video.VideoOptions(32, 24, 20))
    assert (copy / video.VIDEO_NAME).read_bytes() == b"previous"
    assert sorted(p.name for p in copy.iterdir()) == sorted(p.name for p in short_run.iterdir())


def test_render_writes_the_video_and_embeds_it(short_run, tmp_path):
    copy = _copy_run(short_run, tmp_path)
    (copy / "report.html").unlink()
    result = exoctl_in_process(
        "render", str(copy), "--width", "32", "--height", "24", "--fps", "10"
    )
    assert result.returncode == 0, result.stderr
    import av

    with av.open(str(copy / video.VIDEO_NAME)) as container:
        frames = list(container.decode(video=0))
    assert len(frames) == 3 and (frames[0].width, frames[0].height) == (32, 24)
    page = (copy / "report.html").read_text()
    assert page.count('<video id="run-video"') == 1 and "data:video/webm;base64," in page
    assert (
        page.count("<img ")
        == len(report.figure_names(KINDS["exoul7-admittance"], scenarios.load_run_logs(copy), copy))
        == 4
    )


def test_key_results_put_methods_side_by_side_against_the_claim():
    config = scenarios.load("exoul7-admittance")
    metrics = {
        "interaction_force_rms_n": {
            "pid-admittance": {"handle_sensor": 0.5},
            "position-hold": {"handle_sensor": 0.6},
        },
        "interaction_force_max_n": {
            "pid-admittance": {"handle_sensor": 1.0},
            "position-hold": {"handle_sensor": 2.0},
        },
        "hand_tracking_rmse_m": {"pid-admittance": 0.0012},
    }
    columns, rows = KINDS["exoul7-admittance"].key_results(config, metrics)
    assert columns == ["pid-admittance", "position-hold"]
    assert rows[0] == (
        "RMS interaction force, handle_sensor",
        "N",
        ["0.5", "0.6"],
        "no claim (seed 000)",
        "",
    )
    assert rows[2] == ("hand RMS error to the user's target", "mm", ["1.2", "-"], "", "")


@pytest.mark.parametrize("value, verdict", [(0.002, "met"), (0.0020001, "NOT met")])
def test_key_results_bound_by_the_scenario_targets(value, verdict):
    config = scenarios.load("lexos-reaching")
    assert config["targets"]["position_rmse_m"] == 0.002
    metrics = {
        "position_rmse_m": value,
        "user_force_max_n": 2.5,
        "convergence_time_s": None,
        "interaction_force_max_n": {"handle_sensor": 3.0},
    }
    columns, rows = KINDS["lexos"].key_results(config, metrics)
    assert columns == ["this run"]
    assert rows[0] == (
        "position RMS error (after task.settle_s)",
        "mm",
        [f"{value * 1000:.4g}"],
        "<= 2",
        verdict,
    )
    assert rows[1] == (
        "peak user force (after task.settle_s)",
        "N",
        ["2.5"],
        "paper: 3.75",
        "for comparison",
    )
    assert rows[2] == ("position convergence time", "s", ["never"], "", "")


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is installed by make test")
def test_report_in_headless_chromium_decodes_figures_plays_the_video_and_opens_on_the_results(
    short_run, tmp_path
):
    import re

    from matplotlib.image import imread

    page = (short_run / "report.html").as_uri()
    dom = chromium(tmp_path / "profile", "--virtual-time-budget=10000", "--dump-dom", page)
    figures = len(list(short_run.glob("*.png")))
    assert figures == 4 and f"figures decoded: {figures}/{figures}" in dom.stdout, dom.stderr[
        -2000:
    ]
    fps = video.VideoOptions().fps
    duration = json.loads((short_run / "metrics.json").read_text())["duration_s"]
    played = re.search(r"video duration: ([0-9.]+) s, (\d+)x(\d+)", dom.stdout)
    assert played, dom.stdout[-3000:]
    assert abs(float(played[1]) - duration) <= 1 / fps
    assert (int(played[2]), int(played[3])) == (
        video.VideoOptions().width,
        video.VideoOptions().height,
    )
    # The results table, its text as the browser laid it out, inside the first screen.
    box = re.search(
        rf"results table: top (\d+) px, bottom (\d+) px, window {WINDOW[0]}x(\d+)", dom.stdout
    )
    assert box and int(box[2]) <= int(box[3]), dom.stdout[-3000:]
    table = re.search(r'<table id="results">(.*?)</table>', dom.stdout, re.S)[1]
    cells = [re.sub("<[^>]+>", "", c) for c in re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", table)]
    assert cells[:6] == ["quantity", "unit", "pid-admittance", "position-hold", "target", "verdict"]
    rms = json.loads((short_run / "metrics.json").read_text())["interaction_force_rms_n"]
    row = cells.index("RMS interaction force, handle_sensor")
    assert cells[row : row + 6] == [
        "RMS interaction force, handle_sensor",
        "N",
        f"{rms['pid-admittance']['handle_sensor']:.4g}",
        f"{rms['position-hold']['handle_sensor']:.4g}",
        "no claim (seed 000)",
        "",
    ]
    shot = tmp_path / "top.png"
    result = chromium(tmp_path / "profile", f"--screenshot={shot}", page)
    assert shot.is_file(), result.stderr[-2000:]
    pixels = (imread(shot)[..., :3] * 255).round().astype(int)
    assert pixels.shape == (WINDOW[1], WINDOW[0], 3)
    # The table's header row (#dde4ee) is in the picture, between the table's top and bottom.
    header = np.all(pixels == (0xDD, 0xE4, 0xEE), axis=2)
    rows = np.nonzero(header.any(axis=1))[0]
    assert len(rows) and int(box[1]) <= rows.min() and rows.max() <= int(box[2])
