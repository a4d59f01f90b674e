"""A short closed-loop demonstration on every shipped model (what `make demo` runs for now).

Each robot follows a minimum-jerk joint trajectory under joint PD with gravity compensation
(pinocchio's g(q) from the same MJCF) in MuJoCo; the end-effector pose from the C++ kinematics is
checked against MuJoCo's site at the end.
"""

from __future__ import annotations

import numpy as np

from exoctl import models


def minimum_jerk(q0: np.ndarray, q1: np.ndarray, t: float, duration: float) -> np.ndarray:
    """Flash-Hogan minimum-jerk interpolation, q0 + (q1 - q0)(10 s^3 - 15 s^4 + 6 s^5)."""
    s = min(max(t / duration, 0.0), 1.0)
    return q0 + (q1 - q0) * (10 * s**3 - 15 * s**4 + 6 * s**5)


def run_robot(name: str, duration: float = 2.0, control_period: float = 1e-3) -> dict:
    import mujoco
    import pinocchio as pin

    robot = models.load(name)
    m = robot.mj_model
    data = mujoco.MjData(m)
    pin_model = pin.buildModelFromMJCF(str(robot.mjcf_path))
    pin_data = pin_model.createData()
    kinematics = robot.kinematics(["end_effector"])
    from exoctl import _core

    state = _core.KinematicsState(kinematics)

    lower, upper = robot.joint_lower, robot.joint_upper
    q_start = np.clip(np.zeros(robot.nq), lower, upper)
    q_goal = lower + 0.5 * (upper - lower)
    actuated = np.array([j.actuated for j in robot.joints])
    q_goal[~actuated] = q_start[~actuated]
    data.qpos[:] = q_start
    mujoco.mj_forward(m, data)

    # Gains scaled by each joint's own inertia (natural frequency 30 rad/s, critical damping):
    # one gain for all joints would make the light wrist joints unstable at this period.
    inertia = np.diag(pin.crba(pin_model, pin_data, q_goal))
    omega = 30.0
    kp, kd = inertia * omega**2, 2.0 * inertia * omega
    substeps = max(1, round(control_period / m.opt.timestep))
    errors = []
    for k in range(round(duration / control_period)):
        q_ref = minimum_jerk(q_start, q_goal, k * control_period, 0.75 * duration)
        q, dq = data.qpos.copy(), data.qvel.copy()
        tau = pin.computeGeneralizedGravity(pin_model, pin_data, q) + kp * (q_ref - q) - kd * dq
        tau = np.clip(tau, -robot.torque_limits, robot.torque_limits)
        data.ctrl[:] = tau[actuated]
        for _ in range(substeps):
            mujoco.mj_step(m, data)
        errors.append(np.abs(q_ref - data.qpos)[actuated].max())

    kinematics.update(data.qpos.copy(), state)
    mujoco.mj_kinematics(m, data)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    return {
        "robot": name,
        "dof": robot.nq,
        "actuated": int(actuated.sum()),
        "max_error_deg": float(np.degrees(max(errors))),
        "final_error_deg": float(np.degrees(errors[-1])),
        "end_effector_m": state.position(0),
        "kinematics_gap_m": float(np.abs(state.position(0) - data.site_xpos[site]).max()),
    }


def main() -> int:
    print("exoctl demo: joint PD + gravity compensation along a 1.5 s minimum-jerk move, 2 s in MuJoCo")
    for name in models.shipped():
        r = run_robot(name)
        x, y, z = r["end_effector_m"]
        print(
            f"  {r['robot']:8s} {r['dof']} joints ({r['actuated']} actuated): "
            f"max tracking error {r['max_error_deg']:.3f} deg, final {r['final_error_deg']:.4f} deg; "
            f"end effector at ({x:+.3f}, {y:+.3f}, {z:+.3f}) m, "
            f"C++ kinematics vs MuJoCo {r['kinematics_gap_m']:.1e} m"
        )
    return 0
