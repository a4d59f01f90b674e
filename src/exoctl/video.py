"""`exoctl render RUN`: a run replayed from its log as RUN/video.webm, which Chromium plays.

The scene is the one the run simulated: Plant.run stores its compiled MJCF in the log
(attribute `scene_mjcf`). Each frame puts the joints where the log has them at the frame's time
(sample and hold: the last control sample at or before it): the exoskeleton from `q` (columns
`joint_names`), the human arm from `human/q` (columns `human_joint_names`). The cuff forces
(`couplings/<cuff>/wrench_on_robot`, the force the arm exerts on the robot's cuff body) are drawn
as arrows from each cuff and written on the frame with the simulated time. A run of several
methods plays them one after the other, each named on its frames; the video lasts as long as the
runs together.

Rendering is MuJoCo's own, offscreen through EGL (no display needed); encoding is VP9 in WebM by
PyAV (FFmpeg's libvpx), a royalty-free pair every Chromium decodes. A device run's log has what
the controller measured, not the simulated scene and arm, so it is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from exoctl.errors import ConfigError, ExoctlError
from exoctl.files import replaced_atomically

VIDEO_NAME = "video.webm"
#: The largest cuff force of a log is drawn this fraction of the bodies' bounding-box diagonal long
#: (the scale, in cm per N, is written on the frames).
ARROW_LONGEST_PER_DIAGONAL = 0.3
ARROW_WIDTH_M = 0.008
ARROW_RGBA = np.array([0.95, 0.2, 0.1, 1.0], dtype=np.float32)
# The camera, fixed for the whole video: a three-quarter view (deg) of the bodies' bounding box at
# the first sample, from this many times its diagonal (chosen by eye on both shipped robots).
CAMERA_AZIMUTH_DEG, CAMERA_ELEVATION_DEG, CAMERA_DISTANCE_PER_DIAGONAL = 120.0, -20.0, 1.6


@dataclass(frozen=True)
class VideoOptions:
    """Frame size (pixels, even: the encoder's 4:2:0 chroma halves both) and frame rate (1/s).

    The default 320 x 240 at 20 frames/s renders at about real time here (BENCHMARKS.md).
    """

    width: int = 320
    height: int = 240
    fps: int = 20

    def __post_init__(self):
        for name, value, high in (("width", self.width, 3840), ("height", self.height, 2160)):
            if not (isinstance(value, int) and 16 <= value <= high and value % 2 == 0):
                raise ConfigError(
                    f"video {name} must be an even number of pixels in [16, {high}], got {value}"
                )
        if not (isinstance(self.fps, int) and 1 <= self.fps <= 120):
            raise ConfigError(
                f"video fps must be a whole number of frames per second in [1, 120], got {self.fps}"
            )


@dataclass(frozen=True)
class _Replay:
    """One log ready to replay: its scene, and per control sample the qpos and the cuff forces."""

    label: str
    model: object  # mujoco.MjModel
    qpos: np.ndarray  # (samples, nq)
    time: np.ndarray  # (samples,) s
    cuff_bodies: list[int]
    cuff_names: list[str]
    cuff_forces: np.ndarray  # (samples, cuffs, 3) N, base frame


def frame_count(duration_s: float, fps: int) -> int:
    """Frames of a video of `duration_s` at `fps`: its length is within half a frame of the
    run's."""
    return max(1, round(duration_s * fps))


def _replay(label: str, log, where: str) -> _Replay:
    import mujoco

    scene = log.attributes.get("scene_mjcf")
    if scene is None:
        raise ConfigError(
            f"{where}: no simulated scene to replay (a device run's log has what the controller "
            "measured, not the arm; or it was written by an older exoctl: run the scenario again)"
        )
    for channel in ("time", "q"):
        if channel not in log:
            raise ConfigError(f"{where}: no channel '{channel}'")
    try:
        spec = mujoco.MjSpec.from_string(str(scene))
        # A light sky behind the scene (the physics has none): nothing of the run changes.
        spec.add_texture(
            name="exoctl_video_sky",
            type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
            builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
            rgb1=[0.95, 0.95, 0.97],
            rgb2=[0.75, 0.8, 0.85],
            width=64,
            height=64,
        )
        model = spec.compile()
    except ValueError as e:
        raise ConfigError(f"{where}: the scene does not compile: {e}") from None
    model.vis.headlight.ambient[:], model.vis.headlight.diffuse[:] = 0.45, 0.6

    def joints(names):
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, str(name)) for name in names]
        for name, joint in zip(names, ids, strict=True):
            if joint < 0:
                raise ConfigError(f"{where}: joint '{name}' is not a joint of the scene")
        return np.array(ids, dtype=int)

    robot_names = log.attributes.get("joint_names", [])
    human_names = log.attributes.get("human_joint_names", [])
    qpos = np.tile(model.qpos0, (len(log.time), 1))
    for channel, names in (("q", robot_names), ("human/q", human_names)):
        if len(names) == 0:
            continue
        if channel not in log:
            raise ConfigError(f"{where}: no channel '{channel}'")
        values = np.asarray(log[channel]).reshape(len(log.time), -1)
        if values.shape[1] != len(names):
            raise ConfigError(
                f"{where}: channel '{channel}' has {values.shape[1]} columns, "
                f"its joint names {len(names)}"
            )
        qpos[:, model.jnt_qposadr[joints(names)]] = values
    # The arm half transparent: the cuffs and the force arrows inside it show through.
    arm = model.jnt_bodyid[joints(human_names)] if len(human_names) else []
    model.geom_rgba[np.isin(model.geom_bodyid, arm), 3] = 0.45
    cuffs = sorted(
        name.split("/")[1]
        for name in log.channels
        if name.startswith("couplings/") and name.endswith("/wrench_on_robot")
    )
    bodies = []
    for cuff in cuffs:
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, cuff)
        if body < 0:
            raise ConfigError(f"{where}: cuff '{cuff}' is not a body of the scene")
        bodies.append(body)
    forces = (
        np.stack([log[f"couplings/{c}/wrench_on_robot"][:, :3] for c in cuffs], axis=1)
        if cuffs
        else np.zeros((len(log.time), 0, 3))
    )
    return _Replay(label, model, qpos, np.asarray(log.time, dtype=float), bodies, cuffs, forces)


def render(
    logs: dict,
    path: str | Path,
    control_period_s: float,
    options: VideoOptions = VideoOptions(),
    where: str = "log",
) -> Path:
    """Write the video of `logs` ({label: exoctl.sim.Log}, played in order) to `path` atomically.

    control_period_s : the logs' sample period, s (a sample lasts that long in the video).
    Returns `path`; the video has frame_count(sum of the logs' lengths, options.fps) frames.
    """
    try:
        import av
    except ImportError:
        raise ExoctlError("rendering a video needs PyAV: pip install 'exoctl[video]'") from None
    replays = [
        _replay(label, log, f"{where} ({label})" if len(logs) > 1 else where)
        for label, log in logs.items()
    ]
    frames = frame_count(sum(len(r.time) for r in replays) * control_period_s, options.fps)
    path = Path(path)
    with replaced_atomically(path) as tmp:
        container = av.open(str(tmp), mode="w", format="webm")
        try:
            stream = container.add_stream("libvpx-vp9", rate=Fraction(options.fps))
            stream.width, stream.height, stream.pix_fmt = options.width, options.height, "yuv420p"
            # Constant quality at libvpx's fastest setting: the renderer, not the encoder, sets the
            # pace.
            stream.options = {"crf": "32", "b": "0", "deadline": "realtime", "cpu-used": "8"}
            for index, rows in enumerate(
                _frame_rows([len(r.time) for r in replays], control_period_s, frames, options.fps)
            ):
                if not rows:
                    continue
                replay = replays[index]
                renderer = _Renderer(replay.model, options.width, options.height)
                try:
                    renderer.aim(replay)
                    for row in rows:
                        rgb = renderer.frame(replay, row, replay.label if len(replays) > 1 else "")
                        for packet in stream.encode(
                            av.VideoFrame.from_ndarray(rgb, format="rgb24")
                        ):
                            container.mux(packet)
                finally:
                    renderer.close()
            for packet in stream.encode():
                container.mux(packet)
        finally:
            container.close()
    return path


def _frame_rows(
    samples: list[int], control_period_s: float, frames: int, fps: int
) -> list[list[int]]:
    """Per log, the sample each of its frames shows: frame k is at k / fps s of the logs played
    one after the other and shows the last sample at or before that time (counted in samples, so
    a frame on the boundary between two logs shows the first sample of the second)."""
    ends = np.cumsum(samples)
    rows: list[list[int]] = [[] for _ in samples]
    for k in range(frames):
        sample = min(int(math.floor(k / (fps * control_period_s) + 1e-9)), int(ends[-1]) - 1)
        index = int(np.searchsorted(ends, sample, side="right"))
        rows[index].append(sample - int(ends[index] - samples[index]))
    return rows


class _Renderer:
    """MuJoCo's renderer on an offscreen EGL framebuffer of one scene."""

    def __init__(self, model, width: int, height: int):
        import mujoco

        try:
            from mujoco.egl import GLContext

            self._gl = GLContext(width, height)
            self._gl.make_current()
        except Exception as e:  # EGL reports a missing driver in several exception types
            raise ExoctlError(
                f"cannot open an EGL context for offscreen rendering ({type(e).__name__}: {e}); "
                "Debian: apt-get install libegl1 libgl1-mesa-dri"
            ) from None
        self._mj = mujoco
        model.vis.global_.offwidth, model.vis.global_.offheight = width, height
        self._model, self._data = model, mujoco.MjData(model)
        # Text scaled with the frame: MuJoCo's 50 % font at 240 lines, 100 % at 480, ...
        scale = min(max(50, 50 * round(height / 240)), 300)
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale(scale))
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._scene = mujoco.MjvScene(model, maxgeom=model.ngeom + 64)
        # Shadows and reflections cost most of a software renderer's time and show nothing of the
        # run.
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        self._camera = mujoco.MjvCamera()
        mujoco.mjv_defaultFreeCamera(model, self._camera)
        self._option = mujoco.MjvOption()
        self._viewport = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)

    def aim(self, replay: _Replay):
        """Point the camera at the bodies' bounding box at the first sample (CAMERA_*) and scale
        the force arrows to it (ARROW_LONGEST_PER_DIAGONAL)."""
        self._data.qpos[:] = replay.qpos[0]
        self._mj.mj_kinematics(self._model, self._data)
        bodies = self._data.xpos[1:]
        low, high = bodies.min(axis=0), bodies.max(axis=0)
        diagonal = max(float(np.linalg.norm(high - low)), 0.1)
        self._camera.lookat[:] = (low + high) / 2
        self._camera.distance = CAMERA_DISTANCE_PER_DIAGONAL * diagonal
        self._camera.azimuth, self._camera.elevation = CAMERA_AZIMUTH_DEG, CAMERA_ELEVATION_DEG
        largest = (
            float(np.linalg.norm(replay.cuff_forces, axis=2).max()) if replay.cuff_names else 0.0
        )
        self._arrow_m_per_n = (
            ARROW_LONGEST_PER_DIAGONAL * diagonal / largest if largest > 0 else 0.0
        )

    def frame(self, replay: _Replay, row: int, label: str) -> np.ndarray:
        """The picture of sample `row` (height, width, 3) uint8, top row first."""
        mj, d, scene = self._mj, self._data, self._scene
        d.qpos[:] = replay.qpos[row]
        mj.mj_kinematics(self._model, d)
        mj.mjv_updateScene(
            self._model, d, self._option, None, self._camera, mj.mjtCatBit.mjCAT_ALL, scene
        )
        for body, force in zip(replay.cuff_bodies, replay.cuff_forces[row], strict=True):
            if scene.ngeom >= scene.maxgeom or not np.any(force):
                continue
            geom = scene.geoms[scene.ngeom]
            mj.mjv_initGeom(
                geom,
                mj.mjtGeom.mjGEOM_ARROW,
                np.zeros(3),
                np.zeros(3),
                np.eye(3).ravel(),
                ARROW_RGBA,
            )
            start = d.xpos[body].copy()
            mj.mjv_connector(
                geom,
                mj.mjtGeom.mjGEOM_ARROW,
                ARROW_WIDTH_M,
                start,
                start + self._arrow_m_per_n * force,
            )
            scene.ngeom += 1
        mj.mjr_render(self._viewport, scene, self._context)
        names = ["t"] + [f"|F| {cuff}" for cuff in replay.cuff_names]
        values = [f"{replay.time[row]:.3f} s"] + [
            f"{np.linalg.norm(f):.2f} N" for f in replay.cuff_forces[row]
        ]
        if label:
            names, values = [label] + names, [""] + values
        mj.mjr_overlay(
            mj.mjtFont.mjFONT_NORMAL,
            mj.mjtGridPos.mjGRID_TOPRIGHT,
            self._viewport,
            "\n".join(names),
            "\n".join(values),
            self._context,
        )
        if self._arrow_m_per_n > 0:
            mj.mjr_overlay(
                mj.mjtFont.mjFONT_NORMAL,
                mj.mjtGridPos.mjGRID_BOTTOMRIGHT,
                self._viewport,
                f"arrows: force on each cuff, 1 N = {self._arrow_m_per_n * 100:.2g} cm",
                "",
                self._context,
            )
        mj.mjr_readPixels(self._rgb, None, self._viewport, self._context)
        return np.flipud(self._rgb)

    def close(self):
        self._context.free()
        self._gl.free()
