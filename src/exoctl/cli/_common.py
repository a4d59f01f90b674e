"""What several command groups share: listings, number formats, JSON, help texts."""

from __future__ import annotations

import json

from exoctl.errors import ExoctlError


def print_listing(descriptions: dict, width: int) -> int:
    """One line per name: the name padded to `width`, then its description."""
    for name, description in descriptions.items():
        print(f"{name:{width}s} {description}")
    return 0


def fmt(values) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def floats(text: str, name: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ExoctlError(f"{name} must be comma-separated numbers, got '{text}'") from None
    if not values:
        raise ExoctlError(f"{name} must list at least one number")
    return values


def print_json(obj) -> None:
    print(json.dumps(obj, indent=2, default=float))


def add_realtime_args(parser, what: str, cpu_default: int | None = None, poll_idle: bool = True):
    """--priority, --cpu and --poll-idle for a loop (`what`), with the runner's own defaults."""
    from exoctl import _core

    defaults = _core.device.RunnerParams().realtime
    parser.add_argument(
        "--priority",
        type=int,
        default=defaults.priority,
        help=f"SCHED_FIFO priority of the {what}, 0: not real-time (default %(default)s)",
    )
    parser.add_argument(
        "--cpu",
        type=int,
        default=defaults.cpu if cpu_default is None else cpu_default,
        help=f"CPU the {what} is pinned to, -1: not pinned (default %(default)s)",
    )
    if poll_idle:
        parser.add_argument(
            "--poll-idle",
            action="store_true",
            default=defaults.poll_idle,
            help=f"keep the {what}'s CPU (--cpu) out of idle: a SCHED_IDLE thread spins on it "
            "between cycles, the user-space form of idle=poll for that CPU (it costs the CPU's "
            "power; see docs/device-protocol.md)",
        )


LOCKSTEP_HELP = (
    "no wall clock: the {what} steps once per exchange of a state and its command, as fast as "
    "the two processes go (the device sim and the runner both need it)"
)
