"""Paper-style figures (PNG) and a self-contained report.html of a run folder."""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from exoctl.figures import pyplot as _pyplot
from exoctl.files import replaced_atomically
from exoctl.video import VIDEO_NAME

#: The figures run_figures draws of each log, in the report's order (a kind lists those it draws).
RUN_FIGURES = ("path_and_joints", "forces", "constraint", "sliding_surfaces")


def figure_names(kind, logs: dict, folder: Path) -> list[str]:
    """The figures of `logs` that `folder` has, in the order figures() wrote them."""
    if kind.per_run_figures:
        names = [f"{figure}{_suffix(logs, label)}.png" for label in logs for figure in kind.figures]
    else:
        names = [f"{figure}.png" for figure in kind.figures]
    return [name for name in names if (folder / name).is_file()]


def _suffix(logs: dict, label: str) -> str:
    return "" if len(logs) == 1 else f"_{label}"


def figures(kind, logs: dict, folder: Path, reference_path=None, metrics=None, config=None):
    """Write the figures of a run of `kind` (exoctl.scenarios.kinds.common.Kind) into `folder`;
    returns their file names. The kind draws them, calling save(fig, figure) for a figure of the
    whole run, save(fig, figure, label) for one of a log of its (<figure>_<label>.png when there
    are several logs)."""
    plt = _pyplot()
    names = []

    def save(fig, figure, label=None):
        assert figure in kind.figures, figure
        name = f"{figure}{'' if label is None else _suffix(logs, label)}.png"
        fig.tight_layout()
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        names.append(name)

    kind.draw(logs, metrics, save, config, reference_path)
    return names


def run_figures(logs: dict, save, reference_path=None, hand: bool = False, per_log=None) -> None:
    """The figures of RUN_FIGURES of each log that has their channels; `hand`: the human's hand in
    the path; per_log(label, log, save) draws a kind's own figures of the log after them."""
    plt = _pyplot()
    for label, log in logs.items():
        t = log.time
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        truth = "task/position" in log  # a simulation's; a device run has what it measured
        p = log["task/position" if truth else "task/position_measured"] * 1000
        ax[0].plot(p[:, 1], p[:, 2], label="end effector")
        if reference_path is not None:
            r = reference_path * 1000
            ax[0].plot(r[:, 1], r[:, 2], "--", label="reference")
        if "human/hand_position" in log and hand:
            h = log["human/hand_position"] * 1000
            ax[0].plot(h[:, 1], h[:, 2], ":", label="human hand")
        ax[0].set_xlabel("y (mm)")
        ax[0].set_ylabel("z (mm)")
        ax[0].set_title("task-space path")
        ax[0].legend()
        ax[1].plot(t, log["q" if truth else "q_measured"])
        ax[1].set_xlabel("t (s)")
        ax[1].set_ylabel("q (rad)")
        ax[1].set_title("joint angles")
        save(fig, "path_and_joints", label)

        fig, ax = plt.subplots(figsize=(10, 3.5))
        for name in log.channels:
            if name.startswith("sensors/") and name.endswith(
                "wrench_true" if truth else "wrench_measured"
            ):
                ax.plot(t, np.linalg.norm(log[name][:, :3], axis=1), label=name.split("/")[1])
        if "controller/lambda" in log and np.any(log["controller/lambda_desired"]):
            ax.plot(t, log["controller/lambda"], label="lambda (normal force)")
            ax.plot(t, log["controller/lambda_desired"], "--", label="lambda_d")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("force (N)")
        ax.set_title("interaction forces")
        ax.legend()
        save(fig, "forces", label)

        if "controller/phi" in log and np.any(log["controller/lambda_desired"]):
            fig, ax = plt.subplots(figsize=(10, 3))
            ax.plot(t, log["controller/phi"] * 1000)
            ax.set_xlabel("t (s)")
            ax.set_ylabel("phi (mm)")
            ax.set_title("constraint phi = n . x - D (Eq. 21)")
            save(fig, "constraint", label)
        if "controller/S_qp" in log:
            fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
            ax[0].plot(t, log["controller/S_qp"])
            ax[0].set_title("S_qp (Eq. 12)")
            ax[0].set_xlabel("t (s)")
            ax[1].plot(t, log["controller/S_qF"])
            ax[1].set_title("S_qF (Eq. 14)")
            ax[1].set_xlabel("t (s)")
            save(fig, "sliding_surfaces", label)
        if per_log is not None:
            per_log(label, log, save)


def _rows(metrics: dict, prefix=""):
    for key, value in metrics.items():
        if key in ("per_run", "faults"):
            continue
        if isinstance(value, dict):
            yield from _rows(value, f"{prefix}{key} / ")
        else:
            yield f"{prefix}{key}", value


def _faults_table(metrics: dict) -> str:
    """Every fault of metrics.json: injected ones, then what the supervisor recorded."""
    if not metrics.get("supervised", False) and not metrics.get("faults"):
        return "<p>Not supervised (safety.enabled = off).</p>"
    faults = metrics.get("faults", [])
    if not faults:
        return "<p>No fault recorded: the supervisor stayed in running.</p>"
    head = (
        "<tr><th>run</th><th>source</th><th>kind</th><th>time "
        "(s)</th><th>detection latency (s)</th><th>action</th></tr>"
    )
    rows = [
        f"<tr><td>{html.escape(str(f['run']))}</td><td>{f['source']}</td>"
        f"<td>{html.escape(f['kind'])}</td>"
        f"<td>{format_value(f['time_s'])}</td>"
        "<td>"
        f"{'-' if f.get('detection_latency_s') is None else format_value(f['detection_latency_s'])}"
        "</td>"
        f"<td>{html.escape(str(f['action']))}</td></tr>"
        for f in faults
    ]
    return f"<table>{head}{''.join(rows)}</table>"


def format_value(value):
    if isinstance(value, float):
        return f"{value:.6g}"
    if value is None:
        return "never"
    return html.escape(str(value))


def cell(value, scale=1.0):
    if isinstance(value, bool):
        return "yes" if value else "no"
    if value is None:
        return "never"
    return f"{value * scale:.4g}"


def verdict_of(ok: bool) -> str:
    return "met" if ok else "NOT met"


def shown(value, scale=1.0):
    """A key-results cell that may be missing: "-" then."""
    return "-" if value is None else cell(value, scale)


def _results_table(columns: list[str], rows: list[tuple]) -> str:
    head = (
        "<tr><th>quantity</th><th>unit</th>"
        + "".join(f"<th>{html.escape(c)}</th>" for c in columns)
        + "<th>target</th><th>verdict</th></tr>"
    )
    body = "".join(
        f"<tr><td>{html.escape(q)}</td><td>{html.escape(u)}</td>"
        + "".join(f'<td class="number">{html.escape(v)}</td>' for v in values)
        + f"<td>{html.escape(target)}</td><td>{html.escape(verdict)}</td></tr>"
        for q, u, values, target, verdict in rows
    )
    return f'<table id="results">{head}{body}</table>'


def _video(folder: Path) -> str:
    """The run's video as a data URI (the report stays one self-contained file), or a note."""
    path = folder / VIDEO_NAME
    if not path.is_file():
        return (
            "<p>No video: <code>exoctl render RUN</code> (or "
            "<code>exoctl run ... --video</code>) makes one.</p>"
        )
    data = base64.b64encode(path.read_bytes()).decode()
    return (
        '<video id="run-video" controls muted preload="auto" '
        f'src="data:video/webm;base64,{data}"></video>'
    )


def write_html(
    folder: Path,
    config: dict,
    metrics: dict,
    figure_names: list[str],
    notes: list[str],
    results: tuple[list[str], list[tuple]],
    sections: Sequence[tuple[str, str]] = (),
) -> Path:
    """report.html of a run folder: the scenario, its key `results` against the targets (its
    kind's key_results: columns, rows), a kind's own `sections` ((title, HTML body) each),
    figures and the video
    (RUN/video.webm when it exists), then the rest (safety, every metric, the notes against the
    paper, the configuration). Written atomically."""
    rows = "\n".join(
        f"<tr><td>{html.escape(k)}</td><td>{format_value(v)}</td></tr>" for k, v in _rows(metrics)
    )
    images = []
    for name in figure_names:
        data = base64.b64encode((folder / name).read_bytes()).decode()
        images.append(
            f'<figure><img alt="{html.escape(name)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(name)}</figcaption></figure>"
        )
    note_items = "\n".join(f"<li>{html.escape(n)}</li>" for n in notes)
    safety = _faults_table(metrics)
    scenario = config["scenario"]
    summary = (
        f"{metrics['duration_s']:.4g} s simulated, control period "
        f"{config['plant']['control_period_s'] * 1000:g} ms, seed "
        f"{scenario['seed']}, safety supervisor {config['safety']['enabled']}"
    )
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>exoctl run: {html.escape(scenario["kind"])}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:1em auto}}td,th{{padding:2px 12px;text-align:left}}
img,video{{max-width:100%}}table{{border-collapse:collapse}}tr:nth-child(even){{background:#f2f2f2}}
th{{background:#dde4ee}}td.number{{text-align:right;font-variant-numeric:tabular-nums}}h1{{margin:0.2em 0}}</style></head>
<body><h1>exoctl run: {html.escape(scenario["kind"])}</h1>
<p>{html.escape(scenario["description"])}<br>{html.escape(summary)}</p>
<h2>Key results</h2>{_results_table(*results)}
{"".join(f"<h2>{html.escape(title)}</h2>{body}" for title, body in sections)}
<h2>Figures</h2>{"".join(images)}
<h2>Video</h2>{_video(folder)}
<h2>Safety</h2>{safety}
<h2>Against the paper</h2><ul>{note_items}</ul>
<h2>Every metric</h2><table>{rows}</table>
<h2>Configuration</h2><pre>{html.escape(json.dumps(config, indent=2))}</pre>
<p id="figure-check"></p><p id="video-check"></p><p id="results-check"></p>
<script>
// States what the browser made of the page (read by the test that renders it): how many figures
// it decoded, the video's duration, and where the results table lies in the first screen.
window.addEventListener("load", function () {{
  var images = document.images, decoded = 0;
  for (var i = 0; i < images.length; i++) if (images[i].complete && images[i].naturalWidth > 0) decoded++;
  document.getElementById("figure-check").textContent = "figures decoded: " + decoded + "/" + images.length;
  var box = document.getElementById("results").getBoundingClientRect();
  document.getElementById("results-check").textContent = "results table: top " + Math.round(box.top) +
    " px, bottom " + Math.round(box.bottom) + " px, window " + window.innerWidth + "x" + window.innerHeight;
}});
var video = document.getElementById("run-video");
if (video) {{
  var shown = function () {{
    document.getElementById("video-check").textContent = "video duration: " + video.duration + " s, " +
      video.videoWidth + "x" + video.videoHeight;
  }};
  if (video.readyState >= 1) shown(); else video.addEventListener("loadedmetadata", shown);
  video.addEventListener("error", function () {{
    document.getElementById("video-check").textContent = "video error: " + (video.error && video.error.code);
  }});
}}
</script>
</body></html>
"""  # noqa: E501 (the page's HTML, CSS and JavaScript lines, kept as the browser gets them)
    path = folder / "report.html"
    with replaced_atomically(path) as tmp:
        tmp.write_text(page)
    return path
