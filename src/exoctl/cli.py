"""The `exoctl` command line. Bad input gives one line on stderr and exit status 2."""

from __future__ import annotations

import argparse
import math
import sys

from exoctl.errors import ExoctlError


def _models_list(args) -> int:
    from exoctl import models

    for name, description in models.shipped().items():
        print(f"{name:10s} {description}")
    return 0


def _models_show(args) -> int:
    from exoctl import models

    robot = models.load(args.model)
    print(f"model {robot.name}: {robot.mjcf_path}")
    print(f"total moving mass {robot.total_mass:.3f} kg, {robot.nq} joints "
          f"({len(robot.actuated_joints)} actuated, {len(robot.passive_joints)} passive)")
    print(f"  {'joint':20s} {'kind':8s} {'range (deg)':>20s} {'torque limit (N m)':>19s}")
    for j in robot.joints:
        lo, hi = (math.degrees(v) for v in j.range)
        limit = "-" if not j.actuated else ("unlimited" if math.isinf(j.torque_limit) else f"{j.torque_limit:g}")
        print(f"  {j.name:20s} {'actuated' if j.actuated else 'passive':8s} "
              f"{f'[{lo:.1f}, {hi:.1f}]':>20s} {limit:>19s}")
    print("sensors:" if robot.sensors else "sensors: none")
    for s in robot.sensors:
        print(f"  {s.name:20s} {s.axes}-axis {'force/torque' if s.axes == 6 else 'force'} on body {s.body}")
    print("sites: " + ", ".join(robot.sites))
    return 0


def _models_human_arm(args) -> int:
    from exoctl import models

    params = models.HumanArmParams(
        height_m=args.height, mass_kg=args.mass, sex=args.sex,
        joint_stiffness=args.stiffness, joint_damping=args.damping,
    )
    if args.out is None:
        sys.stdout.write(models.human_arm_mjcf(params))
    else:
        path = models.write_human_arm(params, args.out)
        print(f"wrote {path}")
    return 0


def _scenarios(args) -> int:
    from exoctl import scenarios

    for name, description in scenarios.list_scenarios().items():
        print(f"{name:22s} {description}")
    return 0


def _run(args) -> int:
    from pathlib import Path

    from exoctl import scenarios

    config = scenarios.load(args.scenario, args.set or [])
    out = Path(args.out) if args.out else Path("runs") / Path(args.scenario).stem
    if args.out is None:
        out.parent.mkdir(exist_ok=True)
    metrics = scenarios.run(config, out, progress=not args.quiet)
    print(f"wrote {out}/ (config.toml, log.h5, metrics.json, figures, report.html)")
    for key in ("position_rmse_m", "force_rmse_n", "constraint_max_m", "user_force_max_n",
                "convergence_time_s", "realtime_factor"):
        if key in metrics and not isinstance(metrics[key], dict):
            value = metrics[key]
            print(f"  {key:22s} {'never' if value is None else f'{value:.6g}'}")
    print(f"report: {(out / 'report.html').resolve()}")
    return 0


def _report(args) -> int:
    from exoctl import scenarios

    path = scenarios.rebuild_report(args.folder)
    print(f"wrote {path}")
    return 0


def _compare(args) -> int:
    import json
    from pathlib import Path

    from exoctl.scenarios.schema import ConfigError

    columns = []
    for folder in args.folders:
        path = Path(folder) / "metrics.json"
        if not path.is_file():
            raise ConfigError(f"{folder}: not a run folder (no metrics.json)")
        columns.append(json.loads(path.read_text()))
    keys = sorted({k for m in columns for k, v in m.items() if not isinstance(v, (dict, list))})
    width = max(len(k) for k in keys) if keys else 10
    print(f"{'metric':{width}s} " + " ".join(f"{Path(f).name[:18]:>18s}" for f in args.folders))
    for key in keys:
        cells = []
        for m in columns:
            value = m.get(key)
            cells.append(f"{value:18.6g}" if isinstance(value, (int, float)) and not isinstance(value, bool)
                         else f"{str(value):>18s}")
        print(f"{key:{width}s} " + " ".join(cells))
    return 0


def _demo(args) -> int:
    from exoctl import demo

    return demo.main()


def _bench(args) -> int:
    from exoctl import bench

    if args.what == "sim":
        return _bench_sim(bench, args.json)
    if args.steps < 1000:
        raise ExoctlError(f"--steps must be at least 1000, got {args.steps}")
    try:
        return bench.main(args.steps, args.json, args.cpu)
    except ValueError as e:
        raise ExoctlError(str(e)) from None


def _bench_sim(bench, as_json: bool) -> int:
    import json

    report = bench.run_sim()
    if as_json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"{report['scene']}: timestep {report['timestep_s']} s, {report['substeps']} "
          f"sub-steps per {report['control_period_s']} s control period, nv = {report['nv']}")
    for r in report["runs"]:
        print(f"  raw mj_step {r['raw_steps_per_s']:10.0f} steps/s   closed loop "
              f"{r['loop_steps_per_s']:10.0f} steps/s   ratio {r['ratio']:.3f}")
    print(f"median ratio {report['median_ratio']:.3f}; the closed loop runs "
          f"{report['realtime_factor']:.1f}x faster than real time")
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="exoctl", description="Control and simulation of upper-limb rehabilitation exoskeletons."
    )
    commands = parser.add_subparsers(dest="command", required=True)

    models_parser = commands.add_parser("models", help="list, inspect and generate models")
    models_parser.set_defaults(run=_models_list)
    models_commands = models_parser.add_subparsers(dest="models_command")
    show = models_commands.add_parser("show", help="joints, limits, sensors and mass of a model")
    show.add_argument("model", help="shipped model name or MJCF path")
    show.set_defaults(run=_models_show)
    arm = models_commands.add_parser("human-arm", help="generate a human-arm MJCF (de Leva 1996)")
    arm.add_argument("--height", type=float, required=True, help="body height, m")
    arm.add_argument("--mass", type=float, required=True, help="body mass, kg")
    arm.add_argument("--sex", choices=["male", "female"], default="male")
    arm.add_argument("--stiffness", type=float, default=0.0, help="passive joint stiffness, N m/rad")
    arm.add_argument("--damping", type=float, default=0.0, help="passive joint damping, N m s/rad")
    arm.add_argument("--out", "-o", help="output file (default: standard output)")
    arm.set_defaults(run=_models_human_arm)

    listing = commands.add_parser("scenarios", help="list the shipped scenarios")
    listing.set_defaults(run=_scenarios)
    run = commands.add_parser("run", help="simulate a scenario and write its run folder")
    run.add_argument("scenario", help="shipped scenario name or TOML file")
    run.add_argument("--out", help="run folder (default: runs/SCENARIO)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a value, e.g. task.repetitions=2")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(run=_run)
    rep = commands.add_parser("report", help="rebuild a run folder's figures and report.html from its log")
    rep.add_argument("folder")
    rep.set_defaults(run=_report)
    compare = commands.add_parser("compare", help="metrics of several run folders side by side")
    compare.add_argument("folders", nargs="+")
    compare.set_defaults(run=_compare)

    demo = commands.add_parser("demo", help="short closed-loop run on every shipped model")
    demo.set_defaults(run=_demo)

    bench = commands.add_parser(
        "bench", help="per-step time of the control core (C++, Python, numpy), or the simulation's throughput")
    bench.add_argument("what", nargs="?", choices=["core", "sim"], default="core")
    bench.add_argument("--steps", type=int, default=100_000, help="steps per measurement")
    bench.add_argument("--json", action="store_true", help="print the report as JSON")
    bench.add_argument("--cpu", type=int, help="CPU to pin to (default: the quietest one)")
    bench.set_defaults(run=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.run(args)
    except (ExoctlError, OSError) as e:
        print(f"exoctl: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
