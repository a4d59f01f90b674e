"""exoctl bench: the control core's per-step time, or the simulation's throughput."""

from __future__ import annotations

from exoctl.errors import ExoctlError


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
    print(
        f"{report['scene']}: timestep {report['timestep_s']} s, {report['substeps']} "
        f"sub-steps per {report['control_period_s']} s control period, nv = {report['nv']}"
    )
    for r in report["runs"]:
        print(
            f"  raw mj_step {r['raw_steps_per_s']:10.0f} steps/s   closed loop "
            f"{r['loop_steps_per_s']:10.0f} steps/s   ratio {r['ratio']:.3f}"
        )
    print(
        f"median ratio {report['median_ratio']:.3f}; the closed loop runs "
        f"{report['realtime_factor']:.1f}x faster than real time"
    )
    return 0


def add(commands) -> None:
    bench = commands.add_parser(
        "bench",
        help="per-step time of the control core (C++, Python, numpy), or the simulation's "
        "throughput",
    )
    bench.add_argument("what", nargs="?", choices=["core", "sim"], default="core")
    bench.add_argument("--steps", type=int, default=100_000, help="steps per measurement")
    bench.add_argument("--json", action="store_true", help="print the report as JSON")
    bench.add_argument("--cpu", type=int, help="CPU to pin to (default: the quietest one)")
    bench.set_defaults(run=_bench)
