"""exoctl run, report, compare, render and export: a run folder made, rebuilt or read."""

from __future__ import annotations

import sys

from exoctl.cli._common import LOCKSTEP_HELP, add_realtime_args
from exoctl.errors import ExoctlError
from exoctl.safety.faults import FAULT_KINDS


def _run(args) -> int:
    from pathlib import Path

    from exoctl import scenarios

    if args.lockstep and args.device is None and args.hardware is None:
        raise ExoctlError(
            "--lockstep needs --device or --hardware: it paces a device run by the device's states"
        )
    if args.device is not None and args.hardware is not None:
        raise ExoctlError("--device and --hardware: give one (the hardware file names its bus)")
    overrides, served = args.set or [], None
    if args.hardware is not None:
        from exoctl import hardware

        served = hardware.load(args.hardware)
        overrides = hardware.scenario_overrides(served, overrides)
    config = scenarios.load(args.scenario, overrides, args.fault or [])
    on_device = None
    if args.device is not None or args.hardware is not None:
        from exoctl import device, hardware

        device.check_kind(config)
        if served is not None:
            hardware.check_period(served, config["plant"]["control_period_s"])
        on_device = device.OnDevice(
            args.device or "udp://127.0.0.1:0",
            hardware=served,
            priority=args.priority,
            cpu=args.cpu,
            link_tolerance_s=args.link_tolerance_ms * 1e-3,
            handshake_timeout_s=args.handshake_timeout_ms * 1e-3,
            poll_idle=args.poll_idle,
            lockstep=args.lockstep,
        )
    out = Path(args.out) if args.out else Path("runs") / Path(args.scenario).stem
    if args.out is None:
        out.parent.mkdir(exist_ok=True)
    video = None
    if args.video:
        from exoctl.video import VideoOptions

        video = VideoOptions()
    metrics = scenarios.run(
        config, out, progress=not args.quiet and on_device is None, device=on_device, video=video
    )
    print(
        f"wrote {out}/ (config.toml, log.h5, metrics.json, "
        f"figures, {'video, ' if video else ''}report.html)"
    )
    for key in (
        "position_rmse_m",
        "force_rmse_n",
        "constraint_max_m",
        "user_force_max_n",
        "convergence_time_s",
        "realtime_factor",
    ):
        if key in metrics and not isinstance(metrics[key], dict):
            value = metrics[key]
            print(f"  {key:22s} {'never' if value is None else f'{value:.6g}'}")
    for f in metrics.get("faults", []):
        latency = f["detection_latency_s"]
        if f["source"] == "injected":
            print(
                f"  fault {f['kind']}@{f['time_s']:g} s ({f['run']}): "
                + (
                    f"detected in {latency * 1000:.3g} ms as {', '.join(f['detected_as'])}"
                    if f["detected"]
                    else "not detected"
                )
                + f", action {f['action']}"
            )
        else:
            cause = "on its own" if f["injection"] is None else f"injected fault {f['injection']}"
            print(
                f"  supervisor: {f['kind']} at {f['time_s']:g} "
                f"s ({f['run']}, {cause}), action {f['action']}"
            )
    print(f"report: {(out / 'report.html').resolve()}")
    if on_device is not None and on_device.stopped:
        print(
            "exoctl: interrupted: the device was sent its hold; "
            "the run folder has the log up to it",
            file=sys.stderr,
        )
        return 130
    return 0


def _report(args) -> int:
    from exoctl import scenarios

    path = scenarios.rebuild_report(args.folder)
    print(f"wrote {path}")
    return 0


def _render(args) -> int:
    from exoctl import scenarios
    from exoctl.video import VideoOptions

    path = scenarios.render_video(args.folder, VideoOptions(args.width, args.height, args.fps))
    print(f"wrote {path} and {path.parent / 'report.html'}")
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
            cells.append(
                f"{value:18.6g}"
                if isinstance(value, (int, float)) and not isinstance(value, bool)
                else f"{str(value):>18s}"
            )
        print(f"{key:{width}s} " + " ".join(cells))
    return 0


def _export(args) -> int:
    from exoctl import export

    if not args.mcap:
        raise ExoctlError("choose a format: --mcap")
    print(f"wrote {export.write_mcap(args.folder)}")
    return 0


def add(commands) -> None:
    run = commands.add_parser("run", help="simulate a scenario and write its run folder")
    run.add_argument("scenario", help="shipped scenario name or TOML file")
    run.add_argument("--out", help="run folder (default: runs/SCENARIO)")
    run.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a value, e.g. task.repetitions=2",
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument(
        "--video",
        action="store_true",
        help="also render video.webm (as exoctl render RUN with its defaults), embedded in the "
        "report",
    )
    run.add_argument(
        "--fault",
        action="append",
        metavar="KIND@TIME[:PARAM[:DURATION]]",
        help="inject a fault (repeatable), e.g. sensor-nan@0.5, spasm@1.0:12:0.2; "
        "kinds: " + ", ".join(FAULT_KINDS),
    )
    run.add_argument(
        "--device",
        metavar="udp://IP:PORT",
        help="run the controller in the real-time runner against this device (e.g. exoctl device "
        "sim)",
    )
    from exoctl import _core

    defaults = _core.device.RunnerParams()
    add_realtime_args(run, "device loop")
    run.add_argument(
        "--link-tolerance-ms",
        type=float,
        default=defaults.link_tolerance * 1e3,
        help="ms of silent cycles in a row before the link is lost (default %(default)g)",
    )
    run.add_argument(
        "--handshake-timeout-ms",
        type=float,
        default=defaults.handshake_timeout * 1e3,
        help="ms to wait for the device's welcome and its first state (default %(default)g)",
    )
    run.add_argument("--lockstep", action="store_true", help=LOCKSTEP_HELP.format(what="loop"))
    run.add_argument(
        "--hardware",
        metavar="FILE",
        help="run on the CiA 402 drives and Net F/T sensors of this hardware file "
        "(docs/canopen.md; "
        "its bus.sync_period is the scenario's control period)",
    )
    run.set_defaults(run=_run)
    rep = commands.add_parser(
        "report", help="rebuild a run folder's figures and report.html from its log"
    )
    rep.add_argument("folder")
    rep.set_defaults(run=_report)
    compare = commands.add_parser("compare", help="metrics of several run folders side by side")
    compare.add_argument("folders", nargs="+")
    compare.set_defaults(run=_compare)


def add_render(commands) -> None:
    from exoctl.video import VideoOptions

    defaults = VideoOptions()
    render = commands.add_parser(
        "render",
        help="RUN/video.webm: the run replayed from its log (MuJoCo, EGL), "
        "embedded in RUN/report.html",
    )
    render.add_argument("folder", metavar="RUN", help="run folder of a simulation (with log.h5)")
    render.add_argument(
        "--width", type=int, default=defaults.width, help="pixels (even; default %(default)s)"
    )
    render.add_argument(
        "--height", type=int, default=defaults.height, help="pixels (even; default %(default)s)"
    )
    render.add_argument(
        "--fps", type=int, default=defaults.fps, help="frames per second (default %(default)s)"
    )
    render.set_defaults(run=_render)


def add_export(commands) -> None:
    exp = commands.add_parser("export", help="a run folder's log in formats other tools open")
    exp.add_argument("folder", metavar="RUN", help="run folder (with log.h5)")
    exp.add_argument(
        "--mcap",
        action="store_true",
        help="RUN/log.mcap with ROS 2 schemas (JointState, WrenchStamped, ...), sim time",
    )
    exp.set_defaults(run=_export)
