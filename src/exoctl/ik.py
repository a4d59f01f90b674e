"""Offline inverse kinematics: the joint reference of a Cartesian task (seed 003 leaves it out).

Damped least squares on pinocchio's frame Jacobian, over the actuated joints, with a null-space
pull toward mid-range and the joint limits enforced; each point starts from the previous
solution so a path yields a continuous joint trajectory. Solutions are kept per process (the
last few distinct paths), so the cases of a study that share a reference path solve it once.
"""

from __future__ import annotations

import numpy as np

from exoctl.errors import ExoctlError


class IKError(ExoctlError, ValueError):
    """A target of the path could not be reached within the joint limits."""


def solve_path(
    robot,
    frame: str,
    positions: np.ndarray,
    q0: np.ndarray | None = None,
    damping: float = 1e-6,
    tolerance: float = 1e-9,
    iterations: int = 200,
) -> np.ndarray:
    """Joint configurations that put ``frame`` at each of ``positions``.

    Parameters
    ----------
    robot : exoctl.models.RobotModel
    frame : str
        Site (or body) whose origin follows the path.
    positions : ndarray, shape (N, 3)
        Path points in the base frame, m.
    q0 : ndarray, shape (nq,), optional
        Start of the search for the first point (default: mid-range).
    damping : float
        lambda^2 of the damped pseudo-inverse J^T (J J^T + lambda^2 I)^-1.
    tolerance : float
        Largest position residual accepted, m.

    Returns
    -------
    ndarray, shape (N, nq)
        Passive joints keep their q0 value.

    Raises
    ------
    IKError
        When a point is left with a residual above ``tolerance``.
    """
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    if positions.shape[1] != 3:
        raise IKError(f"positions must have shape (N, 3), got {positions.shape}")
    # The model file names the robot: the key holds its path, its contents and the arguments.
    key = (
        str(robot.mjcf_path),
        robot.mjcf_path.stat().st_mtime_ns,
        frame,
        positions.tobytes(),
        None if q0 is None else np.asarray(q0, dtype=float).tobytes(),
        damping,
        tolerance,
        iterations,
    )
    if key not in _SOLVED:
        if len(_SOLVED) >= _KEEP:
            del _SOLVED[next(iter(_SOLVED))]
        _SOLVED[key] = _solve(robot, frame, positions, q0, damping, tolerance, iterations)
    return _SOLVED[key].copy()


_SOLVED: dict = {}
_KEEP = 8


def _solve(robot, frame, positions, q0, damping, tolerance, iterations):
    import pinocchio as pin

    model = robot.pinocchio_model()
    data = model.createData()
    frame_id = _frame_id(pin, model, frame)
    lower, upper = robot.joint_lower, robot.joint_upper
    middle = np.where(np.isfinite(lower + upper), 0.5 * (lower + upper), 0.0)
    active = np.array([j.dof_index for j in robot.actuated_joints])
    q = middle.copy() if q0 is None else np.asarray(q0, dtype=float).copy()
    result = np.empty((len(positions), robot.nq))
    # Hoisted out of the loop (most points converge in one step, so the loop's overhead is
    # most of the cost): the same numbers as computed inside it.
    damping_3 = damping * np.eye(3)
    identity = np.eye(len(active))
    no_pull = np.zeros(len(active))
    lower_active, upper_active, middle_active = lower[active], upper[active], middle[active]
    for k, target in enumerate(positions):
        residual = None  # the norm of the error at q, while q has not moved since
        for _ in range(iterations):
            error = target - _frame_position(pin, model, data, q, frame_id)
            norm = np.linalg.norm(error)
            if norm < tolerance:
                residual = norm
                break
            J = pin.computeFrameJacobian(model, data, q, frame_id, pin.LOCAL_WORLD_ALIGNED)[
                :3, active
            ]
            pseudo_inverse = J.T @ np.linalg.inv(J @ J.T + damping_3)
            # The pull toward mid-range picks the member of the self-motion family; it is
            # switched off for the last digits, which it would otherwise bias.
            pull = no_pull
            if norm > 1e-4:
                pull = (identity - pseudo_inverse @ J) @ (0.1 * (middle_active - q[active]))
            q[active] = np.clip(
                q[active] + pseudo_inverse @ error + pull, lower_active, upper_active
            )
        if residual is None:
            residual = np.linalg.norm(target - _frame_position(pin, model, data, q, frame_id))
        if residual > tolerance:
            raise IKError(
                f"point {k} {np.round(target, 4).tolist()} m of the path is out of reach of "
                f"'{frame}' within the joint limits (residual {residual:.3g} m)"
            )
        result[k] = q
    return result


def _frame_position(pin, model, data, q, frame_id):
    """The frame's origin at q: the joints' placements, then this one frame's (what
    framesForwardKinematics gives it, without placing every other frame)."""
    pin.forwardKinematics(model, data, q)
    return pin.updateFramePlacement(model, data, frame_id).translation


def _frame_id(pin, model, frame: str) -> int:
    for kind in (pin.FrameType.OP_FRAME, pin.FrameType.BODY):
        if model.existFrame(frame, kind):
            return model.getFrameId(frame, kind)
    raise IKError(f"unknown frame '{frame}'")
