"""Loading a robot file (MJCF or URDF) into one object: MuJoCo model, the controllers' pinocchio
model, joints, frames, sensors, limits."""

from __future__ import annotations

import functools
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from exoctl.errors import ModelError

_DATA = Path(__file__).parent / "data"

#: Shipped models: name -> (file, one-line description).
_SHIPPED = {
    "exo-ul7": ("exo-ul7.xml", "EXO-UL7, 7-DOF arm exoskeleton, 3 six-axis F/T sensors (seed 000)"),
    "l-exos": (
        "l-exos.xml",
        "L-Exos, 5-DOF arm exoskeleton, 4 actuated, 3-axis handle sensor (seed 003)",
    ),
}


@dataclass(frozen=True)
class Joint:
    """One degree of freedom of the model.

    Attributes
    ----------
    name : str
    qpos_index, dof_index : int
        Positions in ``MjData.qpos`` and ``MjData.qvel`` (the same in pinocchio's q and v).
    actuated : bool
        Whether an actuator drives it; a passive joint is only measured.
    range : tuple of float
        Position limits (lower, upper), rad (m for a slide joint); (-inf, inf) when unlimited.
    torque_limit : float
        Largest torque the actuators can apply, N m; inf when unlimited, 0 when passive.
    armature, damping : float
        Reflected rotor inertia (kg m^2) and viscous damping (N m s/rad).
    """

    name: str
    qpos_index: int
    dof_index: int
    actuated: bool
    range: tuple[float, float]
    torque_limit: float
    armature: float
    damping: float


@dataclass(frozen=True)
class Sensor:
    """A force (3-axis) or force/torque (6-axis) sensor at an MJCF site.

    Attributes
    ----------
    name : str
        The site's name; the sensor frame is the site frame.
    body : str
        Body the site is attached to.
    force_address : int
        Index of Fx in ``MjData.sensordata``.
    torque_address : int or None
        Index of Tx in ``MjData.sensordata``; None for a 3-axis force sensor.
    """

    name: str
    body: str
    force_address: int
    torque_address: int | None

    @property
    def axes(self) -> int:
        return 3 if self.torque_address is None else 6


@dataclass(frozen=True)
class SafetyModel:
    """What the robot's MJCF <custom> says about its safety (`exoctl_*` numerics, [E] in the shipped
    files): the mechanical range beyond the patient's range of motion, and its drives in an
    emergency stop, per actuator. A file without them: no margin, no braking (a limp arm)."""

    rom_margin_deg: float = 0.0
    short_circuit_damping: tuple[float, ...] = ()  # N m s/rad (motor phases shorted)
    holding_brake_torque: tuple[float, ...] = ()  # N m (slip torque)
    holding_brake_stiffness: tuple[float, ...] = ()  # N m/rad
    holding_brake_delay_s: float = 0.0


@dataclass(frozen=True)
class RobotModel:
    """Everything downstream needs to know about a robot, read from its MJCF or URDF file
    (``mjcf_path``)."""

    name: str
    mjcf_path: Path
    mj_model: mujoco.MjModel
    joints: tuple[Joint, ...]
    sites: tuple[str, ...]
    bodies: tuple[str, ...]
    sensors: tuple[Sensor, ...]
    #: pinocchio's text archive of the controllers' model (``_core.robot_model_archive``).
    pinocchio_archive: str = field(repr=False)
    safety: SafetyModel = SafetyModel()

    @property
    def nq(self) -> int:
        return len(self.joints)

    @property
    def identity(self) -> str:
        """The robot by what it is, not where its file lies (a device handshake's robot, at most
        31 characters): a shipped robot's name; for a file, its model's name and the CRC-32 of
        its pinocchio model, so the same file by another path matches and another robot of that
        name does not."""
        if self.name in _SHIPPED and self.mjcf_path == resolve(self.name):
            return self.name
        return f"{self.name[:22]}-{zlib.crc32(self.pinocchio_archive.encode()):08x}"

    @property
    def actuated_joints(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if j.actuated)

    @property
    def passive_joints(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if not j.actuated)

    @property
    def joint_lower(self) -> np.ndarray:
        return np.array([j.range[0] for j in self.joints])

    @property
    def joint_upper(self) -> np.ndarray:
        return np.array([j.range[1] for j in self.joints])

    @property
    def torque_limits(self) -> np.ndarray:
        return np.array([j.torque_limit for j in self.joints])

    @property
    def total_mass(self) -> float:
        """Mass of every body that moves (kg): the fixed mount is left out."""
        m = self.mj_model
        return float(sum(m.body_mass[b] for b in range(1, m.nbody) if m.body_weldid[b] != 0))

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise ModelError(f"model '{self.name}' has no joint '{name}'; joints: {self._names()}")

    def sensor(self, name: str) -> Sensor:
        for s in self.sensors:
            if s.name == name:
                return s
        known = ", ".join(s.name for s in self.sensors) or "none"
        raise ModelError(f"model '{self.name}' has no sensor '{name}'; sensors: {known}")

    def pinocchio_model(self):
        """A ``pinocchio.Model`` equal to the controllers' (built by the C++ core from MuJoCo's
        compiled model): frames are the bodies (URDF links), sites and joints by name."""
        import pinocchio as pin

        model = pin.Model()
        model.loadFromString(self.pinocchio_archive)
        return model

    def kinematics(self, frames: Sequence[str], pose_frames: Sequence[str] = ()):
        """The C++ kinematics of ``frames`` (pose and Jacobian) and ``pose_frames`` (pose only):
        sites, bodies (URDF links) or joints by name, on the controllers' model."""
        from exoctl import _core

        return _core.Kinematics(str(self.mjcf_path), list(frames), list(pose_frames))

    def _names(self) -> str:
        return ", ".join(j.name for j in self.joints)


def shipped() -> dict[str, str]:
    """Shipped model names and their one-line descriptions."""
    return {name: description for name, (_, description) in _SHIPPED.items()}


def resolve(name_or_path: str | Path) -> Path:
    """Path of a shipped model name, or the given robot file path if it is a file."""
    key = str(name_or_path)
    if key in _SHIPPED:
        return _DATA / _SHIPPED[key][0]
    path = Path(key)
    if path.is_file():
        return path.resolve()
    raise ModelError(
        f"unknown model '{key}': not a shipped model ({', '.join(_SHIPPED)}) and no such file"
    )


def load(name_or_path: str | Path) -> RobotModel:
    """Load a shipped model by name or any MJCF or URDF file by path.

    MuJoCo compiles the file; the controllers' pinocchio model is built from that compiled
    model (``exoctl/models/robot_model.hpp``) and checked against MuJoCo before it is returned.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        ``"exo-ul7"``, ``"l-exos"`` or the path of an MJCF or URDF file.

    Returns
    -------
    RobotModel

    Raises
    ------
    ModelError
        Unknown name, unreadable or malformed file, or a joint type exoctl does not support; the
        message names the file and what is wrong.
    """
    path = resolve(name_or_path)
    name = str(name_or_path) if str(name_or_path) in _SHIPPED else None
    return _load(path, path.stat().st_mtime_ns, name)


@functools.lru_cache(maxsize=16)
def _load(path: Path, mtime_ns: int, name: str | None) -> RobotModel:
    """The model of one file version, read and cross-checked once per process (a study's worker
    loads the same robot for every case). Nothing mutates a RobotModel after loading."""
    try:
        mj_model = compile_robot_file(path)
    except ValueError as e:
        first_line = str(e).strip().splitlines()[0] if str(e).strip() else "unknown error"
        raise ModelError(f"cannot load robot file '{path}': {first_line}") from None
    name = name or mj_model_name(mj_model, path)
    joints = _joints(mj_model, path, urdf=path.suffix.lower() == ".urdf")
    from exoctl import _core

    try:
        archive = _core.robot_model_archive(str(path))
    except ValueError as e:
        raise ModelError(str(e)) from None
    robot = RobotModel(
        name=name,
        mjcf_path=path,
        mj_model=mj_model,
        joints=joints,
        sites=tuple(_name(mj_model, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(mj_model.nsite)),
        bodies=tuple(
            _name(mj_model, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(1, mj_model.nbody)
        ),
        sensors=_sensors(mj_model, path),
        pinocchio_archive=archive,
        safety=_safety(mj_model, path),
    )
    _check_pinocchio_agrees(robot)
    return robot


def compile_robot_file(path: Path) -> mujoco.MjModel:
    """MuJoCo's compiled model of an MJCF or URDF file, static bodies kept as the C++ loader
    keeps them (a URDF's fixed-joint links stay bodies, hence frames)."""
    spec = mujoco.MjSpec.from_file(str(path))
    spec.compiler.fusestatic = False
    return spec.compile()


def _safety(m: mujoco.MjModel, path: Path) -> SafetyModel:
    def numeric(name: str, size: int | None):
        try:
            data = tuple(float(v) for v in m.numeric("exoctl_" + name).data)
        except KeyError:
            return None
        if size is not None and len(data) != size or any(not np.isfinite(v) or v < 0 for v in data):
            raise ModelError(
                f"{path}: custom numeric exoctl_{name} must have "
                f"{size or 1} finite values >= 0, got {data}"
            )
        return data

    scalar = {name: numeric(name, 1) for name in ("rom_margin_deg", "holding_brake_delay_s")}
    per_actuator = {
        name: numeric(name, m.nu)
        for name in ("short_circuit_damping", "holding_brake_torque", "holding_brake_stiffness")
    }
    return SafetyModel(
        **{k: v[0] for k, v in scalar.items() if v is not None},
        **{k: v for k, v in per_actuator.items() if v is not None},
    )


def mj_model_name(mj_model: mujoco.MjModel, path: Path) -> str:
    model_name = mj_model.names[: mj_model.names.index(b"\0")].decode()
    return model_name or path.stem


#: Configurations the load-time check compares pinocchio and MuJoCo at (seeded: loading is
#: deterministic), and the largest difference it accepts.
_CHECK_CONFIGURATIONS = 8
_CHECK_TOLERANCE = 1e-9


def _check_pinocchio_agrees(robot: RobotModel) -> None:
    """The controllers' pinocchio model must be MuJoCo's robot: everything largest_gap()
    compares agrees to 1e-9."""
    gap, what, q = largest_gap(robot)
    if not gap <= _CHECK_TOLERANCE:
        raise ModelError(
            f"exoctl's pinocchio model of '{robot.mjcf_path}' differs from MuJoCo's in {what} "
            f"by {gap:.3g} at q = {np.round(q, 6).tolist()}"
        )


def largest_gap(
    robot: RobotModel, configurations: int = _CHECK_CONFIGURATIONS, seed: int = 0
) -> tuple[float, str, np.ndarray]:
    """The largest difference between the pinocchio model and MuJoCo at random configurations
    inside the joint limits (unlimited joints in [-pi, pi] rad or m), over the pose of every
    body and site, every site's Jacobian, the mass matrix (armature included) and the gravity
    torques: (difference, what differs, the configuration)."""
    import pinocchio as pin

    m = robot.mj_model
    pm = robot.pinocchio_model()
    pd = pm.createData()
    data = mujoco.MjData(m)
    lower = np.where(np.isfinite(robot.joint_lower), robot.joint_lower, -np.pi)
    upper = np.where(np.isfinite(robot.joint_upper), robot.joint_upper, np.pi)
    rng = np.random.default_rng(seed)
    jacp, jacr, mass = np.zeros((3, m.nv)), np.zeros((3, m.nv)), np.zeros((m.nv, m.nv))
    frames = [(mujoco.mjtObj.mjOBJ_BODY, pin.FrameType.BODY, b) for b in range(1, m.nbody)]
    frames += [(mujoco.mjtObj.mjOBJ_SITE, pin.FrameType.OP_FRAME, s) for s in range(m.nsite)]
    worst = (0.0, "nothing", np.zeros(m.nq))
    for _ in range(configurations):
        q = rng.uniform(lower, upper)
        data.qpos[:], data.qvel[:] = q, 0.0
        mujoco.mj_forward(m, data)
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        gaps = []
        for kind, pin_kind, index in frames:
            name = _name(m, kind, index)
            frame = pm.getFrameId(name, pin_kind)
            placement = pd.oMf[frame]
            if kind == mujoco.mjtObj.mjOBJ_BODY:
                position, rotation, jacobian = data.xpos[index], data.xmat[index], None
            else:
                mujoco.mj_jacSite(m, data, jacp, jacr, index)
                position, rotation = data.site_xpos[index], data.site_xmat[index]
                jacobian = np.vstack([jacp, jacr])
            gaps.append(
                (
                    f"the pose of '{name}'",
                    max(
                        np.abs(placement.translation - position).max(),
                        np.abs(placement.rotation - rotation.reshape(3, 3)).max(),
                    ),
                )
            )
            if jacobian is not None:
                pin_jacobian = pin.getFrameJacobian(pm, pd, frame, pin.LOCAL_WORLD_ALIGNED)
                gaps.append((f"the Jacobian of '{name}'", np.abs(pin_jacobian - jacobian).max()))
        mujoco.mj_fullM(m, data, mass)
        pin_mass = pin.crba(pm, pd, q)
        pin_mass = np.triu(pin_mass) + np.triu(pin_mass, 1).T
        gaps.append(("the mass matrix", np.abs(pin_mass - mass).max()))
        gravity = pin.computeGeneralizedGravity(pm, pd, q)
        gaps.append(("the gravity torques", np.abs(gravity - data.qfrc_bias).max()))
        what, gap = max(gaps, key=lambda item: item[1])
        if gap > worst[0]:
            worst = (float(gap), what, q)
    return worst


def _name(m: mujoco.MjModel, kind: mujoco.mjtObj, index: int) -> str:
    return mujoco.mj_id2name(m, kind, index) or f"{kind.name.removeprefix('mjOBJ_').lower()}{index}"


def _joints(m: mujoco.MjModel, path: Path, urdf: bool) -> tuple[Joint, ...]:
    """The joints; in a URDF (which has no actuators) a joint with an effort limit is actuated up
    to it (MuJoCo reads the limit as the joint's actfrcrange)."""
    supported = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    limits = _actuator_torque_limits(m)
    if urdf:
        limits.update(
            {
                j: float(np.max(np.abs(m.jnt_actfrcrange[j])))
                for j in range(m.njnt)
                if m.jnt_actfrclimited[j]
            }
        )
    joints = []
    for j in range(m.njnt):
        name = _name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        if int(m.jnt_type[j]) not in supported:
            kind = mujoco.mjtJoint(m.jnt_type[j]).name.removeprefix("mjJNT_").lower()
            raise ModelError(
                f"cannot use MJCF '{path}': joint '{name}' is a {kind} joint; "
                "exoctl supports hinge and slide joints"
            )
        limited = bool(m.jnt_limited[j])
        lower, upper = m.jnt_range[j] if limited else (-np.inf, np.inf)
        dof = int(m.jnt_dofadr[j])
        joints.append(
            Joint(
                name=name,
                qpos_index=int(m.jnt_qposadr[j]),
                dof_index=dof,
                actuated=j in limits,
                range=(float(lower), float(upper)),
                torque_limit=limits.get(j, 0.0),
                armature=float(m.dof_armature[dof]),
                damping=float(m.dof_damping[dof]),
            )
        )
    return tuple(joints)


def _actuator_torque_limits(m: mujoco.MjModel) -> dict[int, float]:
    """Joint index -> largest actuator torque on it: gear times the actuator force, which
    forcerange bounds and, for a torque motor (fixed gain, no bias), gain times ctrlrange; a
    servo's (position, velocity: a bias) force depends on the state, so only forcerange bounds
    it. The joint's actfrcrange bounds the sum."""
    limits: dict[int, float] = {}
    for a in range(m.nu):
        if int(m.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            continue
        j = int(m.actuator_trnid[a, 0])
        force = np.inf
        motor = int(m.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED) and int(
            m.actuator_biastype[a]
        ) == int(mujoco.mjtBias.mjBIAS_NONE)
        if motor and m.actuator_ctrllimited[a]:
            force = float(np.max(np.abs(m.actuator_ctrlrange[a]))) * abs(m.actuator_gainprm[a, 0])
        if m.actuator_forcelimited[a]:
            force = min(force, float(np.max(np.abs(m.actuator_forcerange[a]))))
        limits[j] = limits.get(j, 0.0) + force * abs(m.actuator_gear[a, 0])
    for j in limits:
        if m.jnt_actfrclimited[j]:
            limits[j] = min(limits[j], float(np.max(np.abs(m.jnt_actfrcrange[j]))))
    return limits


def _sensors(m: mujoco.MjModel, path: Path) -> tuple[Sensor, ...]:
    """Force and torque sensors grouped by site: force alone is 3-axis, force + torque 6-axis."""
    force: dict[int, int] = {}
    torque: dict[int, int] = {}
    for s in range(m.nsensor):
        kind = int(m.sensor_type[s])
        if kind == int(mujoco.mjtSensor.mjSENS_FORCE):
            force[int(m.sensor_objid[s])] = int(m.sensor_adr[s])
        elif kind == int(mujoco.mjtSensor.mjSENS_TORQUE):
            torque[int(m.sensor_objid[s])] = int(m.sensor_adr[s])
    orphans = set(torque) - set(force)
    if orphans:
        site = _name(m, mujoco.mjtObj.mjOBJ_SITE, min(orphans))
        raise ModelError(
            f"cannot use MJCF '{path}': site '{site}' has a torque sensor but no force sensor"
        )
    return tuple(
        Sensor(
            name=_name(m, mujoco.mjtObj.mjOBJ_SITE, site),
            body=_name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.site_bodyid[site])),
            force_address=force[site],
            torque_address=torque.get(site),
        )
        for site in sorted(force)
    )
