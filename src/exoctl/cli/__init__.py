"""The `exoctl` command line: one module per command group. Bad input gives one line on stderr
and exit status 2."""

from __future__ import annotations

import argparse
import sys

from exoctl.cli import (
    bench,
    controller,
    design,
    device,
    hardware,
    models,
    runs,
    safety,
    scenarios,
    studies,
)
from exoctl.errors import ExoctlError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2."""

    def error(self, message):
        self.exit(2, f"exoctl: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="exoctl",
        description="Control and simulation of upper-limb rehabilitation exoskeletons.",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    models.add(commands)
    scenarios.add(commands)
    runs.add(commands)
    bench.add(commands)
    design.add(commands)
    safety.add(commands)
    studies.add(commands)
    runs.add_export(commands)
    runs.add_render(commands)
    device.add(commands)
    controller.add(commands)
    hardware.add(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.run(args)
    except (ExoctlError, OSError) as e:
        print(f"exoctl: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("exoctl: interrupted", file=sys.stderr)
        return 130
