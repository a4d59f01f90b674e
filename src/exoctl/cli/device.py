"""exoctl device: a scenario's plant served as a device."""

from __future__ import annotations

import sys

from exoctl.cli._common import LOCKSTEP_HELP, add_realtime_args
from exoctl.errors import ExoctlError


def _device_sim(args) -> int:
    import json

    from exoctl import device, scenarios
    from exoctl.scenarios.kinds import kind_of

    overrides, served = args.set or [], None
    if args.hardware is not None:
        from exoctl import hardware

        served = hardware.load(args.hardware)
        overrides = hardware.scenario_overrides(served, overrides)
    config = scenarios.load(args.scenario, overrides, args.fault or [])
    device.check_kind(config)
    link = {
        "loss": args.link_loss,
        "duplicate": args.link_duplicate,
        "reorder": args.link_reorder,
        "corrupt": args.link_corrupt,
        "delay": args.link_delay_us * 1e-6,
    }
    for name in ("loss", "duplicate", "reorder", "corrupt"):
        if not 0 <= link[name] <= 1:
            raise ExoctlError(f"--link-{name} must be a probability in [0, 1], got {link[name]}")
    if args.lockstep and link["delay"] != 0:
        raise ExoctlError("--link-delay-us has no meaning with --lockstep (no wall clock)")
    if args.link_drop_at is not None:
        try:
            at, duration = (float(x) for x in args.link_drop_at.split(":"))
        except ValueError:
            raise ExoctlError(
                f"--link-drop-at '{args.link_drop_at}': expected TIME:DURATION in s, e.g. 1.0:0.05"
            ) from None
        if at < 0 or duration <= 0:
            raise ExoctlError(
                f"--link-drop-at '{args.link_drop_at}': TIME must be >= 0 and DURATION > 0"
            )
        link.update(drop_at=at, drop_duration=duration)
    poller, warning = device.idle_poller(args.cpu) if args.poll_idle else (None, "")
    try:
        warning = "; ".join(
            w for w in (device.enter_realtime(args.priority, args.cpu), warning) if w
        )
        if warning:
            print(f"exoctl: warning: device sim: {warning}; it runs without", file=sys.stderr)
        if served is not None:
            hardware.check_period(served, config["plant"]["control_period_s"])
            if any(link[k] for k in ("duplicate", "reorder", "corrupt", "delay")):
                raise ExoctlError(
                    "on a hardware file only --link-loss and --link-drop-at apply (the bus's "
                    "lost frames)"
                )
        elif args.hardware_out is not None:
            raise ExoctlError("--hardware-out needs --hardware")
        serve = device.ServeAsDevice(
            args.listen,
            link,
            watchdog_s=args.watchdog_ms * 1e-3,
            lockstep=args.lockstep,
            announce=lambda line: print(line, flush=True),
            hardware=served,
            hardware_out=args.hardware_out,
        )
        kind_of(config).run(config, lambda fraction: None, execute=serve)
    finally:
        if poller is not None:
            poller.stop()
    for label, session in serve.sessions.items():
        print(json.dumps({"session": label, **session}), flush=True)
    return 130 if serve.stopped else 0


def _device_check(args) -> int:
    import json
    import os

    from exoctl import bringup, device, hardware, scenarios
    from exoctl.scenarios.kinds import kind_of

    if (args.hardware is None) == (args.device is None):
        raise ExoctlError("device check: give --hardware FILE or --device udp://IP:PORT")
    if args.device is not None and args.scenario is None:
        raise ExoctlError("device check --device: give the scenario the device serves (--scenario)")
    if not 0 < args.seconds <= 3600:
        raise ExoctlError(f"--seconds must be in (0, 3600], got {args.seconds:g}")
    if not -1 <= args.cpu < (os.cpu_count() or 1):
        raise ExoctlError(f"--cpu {args.cpu}: this machine has CPUs 0-{(os.cpu_count() or 1) - 1}")
    if not 0 <= args.priority <= 99:
        raise ExoctlError(f"--priority must be in [0, 99], got {args.priority}")
    if args.hardware is not None:
        hw = hardware.load(args.hardware)
        period = hw["bus"]["sync_period"]
    else:
        config = scenarios.load(args.scenario, args.set or [])
        device.check_kind(config)
        device.parse_address(args.device, "--device")
        period = config["plant"]["control_period_s"]
    lines = bringup.pc_lines(period, args.cpu, args.seconds)
    if args.hardware is not None:
        lines += bringup.canopen_lines(hw, args.seconds, args.priority, args.cpu)
    else:
        check = bringup.CheckOnDevice(
            args.device, args.seconds, args.priority, args.cpu, args.lockstep
        )
        kind_of(config).run(config, lambda fraction: None, execute=check)
        lines += check.lines
    summary = bringup.summary(lines)
    target = f"--hardware {args.hardware}" if args.hardware else f"--device {args.device}"
    if args.json:
        report = {"target": target, "period_s": period, "cpu": args.cpu, "seconds": args.seconds}
        print(json.dumps(report | {"lines": lines, "summary": summary}, indent=2, default=float))
    else:
        print(
            f"exoctl device check {target}: period {period * 1e3:g} ms, the loop's CPU "
            f"{args.cpu}, {args.seconds:g} s per test"
        )
        print(bringup.format_report(lines))
    return 0 if summary["ok"] else 1


def add(commands) -> None:
    dev = commands.add_parser("device", help="serve a scenario's plant as a device (UDP protocol)")
    sub = dev.add_subparsers(dest="device_command", required=True)
    serve = sub.add_parser(
        "sim",
        help="the scenario's plant, paced to the wall clock (or in lockstep), as a device for "
        "exoctl run --device",
    )
    serve.add_argument("scenario", help="shipped scenario name or TOML file")
    serve.add_argument(
        "--listen",
        required=True,
        metavar="IP:PORT",
        help="address to serve on; port 0 picks a free one (printed on the first line)",
    )
    serve.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="override a value, as for exoctl run"
    )
    serve.add_argument(
        "--fault",
        action="append",
        metavar="KIND@TIME[:PARAM[:DURATION]]",
        help="inject a fault into the plant, as for exoctl run",
    )
    from exoctl import _core

    serve.add_argument(
        "--watchdog-ms",
        type=float,
        default=_core.device.EndpointParams().watchdog * 1e3,
        help="ms without a valid command before the device's damped hold (default %(default)s)",
    )
    for name, what in (
        ("loss", "lost"),
        ("duplicate", "sent twice"),
        ("reorder", "sent after the next one"),
        ("corrupt", "sent with one bit flipped"),
    ):
        serve.add_argument(
            f"--link-{name}",
            type=float,
            default=0.0,
            metavar="P",
            help=f"probability of a state packet {what}",
        )
    serve.add_argument(
        "--link-delay-us", type=float, default=0.0, metavar="D", help="us before each state is sent"
    )
    add_realtime_args(serve, "device sim")
    serve.add_argument(
        "--link-drop-at",
        metavar="TIME:DURATION",
        help="silence in both directions for DURATION s from device time TIME s (on a hardware "
        "file: every frame the drives send is dropped, the bus silent)",
    )
    serve.add_argument("--lockstep", action="store_true", help=LOCKSTEP_HELP.format(what="plant"))
    serve.add_argument(
        "--hardware",
        metavar="FILE",
        help="serve the plant as this hardware file's CiA 402 drives (a CAN-over-UDP bus at "
        "--listen) and its force sensors as ATI Net F/T boxes; faults: drive-fault@T:NODE, "
        "heartbeat-loss@T:NODE, netft-stream-stop@T:SENSOR[:S], netft-status@T:SENSOR[:S], "
        "netft-saturation@T:SENSOR[:S]",
    )
    serve.add_argument(
        "--hardware-out",
        metavar="FILE",
        help="write the hardware file with the addresses served (for exoctl run --hardware)",
    )
    serve.set_defaults(run=_device_sim)

    import os

    check = sub.add_parser(
        "check",
        help="the bring-up report: can this PC and bus hold the loop? (docs/bring-up.md); exit 0 "
        "when every line passes, 1 when one fails",
    )
    check.add_argument("--hardware", metavar="FILE", help="a hardware file: its CiA 402 bus")
    check.add_argument(
        "--device",
        metavar="udp://IP:PORT",
        help="a device of the exoctl protocol (with --scenario)",
    )
    check.add_argument("--scenario", help="--device: the scenario the device serves")
    check.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="--device: as for exoctl device sim"
    )
    check.add_argument(
        "--seconds",
        type=float,
        default=10.0,
        help="length of the communication test and of each cyclictest run (default %(default)s)",
    )
    add_realtime_args(
        check,
        "loop under test (the communication test and cyclictest)",
        cpu_default=(os.cpu_count() or 1) - 1,
        poll_idle=False,
    )
    check.add_argument(
        "--lockstep",
        action="store_true",
        help="--device: the device steps once per command (exoctl device sim --lockstep); the "
        "counts then do not depend on the machine's timing",
    )
    check.add_argument("--json", action="store_true", help="the same report as JSON")
    check.set_defaults(run=_device_check)
