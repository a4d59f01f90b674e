"""Loading an MJCF robot into one object: MuJoCo model, joints, frames, sensors, limits."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from exoctl.errors import ModelError

_DATA = Path(__file__).parent / "data"

#: Shipped models: name -> (file, one-line description).
_SHIPPED = {
    "exo-ul7": ("exo-ul7.xml", "EXO-UL7, 7-DOF arm exoskeleton, 3 six-axis F/T sensors (seed 000)"),
    "l-exos": ("l-exos.xml", "L-Exos, 5-DOF arm exoskeleton, 4 actuated, 3-axis handle sensor (seed 003)"),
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
class RobotModel:
    """Everything downstream needs to know about a robot, read from its MJCF file."""

    name: str
    mjcf_path: Path
    mj_model: mujoco.MjModel
    joints: tuple[Joint, ...]
    sites: tuple[str, ...]
    bodies: tuple[str, ...]
    sensors: tuple[Sensor, ...]

    @property
    def nq(self) -> int:
        return len(self.joints)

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

    def kinematics(self, frames: list[str]):
        """The C++ kinematics of ``frames`` on this model (pinocchio, same MJCF file)."""
        from exoctl import _core

        return _core.Kinematics(str(self.mjcf_path), list(frames))

    def _names(self) -> str:
        return ", ".join(j.name for j in self.joints)


def shipped() -> dict[str, str]:
    """Shipped model names and their one-line descriptions."""
    return {name: description for name, (_, description) in _SHIPPED.items()}


def resolve(name_or_path: str | Path) -> Path:
    """Path of a shipped model name, or the given MJCF path if it is a file."""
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
    """Load a shipped model by name or any MJCF file by path.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        ``"exo-ul7"``, ``"l-exos"`` or the path of an MJCF file.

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
        mj_model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as e:
        first_line = str(e).strip().splitlines()[0] if str(e).strip() else "unknown error"
        raise ModelError(f"cannot load MJCF '{path}': {first_line}") from None
    name = name or mj_model_name(mj_model, path)
    joints = _joints(mj_model, path)
    _check_pinocchio_agrees(mj_model, path, joints)
    return RobotModel(
        name=name,
        mjcf_path=path,
        mj_model=mj_model,
        joints=joints,
        sites=tuple(_name(mj_model, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(mj_model.nsite)),
        bodies=tuple(_name(mj_model, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(1, mj_model.nbody)),
        sensors=_sensors(mj_model, path),
    )


def mj_model_name(mj_model: mujoco.MjModel, path: Path) -> str:
    model_name = mj_model.names[: mj_model.names.index(b"\0")].decode()
    return model_name or path.stem


def _check_pinocchio_agrees(m: mujoco.MjModel, path: Path, joints: tuple[Joint, ...]) -> None:
    """The controllers read the file with pinocchio: it must see the same chain as MuJoCo.

    Compared at mid-range: the pose of every body and site and every site's Jacobian (which
    also pins the joint order and axes). Joint names are not compared: pinocchio merges the
    joints of one MJCF body into a single composite joint.
    """
    import pinocchio as pin

    try:
        pm = pin.buildModelFromMJCF(str(path))
    except Exception as e:  # pinocchio raises bare ValueError/RuntimeError with C++ context
        message = str(e).strip().splitlines()[-1] if str(e).strip() else type(e).__name__
        raise ModelError(f"pinocchio cannot read MJCF '{path}': {message}") from None
    if (pm.nq, pm.nv) != (m.nq, m.nv):
        raise ModelError(
            f"pinocchio and MuJoCo read different joints from '{path}': "
            f"nq {pm.nq} != {m.nq} or nv {pm.nv} != {m.nv}"
        )
    q = np.array([0.5 * (lo + hi) if np.isfinite(lo + hi) else 0.0 for lo, hi in (j.range for j in joints)])
    data = mujoco.MjData(m)
    data.qpos[:] = q
    mujoco.mj_forward(m, data)
    pd = pm.createData()
    pin.computeJointJacobians(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    frames = [(mujoco.mjtObj.mjOBJ_BODY, pin.FrameType.BODY, b) for b in range(1, m.nbody)]
    frames += [(mujoco.mjtObj.mjOBJ_SITE, pin.FrameType.OP_FRAME, s) for s in range(m.nsite)]
    for kind, pin_kind, index in frames:
        name = _name(m, kind, index)
        if not pm.existFrame(name, pin_kind):
            continue
        frame = pm.getFrameId(name, pin_kind)
        placement = pd.oMf[frame]
        if kind == mujoco.mjtObj.mjOBJ_BODY:
            position, rotation, jacobian = data.xpos[index], data.xmat[index], None
        else:
            mujoco.mj_jacSite(m, data, jacp, jacr, index)
            position, rotation, jacobian = data.site_xpos[index], data.site_xmat[index], np.vstack([jacp, jacr])
        gap = max(
            np.abs(placement.translation - position).max(),
            np.abs(placement.rotation - rotation.reshape(3, 3)).max(),
        )
        if jacobian is not None:
            pin_jacobian = pin.getFrameJacobian(pm, pd, frame, pin.LOCAL_WORLD_ALIGNED)
            gap = max(gap, np.abs(pin_jacobian - jacobian).max())
        if gap > 1e-9:
            raise ModelError(
                f"pinocchio and MuJoCo place '{name}' of '{path}' differently (by {gap:.3g}); "
                "pinocchio's MJCF reader ignores the placement of a jointless body that has "
                "jointed children: move that placement onto the first jointed body"
            )


def _name(m: mujoco.MjModel, kind: mujoco.mjtObj, index: int) -> str:
    return mujoco.mj_id2name(m, kind, index) or f"{kind.name.removeprefix('mjOBJ_').lower()}{index}"


def _joints(m: mujoco.MjModel, path: Path) -> tuple[Joint, ...]:
    supported = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    limits = _actuator_torque_limits(m)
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
    """Joint index -> largest actuator torque on it, from ctrlrange*gear, forcerange, actfrcrange."""
    limits: dict[int, float] = {}
    for a in range(m.nu):
        if int(m.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            continue
        j = int(m.actuator_trnid[a, 0])
        bound = np.inf
        if m.actuator_ctrllimited[a]:
            bound = float(np.max(np.abs(m.actuator_ctrlrange[a]))) * abs(m.actuator_gear[a, 0])
        if m.actuator_forcelimited[a]:
            bound = min(bound, float(np.max(np.abs(m.actuator_forcerange[a]))))
        limits[j] = limits.get(j, 0.0) + bound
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
        raise ModelError(f"cannot use MJCF '{path}': site '{site}' has a torque sensor but no force sensor")
    return tuple(
        Sensor(
            name=_name(m, mujoco.mjtObj.mjOBJ_SITE, site),
            body=_name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.site_bodyid[site])),
            force_address=force[site],
            torque_address=torque.get(site),
        )
        for site in sorted(force)
    )
