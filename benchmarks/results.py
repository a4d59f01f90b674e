"""The README's results, its seed-000 claims and BENCHMARKS.md's E1-E4 tables, from the shipped
scenarios' runs (issue 26, part 6).

    .venv/bin/python benchmarks/results.py [--runs DIR] [--reuse] [--render]

Runs every scenario of SCENARIOS as shipped (`exoctl run NAME --out DIR/NAME`), and seed 000's
E1-E4 under each premise of benchmarks/admittance_premise.py with its two mechanism scenarios
(into DIR/premise/...); --reuse keeps every run that has its metrics.json; --render runs nothing
and rewrites the documents from docs/results.json. Then writes
  - docs/results.json: the numbers the documents show, with the commit and the date of the runs;
  - README.md: the results table and the seed-000 claims with their prose, between their
    markers, rendered from docs/results.json;
  - BENCHMARKS.md: the E1-E4 and mechanism tables between their markers, the same way;
  - docs/figures/: the figures the README shows, copied from the run folders.
tests/test_results.py checks that every block is the one docs/results.json renders, so a number
typed by hand into one fails the suite. Each "paper" cell quotes the paper with its section, or
says "no claim" (an issue's target is labelled as such).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import admittance_premise as premise  # noqa: E402  (benchmarks/ is no package)

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "docs" / "results.json"
README = ROOT / "README.md"
BENCHMARKS = ROOT / "BENCHMARKS.md"
# (document, first marker, last marker) of every block this command writes
TABLE = (
    README,
    "<!-- results table: written by benchmarks/results.py from docs/results.json -->",
    "<!-- end of results table -->",
)
SEED000_README = (
    README,
    "<!-- seed 000 claims: written by benchmarks/results.py from docs/results.json -->",
    "<!-- end of seed 000 claims -->",
)
SEED003_README = (
    README,
    "<!-- seed 003 prose: written by benchmarks/results.py from docs/results.json -->",
    "<!-- end of seed 003 prose -->",
)
INTERACTION_README = (
    README,
    "<!-- interaction forces: written by benchmarks/results.py from docs/results.json -->",
    "<!-- end of interaction forces -->",
)
THEOREM1_README = (
    README,
    "<!-- theorem 1 prose: written by benchmarks/results.py from docs/results.json -->",
    "<!-- end of theorem 1 prose -->",
)
SEED000_TABLES = (
    BENCHMARKS,
    "<!-- seed 000 E1-E4 tables: written by benchmarks/results.py from docs/results.json -->",
    "<!-- end of seed 000 E1-E4 tables -->",
)

# beside a run's metrics.json: the commit and the date it ran at
PROVENANCE = "provenance.json"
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
SEED0_MODEL = 'Sec. IV, Remark 1: "No modeling information is needed"'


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
            "position_convergence_time_s": m.get(
                "position_convergence_time_s", m.get("convergence_time_s")
            ),
            "first_fault": _first_fault(m),
            "start_s": m.get("start_s"),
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
            "force_max_n": m["interaction_force_max_n"],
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


def _first_fault(m: dict) -> dict | None:
    """The first fault the supervisor recorded (kind, time, value), or None."""
    faults = [f for f in m.get("faults", []) if f["source"] == "supervisor"]
    if not faults:
        return None
    f = min(faults, key=lambda f: f["time_s"])
    return {"kind": f["kind"], "time_s": f["time_s"], "value": f["value"]}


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
        f"| | dynamic model in the controller | {'yes' if adm['uses_plant_model'] else 'none'} | "
        f"{SEED0_MODEL} |",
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


# --- seed 000: E1-E4 under each premise, the mechanisms (benchmarks/admittance_premise.py) ---

# What results.json keeps of each experiment's metrics: what the tables and the prose show.
SEED000_KEEP = {
    "steady": (
        "steady",
        "offset_slope",
        "hold_s",
        "designed_settling_time_s",
        "region",
        "provenance",
    ),
    "offsets": ("steady", "offset_slope", "hold_s", "region", "provenance"),
    "tuning": ("designs", "tau_m_s", "region", "provenance"),
    "matched": ("sweep", "impedance_filter_gain", "region", "provenance"),
}
MECHANISM_KEEP = (
    "provenance",
    "fused_torque_rms_nm",
    "task_position_error_max_m",
    "task_position_error_rms_m",
    "interaction_force_rms_n",
    "hand_tracking_rmse_m",
)
# E-number and title of each experiment of admittance_premise.EXPERIMENTS (issue 14's numbering)
SEED000_TITLES = {
    "steady": "E1, steady state after the reach",
    "offsets": "E2, held offsets",
    "matched": "E3, matched design and gain-scale sweep",
    "tuning": "E4, tuning rules",
}
PLAIN, EXACT = "plain", "exact"


def seed000_runs(runs: Path, reuse: bool) -> dict:
    """Every E1-E4 run under every premise and both mechanism runs, cut to what is shown."""
    experiments = {
        key: {
            p: {k: m[k] for k in SEED000_KEEP[key]}
            for p in premise.PREMISES
            for m in [premise.metrics(key, p, runs, reuse)]
        }
        for key in SEED000_TITLES
    }
    mechanisms = {
        name: {
            state: {k: m[k] for k in MECHANISM_KEEP}
            for state, on in (("on", True), ("off", False))
            for m in [premise.mechanism_metrics(name, on, runs, reuse)]
        }
        for name in premise.MECHANISMS
    }
    return {"experiments": experiments, "mechanisms": mechanisms}


def seed000_tables(seed000: dict) -> str:
    """BENCHMARKS.md's E1-E4 tables (a row per premise and method) and the mechanisms' table."""
    out = []
    for key, title in SEED000_TITLES.items():
        runs = seed000["experiments"][key]
        out += [
            f"**{title}** (`{premise.EXPERIMENTS[key]}`):",
            "",
            premise.HEADERS[key],
            *(row for p, m in runs.items() for row in premise.ROWS[key](premise.PREMISES[p][0], m)),
            "",
            *(
                f"- {premise.PREMISES[p][0]}: {premise.region_text(m['region'])}"
                for p, m in runs.items()
            ),
            "",
        ]
    out += ["**The mechanisms no other scenario uses:**", "", premise.MECHANISMS_HEADER]
    for name, states in seed000["mechanisms"].items():
        for state, m in states.items():
            out += list(premise.mechanism_rows(name, state == "on", m))
    return "\n".join([*out, "", seed000_stamp(seed000)])


def seed000_stamp(seed000: dict) -> str:
    """The commits and dates the seed-000 runs ran at (a reused run keeps its own)."""
    runs = [m for runs in seed000["experiments"].values() for m in runs.values()]
    runs += [m for states in seed000["mechanisms"].values() for m in states.values()]
    commits = sorted({m["provenance"]["commit"] for m in runs})
    dates = sorted(m["provenance"]["date"] for m in runs)
    return (
        f"Runs of commit{'s' if len(commits) > 1 else ''} {', '.join(commits)}, "
        f"{dates[0]} to {dates[-1]} (`benchmarks/results.py`)."
    )


def _largest(entries: list) -> dict:
    return max(entries, key=lambda e: e["offset_m"])


def _at_offset_zero(entries: list) -> dict:
    return min(entries, key=lambda e: e["offset_m"])


def seed000_readme(seed000: dict) -> str:
    """The README's seed-000 claims table and the numbers of its prose: the paper's premise (plain
    Eq. 19, no model) with the exact model's value beside it, labelled."""
    ex, mech = seed000["experiments"], seed000["mechanisms"]
    e1 = {
        p: {meth: _largest(v) for meth, v in m["steady"].items()} for p, m in ex["steady"].items()
    }
    pid, filt, hold = (
        e1[PLAIN][k] for k in ("pid-admittance", "impedance-filter", "position-hold")
    )
    slope = ex["offsets"][PLAIN]["offset_slope"]
    s_pid, s_filt, s_hold = (
        slope[k] for k in ("pid-admittance", "impedance-filter", "position-hold")
    )
    designs = ex["tuning"][PLAIN]["designs"]
    settled = [
        label
        for label, d in designs.items()
        if d["simulated"] is not None and d["simulated"]["settling_time_s"] is not None
    ]
    eq16 = designs["yu2011-stiffness"]
    sweep = {
        p: {
            meth: next(e for e in pts if e["gain_scale"] == 1.0) for meth, pts in m["sweep"].items()
        }
        for p, m in ex["matched"].items()
    }
    m_pid, m_filt = sweep[PLAIN]["pid-admittance"], sweep[PLAIN]["impedance-filter"]
    rest = _at_offset_zero(ex["offsets"][PLAIN]["steady"]["pid-admittance"])
    rest_hold = _at_offset_zero(ex["offsets"][PLAIN]["steady"]["position-hold"])
    ft_on, ft_off = (
        mech["exoul7-admittance-feedthrough"][s]["task_position_error_max_m"]["position-hold"]
        for s in ("on", "off")
    )
    ft_force = {
        s: mech["exoul7-admittance-feedthrough"][s]["interaction_force_rms_n"]["position-hold"][
            "handle_sensor"
        ]
        for s in ("on", "off")
    }
    cuffs = " / ".join(_f(v) for v in pid["cuff_force_n"].values())
    e1_verdict = (
        "**reproduced** for the fused force (under 1 % of the position hold's)"
        if pid["fused_force_n"] < 0.01 * hold["fused_force_n"]
        else "**not reproduced** (1 % of the position hold's or more)"
    )
    e2_verdict = (
        "**reproduced**"
        if abs(s_pid["slope_n_per_m"]) < 0.01 * s_hold["predicted_n_per_m"]
        and s_filt["slope_n_per_m"] > 0.1 * s_filt["predicted_n_per_m"]
        else "**not reproduced**"
    ) + (
        " (criterion: the PID admittance's slope under 1 % of K_m, the filter's over 10 % of "
        "its loop's)"
    )
    others = [label for label in settled if label != "yu2011-stiffness"]
    e4_verdict = (
        "**not reproduced**: Eq. (16) (stiffness) does not settle"
        if "yu2011-stiffness" not in settled
        else "**reproduced only in that sense**: Eq. (16) on the stiffness reading is the only "
        "design that settles"
        if not others
        else "**not reproduced**: " + ", ".join(others) + " settle too"
    )

    def sim(label):
        return _response(designs[label])

    def sim_exact(label):
        return _response(ex["tuning"][EXACT]["designs"][label])

    rows = [
        "| claim (seed 000 Sec. III) | experiment "
        "| measured as shipped: plain Eq. (19), the paper's premise "
        "| exact model, labelled | verdict |",
        "|---|---|---|---|---|",
        f"| PID admittance: zero contact force at rest | `exoul7-admittance-steady` (E1, "
        f"{_f(pid['offset_m'] * 1000)} mm reach) | fused tared force {_f(pid['fused_force_n'])} N "
        f"(linear loop: {_f(pid['predicted_fused_force_n'])}) "
        f"| {_f(e1[EXACT]['pid-admittance']['fused_force_n'])} N | {e1_verdict} |",
        f"| impedance filter: force D_i K_m / (D_i + K_m) x offset | same | filter "
        f"{_f(filt['fused_force_n'])} N against {_f(filt['predicted_fused_force_n'])} N "
        f"({_f(100 * filt['fused_force_n'] / filt['predicted_fused_force_n'])} %); position hold "
        f"{_f(hold['fused_force_n'])} N against K_m x offset = "
        f"{_f(hold['predicted_fused_force_n'])} N "
        f"| filter {_f(e1[EXACT]['impedance-filter']['fused_force_n'])} N, hold "
        f"{_f(e1[EXACT]['position-hold']['fused_force_n'])} N | "
        + (
            "**reproduced in kind** (nonzero), smaller than the linear loop"
            if 0 < filt["fused_force_n"] < filt["predicted_fused_force_n"]
            else "**reproduced in kind** (nonzero)"
            if filt["fused_force_n"] > 10 * pid["fused_force_n"]
            else "**not reproduced**"
        )
        + " |",
        f'| small offsets: the filter "can not guarantee zero contract [sic] force" | '
        f"`exoul7-admittance-offsets` (E2), slope of steady force along the offset | "
        f"PID admittance {_f(s_pid['slope_n_per_m'])} N/m "
        f"(loop: {_f(s_pid['predicted_n_per_m'])}); "
        f"filter {_f(s_filt['slope_n_per_m'])} N/m (loop: {_f(s_filt['predicted_n_per_m'])}); hold "
        f"{_f(s_hold['slope_n_per_m'])} N/m (loop: {_f(s_hold['predicted_n_per_m'])}) | "
        + "; ".join(
            f"{k} {_f(ex['offsets'][EXACT]['offset_slope'][k]['slope_n_per_m'])} N/m"
            for k in ("pid-admittance", "impedance-filter", "position-hold")
        )
        + f" | {e2_verdict} |",
        f"| Eq. (16) tunes the admittance from (K_m, T_m, xi_m) | `exoul7-admittance-tuning` (E4), "
        "both readings of K_m | K_m = stiffness: design PM "
        f"{_f(eq16['design']['phase_margin_deg'])} "
        f"deg, simulated {sim('yu2011-stiffness')}; K_m = the low-pass form's gain: "
        f"{sim('yu2011-admittance')} | stiffness: {sim_exact('yu2011-stiffness')}; admittance: "
        f"{sim_exact('yu2011-admittance')} | settles on the stiffness reading only: "
        + ("yes" if "yu2011-stiffness" in settled and "yu2011-admittance" not in settled else "no")
        + " |",
        f"| Eq. (16) suits mechanical systems better than Ziegler-Nichols / Cohen-Coon | same, "
        f"tau_m = {_f(ex['tuning'][PLAIN]['tau_m_s'] * 1000)} ms | ZN (stiffness) design PM "
        f"{_f(designs['ziegler-nichols-stiffness']['design']['phase_margin_deg'])} deg, simulated "
        f"{sim('ziegler-nichols-stiffness')}; CC design PM "
        f"{_f(designs['cohen-coon-stiffness']['design']['phase_margin_deg'])} deg, simulated "
        f"{sim('cohen-coon-stiffness')} | ZN {sim_exact('ziegler-nichols-stiffness')}; CC "
        f"{sim_exact('cohen-coon-stiffness')} | {e4_verdict} |",
        f"| (no claim) force during motion | `exoul7-admittance-matched` (E3), filter gain matched "
        f"to the PID loop's phase margin, scale 1 | PID admittance "
        f"{_f(m_pid['force_rms_motion_n'])} N RMS, hand {_f(m_pid['hand_tracking_rmse_m'] * 1000)} "
        f"mm RMS; filter {_f(m_filt['force_rms_motion_n'])} N, "
        f"{_f(m_filt['hand_tracking_rmse_m'] * 1000)} mm | PID admittance "
        f"{_f(sweep[EXACT]['pid-admittance']['force_rms_motion_n'])} N; filter "
        f"{_f(sweep[EXACT]['impedance-filter']['force_rms_motion_n'])} N | - |",
    ]
    hold_s = ex["steady"][PLAIN]["hold_s"]
    settling = ex["steady"][PLAIN]["designed_settling_time_s"]
    prose = [
        f"Each hold lasts {_f(hold_s / settling)} designed settling times of the Eq. (16) loop "
        f"({_f(settling)} s from `exoctl design admittance`, read by the scenario: "
        f"{_f(hold_s)} s). "
        "Every run uses the gains certified for the experiments' region with b = J_1's null vector "
        "(`gains/exoul7-admittance.toml`); BENCHMARKS.md has every premise's full table "
        "(Remark 2's masses x0.8 and x1.2 too) and where the runs went against the certificate.",
        "",
        "What the fusion can and cannot observe: with w_i = 1 the reference generator sees only "
        "f_0 = sum f_i, the net force on the device. At the E1 hold (plain Eq. 19) the PID "
        f"admittance drives f_0 to {_f(pid['fused_force_n'])} N while the cuffs still carry "
        f"{cuffs} N (upper arm / forearm / handle; {_f(pid['cuff_force_cancelled_n'])} N cancel "
        f"in the sum), and the user's hand stays {_f(pid['hand_to_intended_m'] * 1000)} mm from "
        f"where it intends to be, its muscles pushing {_f(pid['muscle_force_n'])} N against the "
        "other loads on the simulated arm: the cuff forces (which cancel as a net force, not in "
        "their moments about the arm's joints), its passive joint stiffness and its weight. None "
        "of that is in f_0, so f_0 -> 0 does not mean the user is where it intends to be. Part "
        "of that: the sensors are tared at t = 0, before the arm settles onto the cuffs; with the "
        "user at rest and the device holding, the tared fused force is "
        f"{_f(rest_hold['fused_force_n'])} N (E2's 0 mm hold), and the PID admittance yields to "
        f"it (its reference moves {_f(rest['device_reference_displacement_m'] * 1000)} mm with no "
        "offset at all).",
        "",
        "Eq. (17)'s `+f` term (`controller.force_feedthrough`, off by default): f is Eq. (2)'s "
        "end-effector contact wrench, the handle sensor's (`contact_sensor`; it was the fused "
        "f_d of all three sensors, which destabilised the wrist: BENCHMARKS.md). "
        "`exoul7-admittance-feedthrough` tests its claim, that a position hold stays at x_d under "
        f"the user's push: the hold's largest distance from x_d is {_f(ft_on * 1000)} mm with "
        f"the term and {_f(ft_off * 1000)} mm without it, the handle force RMS "
        f"{_f(ft_force['on'])} N and {_f(ft_force['off'])} N: "
        + (
            "**reproduced** (our criterion: under 10 % of the distance without it)"
            if ft_on < 0.1 * ft_off
            else "**not reproduced** (our criterion: under 10 % of the distance without it). "
            "The two cuffs' forces, which Eq. (2) does not model, still move the hold"
        )
        + ".",
        "",
        f"Without the model the PID admittance's force in motion (E3, scale 1) is "
        f"{_f(m_pid['force_rms_motion_n'])} N against "
        f"{_f(sweep[EXACT]['pid-admittance']['force_rms_motion_n'])} N "
        "with the exact model: the certified K_i / K_p takes up gravity slowly, so the arm sags "
        "into the cuffs.",
    ]
    return "\n".join([*rows, "", *prose, "", seed000_stamp(seed000)])


def _response(design: dict) -> str:
    """E4's simulated step response of one design entry, or its safe stop."""
    d = design["simulated"]
    if d is None:
        return f"safe stop at {_f(design['safe_stop_at_s'])} s"
    settling = d["settling_time_s"]
    return f"overshoot {_f(d['overshoot_percent'])} %, " + (
        "not settled" if settling is None else f"settling {_f(settling)} s"
    )


# --- the README's seed-003, interaction-force and Theorem 1 prose: labelled variants ---

OFFSET = "task.initial_offset_mm=[1.52, -8.97, -4.18]"  # 10 mm behind X(t0), in the plane
# the admittance experiments' certified gains (E1-E4 run them)
ADMITTANCE_GAINS = (
    ROOT / "src" / "exoctl" / "scenarios" / "data" / "gains" / "exoul7-admittance.toml"
)
# key (the run folder under DIR/variants/): (scenario, overrides). Each is one labelled departure
# from the shipped scenario whose numbers the prose sets beside it.
VARIANTS = {
    "fp-model-observer": ("lexos-force-position", ["controller.velocity_estimate=model-observer"]),
    "fp-model-gravity": ("lexos-force-position", ["controller.engage=model-gravity"]),
    "fp-kinematic": ("lexos-force-position", ["task.repetitions=1", "controller.engage=kinematic"]),
    "fp-offset": ("lexos-force-position", ["task.repetitions=1", OFFSET]),
    "fp-offset-L3": (
        "lexos-force-position",
        ["task.repetitions=1", OFFSET, "controller.differentiator_lipschitz=3"],
    ),
    "reaching-model-gravity": ("lexos-reaching", ["controller.engage=model-gravity"]),
    "admittance-x10": (
        "exoul7-admittance",
        [
            "controller.B_translation=0.0354",
            "controller.D_translation=0.0988",
            "controller.M_translation=1.45e-5",
        ],
    ),
    "admittance-certified": ("exoul7-admittance", [f"controller.gains={ADMITTANCE_GAINS}"]),
}
# `exoctl design theorem1` over each robot's joint-limit workspace (the command's defaults)
WORKSPACE_ROBOTS = ("exo-ul7", "l-exos")
# The settings of the shipped scenarios the prose names: (scenario, section, key)
SETTINGS = (
    ("lexos-force-position", "controller", "mu"),
    ("lexos-force-position", "controller", "gamma1"),
    ("lexos-force-position", "controller", "gamma2"),
    ("lexos-force-position", "controller", "Kd"),
    ("lexos-force-position", "controller", "differentiator_lipschitz"),
    ("lexos-force-position", "controller", "velocity_observer_hz"),
    ("lexos-force-position", "controller", "tbg_convergence_time_s"),
    ("lexos-force-position", "controller", "approach_clearance_mm"),
    ("lexos-force-position", "controller", "approach_hold_s"),
    ("lexos-force-position", "controller", "approach_time_s"),
    ("lexos-force-position", "controller", "approach_dwell_s"),
    ("lexos-force-position", "task", "settle_s"),
    ("lexos-force-position", "task", "position_tolerance_mm"),
    ("lexos-force-position", "safety", "force_limit_n"),
    ("lexos-force-position", "targets", "force_rmse_n"),
    ("lexos-reaching", "task", "repetitions"),
    ("lexos-reaching", "task", "move_time_s"),
    ("exoul7-admittance", "plant.human", "K_m"),
    ("exoul7-admittance", "controller", "B_translation"),
    ("exoul7-regulation", "plant", "control_period_s"),
)


def run_folder(folder: Path, name: str, overrides: list, reuse: bool) -> dict:
    """`exoctl run NAME --set ...` into `folder` (kept if `reuse` and it has its provenance);
    the run's metrics.json and its provenance."""
    from exoctl import scenarios

    if not (reuse and (folder / PROVENANCE).is_file()):
        stamp = {"commit": premise.commit(), "date": premise.now()}
        folder.parent.mkdir(parents=True, exist_ok=True)
        scenarios.run(scenarios.load(name, overrides), folder, progress=False)
        (folder / PROVENANCE).write_text(json.dumps(stamp) + "\n")
    return json.loads((folder / "metrics.json").read_text()), json.loads(
        (folder / PROVENANCE).read_text()
    )


def workspace_gains(runs: Path, reuse: bool) -> dict:
    """K_p, K_i, K_d that `exoctl design theorem1 --robot R --json` certifies over each robot's
    joint-limit workspace (every row's gain is the same), cached in DIR/theorem1-ROBOT.json."""
    import subprocess

    out = {}
    for robot in WORKSPACE_ROBOTS:
        path = runs / f"theorem1-{robot}.json"
        if not (reuse and path.is_file()):
            exoctl = str(Path(sys.executable).parent / "exoctl")
            command = [exoctl, "design", "theorem1", "--robot", robot]
            report = json.loads(
                subprocess.run(
                    [*command, "--json"], capture_output=True, text=True, check=True
                ).stdout
            )
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps({k: max(report[k]) for k in ("Kp", "Ki", "Kd")}) + "\n")
        out[robot] = json.loads(path.read_text())
    return out


def settings() -> dict:
    """SETTINGS' values as the shipped scenarios resolve them, keyed 'scenario.section.key'."""
    from exoctl import scenarios

    loaded = {name: scenarios.load(name) for name, _, _ in SETTINGS}

    def table(config, section):
        for part in section.split("."):
            config = config[part]
        return config

    return {f"{n}.{s}.{k}": table(loaded[n], s)[k] for n, s, k in SETTINGS}


def gravity_hold_max_nm() -> float:
    """max |g(q0)| over the L-Exos' actuated joints at lexos-force-position's start on the
    surface (the plant's model): what a start with no model leaves the sign integral to carry."""
    import numpy as np

    from exoctl import _core, ik, models, scenarios
    from exoctl.scenarios.kinds import lexos

    task = scenarios.load("lexos-force-position")["task"]
    robot = models.load("l-exos")
    q0 = ik.solve_path(robot, lexos.TASK_FRAME, [np.array(task["start_mm"]) / 1000.0])[0]
    g = _core.model_gravity(str(robot.mjcf_path), q0, 1.0, np.zeros(3))
    return float(max(abs(g[i]) for i, j in enumerate(robot.joints) if j.actuated))


def admittance_gains() -> dict:
    """The task PID gains of the admittance experiments' certified gains file (one per row)."""
    from exoctl.design import gains as gains_files

    table = gains_files.load(str(ADMITTANCE_GAINS))
    return {k: max(table.get("task_pid")[k]) for k in ("Kp", "Ki", "Kd")}


def _ranking(force_rms: dict, method: str) -> str:
    """Where `method`'s RMS force stands against the others at each sensor, in words."""
    names = {
        "upper_arm_sensor": "upper-arm",
        "forearm_sensor": "forearm",
        "handle_sensor": "handle",
    }
    words = {}
    for sensor in force_rms[method]:
        values = sorted(force_rms[m][sensor] for m in force_rms)
        rank = values.index(force_rms[method][sensor])
        word = "lowest" if rank == 0 else "highest" if rank == len(values) - 1 else "middle"
        words.setdefault(word, []).append(names[sensor])
    return "; ".join(
        f"{word} of the {len(force_rms)} at the {' and '.join(where)} "
        f"{'cuff' if len(where) == 1 else 'cuffs'}"
        for word, where in words.items()
    )


def _cuffs(forces: dict) -> str:
    return " / ".join(_f(v) for v in forces.values()) + " N"


def seed003_readme(results: dict) -> str:
    """The README's paragraphs on seed 003 under the results table: the start, force tracking,
    the finite time and the model in the controller, every number from results.json."""
    s, v, c = results["scenarios"], results["variants"], results["settings"]
    fp, r = s["lexos-force-position"], s["lexos-reaching"]
    obs, mg, kin = v["fp-model-observer"], v["fp-model-gravity"], v["fp-kinematic"]
    off, off3, rmg = v["fp-offset"], v["fp-offset-L3"], v["reaching-model-gravity"]
    fpc = "lexos-force-position.controller."
    t_b = c[fpc + "tbg_convergence_time_s"]
    tol = c["lexos-force-position.task.position_tolerance_mm"]
    settle = c["lexos-force-position.task.settle_s"]
    target = c["lexos-force-position.targets.force_rmse_n"]
    moves, move_s = c["lexos-reaching.task.repetitions"], c["lexos-reaching.task.move_time_s"]
    fault = kin["first_fault"]
    kinematic = (
        "runs on"
        if fault is None
        else f"is stopped by the supervisor: {fault['kind']} at {_f(fault['time_s'] * 1000)} ms "
        f"({_f(fault['value'])} N)"
    )

    def within(m):
        t = m["position_convergence_time_s"]
        return "never" if t is None else f"from {_f(t)} s"

    def miss(m):
        t = m["position_convergence_time_s"]
        if t is None:
            return "misses t_b"
        return "meets t_b" if t <= t_b else f"misses t_b by {_f(t - t_b)} s"

    start_s = fp["start_s"]
    lines = [
        f"(`exoctl run NAME` writes these and more into its run folder. `lexos-force-position` "
        f"starts the handle {_f(c[fpc + 'approach_clearance_mm'])} mm above the surface; the law, "
        f"position-only (Sec. VI-A), holds it there {_f(c[fpc + 'approach_hold_s'])} s while its "
        f"sign integral takes up gravity, sets it on the surface in "
        f"{_f(c[fpc + 'approach_time_s'])} s and rests {_f(c[fpc + 'approach_dwell_s'])} s; the "
        "force/position law then engages bumpless from the mean applied torque the drives "
        "reported over that rest (a measured hold, no model), pressing with lambda_d, its sign "
        "integrals preset (`SlidingModeForcePosition::engage`, `controller.engage = "
        f'"approach"`). The task and its metrics start there, {_f(start_s)} s into the run '
        '(`metrics.json` `start_s`). `controller.engage = "model-gravity"` starts on the '
        "surface from the gravity hold g(q0) of the plant's model instead (labelled as using "
        "it): the user's peak force over the whole run is then "
        f"{_f(mg['user_force_max_with_startup_n'])} N, against "
        f"{_f(fp['user_force_max_with_startup_n'])} N from the approach start.)",
        "",
        "What these numbers mean, and what does not reproduce:",
        f"- **Force tracking (seed 003).** {_f(fp['force_rmse_n'], 2)} N RMS against the "
        f"{_f(target)} N target with no model in the controller (the default), "
        f"{_f(obs['force_rmse_n'], 2)} N with the model-based observer "
        "(`--set controller.velocity_estimate=model-observer`, which uses the plant's model). "
        "Each change is stated in `sliding_mode.hpp` or the scenario file:",
        "  - S_r computed by Eq. (9) with its printed sign. Eqs. (7)-(8) give the opposite sign "
        "of the beta term, which turns K_d beta S_vF against eta's force feedback.",
        "  - The position sign integral kept tangent to the surface. Its normal part, removed by "
        "Q, grew unobserved and leaked back as J_phi turned.",
        "  - A bumpless start from the gravity hold (`engage`), measured (`engage = "
        '"approach"`, above), not computed from a model.',
        f"  - mu = {_f(c[fpc + 'mu'])} [E] (not in the paper): eta tanh(mu S_qF) ~ eta mu S_qF "
        "sets the force loop's gain on the force error's integrals; a larger mu takes out more "
        "of the error that the differentiator's quantization noise excites, until the "
        "supervisor's torque-rate limit trips. The sweep, and its cost on faster moves than the "
        "paper's, are in BENCHMARKS.md.",
        f"  - gamma_1 = {_f(c[fpc + 'gamma1'])} and gamma_2 = {_f(c[fpc + 'gamma2'])} [E] (not in "
        "the paper). Each is the smallest value whose sign integral follows the disturbance it "
        "must carry (gravity, the normal load), within Remark 4.2.",
        "  - The joint velocity by default from Levant's robust exact differentiator of the "
        "encoder positions (`exoctl/levant_differentiator.hpp`: Levant 2003, arbitrary order, "
        "sampled as Livne and Levant 2014 say; `controller.velocity_estimate = "
        f'"differentiator"`, L = {_f(c[fpc + "differentiator_lipschitz"])} rad/s^2 [E]), a '
        "sliding-mode differentiator of the paper's own family that knows no model. As an "
        "option, labelled as using the plant's model, a model-based observer "
        '(`exoctl/velocity_observer.hpp`, `velocity_estimate = "model-observer"`, '
        f"`velocity_observer_hz` = {_f(c[fpc + 'velocity_observer_hz'])} [E]): it predicts with "
        "pinocchio's ABA under the commanded torque and the handle force, corrects with the "
        "encoder counts, and an acceleration-disturbance state takes up what the model lacks. "
        "`controller.model_mass_scale` and `model_com_shift_mm` make its model (and the start's "
        "g(q0)) wrong on purpose. Where the model-free force error comes from (quantization, "
        "the filter's lag, the observer's bandwidth) and what a wrong model costs were measured "
        "with earlier defaults: BENCHMARKS.md.",
        f"- **Finite-time convergence (seed 003, Remark 4.5).** The shipped runs start on the "
        f'path, so they have nothing to converge from. `--set "{OFFSET}"` (one repetition) '
        f"starts 10 mm behind X(t0) in the plane, with the time-base generator's t_b = "
        f"{_f(t_b)} s [E]. At the shipped settings the loop is within {_f(tol)} mm "
        f"{within(off)}: it {miss(off)} (force RMS {_f(off['force_rmse_n'])} N after the "
        f"{_f(settle)} s settling; BENCHMARKS.md has the differentiator's part in it). With "
        "`--set controller.differentiator_lipschitz=3` it is within "
        f"{_f(tol)} mm {within(off3)} ({miss(off3)}), with a force RMS of "
        f"{_f(off3['force_rmse_n'])} N after the settling, "
        + ("over" if off3["force_rmse_n"] > target else "within")
        + f" the {_f(target)} N target. A larger L follows faster transients and passes more "
        "quantization noise. The TBG shapes alpha_1 and alpha_2 alike, as Remark 4.5 says. "
        "Sec. VI-A's reaching experiment lists its gains without a TBG, so `lexos-reaching` runs "
        "without one (`controller.tbg_convergence_time_s = 0`).",
        f'- **"Back and forth m = 10" (Sec. VI).** Read as {moves} single {_f(move_s)} s moves '
        f"({moves // 2} round trips): `task.repetitions = {moves}` with `task.repetition = "
        '"move"`; `--set task.repetition=round-trip` makes it '
        f"{moves} round trips.",
        "- **The model in the controller.** `metrics.json` says for every run whether a "
        "controller used the robot's dynamic model (`uses_plant_model`) and for what "
        "(`plant_model_uses`); the report says it too. Seed 003's premise is no model of the "
        "exoskeleton (Sec. I-C, Remarks 4.1, 4.4). "
        + (
            "Neither L-Exos scenario uses one by default. "
            if not (r["uses_plant_model"] or fp["uses_plant_model"])
            else "**A shipped L-Exos scenario uses one.** "
        )
        + "The paper starts its integrals at zero at t0 and says nothing of the hold before it. "
        'Started on the surface with no model, `controller.engage = "kinematic"` (press with '
        "lambda_d along J_phi, kinematics only, gravity left to the law's sign integral) "
        f"{'fails' if fault else 'does not fail'} in `lexos-force-position`: the arm (g(q0) "
        f"up to {_f(results['gravity_hold_max_nm'])} "
        f"N m against K_d gamma_1 = {_f(c[fpc + 'Kd'] * c[fpc + 'gamma1'])} N m/s of sign "
        f"integral) drops onto the surface and {kinematic}. So the default starts in free "
        'space (`engage = "approach"`, above): the arm sags there before the sign integral '
        "takes up gravity, which the user's hand takes "
        f"({_f(fp['user_force_max_with_startup_n'])} N at "
        f"{_f(fp['user_force_max_with_startup_time_s'])} s of task time, under the supervisor's "
        f"{_f(c['lexos-force-position.safety.force_limit_n'])} N; "
        f"{_f(mg['user_force_max_with_startup_n'])} N with the model's g(q0)), and the "
        "force/position law engages on the surface from the measured hold. The simulated user of "
        "that start is the one of a run starting on the surface (`PlantConfig.human_fit_q0`: "
        "placed, fitted and given its rest posture and its hand's rotation on the handle there); "
        "fitted in the raised pose instead, the redundant arm sits in another posture and lifts "
        "the handle off the surface during the task (BENCHMARKS.md). `lexos-reaching` (no "
        "surface) runs with no model at all (`uses_plant_model` "
        f"{str(r['uses_plant_model']).lower()}): the arm sags at t0 until the sign integral "
        f"carries gravity, position RMS {_f(r['position_rmse_mm'])} mm after the "
        f"{_f(settle)} s settling (max {_f(r['position_max_error_mm'])} mm, within 1 mm "
        f"{within(r)}; {_f(rmg['position_rmse_mm'])} mm with the model's g(q0)).",
    ]
    return "\n".join([*lines, "", variants_stamp(results)])


def interaction_readme(results: dict) -> str:
    """The README's paragraph on seed 000's interaction forces (`exoul7-admittance`, plain
    Eq. 19 as shipped) with its two labelled variants."""
    adm = results["scenarios"]["exoul7-admittance"]
    v, c = results["variants"], results["settings"]
    x10, cert = v["admittance-x10"], v["admittance-certified"]
    gains = results["admittance_gains"]
    pid = "pid-admittance"
    forearm_max = adm["force_max_n"][pid]["forearm_sensor"]
    lines = [
        "- **Interaction forces (seed 000; `exoul7-admittance`, plain Eq. 19 with no model, "
        "hand-chosen task PID gains [E]).** The admittance tuned by Eq. (16) from the human "
        "impedance of REFERENCE.md (K_m = "
        f"{_f(c['exoul7-admittance.plant.human.K_m'])} N/m) has B_a = "
        f"{_f(c['exoul7-admittance.controller.B_translation'], 2)} m/(N s). RMS force, upper arm "
        f"/ forearm / handle: PID admittance {_cuffs(adm['force_rms_n'][pid])} (the forearm cuff "
        f"up to {_f(forearm_max)} N), "
        + "; ".join(f"{m} {_cuffs(f)}" for m, f in adm["force_rms_n"].items() if m != pid)
        + f". The PID admittance is the {_ranking(adm['force_rms_n'], pid)}. Seed 000 makes no "
        "claim about these forces.",
        "  - Scaling B_a, D_a and M_a together by 10: PID admittance "
        f"{_cuffs(x10['force_rms_n'][pid])}, the {_ranking(x10['force_rms_n'], pid)}.",
        "  - With the Theorem 1 gains certified for the admittance experiments' region "
        "(`scenarios/data/gains/exoul7-admittance.toml`: K_p = "
        f"{_f(gains['Kp'])}, K_i = {_f(gains['Ki'])}, K_d = {_f(gains['Kd'])}, b = J_1's null "
        "vector) in place of the hand-chosen ones: PID admittance "
        f"{_cuffs(cert['force_rms_n'][pid])}, "
        f"the {_ranking(cert['force_rms_n'], pid)}.",
    ]
    return "\n".join(lines)


def theorem1_readme(results: dict) -> str:
    """The README's paragraph on Theorem 1's gains and the proof's V in `exoul7-regulation`."""
    w, reg = results["workspace_gains"], results["scenarios"]["exoul7-regulation"]
    rate = 1.0 / results["settings"]["exoul7-regulation.plant.control_period_s"]
    rises = " and ".join(
        f"{_f(100 * reg['lyapunov_increases'][k] / reg['lyapunov_samples'][k], 2)} % of the "
        f"samples with {k}"
        for k in reg["lyapunov_increases"]
    )
    return (
        "- **Theorem 1 gains** certified over the full joint-limit workspaces are very large "
        f"(EXO-UL7 K_p = {w['exo-ul7']['Kp']:,.0f}, L-Exos {w['l-exos']['Kp']:,.0f}; `exoctl "
        "design theorem1 --robot R`), far above what the actuators can deliver. Over a region "
        "around a working pose (`--around Q --radius R`) they are usable: `exoul7-regulation` "
        "runs gains certified on q_target +- 0.4 rad (a file written by `exoctl design "
        "theorem1`, named by `controller.gains`), and `metrics.json` `theorem1` checks them "
        "against every configuration the log visited (`certified`, `region`, `gains_file`, "
        "`conditions`, `margin`), and `theorem1.lyapunov` evaluates the proof's V (Eqs. 22-23, "
        "`exoctl.design.theorem1.lyapunov`) along each logged run with the certificate's alpha: "
        "whether it is non-increasing inside sigma (the ball |xt| <= lambda_M(M_x) / (alpha "
        "k_c), within the certified joint box), how often and by how much it rises, and a V(t) "
        f"figure in the report. At the scenario's {rate:.0f} Hz it is not: V rises at {rises} "
        "(BENCHMARKS.md has the cause, measured)."
    )


def variants_stamp(results: dict) -> str:
    commits = sorted({p["commit"] for p in results["variants_provenance"].values()})
    dates = sorted(p["date"] for p in results["variants_provenance"].values())
    return (
        f"Shipped runs of {results['commit']} and the variants' of {', '.join(commits)}, "
        f"{dates[0]} to {dates[-1]} (`benchmarks/results.py`)."
    )


# --- the blocks of the documents ---

BLOCKS = (
    (TABLE, lambda results: table(results)),
    (SEED003_README, seed003_readme),
    (INTERACTION_README, interaction_readme),
    (SEED000_README, lambda results: seed000_readme(results["seed000"])),
    (THEOREM1_README, theorem1_readme),
    (SEED000_TABLES, lambda results: seed000_tables(results["seed000"])),
)


def block(text: str, begin: str, end: str) -> str:
    """The block of document text `text` between markers `begin` and `end`."""
    start, stop = text.index(begin) + len(begin), text.index(end)
    return text[start:stop].strip("\n")


def write_blocks(results: dict) -> None:
    """Every block of BLOCKS rendered from `results` into its document; each document is
    written whole (a temporary file moved over it) once all its blocks are rendered."""
    texts = {}
    for (document, begin, end), render in BLOCKS:
        text = texts.get(document) or document.read_text()
        start, stop = text.index(begin) + len(begin), text.index(end)
        texts[document] = text[:start] + "\n" + render(results) + "\n" + text[stop:]
    for document, text in texts.items():
        partial = document.with_suffix(".partial")
        partial.write_text(text)
        partial.replace(document)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=ROOT / "runs" / "results")
    parser.add_argument("--reuse", action="store_true")
    parser.add_argument(
        "--render",
        action="store_true",
        help="only rewrite the documents' blocks from docs/results.json",
    )
    args = parser.parse_args(argv)
    if args.render:
        write_blocks(json.loads(RESULTS.read_text()))
        return 0
    found, provenance = {}, []
    for name in SCENARIOS:
        m, stamp = run_folder(args.runs / name, name, [], args.reuse)
        found[name] = extract(name, m)
        provenance.append(stamp)
    variants, variants_provenance = {}, {}
    for key, (name, overrides) in VARIANTS.items():
        m, variants_provenance[key] = run_folder(
            args.runs / "variants" / key, name, overrides, args.reuse
        )
        variants[key] = extract(name, m)
    results = {
        # the commits and the first date the scenarios' runs ran at (a reused run keeps its own)
        "commit": ", ".join(sorted({p["commit"] for p in provenance})),
        "date": min(p["date"] for p in provenance),
        "command": ".venv/bin/python benchmarks/results.py",
        "scenarios": found,
        "variants": variants,
        "variants_provenance": variants_provenance,
        "settings": settings(),
        "gravity_hold_max_nm": gravity_hold_max_nm(),
        "admittance_gains": admittance_gains(),
        "workspace_gains": workspace_gains(args.runs, args.reuse),
        "seed000": seed000_runs(args.runs / "premise", args.reuse),
    }
    partial = RESULTS.with_suffix(".partial")
    partial.write_text(json.dumps(results, indent=1) + "\n")
    partial.replace(RESULTS)
    write_blocks(results)
    for name, source, target, _ in FIGURES:
        shutil.copyfile(args.runs / name / source, ROOT / "docs" / "figures" / target)
    return 0


if __name__ == "__main__":
    sys.exit(main())
