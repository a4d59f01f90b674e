"""The coupled human-exoskeleton plant (MuJoCo) and the closed loop around a core controller.

A `Plant` is built from a robot model (any exoctl model), an optional generated human arm and
couplings between the robot's cuff bodies and the arm's segments; the loop itself runs in C++
(`exoctl._core.sim`). Sensors read the coupling wrench that MuJoCo transmits through each cuff
body, as a physical sensor would; nothing copies a controller's numbers into them.

Named accessors in the style of dm_control: `exo_joint_angles()`, `human_joint_angles()`,
`cuff_wrench(name)`, `site_position(name)`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from exoctl import _core, models
from exoctl.errors import ConfigError, ExoctlError
from exoctl.params import HUMAN, PLANT, SENSORS
from exoctl.sim.log import Log

# ATI Mini40 SI-40-2 (../shared/REFERENCE.md): full scale and noise at rest (middle of the ranges).
MINI40_FULL_SCALE = (40.0, 40.0, 120.0, 2.0, 2.0, 2.0)
MINI40_NOISE_STD = (0.015, 0.015, 0.028, 0.0006, 0.0006, 0.0006)


# Wall time this process has spent in Plant.run, s: the simulation's own time, against which a
# study measures the overhead of its cases (exoctl.studies).
_run_wall_s = 0.0


def run_wall_s() -> float:
    """Total wall time spent in Plant.run by this process so far, s."""
    return _run_wall_s


class SimulationDiverged(ExoctlError, RuntimeError):
    """The simulated state went non-finite or too fast; the message gives the time."""


@dataclass(frozen=True)
class CouplingConfig:
    """A cuff: robot body <-> human body, a zero-length spring-damper at the cuff point."""

    robot_body: str
    human_body: str
    stiffness: float = PLANT[
        "coupling_stiffness"
    ].default  # N/m   [E] soft-tissue + strap compliance
    damping: float = PLANT["coupling_damping"].default  # N s/m [E]
    rotational_stiffness: float = 5.0  # N m/rad        [E]
    rotational_damping: float = 0.05  # N m s/rad      [E]


@dataclass(frozen=True)
class TremorConfig:
    frequency_hz: float = 6.0  # 4-12 Hz (REFERENCE.md)
    amplitude_nm: float = 0.3  # [E] 0.1-1 N m
    wander_hz: float = HUMAN["tremor_wander_hz"].default  # frequency wander (REFERENCE.md)
    joints: tuple[str, ...] = ("wrist_flexion", "forearm_pronation")


@dataclass(frozen=True)
class HumanConfig:
    """The human arm and its model: passive, voluntary (Fig. 4 impedance) and/or tremor."""

    # Defaults: the declarations of exoctl.params (units and sources there).
    height_m: float = HUMAN["height_m"].default
    mass_kg: float = HUMAN["mass_kg"].default
    sex: str = HUMAN["sex"].default
    # "passive": a relaxed arm hanging on the cuffs; "compliant": a healthy user who carries the
    # arm's own weight but lets the robot guide it; "voluntary": the user moves toward targets.
    mode: str = HUMAN["mode"].default
    joint_stiffness: float = HUMAN["joint_stiffness"].default
    joint_damping: float = HUMAN["joint_damping"].default
    endpoint_damping: float = HUMAN["endpoint_damping"].default
    # Human impedance of seed 000 Fig. 4, f = K_m / (T_m^2 s^2 + 2 xi_m T_m s + 1) (r - x).
    K_m: float = HUMAN["K_m"].default
    T_m: float = HUMAN["T_m"].default
    xi_m: float = HUMAN["xi_m"].default
    tremor: TremorConfig | None = None
    shoulder_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # misalignment vs the robot
    # Heading of the person about the vertical (deg): 0 faces +x of the robot's base frame; None
    # takes the robot's default (the L-Exos user of seed 003 Sec. VI faces +y).
    yaw_deg: float | None = None


@dataclass(frozen=True)
class SensorConfig:
    noise: bool = SENSORS["noise"].default
    noise_std: tuple[float, ...] = MINI40_NOISE_STD
    full_scale: tuple[float, ...] = MINI40_FULL_SCALE
    bias: tuple[float, ...] = (0.0,) * 6
    adc_bits: int = SENSORS["adc_bits"].default
    tare: bool = SENSORS["tare"].default
    counts_per_revolution: float = SENSORS["counts_per_revolution"].default
    gear_ratio: float = SENSORS["gear_ratio"].default
    velocity_cutoff_hz: float = SENSORS["velocity_cutoff_hz"].default
    velocity_filter_order: int = SENSORS["velocity_filter_order"].default
    delay_samples: int = SENSORS["delay_samples"].default


@dataclass(frozen=True)
class PlaneConfig:
    """A frictionless surface phi(x) = n . x - offset = 0 (seed 003 Eq. 21) under the handle."""

    normal: tuple[float, float, float]
    offset: float
    handle_radius: float = 0.01


@dataclass(frozen=True)
class PlantConfig:
    robot: str = "exo-ul7"
    control_period: float = PLANT["control_period_s"].default
    timestep: float = PLANT["timestep_s"].default
    task_site: str = "end_effector"
    q0: tuple[float, ...] | None = None
    human: HumanConfig | None = field(default_factory=HumanConfig)
    couplings: tuple[CouplingConfig, ...] | None = None  # None: the robot's default cuffs
    sensors: SensorConfig = field(default_factory=SensorConfig)
    viscous_friction: float | None = (
        None  # N m s/rad, B_0 of seed 003 Eq. 3 (None: the MJCF damping)
    )
    coulomb_friction: float = PLANT["coulomb_friction_nm"].default
    plane: PlaneConfig | None = None
    # The robot posture the human arm is placed and fitted in first (None: q0): its shoulder, the
    # rest posture of its joint springs and the hand's rotation on the handle come from there, and
    # the fit in q0 is the nearest one that keeps that rotation. The fit of a redundant arm depends
    # on where it starts: with this, a run that starts elsewhere (e.g. above a surface) has the user
    # of a run starting here.
    human_fit_q0: tuple[float, ...] | None = None
    gravity: bool = True
    seed: int = 0


#: Cuffs of the shipped robots and the human segment each one holds.
DEFAULT_COUPLINGS = {
    "exo-ul7": (
        CouplingConfig("upper_arm_cuff", "upper_arm"),
        CouplingConfig("forearm_cuff", "forearm"),
        CouplingConfig("handle", "hand"),
    ),
    "l-exos": (CouplingConfig("handle", "hand"),),
}
HUMAN_SITE = {"upper_arm": "upper_arm_cuff", "forearm": "forearm_cuff", "hand": "hand_grip"}
DEFAULT_HUMAN_YAW_DEG = {"exo-ul7": 0.0, "l-exos": 90.0}


class Plant:
    """The compiled scene, its initial state and the C++ simulation bound to it."""

    def __init__(self, config: PlantConfig):
        self.config = config
        self.robot = models.load(config.robot)
        self.couplings: tuple[CouplingConfig, ...]
        if config.human is None:
            self.couplings = ()
        elif config.couplings is None:
            self.couplings = DEFAULT_COUPLINGS.get(config.robot, ())
        else:
            self.couplings = config.couplings
        self._human_target: np.ndarray | None = None
        self.model, self._human_prefix, self.scene_mjcf = self._compile()
        self.data = mujoco.MjData(self.model)
        self._initial_posture()
        self._simulation = _core.sim.Simulation(self.model, self.data, self._params())

    # --- scene -------------------------------------------------------------------------
    def _compile(self):
        spec = mujoco.MjSpec.from_file(str(self.robot.mjcf_path))
        spec.option.timestep = self.config.timestep
        if not self.config.gravity:
            spec.option.gravity = [0.0, 0.0, 0.0]
        prefix = "human_"
        human = self.config.human
        if human is not None:
            arm = mujoco.MjSpec.from_string(
                models.human_arm_mjcf(
                    models.HumanArmParams(
                        height_m=human.height_m,
                        mass_kg=human.mass_kg,
                        sex=human.sex,
                        joint_stiffness=human.joint_stiffness,
                        joint_damping=human.joint_damping,
                    )
                )
            )
            arm.option.timestep = self.config.timestep
            shoulder = self._robot_shoulder() + np.asarray(human.shoulder_offset_m, dtype=float)
            yaw = math.radians(
                human.yaw_deg
                if human.yaw_deg is not None
                else DEFAULT_HUMAN_YAW_DEG.get(self.config.robot, 0.0)
            )
            frame = spec.worldbody.add_frame(
                pos=shoulder, quat=[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
            )
            frame.attach_body(arm.body("upper_arm"), prefix, "")
            if human.mode not in ("passive", "compliant", "voluntary"):
                raise ExoctlError(
                    f"human mode must be passive, compliant or voluntary, got '{human.mode}'"
                )
            if human.mode in ("compliant", "voluntary"):
                # The nervous system carries the arm's own weight (MuJoCo gravity compensation).
                for segment in ("upper_arm", "forearm", "hand"):
                    spec.body(prefix + segment).gravcomp = 1.0
        if self.config.plane is not None:
            self._add_plane(spec, self.config.plane)
        try:
            model = spec.compile()
        except ValueError as e:
            raise ExoctlError(f"cannot build the scene for '{self.config.robot}': {e}") from None
        return model, prefix, spec.to_xml()

    def _robot_shoulder(self) -> np.ndarray:
        """The point the human shoulder is placed at: the robot's first joint anchor on its arm."""
        m = self.robot.mj_model
        data = mujoco.MjData(m)
        data.qpos[:] = (
            self._q0()
            if self.config.human_fit_q0 is None
            else self._checked_q(self.config.human_fit_q0, "human_fit_q0")
        )
        mujoco.mj_kinematics(m, data)
        # The shoulder centre is where the first three joint axes meet; for a 3-axis shoulder the
        # anchor of the joint before the upper arm is on all of them.
        j = min(3, m.njnt) - 1
        body = m.jnt_bodyid[j]
        return data.xpos[body] + data.xmat[body].reshape(3, 3) @ m.jnt_pos[j]

    def _add_plane(self, spec, plane: PlaneConfig):
        normal = np.asarray(plane.normal, dtype=float)
        normal /= np.linalg.norm(normal)
        # The surface is handle_radius below phi = 0, so the handle's centre lies on phi = 0, and
        # 1 um more: MuJoCo counts a contact at distance 0, which would let the surface carry the
        # unpowered arm in the first sample and the sensors' tare take that load for zero.
        centre = normal * (plane.offset - plane.handle_radius - 1e-6)
        z = np.array([0.0, 0.0, 1.0])
        axis = np.cross(z, normal)
        angle = math.atan2(np.linalg.norm(axis), z @ normal)
        quat = np.r_[
            math.cos(angle / 2), (axis / (np.linalg.norm(axis) or 1.0)) * math.sin(angle / 2)
        ]
        spec.worldbody.add_geom(
            name="constraint_surface",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0.5, 0.5, 0.01],
            pos=centre,
            quat=quat,
            condim=1,
            contype=2,
            conaffinity=2,
            rgba=[0.4, 0.6, 0.9, 0.4],
        )
        handle = spec.body("handle")
        handle.add_geom(
            name="handle_contact",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[plane.handle_radius, 0, 0],
            condim=1,
            contype=2,
            conaffinity=2,
            mass=0.0,
            rgba=[0.9, 0.2, 0.2, 1],
        )

    # --- initial state -----------------------------------------------------------------
    def _checked_q(self, q, name: str) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.robot.nq,):
            raise ExoctlError(f"{name} must have {self.robot.nq} entries, got {q.size}")
        return q

    def _q0(self) -> np.ndarray:
        if self.config.q0 is not None:
            return self._checked_q(self.config.q0, "q0")
        lower, upper = self.robot.joint_lower, self.robot.joint_upper
        return np.clip(np.zeros(self.robot.nq), lower, upper)

    def _initial_posture(self):
        m, d = self.model, self.data
        self.robot_qpos = np.array([m.jnt_qposadr[self._joint(j.name)] for j in self.robot.joints])
        d.qpos[self.robot_qpos] = self._q0()
        self.human_joints, rest = [], None
        if self.config.human is not None:
            self.human_joints = [
                j
                for j in range(m.njnt)
                if mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j).startswith(self._human_prefix)
            ]
            rest = self._fit_human()
        mujoco.mj_forward(m, d)
        self.human_rest = d.qpos[[m.jnt_qposadr[j] for j in self.human_joints]].copy()
        if rest is not None:
            self.human_rest = rest
        # The relaxed arm's joint springs pull toward the posture it starts in (or is fitted
        # in first).
        m.qpos_spring[[m.jnt_qposadr[j] for j in self.human_joints]] = self.human_rest
        if self.config.viscous_friction is not None:
            m.dof_damping[[m.jnt_dofadr[self._joint(j.name)] for j in self.robot.joints]] = (
                self.config.viscous_friction
            )

    def _fit_human(self) -> np.ndarray | None:
        """Initial human joint angles that fit the arm into the robot.

        Joints named like the robot's (the EXO-UL7 and the generated arm share names and axes)
        copy the robot's angles; otherwise the hand's grip site is placed on the robot's handle
        by least squares within the joint ranges. Returns the fit in human_fit_q0 when that is set
        (the rest posture of the arm's joint springs), else None.
        """
        m, d = self.model, self.data
        addresses = np.array([m.jnt_qposadr[j] for j in self.human_joints])
        lower, upper = m.jnt_range[self.human_joints, 0], m.jnt_range[self.human_joints, 1]
        robot_angles = dict(zip([j.name for j in self.robot.joints], self._q0(), strict=True))
        names = [
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j).removeprefix(self._human_prefix)
            for j in self.human_joints
        ]
        if set(names) <= set(robot_angles):
            d.qpos[addresses] = np.clip([robot_angles[n] for n in names], lower, upper)
            return None
        hands = [c for c in self.couplings if c.human_body == "hand"]
        if not hands:
            return None
        body = self._body(hands[0].robot_body)
        site = self._site(self._human_prefix + HUMAN_SITE["hand"])
        hand = self._body(self._human_prefix + hands[0].human_body)

        def residual(q):
            d.qpos[addresses] = q
            mujoco.mj_kinematics(m, d)
            return d.site_xpos[site] - d.xpos[body]

        # The hand's rotation in the handle's frame: the cuff's rest rotation.
        def relative_rotation():
            return d.xmat[body].reshape(3, 3).T @ d.xmat[hand].reshape(3, 3)

        def fit(robot_q, start, rotation=None):
            d.qpos[self.robot_qpos] = robot_q
            if rotation is not None:
                # The hand on the handle as in the first fit, in position and rotation, nearest to
                # that fit's posture (1 mm of hand error weighing as 0.1 rad of posture change).
                def held(q):
                    position = residual(q)  # also places the arm
                    turn = Rotation.from_matrix(rotation.T @ relative_rotation()).as_rotvec()
                    return np.r_[position, 0.1 * turn, 1e-2 * (q - start)]

                start = least_squares(held, start, bounds=(lower, upper)).x
            result = least_squares(residual, start, bounds=(lower, upper))
            if np.linalg.norm(result.fun) > 1e-4:
                raise ExoctlError(
                    f"the human arm cannot reach the robot's handle "
                    f"({np.linalg.norm(result.fun) * 1000:.1f} mm short); check the body size"
                )
            return result.x

        # From a slightly bent arm: the straight arm is singular and sits on the elbow's bound.
        start = np.clip(np.where(np.array(names) == "elbow_flexion", 0.5, 0.0), lower, upper)
        rest = rotation = None
        if self.config.human_fit_q0 is not None:
            rest = start = fit(self._checked_q(self.config.human_fit_q0, "human_fit_q0"), start)
            residual(rest)  # the arm placed in that fit, to read its hand's rotation on the handle
            rotation = relative_rotation()
        d.qpos[addresses] = fit(self._q0(), start, rotation)
        return rest

    # --- C++ parameters ----------------------------------------------------------------
    def _params(self):
        m, cfg = self.model, self.config
        p = _core.sim.SimulationParams()
        p.control_period = cfg.control_period
        p.robot_dofs = [int(m.jnt_dofadr[self._joint(j.name)]) for j in self.robot.joints]
        actuated = []
        for a in range(m.nu):
            joint = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, m.actuator_trnid[a, 0])
            actuated.append([j.name for j in self.robot.joints].index(joint))
        p.actuated = actuated
        self.actuated = actuated  # the robot joint of each actuator, in ctrl order
        self._actuated_joint_names = [self.robot.joints[a].name for a in actuated]
        mujoco.mj_forward(m, self.data)
        couplings = []
        for c in self.couplings:
            k = _core.sim.Coupling()
            k.robot_body, k.human_body = (
                self._body(c.robot_body),
                self._body(self._human_prefix + c.human_body),
            )
            # The cuff holds the arm where it sits at the start: the attachment point on the arm is
            # the cuff's position expressed in the arm segment's frame.
            R_h = self.data.xmat[k.human_body].reshape(3, 3)
            k.robot_point = np.zeros(3)
            k.human_point = R_h.T @ (self.data.xpos[k.robot_body] - self.data.xpos[k.human_body])
            k.stiffness, k.damping = c.stiffness, c.damping
            k.rotational_stiffness, k.rotational_damping = (
                c.rotational_stiffness,
                c.rotational_damping,
            )
            couplings.append(k)
        p.couplings = couplings
        p.coupling_names = [c.robot_body for c in self.couplings]
        s = cfg.sensors
        sensors = []
        for sensor in self.robot.sensors:
            f = _core.sim.ForceSensorModel()
            f.force_address = self._sensor_address(sensor.name + "_force", sensor.force_address)
            f.torque_address = -1 if sensor.torque_address is None else sensor.torque_address
            f.full_scale = np.asarray(s.full_scale, dtype=float)
            f.noise_std = np.asarray(s.noise_std, dtype=float) if s.noise else np.zeros(6)
            f.bias = np.asarray(s.bias, dtype=float)
            f.adc_bits = s.adc_bits
            f.tare = s.tare
            sensors.append(f)
        p.sensors = sensors
        p.sensor_names = [sensor.name for sensor in self.robot.sensors]
        p.counts_per_revolution = s.counts_per_revolution
        p.gear_ratio = np.full(self.robot.nq, s.gear_ratio)
        p.velocity_cutoff_hz = s.velocity_cutoff_hz
        p.velocity_filter_order = s.velocity_filter_order
        p.delay_samples = s.delay_samples
        p.coulomb_friction = np.full(self.robot.nq, cfg.coulomb_friction)
        # The drives in an emergency stop: the robot's own (models.SafetyModel; empty: none).
        drives = self.robot.safety
        p.short_circuit_damping = np.asarray(drives.short_circuit_damping, dtype=float)
        p.holding_brake_torque = np.asarray(drives.holding_brake_torque, dtype=float)
        p.holding_brake_stiffness = np.asarray(drives.holding_brake_stiffness, dtype=float)
        p.seed = cfg.seed
        p.task_site = self._site(cfg.task_site)
        p.human = self._human_params()
        return p

    def _human_params(self):
        h = _core.sim.HumanModel()
        human = self.config.human
        if human is None:
            return h
        m = self.model
        h.dofs = [int(m.jnt_dofadr[j]) for j in self.human_joints]
        h.endpoint_damping = human.endpoint_damping
        h.voluntary = human.mode == "voluntary"
        h.hand_body = self._body(self._human_prefix + "hand")
        grip = self.model.site_pos[self._site(self._human_prefix + "hand_grip")]
        h.hand_point = np.asarray(grip, dtype=float)
        h.K_m, h.T_m, h.xi_m = human.K_m, human.T_m, human.xi_m
        if self._human_target is not None:
            h.target = self._human_target
        if human.tremor is not None:
            names = [
                mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j).removeprefix(self._human_prefix)
                for j in self.human_joints
            ]
            unknown = set(human.tremor.joints) - set(names)
            if unknown:
                raise ExoctlError(f"tremor joints {sorted(unknown)} are not human joints ({names})")
            h.tremor_hz = human.tremor.frequency_hz
            h.tremor_amplitude = human.tremor.amplitude_nm
            h.tremor_wander_hz = human.tremor.wander_hz
            h.tremor_gain = np.array(
                [1.0 if name in human.tremor.joints else 0.0 for name in names]
            )
        return h

    # --- lookups -----------------------------------------------------------------------
    def _id(self, kind, name):
        index = mujoco.mj_name2id(self.model, kind, name)
        if index < 0:
            raise ExoctlError(
                f"the scene has no {kind.name.removeprefix('mjOBJ_').lower()} '{name}'"
            )
        return index

    def _body(self, name):
        return self._id(mujoco.mjtObj.mjOBJ_BODY, name)

    def _site(self, name):
        return self._id(mujoco.mjtObj.mjOBJ_SITE, name)

    def _joint(self, name):
        return self._id(mujoco.mjtObj.mjOBJ_JOINT, name)

    def _sensor_address(self, name, fallback):
        index = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        return int(self.model.sensor_adr[index]) if index >= 0 else fallback

    # --- accessors (dm_control style) --------------------------------------------------
    def exo_joint_angles(self) -> np.ndarray:
        return self.data.qpos[self.robot_qpos].copy()

    def human_joint_angles(self) -> np.ndarray:
        return self.data.qpos[[self.model.jnt_qposadr[j] for j in self.human_joints]].copy()

    def site_position(self, name: str) -> np.ndarray:
        return self.data.site_xpos[self._site(name)].copy()

    def cuff_wrench(self, sensor: str) -> np.ndarray:
        """Noise-free wrench the cuff side exerts on the robot at `sensor`, sensor frame (6,)."""
        s = self.robot.sensor(sensor)
        index = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, sensor + "_force")
        adr = int(self.model.sensor_adr[index])
        force = -self.data.sensordata[adr : adr + 3]
        torque = np.zeros(3)
        if s.torque_address is not None:
            t_index = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, sensor + "_torque")
            t_adr = int(self.model.sensor_adr[t_index])
            torque = -self.data.sensordata[t_adr : t_adr + 3]
        return np.r_[force, torque]

    # --- running -----------------------------------------------------------------------
    def run(self, controller, duration: float) -> Log:
        """Run `controller` (an exoctl._core.sim controller) for `duration` s; return the log.

        Raises SimulationDiverged, naming the simulated time, when the state blows up.
        """
        steps = int(round(duration / self.config.control_period))
        if steps < 1:
            raise ExoctlError(f"duration {duration} s is shorter than one control period")
        global _run_wall_s
        started = time.perf_counter()
        try:
            result = self._simulation.run(controller, steps)
        except ValueError as e:  # a controller built for another period: one line, before a step
            raise ConfigError(str(e)) from None
        log = Log.from_simulation(
            self._simulation.log(), self._simulation.channels(controller), result
        )
        _run_wall_s += time.perf_counter() - started
        # Names of the columns of the joint channels (q: every joint; tau_*: the actuated ones).
        log.attributes["joint_names"] = [j.name for j in self.robot.joints]
        log.attributes["actuated_joint_names"] = self._actuated_joint_names
        # What a replay needs (exoctl.video): the scene as compiled, and the columns of human/q.
        log.attributes["scene_mjcf"] = self.scene_mjcf
        log.attributes["human_joint_names"] = [
            mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in self.human_joints
        ]
        if result.diverged:
            raise SimulationDiverged(
                f"simulation diverged at t = {result.time:.4f} s ({result.reason})"
            )
        return log

    def set_human_target(self, positions) -> None:
        """The voluntary human's intended hand positions, one per control step (N, 3), m, base
        frame.

        Call before the first run and before supervise(): the simulation is rebuilt with them.
        """
        positions = np.asarray(positions, dtype=float)
        if positions.ndim != 2 or positions.shape[1] != 3 or len(positions) == 0:
            raise ExoctlError(f"human target must have shape (N, 3), got {positions.shape}")
        self._human_target = np.ascontiguousarray(positions.T)
        self._simulation = _core.sim.Simulation(self.model, self.data, self._params())

    def supervise(self, safety, faults=()) -> None:
        """Put a safety supervisor between the controller and the actuators and inject faults.

        safety : exoctl._core.SafetyParams or None (no supervisor, faults still injected), for
            this plant's robot, actuators and sensors (exoctl.core_params.safety_params).
        faults : FaultSpec sequence; a spasm without an explicit index acts on the human elbow.
        Call again after replacing the simulation; the supervisor's state carries across runs.
        """
        if safety is not None:
            supervisor = _core.SafetySupervisor(safety)
            try:
                self._simulation.set_supervisor(supervisor, str(self.robot.mjcf_path))
            except ValueError as e:
                raise ExoctlError(f"safety: {e}") from None
        names = [
            mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_JOINT, j).removeprefix(
                self._human_prefix
            )
            for j in self.human_joints
        ]
        injections = []
        for f in faults:
            index = None
            if f.kind == "spasm" and f.index == 0 and "elbow_flexion" in names:
                index = names.index("elbow_flexion")
            injections.append(f.injection(index))
        try:
            self._simulation.set_faults(injections)
        except ValueError as e:
            raise ExoctlError(str(e)) from None

    def safety_faults(self) -> list[dict]:
        """The supervisor's fault ring, oldest first.

        Each entry: cycle, time, kind, index, value, limit, action.
        """
        return self._simulation.safety_faults()

    def raw_step_rate(self, steps: int = 20000) -> float:
        """Plain mj_step calls per second on this scene (a copy of the current state)."""
        return _core.sim.raw_step_rate(self.model, self.data, steps)

    @property
    def substeps(self) -> int:
        return self._simulation.substeps
