"""What Eq. (17)'s +f puts on each joint, against what the cuffs put there (issue 26, part 5).

    .venv/bin/python benchmarks/feedthrough_torques.py RUN_FOLDER [METHOD]

RUN_FOLDER: an `exoctl run exoul7-admittance-feedthrough --out RUN_FOLDER` (METHOD: which of its
logged methods; a run of one method has one log, "run"). From the log, per joint, the RMS over
the run of
  - cuffs: sum_i J_i^T W_i, each sensor's measured wrench W_i (base axes, about the sensor) through
    the Jacobian of its own frame, which moves only with the joints proximal to its link: the
    torque the user puts on the joints through the three sensors;
  - +f, fused: -J_1^T f_d, f_d = [f_0; tau_0] of the controller (about the task frame): what the
    fused feedthrough adds;
  - +f, end effector: -J_1^T W_3 of the handle sensor (at the task frame): Eq. (2)'s f;
and what each feedthrough leaves of the cuffs' torque (cuffs + feedthrough; zero is a complete
cancellation). Pinocchio's frame Jacobians (LOCAL_WORLD_ALIGNED), not the controller's.
"""

import sys

import numpy as np
import pinocchio as pin

from exoctl import models, scenarios
from exoctl.scenarios.kinds.common import EXO_SENSORS


def joint_torques(log, robot):
    """(cuffs, fused +f, end-effector +f), each (N, 7) N m, at every logged sample."""
    model = robot.pinocchio_model()
    data = model.createData()
    frames = [model.getFrameId(name) for name in (*EXO_SENSORS, "end_effector")]
    q = log["q"]
    wrenches = [log[f"sensors/{name}/wrench_measured"] for name in EXO_SENSORS]
    fused = log["controller/wrench_base"]
    out = np.zeros((3, len(q), model.nv))
    for k in range(len(q)):
        pin.computeJointJacobians(model, data, q[k])  # and the joint placements
        pin.updateFramePlacements(model, data)
        jacobians = [pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED) for f in frames]
        base = []
        for f, w in zip(frames, wrenches, strict=False):
            R = data.oMf[f].rotation
            base.append(np.r_[R @ w[k, :3], R @ w[k, 3:]])
        out[0, k] = sum(J.T @ b for J, b in zip(jacobians, base, strict=False))
        out[1, k] = -jacobians[-1].T @ fused[k]
        out[2, k] = -jacobians[-1].T @ base[2]
    return out


def rms(x):
    return np.sqrt(np.mean(x**2, axis=0))


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print("usage: feedthrough_torques.py RUN_FOLDER [METHOD]", file=sys.stderr)
        return 2
    logs = scenarios.load_run_logs(argv[0])
    method = argv[1] if len(argv) > 1 else next(iter(logs))
    if method not in logs:
        print(f"feedthrough_torques: {argv[0]} has no method {method}", file=sys.stderr)
        return 2
    robot = models.load("exo-ul7")
    cuffs, fused, end_effector = joint_torques(logs[method], robot)
    rows = {
        "cuffs, sum J_i^T W_i": cuffs,
        "+f fused, -J_1^T f_d": fused,
        "+f end effector, -J_1^T W_3": end_effector,
        "left by +f fused": cuffs + fused,
        "left by +f end effector": cuffs + end_effector,
    }
    print("| joint torque RMS (N m) | " + " | ".join(f"joint {j + 1}" for j in range(7)) + " |")
    print("|---|" + "---|" * 7)
    for label, x in rows.items():
        print(f"| {label} | " + " | ".join(f"{v:.3g}" for v in rms(x)) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
