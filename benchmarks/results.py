"""The README's results table and figures, from the shipped scenarios' runs (issue 26, part 6).

    .venv/bin/python benchmarks/results.py [--runs DIR] [--reuse] [--render]

Runs every scenario of SCENARIOS as shipped (`exoctl run NAME --out DIR/NAME`; --reuse keeps a
DIR/NAME that has a metrics.json; --render runs nothing and rewrites README.md from
docs/results.json), then writes
  - docs/results.json: the numbers the table shows, with the commit and the date of the runs;
  - README.md: the table between the results markers, rendered from docs/results.json;
  - docs/figures/: the figures the README shows, copied from the run folders.
tests/test_results.py checks that README.md's table is the one docs/results.json renders, so a
number typed by hand into the table fails the suite. Each "paper" cell quotes the paper with its
section, or says "no claim" (an issue's target is labelled as such).
"""

from __future__ import annotations

import argparse
import datetime
import json
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "docs" / "results.json"
README = ROOT / "README.md"
BEGIN = "<!-- results table: written by benchmarks/results.py from docs/results.json -->"
END = "<!-- end of results table -->"

SCENARIOS = ("lexos-reaching", "lexos-force-position", "exoul7-admittance", "exoul7-regulation")
# (run folder's figure, the README's copy, its caption)
FIGURES = (
    ("lexos-force-position", "forces.png", "lexos-force-position_forces.png", "forces"),
    (
        "lexos-force-position",
        "path_and_joints.png",
        "lexos-force-position_path.png",
        "path and joints",
    ),
    ("lexos-force-position", "constraint.png", "lexos-force-position_constraint.png", "constraint"),
    ("lexos-reaching", "path_and_joints.png", "lexos-reaching_path.png", "path and joints"),
    (
        "exoul7-admittance",
        "forces_pid-admittance.png",
        "exoul7-admittance_forces_pid.png",
        "forces with PID admittance",
    ),
    (
        "exoul7-admittance",
        "forces_position-hold.png",
        "exoul7-admittance_forces_hold.png",
        "forces with position hold",
    ),
)

SEED3_FORCE = (
    'Sec. VI-A: "a maximum force of 3.75N, i.e, max \\|lambda_d(t)\\| <= 3.75 N" (the user\'s '
    "force without force control)"
)
SEED3_MODEL = 'Abstract: "without explicit knowledge of the regressor"'


def _mm(value):
    return None if value is None else value * 1000.0


def extract(name: str, m: dict) -> dict:
    """The numbers of scenario `name`'s metrics.json that the table shows."""
    if name.startswith("lexos"):
        out = {
            "position_rmse_mm": _mm(m["position_rmse_m"]),
            "position_max_error_mm": _mm(m["position_max_error_m"]),
            "user_force_max_n": m["user_force_max_n"],
            "user_force_max_time_s": m["user_force_max_time_s"],
            "user_force_rms_n": m["user_force_rms_n"],
            "user_force_max_with_startup_n": m["user_force_max_with_startup_n"],
            "user_force_max_with_startup_time_s": m["user_force_max_with_startup_time_s"],
            "uses_plant_model": m["uses_plant_model"],
        }
        if "force_rmse_n" in m:
            out.update(
                force_rmse_n=m["force_rmse_n"],
                force_max_error_n=m["force_max_error_n"],
                convergence_time_s=m["convergence_time_s"],
                constraint_max_mm=_mm(m["constraint_max_m"]),
                regime_time_s=m["force_sliding_regime"]["time_s"],
            )
        return out
    if name == "exoul7-admittance":
        return {
            "force_rms_n": m["interaction_force_rms_n"],
            "hand_tracking_rmse_mm": {k: _mm(v) for k, v in m["hand_tracking_rmse_m"].items()},
            "uses_plant_model": m["uses_plant_model"],
        }
    t1 = m["theorem1"]
    return {
        "runs": m["runs"],
        "certified": t1["certified"],
        "margin": t1["margin"],
        "final_error_max_mm": {k: _mm(v) for k, v in m["final_error_max_m"].items()},
        "convergence_time_max_s": m["convergence_time_max_s"],
        "lyapunov_increases": {k: v["increases_inside_sigma"] for k, v in t1["lyapunov"].items()},
        "lyapunov_samples": {k: v["samples"] for k, v in t1["lyapunov"].items()},
        "V0": {k: v["V0"] for k, v in t1["lyapunov"].items()},
        "V_final": {k: v["V_final"] for k, v in t1["lyapunov"].items()},
    }


def _f(value, digits=3, unit=""):
    if value is None:
        return "never"
    return f"{value:.{digits}g}{unit}"


def table(results: dict) -> str:
    """The README's figures and Markdown table of `results` (docs/results.json)."""
    s = results["scenarios"]
    r, fp, adm, reg = (s[n] for n in SCENARIOS)
    rows = [
        "| scenario | metric | exoctl | paper |",
        "|---|---|---|---|",
        f"| `lexos-reaching` (seed 003 Sec. VI-A) | position RMS error after settling | "
        f"{_f(r['position_rmse_mm'])} mm (max {_f(r['position_max_error_mm'])} mm) | "
        "no claim (the issue's target: <= 2 mm) |",
        f"| | user's peak force on the handle | after settling {_f(r['user_force_max_n'])} N at "
        f"{_f(r['user_force_max_time_s'])} s (RMS {_f(r['user_force_rms_n'])} N); whole run "
        f"{_f(r['user_force_max_with_startup_n'])} N at "
        f"{_f(r['user_force_max_with_startup_time_s'])} s | "
        f"{SEED3_FORCE} |",
        f"| | dynamic model in the controller | {'yes' if r['uses_plant_model'] else 'none'} | "
        f"{SEED3_MODEL} |",
        f"| `lexos-force-position` (Sec. VI-B) | force RMS error after settling | "
        f"{_f(fp['force_rmse_n'])} N (max {_f(fp['force_max_error_n'])} N) | "
        'Sec. VI-B: "convergence to the desired force", no number (the issue\'s target: '
        "<= 0.05 N) |",
        f"| | force convergence (0.1 s mean error within 0.05 N) | "
        f"{_f(fp['convergence_time_s'], unit=' s')}; Theorem 3.1's regime from "
        f"{_f(fp['regime_time_s'], unit=' s')} | "
        'Sec. III: "converge to zero at the desired finite time t_b > 0" |',
        f"| | constraint \\|phi\\| max | {_f(fp['constraint_max_mm'])} mm | "
        'Sec. VI-B: "complying to the holonomic constraint", no number (the issue\'s target: '
        "<= 1 mm) |",
        f"| | position RMS error after settling | {_f(fp['position_rmse_mm'])} mm "
        f"(max {_f(fp['position_max_error_mm'])} mm) | no claim (the issue's target: <= 2 mm) |",
        f"| | user's peak force on the handle | after settling {_f(fp['user_force_max_n'])} N; "
        f"whole run {_f(fp['user_force_max_with_startup_n'])} N at "
        f"{_f(fp['user_force_max_with_startup_time_s'])} s (the start) | {SEED3_FORCE} |",
        f"| | dynamic model in the controller | {'yes' if fp['uses_plant_model'] else 'none'} | "
        f"{SEED3_MODEL} |",
        "| `exoul7-admittance` (seed 000) | RMS force, upper-arm / forearm / handle sensor | "
        + "; ".join(
            f"{method} " + " / ".join(_f(v) for v in forces.values()) + " N"
            for method, forces in adm["force_rms_n"].items()
        )
        + ' | no claim (Sec. III says only: "If the arm and exoskeleton device are moving '
        'together perfectly, the force between the user and the device should be zero") |',
        "| | hand tracking RMS | "
        + "; ".join(f"{k} {_f(v)} mm" for k, v in adm["hand_tracking_rmse_mm"].items())
        + " | no claim |",
        f"| `exoul7-regulation` (Theorem 1) | {reg['runs']} starts, certified gains, final "
        "position error | "
        + "; ".join(
            f"{k} {_f(v)} mm ("
            + (
                "not within 1 mm in every run"
                if reg["convergence_time_max_s"][k] is None
                else f"every run within 1 mm from {_f(reg['convergence_time_max_s'][k])} s"
            )
            + ")"
            for k, v in reg["final_error_max_mm"].items()
        )
        + f"; certified over the visited configurations: {reg['certified']} "
        f"(margin {_f(reg['margin'])}) | "
        'Sec. IV, Theorem 1: "semiglobally asymptotically stable" under Eq. (21); no rate |',
        "| | the proof's V (Eqs. 22-23) inside sigma | "
        + "; ".join(
            f"{k} {_f(reg['V0'][k])} J -> {_f(reg['V_final'][k])} J, rises at "
            f"{reg['lyapunov_increases'][k]} of {reg['lyapunov_samples'][k]} samples"
            for k in reg["V0"]
        )
        + ' | Sec. IV, proof: "V_dot is negative semi-definite on the ball Sigma" |',
    ]
    figures = [
        f"![{name}: {caption}](docs/figures/{target})" for name, _, target, caption in FIGURES
    ]
    stamp = f"Runs of commit {results['commit']} on {results['date']} (`benchmarks/results.py`)."
    return "\n".join([*figures, "", *rows, "", stamp])


def readme_block(text: str) -> str:
    """The results table of README text `text` (between the markers)."""
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[start:end].strip("\n")


def write_readme(results: dict) -> None:
    text = README.read_text()
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    README.write_text(text[:start] + "\n" + table(results) + "\n" + text[end:])


def _git(*args) -> str:
    return subprocess.run(
        ["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=True
    ).stdout.strip()


def _commit() -> str:
    dirty = _git("status", "--porcelain", "--untracked-files=no")
    return _git("rev-parse", "--short", "HEAD") + ("+changes" if dirty else "")


def main(argv=None) -> int:
    from exoctl import scenarios

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=ROOT / "runs" / "results")
    parser.add_argument("--reuse", action="store_true")
    parser.add_argument(
        "--render", action="store_true", help="only rewrite README.md from docs/results.json"
    )
    args = parser.parse_args(argv)
    if args.render:
        write_readme(json.loads(RESULTS.read_text()))
        return 0
    found = {}
    for name in SCENARIOS:
        folder = args.runs / name
        if not (args.reuse and (folder / "metrics.json").is_file()):
            scenarios.run(scenarios.load(name), folder, progress=False)
        found[name] = extract(name, json.loads((folder / "metrics.json").read_text()))
    results = {
        "commit": _commit(),
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "command": ".venv/bin/python benchmarks/results.py",
        "scenarios": found,
    }
    RESULTS.write_text(json.dumps(results, indent=1) + "\n")
    write_readme(results)
    for name, source, target, _ in FIGURES:
        shutil.copyfile(args.runs / name / source, ROOT / "docs" / "figures" / target)
    return 0


if __name__ == "__main__":
    sys.exit(main())
