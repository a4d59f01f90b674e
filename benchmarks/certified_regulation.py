"""Theorem 1's regulation with certified gains on the L-Exos, in MuJoCo (issue 5): every start
inside the proof's ball converges, for Eq. (19) and for Eq. (25) with g_hat = 0.9 g.

    .venv/bin/python benchmarks/certified_regulation.py [--starts N]

mj_step at 1 kHz with the C++ TaskSpacePid and no torque limit (Theorem 1 has no saturation),
gains from `theorem1.propose` on the box q_goal +- 0.25 rad, starts drawn uniformly in the box
and kept when inside sigma. Prints, per variant, the largest final task error, augmented-row
error and joint speed after 10 s over N starts (default 20). tests/test_design.py runs the same
with 4 starts.
"""

import argparse

import mujoco
import numpy as np

from exoctl import _core, models
from exoctl.design import theorem1
from exoctl.params import make

Q_GOAL = np.array([0.0, 0.3, 0.0, 1.2])
VARIANTS = {"eq19": None, "eq25": 0.9}  # g_hat = scale g in Eq. (25); None: Eq. (19)


def certified(variant):
    """(robot, task, design, proposed gains, k_g) for the variant on the box Q_GOAL +- 0.25."""
    robot = models.load("l-exos")
    task = theorem1.make_task(robot, center=Q_GOAL)
    ws = theorem1.make_workspace(
        robot, task, lower=Q_GOAL - 0.25, upper=Q_GOAL + 0.25, singularity_fraction=0.0
    )
    design = theorem1.estimate(task, ws, samples=20_000, seed=5).design
    scale = VARIANTS[variant]
    k_g = design["k_g"] if scale is None else abs(1 - scale) * design["k_g"]
    # A Kp above the minimum, for an integral time constant of about 1.5 s.
    return robot, task, design, theorem1.propose(design, task.n, kp=20_000.0, k_g=k_g), k_g


def starts(robot, task, sigma, count, seed=7):
    """`count` starts drawn uniformly in the box, those inside the proof's ball sigma."""
    rng = np.random.default_rng(seed)
    kept = []
    while len(kept) < count:
        q0 = Q_GOAL + rng.uniform(-0.25, 0.25, task.n)
        if distance(robot, task, q0, Q_GOAL) <= sigma:
            kept.append(q0)
    return kept


def distance(robot, task, q_start, q_goal):
    """The task frame's distance between the two joint positions (m)."""
    kin = _core.Kinematics(str(robot.mjcf_path), [task.frame])
    ks = _core.KinematicsState(kin)
    q = task.q_fixed.copy()
    ends = []
    for qa in (q_start, q_goal):
        q[list(task.dof)] = qa
        kin.update(q, ks)
        ends.append(ks.position(0).copy())
    return np.linalg.norm(ends[1] - ends[0])


def regulate(robot, task, gains_, q_start, q_goal, gravity_scale, seconds=10.0):
    """mj_step at 1 kHz with the C++ TaskSpacePid (Eq. 19, or Eq. 25 with g_hat = scale g)."""
    m = robot.mj_model
    m.opt.timestep = 1e-3
    m.actuator_ctrllimited[:] = 0  # Theorem 1 has no saturation
    d = mujoco.MjData(m)
    kin = _core.Kinematics(str(robot.mjcf_path), [task.frame])
    ks = _core.KinematicsState(kin)
    idx = list(task.dof)
    comp = gravity_scale is not None
    pid = _core.TaskSpacePid(
        task.n,
        make(
            _core.TaskSpacePidParams,
            dt=1e-3,
            Kp=np.array(gains_["Kp"]),
            Ki=np.array(gains_["Ki"]),
            Kd=np.array(gains_["Kd"]),
            torque_limit=np.full(task.n, np.inf),
            task=_core.TaskKind.position,
            gravity_compensation=comp,
            augmentation=make(_core.AugmentedTaskSpaceParams, b=task.b),
        ),
    )
    d.qpos[:] = task.q_fixed
    d.qpos[idx] = q_goal
    kin.update(d.qpos, ks)
    goal = ks.position(0).copy()
    d.qpos[idx] = q_start
    kin.update(d.qpos, ks)
    initial = np.linalg.norm(goal - ks.position(0))
    state, out = pid.make_state(), pid.make_output()
    gravity = None
    for _ in range(int(seconds / 1e-3)):
        kin.update(d.qpos, ks)
        J = np.asarray(ks.jacobian(0))[:, idx]
        if comp:
            saved = d.qvel.copy()
            d.qvel[:] = 0
            mujoco.mj_forward(m, d)
            gravity = gravity_scale * d.qfrc_bias[idx]
            d.qvel[:] = saved
        pid.update(
            ks.position(0), ks.rotation(0), J, d.qvel[idx], goal, state, out, gravity=gravity
        )
        d.ctrl[:] = out.tau
        mujoco.mj_step(m, d)
    kin.update(d.qpos, ks)
    return (
        initial,
        np.linalg.norm(goal - ks.position(0)),
        abs(out.error[3]),
        np.abs(d.qvel[idx]).max(),
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=20)
    args = parser.parse_args()
    print("| variant | starts | final error max (m) | augmented row max | speed max (rad/s) |")
    print("|---|---|---|---|---|")
    for variant, scale in VARIANTS.items():
        robot, task, _, proposed, _ = certified(variant)
        runs = [
            regulate(robot, task, proposed, q0, Q_GOAL, scale)
            for q0 in starts(robot, task, proposed["sigma"], args.starts)
        ]
        final, aug, speed = (max(r[i] for r in runs) for i in (1, 2, 3))
        print(f"| {variant} | {len(runs)} | {final:.3g} | {aug:.3g} | {speed:.3g} |")


if __name__ == "__main__":
    main()
