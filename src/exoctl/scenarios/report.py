"""Paper-style figures (PNG) and a self-contained report.html of a run folder."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np

from exoctl.figures import pyplot as _pyplot
from exoctl.files import replaced_atomically
from exoctl.video import VIDEO_NAME

#: The figures of a run, in the report's order; each log of a run of several has its own, named
#: <figure>_<label>.png.
FIGURES = ("path_and_joints", "forces", "constraint", "sliding_surfaces", "lyapunov")
#: The figures of the experiment kinds of exoctl.scenarios.admittance_experiments, one per run.
EXPERIMENT_FIGURES = ("steady_state", "offset_slope", "tuning_steps", "pareto")


def figure_names(logs: dict, folder: Path) -> list[str]:
    """The figures of `logs` that `folder` has, in the order figures() wrote them."""
    names = [f"{figure}{_suffix(logs, label)}.png" for label in logs for figure in FIGURES]
    names += [f"{figure}.png" for figure in EXPERIMENT_FIGURES]
    return [name for name in names if (folder / name).is_file()]


def _suffix(logs: dict, label: str) -> str:
    return "" if len(logs) == 1 else f"_{label}"


def experiment_report(kind: str):
    """(figures, section, notes) of an experiment kind (admittance_experiments.REPORTS), or None.
    Imported at the call: that module and the runners import each other, and this module is
    imported before both."""
    from exoctl.scenarios.admittance_experiments import REPORTS

    return REPORTS.get(kind)


def figures(
    kind: str, logs: dict, folder: Path, reference_path=None, metrics=None, config=None
) -> list[str]:
    """Write the figures of a run into `folder`; returns their file names. An experiment kind of
    exoctl.scenarios.admittance_experiments draws its own, from its logs and `metrics`. The
    Lyapunov figure of a run with metrics theorem1.lyapunov needs its `config` (the gains)."""
    plt = _pyplot()
    names = []

    def save(fig, figure):
        assert figure in FIGURES, figure
        name = f"{figure}{suffix}.png"
        fig.tight_layout()
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        names.append(name)

    def save_experiment(fig, figure):
        assert figure in EXPERIMENT_FIGURES, figure
        fig.tight_layout()
        fig.savefig(folder / f"{figure}.png", dpi=110)
        plt.close(fig)
        names.append(f"{figure}.png")

    experiment = experiment_report(kind)
    if experiment is not None:
        draw, _, _ = experiment
        draw(logs, metrics, save_experiment)
        return names

    for label, log in logs.items():
        t = log.time
        suffix = _suffix(logs, label)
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
        ax[0].set_xlabel("y (mm)")
        ax[0].set_ylabel("z (mm)")
        ax[0].set_title("task-space path")
        ax[0].legend()
        ax[1].plot(t, log["q" if truth else "q_measured"])
        ax[1].set_xlabel("t (s)")
        ax[1].set_ylabel("q (rad)")
        ax[1].set_title("joint angles")
        save(fig, "path_and_joints")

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
        save(fig, "forces")

        if "controller/phi" in log and np.any(log["controller/lambda_desired"]):
            fig, ax = plt.subplots(figsize=(10, 3))
            ax.plot(t, log["controller/phi"] * 1000)
            ax.set_xlabel("t (s)")
            ax.set_ylabel("phi (mm)")
            ax.set_title("constraint phi = n . x - D (Eq. 21)")
            save(fig, "constraint")
        if "controller/S_qp" in log:
            fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
            ax[0].plot(t, log["controller/S_qp"])
            ax[0].set_title("S_qp (Eq. 12)")
            ax[0].set_xlabel("t (s)")
            ax[1].plot(t, log["controller/S_qF"])
            ax[1].set_title("S_qF (Eq. 14)")
            ax[1].set_xlabel("t (s)")
            save(fig, "sliding_surfaces")
        entries = ((metrics or {}).get("theorem1") or {}).get("lyapunov", {})
        if (
            len(logs) == 1 and len(entries) == 1
        ):  # log.h5 of one run has no label: it loads as "run"
            entries = {label: next(iter(entries.values()))}
        if label in entries and config is not None:
            save(_lyapunov_figure(plt, config, log, entries[label]), "lyapunov")
    return names


def _lyapunov_figure(plt, config, log, entry):
    """V(t) of Eqs. (22)-(23) (log scale), samples outside sigma marked, and V's increments."""
    from exoctl import models
    from exoctl.scenarios.runners import lyapunov_series

    series, inside = lyapunov_series(models.load("exo-ul7"), config["controller"], entry, log)
    t, V = series["time"], series["V"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
    positive = V > 0
    ax[0].semilogy(
        t[positive],
        V[positive],
        lw=0.8,
        label=f"V ({inside.sum()} of {V.size} samples inside sigma)",
    )
    if np.any(~inside):
        ax[0].semilogy(
            t[~inside & positive], V[~inside & positive], "r.", ms=2, label="outside sigma"
        )
    ax[0].set_xlabel("t (s)")
    ax[0].set_ylabel("V (J)")
    ax[0].legend()
    ax[0].set_title(f"Lyapunov V, Eqs. (22)-(23), alpha = {entry['alpha']:.3g}")
    step = np.diff(V)
    both = inside[1:] & inside[:-1]
    rising = both & (step > entry["tolerance"])
    ax[1].semilogy(
        t[1:][rising], step[rising], "r.", ms=2, label=f"increases inside sigma ({rising.sum()})"
    )
    ax[1].semilogy(
        t[1:][both & ~rising], -step[both & ~rising], "b.", ms=1, alpha=0.3, label="-(decreases)"
    )
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("|V(t_k+1) - V(t_k)| (J)")
    ax[1].legend()
    ax[1].set_title("V's increments between control samples")
    return fig


def lyapunov_sentence(variant: str, entry: dict) -> str:
    """The report's one-sentence verdict on V along a logged run."""
    head = (
        f"{variant}: the Lyapunov function V of Eqs. (22)-(23) (alpha "
        f"= {entry['alpha']:.3g}, sigma = {entry['sigma']:.3g})"
    )
    verdict = entry["non_increasing_inside_sigma"]
    if verdict is None:
        return head + " cannot be judged: no logged sample lies inside sigma (no certified region)."
    if verdict:
        return (
            head
            + f" is non-increasing at every one of the {entry['samples_inside_sigma']} samples "
            "inside sigma, as the proof says (from "
            f"{entry['V0']:.4g} J to {entry['V_final']:.4g} J)."
        )
    relative = entry["max_increase_relative_to_V0"]
    return (
        head
        + f" is NOT non-increasing inside sigma: it rises at {entry['increases_inside_sigma']} of "
        f"{entry['samples_inside_sigma']} samples, by at most "
        f"{entry['max_increase']:.3g} J (at t = {entry['max_increase_time_s']:.4g} s"
        + ("" if relative is None else f", {relative:.2g} of V(0)")
        + f"), while it falls from {entry['V0']:.4g} J to {entry['V_final']:.4g} J over the run; "
        f"the torque was saturated at {entry['saturated_samples_inside_sigma']} of those samples."
    )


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
        f"<td>{_format(f['time_s'])}</td>"
        "<td>"
        f"{'-' if f.get('detection_latency_s') is None else _format(f['detection_latency_s'])}"
        "</td>"
        f"<td>{html.escape(str(f['action']))}</td></tr>"
        for f in faults
    ]
    return f"<table>{head}{''.join(rows)}</table>"


def _format(value):
    if isinstance(value, float):
        return f"{value:.6g}"
    if value is None:
        return "never"
    return html.escape(str(value))


def _value(value, scale=1.0):
    if isinstance(value, bool):
        return "yes" if value else "no"
    if value is None:
        return "never"
    return f"{value * scale:.4g}"


def _verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


def key_results(kind: str, config: dict, metrics: dict) -> tuple[list[str], list[tuple]]:
    """The run's key results against the paper's or the issue's targets: (columns: one per method
    or variant, rows: (quantity, unit, value per column, target, verdict)). Lengths in mm."""
    rows = []
    if kind == "lexos":
        targets, columns = config["targets"], ["this run"]

        def bounded(quantity, key, unit, scale=1.0):
            value = metrics.get(key)
            ok = value is not None and value <= targets[key]
            rows.append(
                (
                    quantity,
                    unit,
                    [_value(value, scale)],
                    f"<= {targets[key] * scale:g}",
                    _verdict(ok),
                )
            )

        bounded("position RMS error (after task.settle_s)", "position_rmse_m", "mm", 1000)
        if config["task"]["force_control"]:
            bounded("force RMS error (after task.settle_s)", "force_rmse_n", "N")
            bounded("largest |phi| off the surface (Eq. 21)", "constraint_max_m", "mm", 1000)
            rows.append(
                ("force convergence time", "s", [_value(metrics.get("convergence_time_s"))], "", "")
            )
        elif "user_force_max_n" in metrics:
            rows.append(
                (
                    "peak user force (after task.settle_s)",
                    "N",
                    [_value(metrics["user_force_max_n"])],
                    f"paper: {targets['user_force_max_n']:g}",
                    "for comparison",
                )
            )
        key = (
            "position_convergence_time_s"
            if config["task"]["force_control"]
            else "convergence_time_s"
        )
        rows.append(("position convergence time", "s", [_value(metrics.get(key))], "", ""))
        rows.append(
            (
                "peak handle force",
                "N",
                [_value(metrics["interaction_force_max_n"]["handle_sensor"])],
                "",
                "",
            )
        )
    elif kind == "exoul7-admittance":
        rms, peak = metrics["interaction_force_rms_n"], metrics["interaction_force_max_n"]
        columns = list(rms)
        for sensor in next(iter(rms.values()), {}):
            values = [rms[m][sensor] for m in columns]
            # Seed 000 makes no claim about force during motion (no experiments section).
            claim, verdict = "no claim (seed 000)", ""
            rows.append(
                (
                    f"RMS interaction force, {sensor}",
                    "N",
                    [_value(v) for v in values],
                    claim,
                    verdict,
                )
            )
        for sensor in next(iter(peak.values()), {}):
            rows.append(
                (
                    f"peak interaction force, {sensor}",
                    "N",
                    [_value(peak[m][sensor]) for m in columns],
                    "",
                    "",
                )
            )
        for key, quantity in (
            ("hand_tracking_rmse_m", "hand RMS error to the user's target"),
            ("position_rmse_m", "end effector RMS error to the hand"),
        ):
            if key in metrics:
                rows.append(
                    (
                        quantity,
                        "mm",
                        [
                            _value(metrics[key][m], 1000) if m in metrics[key] else "-"
                            for m in columns
                        ],
                        "",
                        "",
                    )
                )
        stability = metrics.get("coupled_stability")
        if stability and "pid-admittance" in columns:
            from exoctl.design.stability import critical_text

            person = config["plant"]["human"]["K_m"]

            def pid_only(value):
                return [value if m == "pid-admittance" else "-" for m in columns]

            k = stability["critical_K_m_n_m"]
            rows.append(
                (
                    "critical human stiffness K_m (linearised whole-arm loop)",
                    "N/m",
                    pid_only(critical_text(k, stability["stable"], _value)),
                    f"above this person's {_value(person)}",
                    _verdict(stability["stable"]),
                )
            )
            d = stability["critical_delay_samples"]
            rows.append(
                (
                    "measurement delay at which the loop turns unstable",
                    "samples",
                    pid_only(str(d) if d is not None else "none up to 200"),
                    "",
                    "",
                )
            )
    elif kind.startswith("exoul7-admittance-"):
        from exoctl.scenarios.admittance_experiments import key_results as experiment_results

        columns, rows = experiment_results(kind, metrics, _value)
    else:  # exoul7-regulation
        converged = metrics["all_converged"]
        columns = list(converged)
        rows.append(
            (
                f"every run converged ({metrics['runs']} per variant)",
                "",
                [_value(converged[v]) for v in columns],
                "yes (Theorem 1, seed 000)",
                _verdict(all(converged.values())),
            )
        )
        rows.append(
            (
                "largest final error",
                "mm",
                [_value(metrics["final_error_max_m"][v], 1000) for v in columns],
                "",
                "",
            )
        )
        rows.append(
            (
                "longest convergence time",
                "s",
                [_value(metrics["convergence_time_max_s"][v]) for v in columns],
                "",
                "",
            )
        )
        lyapunov = metrics.get("theorem1", {}).get("lyapunov")
        if lyapunov:
            verdicts = [
                lyapunov[v]["non_increasing_inside_sigma"] if v in lyapunov else None
                for v in columns
            ]
            rows.append(
                (
                    "V of Eqs. (22)-(23) non-increasing inside sigma (logged run)",
                    "",
                    ["no sample inside" if ok is None else _value(ok) for ok in verdicts],
                    "yes (proof of Theorem 1)",
                    _verdict(all(ok is True for ok in verdicts)),
                )
            )
    return columns, rows


def _results_table(kind: str, config: dict, metrics: dict) -> str:
    columns, rows = key_results(kind, config, metrics)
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
    sections: list[tuple[str, str]] = (),
) -> Path:
    """report.html of a run folder: the scenario, its key results against the targets, an
    experiment kind's own `sections` ((title, HTML body) each), figures and the video
    (RUN/video.webm when it exists), then the rest (safety, every metric, the notes against the
    paper, the configuration). Written atomically."""
    rows = "\n".join(
        f"<tr><td>{html.escape(k)}</td><td>{_format(v)}</td></tr>" for k, v in _rows(metrics)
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
<h2>Key results</h2>{_results_table(scenario["kind"], config, metrics)}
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
