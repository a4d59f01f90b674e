"""exoctl studies and exoctl study: population studies."""

from __future__ import annotations

import sys

from exoctl.cli._common import print_listing
from exoctl.errors import ExoctlError


def _studies(args) -> int:
    from exoctl import studies

    return print_listing(studies.list_studies(), 32)


def _study(args) -> int:
    from pathlib import Path

    from exoctl import studies

    if args.cases is not None and args.cases < 1:
        raise ExoctlError(f"--cases must be >= 1, got {args.cases}")
    study = studies.load(args.study, args.cases)
    try:
        summary = studies.run(
            study, Path(args.out), workers=args.workers, ray=args.ray, progress=not args.quiet
        )
    except KeyboardInterrupt:
        print(
            "exoctl: interrupted; the finished cases are kept in "
            f"{args.out}/cases, run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    except studies.WorkerLost as e:
        print(
            f"exoctl: {e}; the finished cases are kept, run the same command again to resume",
            file=sys.stderr,
        )
        return 1
    counts = summary["counts"]
    print(
        f"{summary['cases']} cases: {summary['ran']} run now ({counts.get('failed', 0)} failed, "
        f"{counts.get('diverged', 0)} diverged), {summary['skipped']} already done"
    )
    if summary["ran"]:
        print(
            f"  {summary['elapsed_s']:.1f} s for {summary['ran']} cases: "
            f"{3600 * summary['ran'] / summary['elapsed_s']:.0f} cases/hour; mean case "
            f"{summary['case_wall_s'] / summary['ran']:.3f} s, "
            f"{100 * summary['overhead_fraction']:.1f} % of it outside the simulation loop"
        )
    if summary["modelled_stability"]:
        outside = summary["outside_stability"]
        print(
            f"coupled stability: {len(outside)} of {summary['modelled_stability']} modelled "
            "cases outside their gains' boundary"
        )
        for row in outside:
            print(f"  case {row['case']}: {row['command']}")
    print(f"wrote {summary['parquet']}")
    print(f"report: {summary['report'].resolve()}")
    return 0


def add(commands) -> None:
    listing = commands.add_parser("studies", help="list the shipped population studies")
    listing.set_defaults(run=_studies)
    study = commands.add_parser(
        "study", help="run a population study: many users, controllers and faults"
    )
    study.add_argument("study", help="shipped study name or study TOML file")
    study.add_argument("--out", required=True, help="study folder (rerunning into it resumes)")
    study.add_argument(
        "--cases", type=int, help="number of cases (overrides the file's design.cases)"
    )
    study.add_argument(
        "--workers",
        type=int,
        help="local worker processes (default: the machine's cores); "
        "with --ray, the number of actors (default: the cluster's CPUs)",
    )
    study.add_argument(
        "--ray",
        metavar="ADDRESS|auto|local",
        help="run on a Ray cluster: its address, 'auto', or 'local' (started and stopped here)",
    )
    study.add_argument("--quiet", action="store_true", help="no progress bar")
    study.set_defaults(run=_study)
