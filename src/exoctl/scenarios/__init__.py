"""Shipped scenarios that reproduce the papers' experiments, and `exoctl run`.

A scenario is a TOML file (see data/*.toml); `load` validates it (unknown keys, wrong types and
out-of-range values are rejected naming the key), `run` simulates it and writes a run folder:
config.toml, log.h5, metrics.json, figures (PNG), optionally video.webm (exoctl.video) and
report.html, all written into a temporary folder first and moved into place at the end, so an
interrupted run leaves no half result.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from exoctl.scenarios import report
from exoctl.scenarios.kinds import kind_of, schema_for
from exoctl.scenarios.schema import (
    ConfigError,
    apply_override,
    find_file,
    parse_file,
    shipped_files,
    to_toml,
    validate,
)

DATA = Path(__file__).parent / "data"

__all__ = [
    "ConfigError",
    "describe",
    "evaluate",
    "list_scenarios",
    "load",
    "load_run_logs",
    "run",
    "rebuild_report",
    "render_video",
]


def list_scenarios() -> dict[str, str]:
    """Shipped scenario names and descriptions."""
    return shipped_files(DATA, "scenario")


def load(name_or_path: str, overrides: Sequence[str] = (), faults: Sequence[str] = ()) -> dict:
    """A validated scenario; overrides are `KEY=VALUE`, faults `KIND@TIME[:PARAM[:DURATION]]`."""
    path = find_file(name_or_path, DATA, "scenario")
    raw = parse_file(path)
    gains = (
        raw.get("controller", {}).get("gains") if isinstance(raw.get("controller"), dict) else None
    )
    if isinstance(gains, str) and gains:
        # A scenario names its gains file from its own folder; --set controller.gains from the cwd.
        raw["controller"] = dict(raw["controller"], gains=str(path.parent / gains))
    robot = raw.get("scenario", {}).get("robot") if isinstance(raw.get("scenario"), dict) else None
    if isinstance(robot, str) and robot and (path.parent / robot).is_file():
        # A robot file the same way (a shipped robot is a name, not a file beside the scenario).
        raw["scenario"] = dict(raw["scenario"], robot=str(path.parent / robot))
    for assignment in overrides:
        apply_override(raw, assignment)
    if faults:
        from exoctl.safety import FaultSpec

        raw = dict(raw, faults=list(raw.get("faults", [])))
        for text in faults:
            spec = FaultSpec.parse(text)
            entry = {"kind": spec.kind, "time_s": spec.time}
            if spec.param is not None:
                entry["param"] = spec.param
            if spec.duration is not None:
                entry["duration_s"] = spec.duration
            raw["faults"].append(entry)
    return validate(raw)


def describe(name_or_path: str) -> list[dict]:
    """Every parameter of a scenario: its key, value here, default, unit, bounds and description."""
    from exoctl.params import walk

    config = load(name_or_path)
    rows = []
    for key, field in walk(schema_for(config["scenario"]["kind"])):
        value = config
        for part in key.split("."):
            value = value[part]
        bounds = field.choices or (field.low, field.high)
        rows.append(
            {
                "key": key,
                "value": value,
                "default": field.default,
                "unit": field.unit,
                "type": field.kind,
                "bounds": list(bounds),
                "description": field.doc,
                "cpp_default": field.cpp,
            }
        )
    return rows


def _progress_bar(stream=sys.stderr):
    start = time.time()

    def show(fraction: float):
        width = 30
        filled = int(width * min(max(fraction, 0.0), 1.0))
        stream.write(
            f"\r[{'#' * filled}{'.' * (width - filled)}] "
            f"{100 * fraction:5.1f}%  {time.time() - start:6.1f} s"
        )
        stream.flush()
        if fraction >= 1.0:
            stream.write("\n")

    return show


def _make_staging_folder(out: Path) -> Path:
    """The temporary folder beside `out` that the run is written into, made before the run starts:
    creating it is the writability check (os.access says yes to root on a read-only folder)."""
    parent = out.parent if str(out.parent) else Path(".")
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder")
    if not parent.is_dir():
        raise ConfigError(f"--out {out}: folder {parent} does not exist")
    try:
        tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{out.name}."))
    except OSError as e:
        raise ConfigError(f"--out {out}: not writable ({e.strerror})") from None
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)  # mkdtemp makes it private; the run folder is an ordinary one
    return tmp


def run(config: dict, out: Path, progress: bool = True, device=None, video=None) -> dict:
    """Simulate `config`, or run its controller on `device` (an exoctl.device.OnDevice), and write
    the run folder `out`; `video` (exoctl.video.VideoOptions) renders video.webm into it too, which
    the report embeds. Returns the metrics."""
    out = Path(out)
    if video is not None and device is not None:
        raise ConfigError(
            "--video: a device run cannot be rendered (its log has what the controller measured, "
            "not the simulated arm)"
        )
    tmp = _make_staging_folder(out)
    try:
        result, metrics = evaluate(
            config, _progress_bar() if progress else (lambda fraction: None), device
        )
        (tmp / "config.toml").write_text(to_toml(config))
        _save_logs(result["logs"], tmp / "log.h5")
        (tmp / "metrics.json").write_text(
            json.dumps(_json_ready(metrics), indent=2, allow_nan=False) + "\n"
        )
        names = report.figures(
            kind_of(config), result["logs"], tmp, result.get("reference_path"), metrics, config
        )
        if video is not None:
            from exoctl import video as rendering

            rendering.render(
                result["logs"],
                tmp / rendering.VIDEO_NAME,
                config["plant"]["control_period_s"],
                video,
            )
        _write_report(tmp, config, metrics, names)
        _move_into_place(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return metrics


def evaluate(config: dict, progress=lambda fraction: None, device=None) -> tuple[dict, dict]:
    """Simulate `config`, or run its controller on `device` (exoctl.device.OnDevice), without
    writing anything: (the runner's result with its logs, metrics)."""
    started = time.time()
    kind = kind_of(config)
    result = (
        kind.run(config, progress) if device is None else kind.run(config, progress, execute=device)
    )
    metrics = _common_metrics(config, result, time.time() - started)
    if device is not None:
        metrics.update(device.metrics())
    metrics.update(result["metrics"])
    metrics.update(safety_metrics(config, result["logs"], result["recorded_faults"]))
    metrics.update(kind.extra_metrics(config))
    return result, metrics


def safety_metrics(config: dict, logs: dict, recorded: dict) -> dict:
    """`faults`: per injected fault and run (source "injected": detection latency, action, peak
    force), then every fault the supervisor recorded (source "supervisor": kind, time, index,
    value, limit, action; `injection` the index of the injected fault active at that time, with
    `detection_latency_s` from its start, or null with a null latency for a fault the supervisor
    found on its own). `recorded` maps a run to its supervisor's fault ring (Plant.safety_faults),
    runs without a log included. Also the supervisor's final level per logged run, and
    `supervised`."""
    from exoctl.safety.faults import fault_report, level_of
    from exoctl.scenarios.kinds.common import safety_setup

    safety, faults = safety_setup(config)
    entries, final = [], {}
    for name, log in logs.items():
        for entry in fault_report(
            log, faults, config["safety"]["force_limit_n"], config["plant"]["control_period_s"]
        ):
            entries.append({"run": name, "source": "injected", **entry})
        if "supervisor/level" in log:
            final[name] = level_of(log["supervisor/level"][-1])
    for name, records in recorded.items():
        injected = {e["kind"]: e for e in entries if e["run"] == name}
        for record in records:
            cause = None
            for i, fault in enumerate(faults):
                duration = fault.as_dict()["duration_s"]
                end = math.inf if duration is None else fault.time + duration
                if fault.time - 1e-9 <= record["time"] < end + 1e-9:
                    cause = i
            latency = None
            if cause is not None:
                entry = injected.get(faults[cause].kind, {})
                start = (
                    entry.get("limit_crossed_s")
                    or entry.get("oscillation_onset_s")
                    or faults[cause].time
                )
                latency = max(record["time"] - start, 0.0)
            entries.append(
                {
                    "run": name,
                    "source": "supervisor",
                    "kind": record["kind"],
                    "time_s": record["time"],
                    "index": record["index"],
                    "value": record["value"],
                    "limit": record["limit"],
                    "action": record["action"],
                    "injection": cause,
                    "detection_latency_s": latency,
                }
            )
    return {"supervised": safety is not None, "faults": entries, "supervisor_final_level": final}


def _json_ready(value):
    """Strict JSON: a non-finite number (a limit never reached, say) becomes null."""
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _common_metrics(config, result, wall):
    logs = result["logs"]
    duration = sum(
        float(log.time[-1] - log.time[0]) + config["plant"]["control_period_s"]
        for log in logs.values()
    )
    return {
        "duration_s": duration,
        "control_period_s": config["plant"]["control_period_s"],
        "wall_time_s": wall,
        "realtime_factor": duration / wall if wall > 0 else None,
    }


def _save_logs(logs: dict, path: Path):
    if len(logs) == 1:
        next(iter(logs.values())).save(path)
        return
    import h5py

    with h5py.File(path, "w") as f:
        for label, log in logs.items():
            group = f.create_group(label)
            for key, value in log.attributes.items():
                group.attrs[key] = value
            for name, channel in log.channels.items():
                dataset = group.create_dataset(name, data=channel.data, compression="lzf")
                dataset.attrs["unit"] = channel.unit
                dataset.attrs["frame"] = channel.frame


def _move_into_place(tmp: Path, out: Path):
    if not out.exists():
        os.replace(tmp, out)
        return
    for item in tmp.iterdir():
        os.replace(item, out / item.name)


def rebuild_report(folder: Path) -> Path:
    """`exoctl report DIR`: figures and report.html again from log.h5, config.toml, metrics.json."""
    config, metrics, logs = _read_run_folder(folder)
    names = report.figures(kind_of(config), logs, Path(folder), metrics=metrics, config=config)
    return _write_report(Path(folder), config, metrics, names)


def _write_report(folder: Path, config: dict, metrics: dict, figure_names: list[str]) -> Path:
    """report.html with the kind's key results, notes against the paper and own section."""
    kind = kind_of(config)
    return report.write_html(
        folder,
        config,
        metrics,
        figure_names,
        kind.paper_notes(config, metrics),
        kind.key_results(config, metrics),
        [] if kind.section is None else [kind.section(metrics)],
    )


def render_video(folder: Path, options=None) -> Path:
    """`exoctl render RUN`: RUN/video.webm replayed from log.h5 (exoctl.video), then report.html
    again with the video in it (the figures are kept as they are). Returns the video's path."""
    from exoctl import video

    folder = Path(folder)
    config, metrics, logs = _read_run_folder(folder)
    path = video.render(
        logs,
        folder / video.VIDEO_NAME,
        config["plant"]["control_period_s"],
        options or video.VideoOptions(),
        where=str(folder / "log.h5"),
    )
    _write_report(folder, config, metrics, report.figure_names(kind_of(config), logs, folder))
    return path


def _read_run_folder(folder: Path) -> tuple[dict, dict, dict]:
    """(config, metrics, logs) of a run folder; ConfigError naming the file it lacks."""
    folder = Path(folder)
    for name in ("config.toml", "log.h5", "metrics.json"):
        if not (folder / name).is_file():
            raise ConfigError(f"{folder}: not a run folder (no {name})")
    config = validate(parse_file(folder / "config.toml"))
    return config, json.loads((folder / "metrics.json").read_text()), load_run_logs(folder)


def load_run_logs(folder: Path) -> dict:
    """A run folder's log.h5: {"run": Log} for one run, {method: Log} for a file of groups."""
    import h5py

    from exoctl.sim.log import Log

    path = Path(folder) / "log.h5"
    if not path.is_file():
        raise ConfigError(f"{folder}: not a run folder (no log.h5)")
    with h5py.File(path, "r") as f:
        grouped = (
            all(isinstance(f[k], h5py.Group) and "time" in f[k] for k in f.keys())
            and "time" not in f
        )
        labels = list(f.keys()) if grouped else None
    if labels:
        return {label: _load_group(path, label) for label in labels}
    return {"run": Log.load(path)}


def _load_group(path, label):
    import h5py

    from exoctl.sim.log import Channel, Log

    channels = {}
    with h5py.File(path, "r") as f:
        group = f[label]

        def visit(name, item):
            if isinstance(item, h5py.Dataset):
                channels[name] = Channel(
                    item[()], str(item.attrs.get("unit", "")), str(item.attrs.get("frame", ""))
                )

        group.visititems(visit)
        attributes = dict(group.attrs)
    return Log(channels, attributes)
