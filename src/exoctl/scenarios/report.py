"""Paper-style figures (PNG) and a self-contained report.html of a run folder."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figures(kind: str, logs: dict, folder: Path, reference_path=None, metrics=None) -> list[str]:
    """Write the figures of a run into `folder`; returns their file names. An experiment kind of
    exoctl.scenarios.admittance_experiments draws its own, from its logs and `metrics`."""
    plt = _pyplot()
    names = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        names.append(name)

    if kind == "exoul7-admittance-steady":
        from exoctl.scenarios.admittance_experiments import steady_figures

        steady_figures(logs, metrics, metrics["window_s"], save)
        return names
    if kind == "exoul7-admittance-tuning":
        from exoctl.scenarios.admittance_experiments import tuning_figures

        tuning_figures(logs, metrics, save)
        return names
    if kind == "exoul7-admittance-matched":
        from exoctl.scenarios.admittance_experiments import matched_figures

        matched_figures(logs, metrics, save)
        return names

    for label, log in logs.items():
        t = log.time
        suffix = "" if len(logs) == 1 else f"_{label}"
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        truth = "task/position" in log  # a simulation's; a device run has what it measured
        p = log["task/position" if truth else "task/position_measured"] * 1000
        ax[0].plot(p[:, 1], p[:, 2], label="end effector")
        if reference_path is not None:
            r = reference_path * 1000
            ax[0].plot(r[:, 1], r[:, 2], "--", label="reference")
        if "human/hand_position" in log and kind == "exoul7-admittance":
            h = log["human/hand_position"] * 1000
            ax[0].plot(h[:, 1], h[:, 2], ":", label="human hand")
        ax[0].set_xlabel("y (mm)"); ax[0].set_ylabel("z (mm)"); ax[0].set_title("task-space path"); ax[0].legend()
        ax[1].plot(t, log["q" if truth else "q_measured"]); ax[1].set_xlabel("t (s)"); ax[1].set_ylabel("q (rad)"); ax[1].set_title("joint angles")
        save(fig, f"path_and_joints{suffix}.png")

        fig, ax = plt.subplots(figsize=(10, 3.5))
        for name in log.channels:
            if name.startswith("sensors/") and name.endswith("wrench_true" if truth else "wrench_measured"):
                ax.plot(t, np.linalg.norm(log[name][:, :3], axis=1), label=name.split("/")[1])
        if "controller/lambda" in log and np.any(log["controller/lambda_desired"]):
            ax.plot(t, log["controller/lambda"], label="lambda (normal force)")
            ax.plot(t, log["controller/lambda_desired"], "--", label="lambda_d")
        ax.set_xlabel("t (s)"); ax.set_ylabel("force (N)"); ax.set_title("interaction forces"); ax.legend()
        save(fig, f"forces{suffix}.png")

        if "controller/phi" in log and np.any(log["controller/lambda_desired"]):
            fig, ax = plt.subplots(figsize=(10, 3))
            ax.plot(t, log["controller/phi"] * 1000)
            ax.set_xlabel("t (s)"); ax.set_ylabel("phi (mm)"); ax.set_title("constraint phi = n . x - D (Eq. 21)")
            save(fig, f"constraint{suffix}.png")
        if "controller/S_qp" in log:
            fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
            ax[0].plot(t, log["controller/S_qp"]); ax[0].set_title("S_qp (Eq. 12)"); ax[0].set_xlabel("t (s)")
            ax[1].plot(t, log["controller/S_qF"]); ax[1].set_title("S_qF (Eq. 14)"); ax[1].set_xlabel("t (s)")
            save(fig, f"sliding_surfaces{suffix}.png")
    return names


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
    head = "<tr><th>run</th><th>source</th><th>kind</th><th>time (s)</th><th>detection latency (s)</th><th>action</th></tr>"
    rows = [f"<tr><td>{html.escape(str(f['run']))}</td><td>{f['source']}</td><td>{html.escape(f['kind'])}</td>"
            f"<td>{_format(f['time_s'])}</td>"
            f"<td>{'-' if f.get('detection_latency_s') is None else _format(f['detection_latency_s'])}</td>"
            f"<td>{html.escape(str(f['action']))}</td></tr>" for f in faults]
    return f"<table>{head}{''.join(rows)}</table>"


def _format(value):
    if isinstance(value, float):
        return f"{value:.6g}"
    if value is None:
        return "never"
    return html.escape(str(value))


def write_html(folder: Path, config: dict, metrics: dict, figure_names: list[str], notes: list[str],
               sections: list[tuple[str, str]] = ()) -> Path:
    """report.html; `sections` are an experiment's own (title, HTML body), after the metrics."""
    rows = "\n".join(f"<tr><td>{html.escape(k)}</td><td>{_format(v)}</td></tr>" for k, v in _rows(metrics))
    images = []
    for name in figure_names:
        data = base64.b64encode((folder / name).read_bytes()).decode()
        images.append(f'<figure><img alt="{html.escape(name)}" src="data:image/png;base64,{data}">'
                      f"<figcaption>{html.escape(name)}</figcaption></figure>")
    note_items = "\n".join(f"<li>{html.escape(n)}</li>" for n in notes)
    safety = _faults_table(metrics)
    scenario = config["scenario"]
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>exoctl run: {html.escape(scenario['kind'])}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto}}td{{padding:2px 12px}}
img{{max-width:100%}}table{{border-collapse:collapse}}tr:nth-child(even){{background:#f2f2f2}}</style></head>
<body><h1>exoctl run: {html.escape(scenario['kind'])}</h1>
<p>{html.escape(scenario['description'])}</p>
<h2>Metrics</h2><table>{rows}</table>
{''.join(f"<h2>{html.escape(title)}</h2>{body}" for title, body in sections)}
<h2>Safety</h2>{safety}
<h2>Against the paper</h2><ul>{note_items}</ul>
<h2>Figures</h2>{''.join(images)}
<h2>Configuration</h2><pre>{html.escape(json.dumps(config, indent=2))}</pre>
<p id="figure-check"></p>
<script>
// States how many figures the browser decoded (read by the test that renders this page).
window.addEventListener("load", function () {{
  var images = document.images, decoded = 0;
  for (var i = 0; i < images.length; i++) if (images[i].complete && images[i].naturalWidth > 0) decoded++;
  document.getElementById("figure-check").textContent = "figures decoded: " + decoded + "/" + images.length;
}});
</script>
</body></html>
"""
    path = folder / "report.html"
    path.write_text(page)
    return path
