"""exoctl scenarios: list the shipped scenarios, or describe one."""

from __future__ import annotations

from exoctl.cli._common import print_json, print_listing


def _scenarios(args) -> int:
    from exoctl import scenarios

    return print_listing(scenarios.list_scenarios(), 22)


def _scenarios_describe(args) -> int:
    from exoctl import scenarios

    rows = scenarios.describe(args.scenario)
    if args.json:
        print_json(rows)
        return 0

    def text(value, width=32):
        value = "" if value is None else str(value)
        return value if len(value) <= width else value[: width - 3] + "..."  # the JSON has it whole

    def bounds(row):
        if row["type"] in ("str", "strs"):
            return "|".join(row["bounds"]) if row["bounds"] and row["bounds"][0] is not None else ""
        low, high = row["bounds"]
        if low is None and high is None:
            return ""
        return f"[{'' if low is None else f'{low:g}'}, {'' if high is None else f'{high:g}'}]"

    table = [("key", "value", "default", "unit", "bounds", "description")]
    for r in rows:
        origin = f" [C++ {r['cpp_default']}]" if r["cpp_default"] else ""
        default = "" if r["value"] == r["default"] else text(r["default"])
        table.append(
            (r["key"], text(r["value"]), default, r["unit"], bounds(r), r["description"] + origin)
        )
    widths = [max(len(row[i]) for row in table) for i in range(5)]
    for row in table:
        print(
            "  ".join(cell.ljust(width) for cell, width in zip(row[:5], widths, strict=True))
            + "  "
            + row[5]
        )
    return 0


def add(commands) -> None:
    listing = commands.add_parser("scenarios", help="list the shipped scenarios, or describe one")
    listing.set_defaults(run=_scenarios)
    describe = listing.add_subparsers(dest="scenarios_command").add_parser(
        "describe", help="every parameter of a scenario: value, default, unit, bounds, description"
    )
    describe.add_argument("scenario", help="shipped scenario name or TOML file")
    describe.add_argument("--json", action="store_true", help="print the table as JSON")
    describe.set_defaults(run=_scenarios_describe)
