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
        "| claim (seed 000 Sec. III) | experiment | measured, plain Eq. (19) (the paper's premise) "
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
        f'| small offsets: the filter "can not guarantee zero contact force" | '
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


# --- the blocks of the documents ---

BLOCKS = (
    (TABLE, lambda results: table(results)),
    (SEED000_README, lambda results: seed000_readme(results["seed000"])),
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
    from exoctl import scenarios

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
        folder = args.runs / name
        if not (args.reuse and (folder / PROVENANCE).is_file()):
            stamp = {"commit": premise.commit(), "date": premise.now()}
            scenarios.run(scenarios.load(name), folder, progress=False)
            (folder / PROVENANCE).write_text(json.dumps(stamp) + "\n")
        found[name] = extract(name, json.loads((folder / "metrics.json").read_text()))
        provenance.append(json.loads((folder / PROVENANCE).read_text()))
    results = {
        # the commits and the first date the scenarios' runs ran at (a reused run keeps its own)
        "commit": ", ".join(sorted({p["commit"] for p in provenance})),
        "date": min(p["date"] for p in provenance),
        "command": ".venv/bin/python benchmarks/results.py",
        "scenarios": found,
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
