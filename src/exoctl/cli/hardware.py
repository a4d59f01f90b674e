"""exoctl hardware: hardware files (CiA 402 drives on a CAN bus)."""

from __future__ import annotations

from exoctl.cli._common import print_json


def _hardware_describe(args) -> int:
    from exoctl import hardware

    rows = hardware.describe(hardware.load(args.file))
    if args.json:
        print_json(rows)
        return 0

    def text(v, hexed):
        if v is None:
            return ""
        if hexed:  # CiA identities and device types, as the manuals print them
            return f"0x{v:08X}"
        return str(v) if isinstance(v, int) else f"{v:g}"

    def bounds(r, hexed):
        if not r["bounds"] or r["bounds"] == [None, None]:
            return ""
        if isinstance(r["bounds"][0], str):
            return "|".join(r["bounds"])
        return f"[{text(r['bounds'][0], hexed)}, {text(r['bounds'][1], hexed)}]"

    table = [("key", "value", "unit", "bounds", "description")]
    for r in rows:
        hexed = r["key"].rsplit(".", 1)[-1] in ("device_type", "vendor_id", "product_code")
        shown = text(r["value"], hexed) if not isinstance(r["value"], str | bool) else r["value"]
        table.append((r["key"], str(shown), r["unit"], bounds(r, hexed), r["description"]))
    widths = [max(len(row[i]) for row in table) for i in range(4)]
    for row in table:
        print("  ".join(c.ljust(w) for c, w in zip(row[:4], widths, strict=True)) + "  " + row[4])
    return 0


def add(commands) -> None:
    hw = commands.add_parser("hardware", help="hardware files: CiA 402 drives on a CAN bus")
    sub = hw.add_subparsers(dest="hardware_command", required=True)
    describe = sub.add_parser(
        "describe", help="every key of a hardware file with its value, unit and bounds"
    )
    describe.add_argument("file", help="hardware TOML file, or a shipped one (lexos, exoul7)")
    describe.add_argument("--json", action="store_true", help="the rows as JSON")
    describe.set_defaults(run=_hardware_describe)
