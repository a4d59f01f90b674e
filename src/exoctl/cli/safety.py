"""exoctl safety: the supervisor's fault-injection sweep and fuzzing."""

from __future__ import annotations

import os

from exoctl.cli._common import print_json
from exoctl.errors import ExoctlError


def _safety_sweep(args) -> int:
    from exoctl import safety_sweep as sweep

    if args.figure and (
        args.spasm_grid == "none"
        or not os.access(os.path.dirname(os.path.abspath(args.figure)), os.W_OK)
    ):
        raise ExoctlError(f"--figure {args.figure}: needs --spasm-grid and a writable folder")
    report = sweep.run(time=args.time, duration=args.duration)
    if args.spasm_grid != "none":
        report["spasm_grid"] = sweep.spasm_grid(
            sweep.FULL_GRID if args.spasm_grid == "full" else sweep.SHORT_GRID, time=args.time
        )
        if args.figure:
            sweep.grid_figure(report["spasm_grid"], args.figure)
    if args.json:
        print_json(report)
    else:
        sweep.print_table(report)
        if "spasm_grid" in report:
            sweep.print_grid(report["spasm_grid"])
    # The grid maps where the rule can be met; the exit status holds the sweep's own rows.
    return 0 if report["all_targets_met"] else 1


def _safety_fuzz(args) -> int:
    from exoctl import safety_sweep as sweep

    if args.inputs < 1:
        raise ExoctlError(f"--inputs must be >= 1, got {args.inputs}")
    report = sweep.fuzz(args.inputs, args.seed)
    print_json(report)
    return 0 if not any(report["violations"].values()) else 1


def add(commands) -> None:
    safety = commands.add_parser(
        "safety", help="fault-injection sweep and fuzzing of the safety supervisor"
    )
    sub = safety.add_subparsers(dest="safety_command", required=True)
    sweep = sub.add_parser(
        "sweep", help="inject every fault class into a short EXO-UL7 run; check the targets"
    )
    sweep.add_argument("--time", type=float, default=0.3, help="injection time, s")
    sweep.add_argument(
        "--duration",
        type=float,
        default=0.5,
        help="run length, s (the spasm's run: to 0.6 s after it)",
    )
    sweep.add_argument(
        "--spasm-grid",
        choices=["none", "short", "full"],
        default="none",
        help="also the spasm grid: magnitude x duration x rom margin (full: 48 runs)",
    )
    sweep.add_argument("--figure", help="with --spasm-grid: write its heat map (PNG) here")
    sweep.add_argument("--json", action="store_true")
    sweep.set_defaults(run=_safety_sweep)
    fuzz = sub.add_parser(
        "fuzz", help="random, NaN, Inf, 1e15, denormal, out-of-order inputs (C++)"
    )
    fuzz.add_argument("--inputs", type=int, default=1_000_000)
    fuzz.add_argument("--seed", type=int, default=0)
    fuzz.set_defaults(run=_safety_fuzz)
