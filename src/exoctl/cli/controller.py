"""exoctl controller: a scenario's controller for a C++ program."""

from __future__ import annotations


def _controller_export(args) -> int:
    from exoctl import device, scenarios
    from exoctl.scenarios.kinds import kind_of

    config = scenarios.load(args.scenario, args.set or [])
    kind_of(config).run(config, lambda fraction: None, execute=device.ExportController(args.output))
    print(f"wrote {args.output}")
    return 0


def add(commands) -> None:
    controller = commands.add_parser(
        "controller", help="a scenario's controller for a C++ program (examples/device_runner)"
    )
    sub = controller.add_subparsers(dest="controller_command", required=True)
    export = sub.add_parser(
        "export",
        help="write seed 003's controller as the scenario resolves it (TOML: its SlidingModeSetup "
        "by field, and what the device handshake describes)",
    )
    export.add_argument("scenario", help="shipped scenario name or TOML file")
    export.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="override a value, as for exoctl run"
    )
    export.add_argument("-o", "--output", required=True, metavar="FILE", help="the TOML to write")
    export.set_defaults(run=_controller_export)
