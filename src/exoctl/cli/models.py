"""exoctl models: list, show, check and generate models."""

from __future__ import annotations

import math
import sys

from exoctl.cli._common import print_listing
from exoctl.errors import ExoctlError


def _models_list(args) -> int:
    from exoctl import models

    return print_listing(models.shipped(), 10)


def _models_show(args) -> int:
    from exoctl import models

    robot = models.load(args.model)
    print(f"model {robot.name}: {robot.mjcf_path}")
    print(
        f"total moving mass {robot.total_mass:.3f} kg, {robot.nq} joints "
        f"({len(robot.actuated_joints)} actuated, {len(robot.passive_joints)} passive)"
    )
    print(f"  {'joint':20s} {'kind':8s} {'range (deg)':>20s} {'torque limit (N m)':>19s}")
    for j in robot.joints:
        lo, hi = (math.degrees(v) for v in j.range)
        limit = (
            "-"
            if not j.actuated
            else ("unlimited" if math.isinf(j.torque_limit) else f"{j.torque_limit:g}")
        )
        print(
            f"  {j.name:20s} {'actuated' if j.actuated else 'passive':8s} "
            f"{f'[{lo:.1f}, {hi:.1f}]':>20s} {limit:>19s}"
        )
    print("sensors:" if robot.sensors else "sensors: none")
    for s in robot.sensors:
        print(
            f"  {s.name:20s} {s.axes}-axis "
            f"{'force/torque' if s.axes == 6 else 'force'} on body {s.body}"
        )
    print("sites: " + ", ".join(robot.sites))
    return 0


def _models_check(args) -> int:
    from exoctl import models
    from exoctl.models.robot import largest_gap

    if args.configurations < 1:
        raise ExoctlError(f"--configurations must be >= 1, got {args.configurations}")
    for name in args.model:
        gap, what, _ = largest_gap(models.load(name), configurations=args.configurations, seed=1)
        print(
            f"{name}: largest difference {gap:.3g} ({what}) "
            f"over {args.configurations} configurations"
        )
    return 0


def _models_human_arm(args) -> int:
    from exoctl import models

    params = models.HumanArmParams(
        height_m=args.height,
        mass_kg=args.mass,
        sex=args.sex,
        joint_stiffness=args.stiffness,
        joint_damping=args.damping,
    )
    if args.out is None:
        sys.stdout.write(models.human_arm_mjcf(params))
    else:
        path = models.write_human_arm(params, args.out)
        print(f"wrote {path}")
    return 0


def add(commands) -> None:
    models_parser = commands.add_parser("models", help="list, inspect and generate models")
    models_parser.set_defaults(run=_models_list)
    models_commands = models_parser.add_subparsers(dest="models_command")
    show = models_commands.add_parser("show", help="joints, limits, sensors and mass of a model")
    show.add_argument("model", help="shipped model name or MJCF or URDF path")
    show.set_defaults(run=_models_show)
    check = models_commands.add_parser(
        "check", help="largest difference between the controllers' pinocchio model and MuJoCo"
    )
    check.add_argument("model", nargs="+", help="shipped model names or MJCF or URDF paths")
    check.add_argument(
        "--configurations", type=int, default=1000, help="random configurations per model"
    )
    check.set_defaults(run=_models_check)
    arm = models_commands.add_parser("human-arm", help="generate a human-arm MJCF (de Leva 1996)")
    arm.add_argument("--height", type=float, required=True, help="body height, m")
    arm.add_argument("--mass", type=float, required=True, help="body mass, kg")
    arm.add_argument("--sex", choices=["male", "female"], default="male")
    arm.add_argument(
        "--stiffness", type=float, default=0.0, help="passive joint stiffness, N m/rad"
    )
    arm.add_argument("--damping", type=float, default=0.0, help="passive joint damping, N m s/rad")
    arm.add_argument("--out", "-o", help="output file (default: standard output)")
    arm.set_defaults(run=_models_human_arm)
