"""`exoctl bench`: per-step time of the control core, in C++, through Python, and against numpy.

The pipeline timed is the seed 000 step on the EXO-UL7: kinematics of the task frame and three
sensor frames, fusion of three 6-axis sensors, PID admittance (Eqs. 14-15), augmented task-space
PID (Eqs. 3-4, 17-19) and torque saturation. The numpy version is the same step written plainly
with pinocchio's Python bindings (NumpyAdmittancePipeline); a test checks that both compute the
same torque.
"""

from __future__ import annotations

import json
import os
import platform
import time

import numpy as np

SENSORS = ["upper_arm_sensor", "forearm_sensor", "handle_sensor"]


def build_pipeline(gravity_compensation: bool = False):
    """The benchmark's EXO-UL7 robot, pipeline Params and pipeline (C++)."""
    from exoctl import _core, models
    from exoctl.params import make

    robot = models.load("exo-ul7")
    params = make(
        _core.TaskSpacePipelineParams,
        task_frame="end_effector",
        sensor_frames=SENSORS,
        fusion=make(
            _core.WrenchFusionParams,
            force_weights=np.ones(3),
            torque_weights=np.ones(3),
            moment_arm=[True, True, False],
        ),
        reference=_core.ReferenceKind.pid_admittance,
        admittance=make(
            _core.PidAdmittanceParams,
            dt=1e-3,
            B=np.full(6, 0.01),
            D=np.full(6, 0.002),
            M=np.full(6, 1e-4),
            derivative_cutoff_hz=20.0,
            bounds=make(_core.ReferenceBounds, velocity_limit=np.full(6, 0.5)),
        ),
        controller=make(
            _core.TaskSpacePidParams,
            dt=1e-3,
            Kp=np.full(7, 400.0),
            Ki=np.full(7, 20.0),
            Kd=np.full(7, 15.0),
            torque_limit=robot.torque_limits,
            integral_limit=np.full(7, 5.0),
            gravity_compensation=gravity_compensation,
            augmentation=make(_core.AugmentedTaskSpaceParams, b=np.eye(7)[6]),
        ),
    )
    return robot, params, _core.TaskSpacePipeline(str(robot.mjcf_path), params)


def lexos_sliding_mode():
    """Seed 003's controller with its Sec. VI gains on the 4 actuated L-Exos joints."""
    from exoctl import _core
    from exoctl.params import make

    n = 4
    return _core.SlidingModeForcePosition(
        n,
        make(
            _core.SlidingModeParams,
            dt=3e-4,
            Kd=np.full(n, 10.0),
            alpha1=np.full(n, 25.0),
            gamma1=np.full(n, 0.5),
            alpha2=4.0,
            gamma2=0.01,
            rho_position=200.0,
            rho_force=200.0,
            eta=3.1,
            beta=0.8,
            mu=10.0,
            force_control=True,
            torque_limit=np.full(n, 30.0),
            use_time_base_generator=True,
            time_base_generator=make(
                _core.TimeBaseGeneratorParams, convergence_time=1.0, alpha0=1.5
            ),
        ),
    )


class NumpyAdmittancePipeline:
    """The benchmark pipeline in plain numpy + pinocchio's Python bindings (no gravity term)."""

    def __init__(self, robot):
        import pinocchio as pin

        self.pin = pin
        self.model = robot.pinocchio_model()
        self.data = self.model.createData()
        self.frames = [
            self.model.getFrameId(name, pin.FrameType.OP_FRAME)
            for name in ["end_effector", *SENSORS]
        ]
        self.dt = 1e-3
        self.B, self.D, self.M = np.full(6, 0.01), np.full(6, 0.002), np.full(6, 1e-4)
        self.velocity_limit = 0.5
        w_dt = 2 * np.pi * 20.0 * self.dt
        self.pole, self.gain = (2 - w_dt) / (2 + w_dt), 2 * 2 * np.pi * 20.0 / (2 + w_dt)
        self.Kp, self.Ki, self.Kd = np.full(7, 400.0), np.full(7, 20.0), np.full(7, 15.0)
        self.integral_limit = 5.0
        self.torque_limit = robot.torque_limits
        self.b = np.eye(7)[6]
        self.threshold, self.damping_max = 1e-3, 0.05

    def reset(self, q):
        pin = self.pin
        pin.framesForwardKinematics(self.model, self.data, q)
        pose = self.data.oMf[self.frames[0]]
        self.R0 = pose.rotation.copy()
        self.x = np.r_[pose.translation, np.zeros(3)]
        self.f_prev = np.zeros(6)
        self.f_int = np.zeros(6)
        self.f_der = np.zeros(6)
        self.v_prev = np.zeros(6)
        self.xi = np.zeros(7)
        self.x_a = 0.0

    def update(self, q, dq, forces, torques):
        pin, model, data = self.pin, self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        p = data.oMf[self.frames[0]].translation
        R = data.oMf[self.frames[0]].rotation
        J1 = pin.getFrameJacobian(model, data, self.frames[0], pin.LOCAL_WORLD_ALIGNED)
        f0, t0 = np.zeros(3), np.zeros(3)
        for i, arm in enumerate((True, True, False)):
            pose = data.oMf[self.frames[1 + i]]
            f = pose.rotation @ forces[:, i]
            t = pose.rotation @ torques[:, i]
            if arm:
                t = t + np.cross(pose.translation, f)
            f0 += f
            t0 += t
        wrench = np.r_[f0, t0]
        # PID admittance, Tustin (as admittance.hpp), velocity bound.
        f_int = self.f_int + 0.5 * self.dt * (wrench + self.f_prev)
        self.f_der = self.pole * self.f_der + self.gain * (wrench - self.f_prev)
        v = np.clip(
            self.B * wrench + self.D * f_int + self.M * self.f_der,
            -self.velocity_limit,
            self.velocity_limit,
        )
        self.x = self.x + 0.5 * self.dt * (v + self.v_prev)
        self.f_int, self.f_prev, self.v_prev = f_int, wrench, v
        # Augmented Jacobian with the damped inverse of task_space.hpp.
        gram = J1 @ J1.T
        w = np.sqrt(max(np.linalg.det(gram), 0.0))
        if w < self.threshold:
            gram = gram + self.damping_max**2 * (1 - w / self.threshold) ** 2 * np.eye(6)
        h = self.b - J1.T @ np.linalg.solve(gram, J1 @ self.b)
        J = np.vstack([J1, h])
        # Task-space PID.
        R_d = pin.exp3(self.x[3:]) @ self.R0
        self.x_a += self.dt * h @ dq
        error = np.r_[self.x[:3] - p, pin.log3(R_d @ R.T), -self.x_a]
        error_rate = np.r_[v, 0.0] - J @ dq
        # Eq. (19): xi integrates whether or not the torque saturates (no anti-windup).
        self.xi = np.clip(
            self.xi + self.dt * self.Ki * error, -self.integral_limit, self.integral_limit
        )
        tau = J.T @ (self.Kp * error + self.xi + self.Kd * error_rate)
        if not np.all(np.isfinite(tau)):
            return np.zeros(7)
        return np.clip(tau, -self.torque_limit, self.torque_limit)


def samples(robot, count: int, seed: int = 0):
    """A smooth joint trajectory and sensor wrenches of plausible size, cycled by the loops."""
    rng = np.random.default_rng(seed)
    t = np.arange(count) * 1e-3
    middle = 0.5 * (robot.joint_lower + robot.joint_upper)
    span = 0.25 * (robot.joint_upper - robot.joint_lower)
    phase = rng.uniform(0, 2 * np.pi, 7)
    q = middle + span * np.sin(2 * np.pi * 0.5 * t[:, None] + phase)
    dq = span * 2 * np.pi * 0.5 * np.cos(2 * np.pi * 0.5 * t[:, None] + phase)
    forces = rng.normal(scale=2.0, size=(count, 9))
    torques = rng.normal(scale=0.05, size=(count, 9))
    return q, dq, forces, torques


def interruptions(seconds: float = 0.2, gap_ns: int = 5000) -> int:
    """Gaps longer than gap_ns between back-to-back clock reads in `seconds` on this CPU."""
    clock = time.perf_counter_ns
    count, previous = 0, clock()
    end = previous + int(seconds * 1e9)
    while previous < end:
        now = clock()
        if now - previous > gap_ns:
            count += 1
        previous = now
    return count


def pin_to_quietest_cpu(cpu: int | None) -> dict:
    """Pin this process to `cpu`, or to the allowed CPU with the fewest interruptions.

    A real-time control thread runs pinned to a quiet core; on a shared or virtual machine the
    cores differ a lot (on the 2-core VM this was written on, one core showed thousands of >5 us
    interruptions a second and the other a few), and the tails of the timings follow them.
    """
    allowed = sorted(os.sched_getaffinity(0))
    if cpu is not None and cpu not in allowed:
        raise ValueError(f"--cpu must be one of {allowed}, got {cpu}")
    probes = {}
    for candidate in allowed if cpu is None else [cpu]:
        os.sched_setaffinity(0, {candidate})
        probes[candidate] = interruptions()
    chosen = cpu if cpu is not None else min(probes, key=lambda c: probes[c])
    os.sched_setaffinity(0, {chosen})
    return {"cpu": chosen, "interruptions_over_5us_per_0.2s": probes}


# The spread of a measurement: the medians of this many consecutive blocks of its steps.
BLOCKS = 5
# The numpy step is ~100x the C++ one (BENCHMARKS.md): it runs this fraction of the steps, so
# that it does not take most of the run's time.
NUMPY_STEP_FRACTION = 10


def stats(ns: np.ndarray) -> dict:
    us = np.asarray(ns) / 1000.0
    blocks = [float(np.median(b)) for b in np.array_split(us, BLOCKS)]
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "p99_9_us": float(np.percentile(us, 99.9)),
        "block_median_min_us": min(blocks),
        "block_median_max_us": max(blocks),
        "steps": int(us.size),
    }


def run(steps: int = 100_000, cpu: int | None = None) -> dict:
    from exoctl import _core, _devtools, models
    from exoctl.params import make

    placement = pin_to_quietest_cpu(cpu)
    robot, _, pipeline = build_pipeline()
    pool = min(steps, 10_000)
    q, dq, forces, torques = samples(robot, pool)
    report = {
        "machine": {
            "cpu_count": os.cpu_count(),
            "python": platform.python_version(),
            "processor": platform.processor() or platform.machine(),
            **placement,
        }
    }

    # C++: timing loops inside the extension.
    cpp = _devtools.benchmark_pipeline(pipeline, q, dq, forces, torques, steps)
    report["cpp"] = {name: stats(values) for name, values in cpp.items()}
    _, _, gravity_pipeline = build_pipeline(gravity_compensation=True)
    report["cpp"]["pipeline_gravity_compensated"] = stats(
        _devtools.benchmark_pipeline(gravity_pipeline, q, dq, forces, torques, steps)["pipeline"]
    )
    report["cpp"]["impedance_filter"] = stats(
        _devtools.benchmark_impedance_filter(
            _core.ImpedanceFilter(
                make(
                    _core.ImpedanceFilterParams,
                    dt=1e-3,
                    M=np.full(6, 1.0),
                    B=np.full(6, 20.0),
                    D=np.full(6, 100.0),
                )
            ),
            steps,
        )
    )
    report["cpp"]["sliding_mode_4dof"] = stats(
        _devtools.benchmark_sliding_mode(lexos_sliding_mode(), steps)
    )
    report["cpp"]["velocity_observer_5dof"] = stats(
        _devtools.benchmark_velocity_observer(
            str(models.load("l-exos").mjcf_path), 3e-4, 10.0, "handle_sensor", steps
        )
    )

    # Through Python: one bound call per step.
    state, output = _core.TaskSpacePipelineState(pipeline), _core.TaskSpacePipelineOutput(pipeline)
    pipeline.reset(q[0], state)
    force_cols = forces.reshape(pool, 3, 3).transpose(0, 2, 1)
    torque_cols = torques.reshape(pool, 3, 3).transpose(0, 2, 1)
    force_arrays = [np.ascontiguousarray(f) for f in force_cols]
    torque_arrays = [np.ascontiguousarray(t) for t in torque_cols]
    clock = time.perf_counter_ns
    times = np.full(steps, 0.0)  # written now: no page fault inside a timed step
    for k in range(steps):
        i = k % pool
        start = clock()
        pipeline.update(q[i], dq[i], force_arrays[i], torque_arrays[i], state, output)
        times[k] = clock() - start
    report["python"] = {"pipeline": stats(times)}

    # numpy + pinocchio Python bindings.
    reference = NumpyAdmittancePipeline(robot)
    reference.reset(q[0])
    times = np.full(steps // NUMPY_STEP_FRACTION, 0.0)
    for k in range(times.size):
        i = k % pool
        start = clock()
        reference.update(q[i], dq[i], force_arrays[i], torque_arrays[i])
        times[k] = clock() - start
    report["numpy"] = {"pipeline": stats(times)}
    report["speedup_cpp_over_numpy"] = (
        report["numpy"]["pipeline"]["median_us"] / report["cpp"]["pipeline"]["median_us"]
    )
    report["speedup_python_bound_over_numpy"] = (
        report["numpy"]["pipeline"]["median_us"] / report["python"]["pipeline"]["median_us"]
    )
    return report


def format_report(report: dict) -> str:
    machine = report["machine"]
    lines = [
        f"pinned to CPU {machine['cpu']} (interruptions > 5 us in 0.2 s, per CPU: "
        f"{machine['interruptions_over_5us_per_0.2s']})",
        f"{'stage':34s} {'median us':>10s} {f'{BLOCKS} blocks':>15s} {'p99 us':>9s} "
        f"{'p99.9 us':>9s} {'steps':>8s}",
    ]
    for section in ("cpp", "python", "numpy"):
        for name, s in report[section].items():
            lines.append(
                f"{section + ' ' + name:34s} {s['median_us']:10.3f} "
                f"{s['block_median_min_us']:7.3f}-{s['block_median_max_us']:<7.3f} "
                f"{s['p99_us']:9.3f} {s['p99_9_us']:9.3f} {s['steps']:8d}"
            )
    lines.append(
        f"C++ pipeline is {report['speedup_cpp_over_numpy']:.1f}x faster than numpy "
        f"(through Python: {report['speedup_python_bound_over_numpy']:.1f}x)"
    )
    return "\n".join(lines)


def main(steps: int, as_json: bool, cpu: int | None = None) -> int:
    report = run(steps, cpu)
    print(json.dumps(report, indent=2) if as_json else format_report(report))
    return 0


def exo_admittance_plant(seconds: float):
    """EXO-UL7 + voluntary human reaching, fused 3-sensor PID admittance: the seed 000 loop."""
    from exoctl import _core, sim

    q0 = (0.3, 0.4, 0.0, 1.2, 0.0, 0.0, 0.0)
    plant = sim.Plant(
        sim.PlantConfig(
            robot="exo-ul7",
            q0=q0,
            human=sim.HumanConfig(mode="voluntary", tremor=sim.TremorConfig()),
        )
    )
    robot, _, pipeline = build_pipeline(gravity_compensation=True)
    start = plant.site_position("human_hand_grip")
    dt = plant.config.control_period
    steps = int(round(seconds / dt))
    moves = int(np.ceil(seconds / 2.0))
    _, target, _ = sim.back_and_forth(start, start + np.array([0.08, 0.04, 0.06]), 2.0, moves, dt)
    plant.set_human_target(target[:steps])
    return plant, _core.PipelineController(pipeline)


def run_sim(seconds: float = 5.0, repeats: int = 3) -> dict:
    """Closed-loop physics steps per second against plain mj_step on the same scene, alternated."""
    plant, controller = exo_admittance_plant(seconds * repeats)
    rows = []
    for _ in range(repeats):
        raw = plant.raw_step_rate(int(seconds / plant.config.timestep))
        log = plant.run(controller, seconds)
        loop = log.attributes["steps"] * plant.substeps / log.attributes["wall_time_s"]
        rows.append({"raw_steps_per_s": raw, "loop_steps_per_s": loop, "ratio": loop / raw})
    ratios = [r["ratio"] for r in rows]
    return {
        "scene": "exo-ul7 + voluntary human with tremor, 3 cuffs, PID admittance + task PID",
        "timestep_s": plant.config.timestep,
        "control_period_s": plant.config.control_period,
        "substeps": plant.substeps,
        "nv": plant.model.nv,
        "runs": rows,
        "median_ratio": float(np.median(ratios)),
        "realtime_factor": float(
            np.median([r["loop_steps_per_s"] for r in rows]) * plant.config.timestep
        ),
    }
