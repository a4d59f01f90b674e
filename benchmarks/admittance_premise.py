"""Seed 000's E1-E4 under the paper's model-free premise (issue 26, part 5).

    .venv/bin/python benchmarks/admittance_premise.py [--only steady,offsets,tuning,matched]
        [--json PATH]
    .venv/bin/python benchmarks/admittance_premise.py --mechanisms

--mechanisms runs the two scenarios of the mechanisms no other scenario uses, each as shipped and
with the mechanism off: exoul7-admittance-feedthrough (Eq. 17's +f) and exoul7-admittance-rotation
(the rotational admittance on the fused torque).

Each experiment scenario as shipped (the certified gains file gains/exoul7-admittance.toml: its
b is J_1's null vector at q0, not e_7), run four times:
  - plain Eq. (19): no gravity model (the paper's premise, Remark 1: "No modeling information");
  - Remark 2 / Eq. (25) with an approximate gravity: every link mass x0.8, then x1.2;
  - Eq. (25) with the plant's own g: the exact model, labelled (a departure from the premise).
Prints one Markdown table per experiment, a row per (premise, method); --json writes the
metrics. The supervisor runs as shipped.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from exoctl import models, scenarios
from exoctl.design import gains as gains_files
from exoctl.scenarios.kinds.common import exo_task

# Eq. (19) bounds no integral: every premise runs without the scenarios' 30 N bound.
NO_BOUND = "controller.integral_limit=1e6"
PREMISES = {
    "plain Eq. (19), no model": [NO_BOUND, "controller.gravity_compensation=false"],
    "Remark 2, masses x0.8": [
        NO_BOUND,
        "controller.gravity_compensation=true",
        "controller.gravity_mass_scale=0.8",
    ],
    "Remark 2, masses x1.2": [
        NO_BOUND,
        "controller.gravity_compensation=true",
        "controller.gravity_mass_scale=1.2",
    ],
    "exact model (Eq. 25, g_hat = g) [departure]": [
        NO_BOUND,
        "controller.gravity_compensation=true",
        "controller.gravity_mass_scale=1.0",
    ],
}
EXPERIMENTS = {
    "steady": "exoul7-admittance-steady",
    "offsets": "exoul7-admittance-offsets",
    "tuning": "exoul7-admittance-tuning",
    "matched": "exoul7-admittance-matched",
}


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


def tuning_rows(premise, m):
    for label, e in m["designs"].items():
        sim = e["simulated"]
        yield (
            f"| {premise} | {label} | {_g(e['design']['phase_margin_deg'], 1, 3)} deg "
            f"| {'-' if sim is None else _g(sim['overshoot_percent'], 1, 3) + ' %'} "
            f"| {'-' if sim is None else _g(sim['settling_time_s'], 1, 3) + ' s'} "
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


MECHANISMS = {
    "exoul7-admittance-feedthrough": ("+f", "controller.force_feedthrough=false"),
    "exoul7-admittance-rotation": (
        "rotational admittance",
        "controller.B_rotation=0 controller.D_rotation=0",
    ),
}


def mechanisms() -> None:
    print(
        "| scenario | mechanism | fused torque RMS (N m) | device to x_d, max / RMS (mm) "
        "| handle force RMS (N) | hand tracking RMS (mm) |\n|---|---|---|---|---|---|"
    )
    for name, (mechanism, off) in MECHANISMS.items():
        for label, overrides in ((f"{mechanism} on", []), (f"{mechanism} off", off.split())):
            _, m = scenarios.evaluate(scenarios.load(name, overrides))
            for method in m["fused_torque_rms_nm"]:
                print(
                    f"| {name} | {label} ({method}) | {_g(m['fused_torque_rms_nm'][method])} "
                    f"| {_g(m['task_position_error_max_m'][method], 1000)} / "
                    f"{_g(m['task_position_error_rms_m'][method], 1000)} "
                    f"| {_g(m['interaction_force_rms_n'][method]['handle_sensor'])} "
                    f"| {_g(m.get('hand_tracking_rmse_m', {}).get(method), 1000)} |",
                    flush=True,
                )


def region(config, result, stride=100) -> str:
    """Where the runs went against the gains' certificate: the largest joint offset from q0, whether
    every visited configuration is inside the certificate's box, and sigma_min of the augmented
    Jacobian J over them (every `stride`-th logged sample)."""
    robot = models.load("exo-ul7")
    task = exo_task(robot, config["controller"])
    columns = [robot.joint(name).qpos_index for name in task.joint_names]
    q = np.vstack([log["q"][::stride] for log in result["logs"].values()])[:, columns]
    q0 = np.asarray(config["task"]["q0"])[columns]
    certifier = task.certifier()
    sigma = min(np.linalg.svd(certifier.task_quantities(row)[0], compute_uv=False)[-1] for row in q)
    gains_file = config["controller"]["gains"]
    certificate = gains_files.load(gains_file).get("certificate") if gains_file else None
    inside = (
        "no certificate"
        if certificate is None
        else str(
            bool(
                np.all(q >= np.asarray(certificate["lower"]))
                and np.all(q <= np.asarray(certificate["upper"]))
            )
        )
    )
    return (
        f"visited: max |q - q0| {np.max(np.abs(q - q0)):.3f} rad, inside the certificate box: "
        f"{inside}, sigma_min(J) >= {sigma:.3g}"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default=",".join(EXPERIMENTS))
    parser.add_argument(
        "--premises",
        default=",".join(map(str, range(len(PREMISES)))),
        help="comma-separated indices into PREMISES (0: plain Eq. 19, ..., 3: exact model)",
    )
    parser.add_argument("--json", type=Path)
    parser.add_argument("--mechanisms", action="store_true")
    args = parser.parse_args(argv)
    if args.mechanisms:
        mechanisms()
        return 0
    out = {}
    for key in args.only.split(","):
        name = EXPERIMENTS[key]
        print(f"\n{name}\n\n{HEADERS[key]}", flush=True)
        for index in args.premises.split(","):
            premise, overrides = list(PREMISES.items())[int(index)]
            config = scenarios.load(name, overrides)
            result, metrics = scenarios.evaluate(config)
            metrics["region"] = region(config, result)
            out.setdefault(name, {})[premise] = metrics
            for row in ROWS[key](premise, metrics):
                print(row, flush=True)
            print(f"| {premise}: {metrics['region']} |", flush=True)
            if args.json:
                args.json.write_text(json.dumps(out, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
