"""A study's table (cases.parquet) and its self-contained report.html."""

from __future__ import annotations

import base64
import html
import io
import json
import math
from pathlib import Path

import numpy as np

from exoctl.files import replaced_atomically

#: Cluster sizes the report projects the study's time onto, from the measured per-case cost.
PROJECTED_CORES = (1, 2, 8, 32, 128)
WORST = 3


def flatten(metrics: dict, prefix: str = "") -> dict[str, float | None]:
    """Scalar metrics by dotted path; lists (fault records, per-run lists) and flags left out."""
    out = {}
    for key, value in metrics.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, path + "."))
        elif value is None:
            out[path] = None
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[path] = float(value)
    return out


def tripped(metrics: dict) -> bool:
    """The supervisor left its running level in some run of the case."""
    return any(level != "running" for level in metrics.get("supervisor_final_level", {}).values())


def outside_stability(metrics: dict) -> bool | None:
    """The case's person is outside its gains' coupled-stability boundary: the linearised
    whole-arm loop of its PID admittance with that person (and its delay) is unstable (exoctl
    design stability); None where the loop is not modelled."""
    stability = metrics.get("coupled_stability")
    return None if stability is None else not stability["stable"]


def outside_rows(table_rows) -> list[dict]:
    """The rows of the people outside their gains' boundary, in design order."""
    return [r for r in table_rows if r["status"] == "ok" and r["outside_stability"]]


def rows(study, cases, results) -> list[dict]:
    """One row per finished case, in design order."""
    out = []
    for case in cases:
        result = results.get(case.key)
        if result is None:
            continue
        metrics = result["metrics"]
        row = {
            "case": case.index,
            "sample": case.sample,
            "key": case.key,
            "seed": case.seed,
            "status": result["status"],
            "error": result["error"],
            "wall_time_s": result["wall_time_s"],
            "sim_wall_s": result["sim_wall_s"],
            "tripped": tripped(metrics),
            "outside_stability": outside_stability(metrics),
            "supervisor_faults": sum(
                1 for f in metrics.get("faults", []) if f["source"] == "supervisor"
            ),
            "command": case.command(study.scenario),
        }
        for name, value in case.factors.items():
            row[f"factor.{name}"] = (
                value if isinstance(value, (int, float, str)) else json.dumps(value)
            )
        for name, value in flatten(metrics).items():
            row[f"metric.{name}"] = value
        out.append(row)
    return out


def write_table(study, cases, results, path: Path):
    """cases.parquet (written whole, then renamed into place); returns the rows."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table_rows = rows(study, cases, results)
    names = list(dict.fromkeys(k for r in table_rows for k in r))
    columns = {}
    for name in names:
        values = [r.get(name) for r in table_rows]
        present = [v for v in values if v is not None]
        if (
            name.startswith("metric.")
            or name in ("wall_time_s", "sim_wall_s")
            or (present and all(isinstance(v, float) for v in present))
        ):
            columns[name] = pa.array(
                [None if v is None else float(v) for v in values], pa.float64()
            )
        elif present and all(isinstance(v, bool) for v in present):
            columns[name] = pa.array(values, pa.bool_())
        elif present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
            columns[name] = pa.array(values, pa.uint64() if name == "seed" else pa.int64())
        else:
            columns[name] = pa.array([None if v is None else str(v) for v in values], pa.string())
    with replaced_atomically(path) as tmp:
        pq.write_table(pa.table(columns), tmp)
    return table_rows


def _figure_png(fig) -> str:
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode()


def _key_metrics(study, table_rows) -> list[str]:
    """The study's key metric names (with placeholders), or the first few scalar ones."""
    if study.metrics:
        return list(study.metrics)
    names = [
        k[len("metric.") :]
        for k in dict.fromkeys(k for r in table_rows for k in r)
        if k.startswith("metric.")
    ]
    return [n for n in names if n not in ("duration_s", "control_period_s")][:4]


def _value(study, row, metric):
    factors = {
        name[len("factor.") :]: _decode(v) for name, v in row.items() if name.startswith("factor.")
    }
    return row.get("metric." + study.metric_column(metric, factors))


def _decode(value):
    if isinstance(value, str) and value.startswith("["):
        return json.loads(value)
    return value


def _group(study, row) -> str:
    if study.group_by is None:
        return "all cases"
    value = _decode(row[f"factor.{study.group_by}"])
    return str(value[0] if isinstance(value, list) and len(value) == 1 else value)


def spearman(x, y) -> float | None:
    """Spearman's rank correlation (scipy.stats.spearmanr), None when undefined."""
    from scipy.stats import spearmanr

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    if keep.sum() < 3 or np.ptp(x[keep]) == 0 or np.ptp(y[keep]) == 0:
        return None
    return float(spearmanr(x[keep], y[keep]).statistic)


def write_html(study, cases, results, table_rows, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    e = html.escape
    ok = [r for r in table_rows if r["status"] == "ok"]
    counts = {
        s: sum(1 for r in table_rows if r["status"] == s) for s in ("ok", "failed", "diverged")
    }
    n_tripped = sum(1 for r in table_rows if r["tripped"])
    parts = [
        f"<h1>Study {e(study.name)}</h1><p>{e(study.description)}</p>",
        f"<p>Base scenario <code>{e(study.scenario)}</code>; {len(cases)} cases "
        f"({study.sampling} design of the distributions, seed {study.seed}; lists in full "
        "factorial); "
        f"{len(table_rows)} finished: {counts['ok']} ok, {counts['failed']} failed, "
        f"{counts['diverged']} diverged; the supervisor tripped in {n_tripped}.</p>",
    ]
    parts.append(
        "<h2>Factors</h2><table><tr><th>name</th><th>key</th><th>values</th></tr>"
        + "".join(
            f"<tr><td>{e(f.name)}</td><td><code>{e(f.key)}</code>"
            f"{' (scale)' if f.scale else ''}</td><td>"
            + e(
                json.dumps(list(f.values))
                if f.values is not None
                else (
                    f"uniform {list(f.uniform)}"
                    if f.uniform
                    else f"log-uniform {list(f.log_uniform)}"
                )
            )
            + "</td></tr>"
            for f in study.factors
        )
        + "</table>"
    )

    walls = np.array([r["wall_time_s"] for r in table_rows])
    sims = np.array([r["sim_wall_s"] for r in table_rows])
    if len(walls):
        total = float(walls.sum())
        overhead = float(1.0 - sims.sum() / total) if total > 0 else 0.0
        parts.append(
            "<h2>Cost</h2>"
            f"<p>Measured per-case cost: mean {walls.mean():.3g} s of one core (median "
            f"{np.median(walls):.3g} s, "
            f"max {walls.max():.3g} s), {total:.4g} core-seconds in all; {100 * overhead:.1f} % of "
            "it outside "
            "the simulation loop (model building, IK, metrics). Projected wall time of the whole "
            "study on a "
            "cluster of C cores, total / C from these measured costs (a projection assuming the "
            "cases spread "
            "evenly, not a measurement; see BENCHMARKS.md for the measured "
            "scaling):</p><table><tr><th>cores C"
            "</th><th>projected time</th></tr>"
            + "".join(
                f"<tr><td>{c}</td><td>{_duration(total * len(cases) / len(walls) / c)}</td></tr>"
                for c in PROJECTED_CORES
            )
            + "</table>"
        )

    metrics = _key_metrics(study, table_rows)
    groups = list(dict.fromkeys(_group(study, r) for r in table_rows))
    parts.append("<h2>Key metrics per " + e(study.group_by or "study") + "</h2>")
    for metric in metrics:
        data = {
            g: [
                v
                for r in ok
                if _group(study, r) == g
                and (v := _value(study, r, metric)) is not None
                and math.isfinite(v)
            ]
            for g in groups
        }
        if not any(data.values()):
            continue
        fig, ax = plt.subplots(figsize=(7, 0.6 + 0.5 * len(groups)))
        labels = [g for g in groups if data[g]]
        ax.boxplot([data[g] for g in labels], orientation="horizontal", tick_labels=labels)
        for i, g in enumerate(labels):
            ax.plot(
                data[g],
                np.full(len(data[g]), i + 1) + np.linspace(-0.15, 0.15, len(data[g])),
                ".",
                alpha=0.4,
                color="k",
            )
        ax.set_xlabel(metric)
        parts.append(f"<h3>{e(metric)}</h3><img src='{_figure_png(fig)}'>")
        parts.append(
            "<table><tr><th>group</th><th>n</th><th>median</th><th>90th pct</th><th>max</th></tr>"
            + "".join(
                f"<tr><td>{e(g)}</td><td>{len(data[g])}</td><td>{np.median(data[g]):.4g}</td>"
                f"<td>{np.percentile(data[g], 90):.4g}</td><td>{np.max(data[g]):.4g}</td></tr>"
                for g in labels
            )
            + "</table>"
        )

    numeric = [
        f
        for f in study.factors
        if f.values is None
        or all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in f.values)
    ]
    if numeric and metrics:
        parts.append(
            "<h2>What drives them</h2><p>Spearman rank correlation of each numeric factor with "
            "each "
            "key metric over the ok cases, within each group (|rho| near 1: the factor orders the "
            "metric; near 0: it does not).</p>"
        )
        for g in groups:
            members = [r for r in ok if _group(study, r) == g]
            header = "".join(f"<th>{e(m)}</th>" for m in metrics)
            body = ""
            for f in numeric:
                cells = ""
                for m in metrics:
                    rho = spearman(
                        [r[f"factor.{f.name}"] for r in members],
                        [_none_nan(_value(study, r, m)) for r in members],
                    )
                    cells += f"<td>{'-' if rho is None else f'{rho:+.2f}'}</td>"
                body += f"<tr><td>{e(f.name)}</td>{cells}</tr>"
            parts.append(f"<h3>{e(g)}</h3><table><tr><th>factor</th>{header}</tr>{body}</table>")

    if metrics:
        parts.append(
            f"<h2>Worst cases</h2><p>The {WORST} largest values of each key metric, with the line "
            "that reproduces the case.</p>"
        )
        for metric in metrics:
            scored = [
                (v, r)
                for r in ok
                if (v := _value(study, r, metric)) is not None and math.isfinite(v)
            ]
            scored.sort(key=lambda item: -item[0])
            if scored:
                parts.append(
                    f"<h3>{e(metric)}</h3><ul>"
                    + "".join(
                        f"<li>{v:.4g} (case {r['case']}, {e(_group(study, r))}): "
                        f"<code>{e(r['command'])}</code></li>"
                        for v, r in scored[:WORST]
                    )
                    + "</ul>"
                )
    modelled = [r for r in ok if r["outside_stability"] is not None]
    if modelled:
        from exoctl.design.stability import critical_text

        outside = outside_rows(table_rows)
        parts.append(
            "<h2>Coupled stability</h2><p>The people outside their gains' stability boundary (the "
            "linearised whole-arm loop with the person, exoctl design stability): "
            f"{len(outside)} of {len(modelled)} modelled cases.</p>"
        )
        if outside:
            parts.append(
                "<ul>"
                + "".join(
                    f"<li>case {r['case']} ({e(_group(study, r))}), K_m margin: "
                    + e(
                        critical_text(
                            r.get("metric.coupled_stability.K_m_margin"),
                            not r["outside_stability"],
                            lambda v: f"{v:.3g}",
                        )
                    )
                    + f": <code>{e(r['command'])}</code></li>"
                    for r in outside
                )
                + "</ul>"
            )
    bad = [r for r in table_rows if r["status"] != "ok" or r["tripped"]]
    if bad:
        parts.append(
            "<h2>Failed, diverged and tripped cases</h2><ul>"
            + "".join(
                f"<li>case {r['case']} "
                f"{r['status']}{' (supervisor tripped)' if r['tripped'] else ''}"
                f"{': ' + e(r['error']) if r['error'] else ''}"
                f"<br><code>{e(r['command'])}</code></li>"
                for r in bad[:50]
            )
            + "</ul>"
        )
        if len(bad) > 50:
            parts.append(f"<p>... and {len(bad) - 50} more (cases.parquet).</p>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em "
        "auto}table{border-collapse:collapse}"
        "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}code{font-size:85%}"
    )
    text = (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>Study {e(study.name)}</title>"
        f"<style>{style}</style></head><body>{''.join(parts)}</body></html>\n"
    )
    with replaced_atomically(path) as tmp:
        tmp.write_text(text)
    return path


def _none_nan(value):
    return math.nan if value is None else value


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"
