"""Seed 000's E1-E4 under the paper's model-free premise (issue 26, part 5).

    .venv/bin/python benchmarks/admittance_premise.py [--only steady,offsets,tuning,matched]
        [--premises plain,mass-0.8,mass-1.2,exact] [--runs DIR] [--reuse]
    .venv/bin/python benchmarks/admittance_premise.py --mechanisms [--runs DIR] [--reuse]

Each experiment scenario as shipped (the certified gains file gains/exoul7-admittance.toml: its
b is J_1's null vector at q0, not e_7), run under each of PREMISES:
  - plain Eq. (19): no gravity model, no integral bound (the paper's premise, Remark 1: "No
    modeling information"), the shipped default;
  - Remark 2 / Eq. (25) with an approximate gravity: every link mass x0.8, then x1.2;
  - Eq. (25) with the plant's own g: the exact model, labelled (a departure from the premise).
--mechanisms runs the two scenarios of the mechanisms no other scenario uses, each as shipped and
with the mechanism off: exoul7-admittance-feedthrough (Eq. 17's +f) and exoul7-admittance-rotation
(the rotational admittance on the fused torque).

Each run's metrics (and `region`: where it went against the gains' certificate) go to
DIR/EXPERIMENT/PREMISE/metrics.json (DIR: runs/results/premise); --reuse keeps a run whose file
exists.
Prints one Markdown table per experiment, a row per (premise, method). benchmarks/results.py
runs the same grid through `metrics` and writes the tables into BENCHMARKS.md and the README.
The supervisor runs as shipped.
"""

import argparse
import datetime
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from exoctl import models, scenarios
from exoctl.design import gains as gains_files
from exoctl.scenarios import _json_ready
from exoctl.scenarios.kinds.common import exo_task

ROOT = Path(__file__).resolve().parent.parent
RUNS = ROOT / "runs" / "results" / "premise"  # benchmarks/results.py runs the same grid there
# key (the run folder's name): (the tables' label, the scenario overrides). The shipped files run
# the paper's premise (plain Eq. 19: no model, no integral bound); the others add a model.
WITH_GRAVITY = "controller.gravity_compensation=true"
PREMISES = {
    "plain": ("plain Eq. (19), no model (as shipped)", []),
    "mass-0.8": (
        "Remark 2, masses x0.8",
        [WITH_GRAVITY, "controller.gravity_mass_scale=0.8"],
    ),
    "mass-1.2": (
        "Remark 2, masses x1.2",
        [WITH_GRAVITY, "controller.gravity_mass_scale=1.2"],
    ),
    "exact": (
        "exact model (Eq. 25, g_hat = g) [departure]",
        [WITH_GRAVITY, "controller.gravity_mass_scale=1.0"],
    ),
}
EXPERIMENTS = {
    "steady": "exoul7-admittance-steady",
    "offsets": "exoul7-admittance-offsets",
    "tuning": "exoul7-admittance-tuning",
    "matched": "exoul7-admittance-matched",
}
MECHANISMS = {
    "exoul7-admittance-feedthrough": ("+f", ["controller.force_feedthrough=false"]),
    "exoul7-admittance-rotation": (
        "rotational admittance",
        ["controller.B_rotation=0", "controller.D_rotation=0"],
    ),
}


def _git(*args) -> str:
    return subprocess.run(
        ["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=True
    ).stdout.strip()


def commit() -> str:
    """HEAD's short hash, "+changes" when tracked files differ from it."""
    dirty = _git("status", "--porcelain", "--untracked-files=no")
    return _git("rev-parse", "--short", "HEAD") + ("+changes" if dirty else "")


def now() -> str:
    return datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")


def cached(folder: Path, reuse: bool, evaluate) -> dict:
    """folder/metrics.json, written by `evaluate()` (the metrics of one run, with the commit and
    the date it ran at as `provenance`) unless `reuse` and it exists already. Written whole or
    not at all (a stopped grid leaves no half file)."""
    path = folder / "metrics.json"
    if reuse and path.is_file():
        return json.loads(path.read_text())
    provenance = {"commit": commit(), "date": now()}
    metrics = _json_ready(dict(evaluate(), provenance=provenance))
    folder.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(".partial")
    partial.write_text(json.dumps(metrics, indent=1, allow_nan=False) + "\n")
    partial.replace(path)
    return metrics


def metrics(key: str, premise: str, runs: Path = RUNS, reuse: bool = False) -> dict:
    """Metrics of experiment `key` (of EXPERIMENTS) under premise `premise` (of PREMISES)."""

    def evaluate():
        config = scenarios.load(EXPERIMENTS[key], PREMISES[premise][1])
        result, out = scenarios.evaluate(config)
        out["region"] = region(config, result)
        return out

    return cached(runs / key / premise, reuse, evaluate)


def mechanism_metrics(name: str, on: bool, runs: Path = RUNS, reuse: bool = False) -> dict:
    """Metrics of mechanism scenario `name` (of MECHANISMS) as shipped (`on`) or with it off."""

    def evaluate():
        overrides = [] if on else MECHANISMS[name][1]
        return scenarios.evaluate(scenarios.load(name, overrides))[1]

    return cached(runs / name / ("on" if on else "off"), reuse, evaluate)


def _g(value, scale=1.0, digits=4):
    return "-" if value is None else f"{value * scale:.{digits}g}"


def steady_rows(premise, m):
    for method, entries in m["steady"].items():
        e = max(entries, key=lambda e: e["offset_m"])
        yield (
            f"| {premise} | {method} | {_g(e['offset_m'], 1000)} | {_g(e['fused_force_n'])} "
            f"| {_g(e['predicted_fused_force_n'])} | {_g(e.get('hand_to_intended_m'), 1000)} "
            f"| {_g(e['device_reference_displacement_m'], 1000)} |"
        )


def offsets_rows(premise, m):
    for method, fit in m["offset_slope"].items():
        points = " / ".join(_g(e["fused_force_along_offset_n"]) for e in m["steady"][method])
        yield (
            f"| {premise} | {method} | {_g(fit['slope_n_per_m'])} | {_g(fit['predicted_n_per_m'])} "
            f"| {_g(fit['intercept_n'])} | {points} |"
        )


def _settling(value):
    return "not settled" if value is None else f"{value:.3g} s"


def tuning_rows(premise, m):
    for label, e in m["designs"].items():
        sim = e["simulated"]
        yield (
            f"| {premise} | {label} | {_g(e['design']['phase_margin_deg'], 1, 3)} deg "
            f"| {'-' if sim is None else _g(sim['overshoot_percent'], 1, 3) + ' %'} "
            f"| {'-' if sim is None else _settling(sim['settling_time_s'])} "
            f"| {'-' if sim is None else _g(sim['final_value'], 1, 3)} "
            f"| {_g(e['safe_stop_at_s'], 1, 3)} | {_g(e['peak_fused_force_n'], 1, 3)} |"
        )


def matched_rows(premise, m):
    for method, points in m["sweep"].items():
        for p in points:
            yield (
                f"| {premise} | {method} | {_g(p['gain_scale'])} | {_g(p['force_rms_motion_n'])} "
                f"| {_g(p.get('hand_tracking_rmse_m'), 1000)} | {_g(p['safe_stop_at_s'])} |"
            )


HEADERS = {
    "steady": "| premise | method | offset (mm) | fused force (N) | linear loop (N) "
    "| hand to intended (mm) | reference moved (mm) |\n|---|---|---|---|---|---|---|",
    "offsets": "| premise | method | fitted slope (N/m) | linear loop (N/m) | intercept (N) "
    "| fused force along x at each offset (N) |\n|---|---|---|---|---|---|",
    "tuning": "| premise | design | design PM | simulated overshoot | settling | final x_d/r "
    "| safe stop (s) | peak fused force (N) |\n|---|---|---|---|---|---|---|---|",
    "matched": "| premise | method | gain scale | force RMS in motion (N) | hand RMS (mm) "
    "| safe stop (s) |\n|---|---|---|---|---|---|",
}
ROWS = {
    "steady": steady_rows,
    "offsets": offsets_rows,
    "tuning": tuning_rows,
    "matched": matched_rows,
}


MECHANISMS_HEADER = (
    "| scenario | run | fused torque RMS (N m) | device to x_d, max / RMS (mm) "
    "| handle force RMS (N) | hand tracking RMS (mm) |\n|---|---|---|---|---|---|"
)


def mechanism_rows(name, on, m):
    mechanism = MECHANISMS[name][0]
    label = f"{mechanism} {'on' if on else 'off'}"
    for method in m["fused_torque_rms_nm"]:
        yield (
            f"| {name} | {label} ({method}) | {_g(m['fused_torque_rms_nm'][method])} "
            f"| {_g(m['task_position_error_max_m'][method], 1000)} / "
            f"{_g(m['task_position_error_rms_m'][method], 1000)} "
            f"| {_g(m['interaction_force_rms_n'][method]['handle_sensor'])} "
            f"| {_g(m.get('hand_tracking_rmse_m', {}).get(method), 1000)} |"
        )


def region(config, result, stride=100) -> dict:
    """Where the runs went against the gains' certificate: the largest joint offset from q0
    (rad), whether every visited configuration is inside the certificate's box (None without a
    certificate), and the least sigma_min of the augmented Jacobian J over them (every
    `stride`-th logged sample)."""
    robot = models.load("exo-ul7")
    task = exo_task(robot, config["controller"])
    columns = [robot.joint(name).qpos_index for name in task.joint_names]
    q = np.vstack([log["q"][::stride] for log in result["logs"].values()])[:, columns]
    q0 = np.asarray(config["task"]["q0"])[columns]
    certifier = task.certifier()
    sigma = min(np.linalg.svd(certifier.task_quantities(row)[0], compute_uv=False)[-1] for row in q)
    gains_file = config["controller"]["gains"]
    certificate = gains_files.load(gains_file).get("certificate") if gains_file else None
    inside = None
    if certificate is not None:
        inside = bool(
            np.all(q >= np.asarray(certificate["lower"]))
            and np.all(q <= np.asarray(certificate["upper"]))
        )
    return {
        "max_joint_offset_rad": float(np.max(np.abs(q - q0))),
        "inside_certificate": inside,
        "sigma_min": float(sigma),
    }


def region_text(r: dict) -> str:
    inside = "no certificate" if r["inside_certificate"] is None else r["inside_certificate"]
    return (
        f"visited: max \\|q - q0\\| {r['max_joint_offset_rad']:.3f} rad, inside the certificate "
        f"box: {inside}, sigma_min(J) >= {r['sigma_min']:.3g}"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default=",".join(EXPERIMENTS))
    parser.add_argument("--premises", default=",".join(PREMISES))
    parser.add_argument("--runs", type=Path, default=RUNS)
    parser.add_argument("--reuse", action="store_true")
    parser.add_argument("--mechanisms", action="store_true")
    args = parser.parse_args(argv)
    keys, premises = args.only.split(","), args.premises.split(",")
    unknown = sorted(set(keys) - set(EXPERIMENTS)) + sorted(set(premises) - set(PREMISES))
    if unknown:
        print(
            f"admittance_premise: unknown experiment or premise {', '.join(unknown)}",
            file=sys.stderr,
        )
        return 2
    if args.mechanisms:
        print(MECHANISMS_HEADER)
        for name in MECHANISMS:
            for on in (True, False):
                for row in mechanism_rows(
                    name, on, mechanism_metrics(name, on, args.runs, args.reuse)
                ):
                    print(row, flush=True)
        return 0
    for key in keys:
        print(f"\n{EXPERIMENTS[key]}\n\n{HEADERS[key]}", flush=True)
        for premise in premises:
            m = metrics(key, premise, args.runs, args.reuse)
            for row in ROWS[key](PREMISES[premise][0], m):
                print(row, flush=True)
            print(f"| {PREMISES[premise][0]}: {region_text(m['region'])} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
