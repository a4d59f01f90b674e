"""exoctl design: gains from seed 000 (Eq. 16, Theorem 1, coupled stability) and seed 003."""

from __future__ import annotations

import json
import shlex
import sys

from exoctl.cli._common import floats, fmt, print_json
from exoctl.errors import ExoctlError


def _design_admittance(args) -> int:
    from exoctl.design import admittance, gains

    if args.axes < 1:
        raise ExoctlError(f"--axes must be >= 1, got {args.axes}")
    human = admittance.HumanImpedance(args.km, args.tm, args.xi, args.tau_m)
    tuned = admittance.tune(human, args.rule, zn_a=args.zn_a)
    report = {
        "human": {"K_m": human.K_m, "T_m": human.T_m, "xi_m": human.xi_m, "tau_m": human.tau_m},
        **tuned.as_dict(),
        "frequency": admittance.frequency_report(human, tuned),
    }
    written = []
    if args.out:
        g = gains.make(
            {"rule": args.rule, "source": "exoctl design admittance"},
            admittance={
                "B": [tuned.B_a] * args.axes,
                "D": [tuned.D_a] * args.axes,
                "M": [tuned.M_a] * args.axes,
            },
        )
        written.append(str(gains.write(g, args.out)))
    if args.figures:
        written += [str(p) for p in admittance.save_figures(human, tuned, args.figures)]
    report["written"] = written
    if args.json:
        print_json(report)
        return 0
    f = report["frequency"]
    print(
        f"rule {tuned.rule}: K_c = {tuned.K_c:.6g}, T_i "
        f"= {tuned.T_i:.6g} s, T_d = {tuned.T_d:.6g} s"
    )
    print(
        f"Eq. (14): B_a = {tuned.B_a:.6g} (m/s)/N, D_a = {tuned.D_a:.6g} m/(N s), "
        f"M_a = {tuned.M_a:.6g} m/N"
    )
    gm = "inf" if f["gain_margin"] is None else f"{f['gain_margin']:.4g}"
    pm = "inf" if f["phase_margin_deg"] is None else f"{f['phase_margin_deg']:.4g} deg"
    print(
        f"loop (Fig. 4): gain margin {gm}, phase margin {pm}, "
        f"closed loop {'stable' if f['stable'] else 'UNSTABLE'}"
    )
    for path in written:
        print(f"wrote {path}")
    return 0


def _design_identify(args) -> int:
    from exoctl.design import admittance, gains, identify

    record = identify.read(args.log, sensor=args.sensor, axis=args.axis)
    result = identify.identify(record)
    report = {
        "log": record.source,
        "sensor": record.sensor,
        "axis": record.axis,
        **result.as_dict(),
    }
    if args.out:
        human = admittance.HumanImpedance(result.K_m, result.T_m, result.xi_m)
        tuned = admittance.tune(human, "yu2011")
        g = gains.make(
            {"rule": "yu2011", "source": f"exoctl design identify {record.source}"},
            admittance={"B": [tuned.B_a], "D": [tuned.D_a], "M": [tuned.M_a]},
        )
        report["written"] = str(gains.write(g, args.out))
    if args.json:
        print_json(report)
        return 0
    where = f" (sensor {record.sensor}, axis {record.axis})" if record.sensor else ""
    print(f"{record.source}{where}: {result.samples} samples, R^2 = {result.r_squared:.4f}")
    for name, unit in (("K_m", "N/m"), ("T_m", "s"), ("xi_m", "")):
        print(
            f"  {name:5s} = {getattr(result, name):.6g} +- {result.std[name]:.2g} {unit} (1 sigma)"
        )
    if args.out:
        print(f"wrote {report['written']}")
    return 0


def _design_theorem1(args) -> int:
    from exoctl import models
    from exoctl.design import gains, theorem1

    robot = models.load(args.robot)
    lower = floats(args.lower, "--lower") if args.lower else None
    upper = floats(args.upper, "--upper") if args.upper else None
    around = floats(args.around, "--around") if args.around else None
    if (around is None) != (args.radius is None):
        raise ExoctlError("--around and --radius go together (a joint box around a working pose)")
    if around is not None and (lower is not None or upper is not None):
        raise ExoctlError("--around/--radius or --lower/--upper, not both")
    if args.threads < 1:
        raise ExoctlError(f"--threads must be >= 1, got {args.threads}")
    check = None
    if args.check:
        check = gains.load(args.check).get("task_pid")
        if check is None:
            raise ExoctlError(f"{args.check}: no [task_pid] table to check")
    report, task = theorem1.certify(
        robot,
        frame=args.frame,
        b=floats(args.b, "--b") if args.b else None,
        lower=lower,
        upper=upper,
        around=around,
        radius=args.radius,
        limit_margin=args.margin,
        singularity_fraction=args.singularity_fraction,
        samples=args.samples,
        seed=args.seed,
        threads=args.threads,
        refine=not args.no_refine,
        safety_margin=args.safety_margin,
        kp=args.kp,
        kp_factor=args.kp_factor,
        mass_scale=args.mass_scale,
        check=check,
        out=args.out,
        source="exoctl " + shlex.join(sys.argv[1:]),
    )
    if args.json:
        print_json(report)
        return 0
    ws = report["workspace"]["singularity_exclusion"]
    print(
        f"{robot.name}: {task.kind} task at {task.frame}, {task.n} coordinates"
        f"{' (augmented, Eqs. 3-4)' if task.augmented else ''}; {report['samples']} samples in "
        f"{report['sampling_seconds']:.2f} s ({report['threads']} threads)"
    )
    region = (
        f"+- {args.radius:g} rad around {fmt(around)} (cut to the joint limits)"
        if around is not None
        else f"joint limits - {args.margin:g} rad"
        if lower is None and upper is None
        else "the given box"
    )
    print(
        f"workspace: {region}, excluding sigma_min(J) < {ws['sigma_min_J_threshold']:.3g} "
        f"({ws['excluded_fraction']:.1%} of samples; lambda_max(M_x) reaches "
        f"{ws['lambda_max_Mx_in_excluded_region']:.3g} there: unbounded near singularities)"
    )
    print(
        f"safety margin {report['safety_margin']:.0%}: lambda_min(M_x) = "
        f"{report['lambda_min_Mx']:.6g}, lambda_max(M_x) = {report['lambda_max_Mx']:.6g}, "
        f"k_g = {report['k_g']:.6g}, k_c = {report['k_c']:.6g}"
    )
    print(
        f"Remark 1: n max|m_ij| = {report['remark1']['bound']:.6g} >= lambda_max "
        f"({'holds' if report['remark1']['holds'] else 'FAILS'})"
    )
    print(
        f"proposed: Kp = {report['Kp'][0]:.6g}, Ki = {report['Ki'][0]:.6g}, "
        f"Kd = {report['Kd'][0]:.6g} (x I); beta = {report['beta']:.6g}, "
        f"alpha = {report['alpha']:.6g}, sigma = {report['sigma']:.6g}"
    )
    rows = [("proposed", report["conditions"])]
    if "check" in report:
        rows.append((f"check {args.check}", report["check"]["conditions"]))
    for label, conds in rows:
        for c in conds:
            print(
                f"  {label}: {c['inequality']}: {c['lhs']:.6g} vs {c['rhs']:.6g} "
                f"{'holds' if c['holds'] else 'FAILS'}"
            )
    if "check" in report:
        verdict = "satisfy" if report["check"]["all_hold"] else "do NOT satisfy"
        print(
            f"check: {args.check} {verdict} Eq. (21) on this "
            f"region (margin {report['check']['margin']:+.3g})"
        )
        region = report["check"].get("largest_region")
        if region is not None:
            if region["radius"] > 0:
                print(
                    "  largest certified region around the working pose: +- "
                    f"{region['radius']:.4g} "
                    f"rad (lower {fmt(region['lower'])}, upper {fmt(region['upper'])})"
                )
            else:
                print(
                    "  no region around the working pose certifies them (they fail "
                    "Eq. (21) at every radius down to the bisection tolerance)"
                )
    comp = report["gravity_compensated"]
    print(
        f"Remark 2 (g_hat = {comp['mass_scale']:g} g): k~_g = {comp['k_g_tilde']:.6g}, "
        f"Kp >= {comp['Kp_min']:.6g}"
    )
    if "written" in report:
        print(f"wrote {report['written']}")
    return 0


def _design_stability(args) -> int:
    from pathlib import Path

    from exoctl import scenarios
    from exoctl.scenarios import stability

    config = scenarios.load(args.scenario, args.set or [])
    result = stability.report(config)
    written = []
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        written.append(str(stability.save_map(config, result, out)))
        path = out / "stability.json"
        path.write_text(json.dumps(result, indent=2, default=float) + "\n")
        written.append(str(path))
    result["written"] = written
    if args.json:
        print_json(result)
        return 0

    def number(v, unit="", fmt=".4g"):
        return "none in range" if v is None else f"{v:{fmt}}{unit}"

    p = result["person"]
    print(
        f"person K_m = {p['K_m']:g} N/m, T_m = {p['T_m']:.4g} s, xi_m = {p['xi_m']:.4g}, "
        f"B_e = {p['endpoint_damping']:g} N s/m; dt = {result['control_period_s']:g} s, "
        f"delay {result['delay_samples']} samples"
    )
    inner = result["inner_loop_critical_delay_samples"]
    print(
        "the robot's own position loop turns unstable at a measurement delay of "
        + ", ".join(f"{k} {number(v, fmt='d')}" for k, v in inner.items())
        + " samples"
    )
    w = result["whole_arm"]
    if w is not None:
        print(
            f"whole arm (PID admittance, every joint and cuff): "
            f"{'stable' if w['stable'] else 'UNSTABLE'}; critical K_m "
            f"{number(w['K_m']['high'], ' N/m')}; stable xi_m [{number(w['xi_m']['low'])}, "
            f"{number(w['xi_m']['high'])}], T_m [{number(w['T_m']['low'])}, "
            f"{number(w['T_m']['high'])}] s; unstable from a delay of "
            f"{number(w['critical_delay_samples'], fmt='d')} samples"
        )
    for method, axes in result["methods"].items():
        for name, r in axes.items():
            m = r["margins"]
            crossings = ", ".join(
                f"{c['phase_margin_deg']:.1f} deg at {c['omega_rad_s']:.3g} rad/s"
                for c in m["crossovers"]
            )
            print(
                f"{method} {name}: {'stable' if r['stable'] else 'UNSTABLE'} "
                f"(max |z| = {r['spectral_radius']:.6f}); gain margin "
                f"{number(m['gain']['upper'], 'x')}, admittance gain margin "
                f"{number(m['admittance_gain']['upper'], 'x')}, delay margin "
                f"{number(m['delay_margin_s'] and m['delay_margin_s'] * 1000, ' ms')}; "
                f"phase margins: {crossings or 'no crossover'}"
            )
            print(
                f"  critical K_m {number(r['K_m']['high'], ' N/m')}; stable T_m "
                f"[{number(r['T_m']['low'])}, {number(r['T_m']['high'])}] s, xi_m "
                f"[{number(r['xi_m']['low'])}, {number(r['xi_m']['high'])}]; Re Y < 0 in "
                + (
                    ", ".join(f"[{a:.3g}, {b:.3g}]" for a, b in r["non_passive_bands_rad_s"])
                    + " rad/s"
                    if r["non_passive_bands_rad_s"]
                    else "no band (passive port)"
                )
            )
    for rule, d in result["designs"].items():
        ks = ", ".join(
            f"{name} {number(a['K_m']['high'], ' N/m')}" for name, a in d["axes"].items()
        )
        print(f"design {rule}: B_a = {d['gains']['B_a']:.4g}; critical K_m {ks}")
    for file in written:
        print(f"wrote {file}")
    return 0


def _design_sliding_mode(args) -> int:
    from exoctl.design import gains, sliding_mode

    if args.joints < 1:
        raise ExoctlError(f"--joints must be >= 1, got {args.joints}")
    alpha1 = floats(args.alpha1, "--alpha1")
    proposed = sliding_mode.propose(
        args.joints,
        alpha1=alpha1,
        alpha2=args.alpha2,
        eta=args.eta,
        beta=args.beta,
        rho=args.rho,
        much=args.much,
    )
    given = {
        "alpha1": alpha1,
        "alpha2": args.alpha2,
        "eta": args.eta,
        "beta": args.beta,
        "rho_position": args.rho,
        "rho_force": args.rho,
    }
    if args.kd:
        given["Kd"] = floats(args.kd, "--kd")
    if args.gamma1:
        given["gamma1"] = floats(args.gamma1, "--gamma1")
    if args.gamma2 is not None:
        given["gamma2"] = args.gamma2
    report = {
        "proposed": proposed,
        "proposed_conditions": sliding_mode.check(proposed, args.joints, args.much),
        "much_factor": args.much,
    }
    if args.kd or args.gamma1 or args.gamma2 is not None:
        report["given"] = given
        report["given_conditions"] = sliding_mode.check(given, args.joints, args.much)
    if args.check:
        table = gains.load(args.check).get("sliding_mode")
        if table is None:
            raise ExoctlError(f"{args.check}: no [sliding_mode] table to check")
        report["check"] = {k: list(v) if isinstance(v, tuple) else v for k, v in table.items()}
        report["check_conditions"] = sliding_mode.check(report["check"], None, args.much)
    if args.out:
        g = gains.make(
            {"rule": "remark-4.2", "source": "exoctl design sliding-mode"}, sliding_mode=proposed
        )
        report["written"] = str(gains.write(g, args.out))
    if args.json:
        print_json(report)
        return 0
    p = proposed
    print(
        f"proposed (Remark 4.2, '>>' = x{args.much:g}): Kd = {p['Kd']}, alpha1 = {p['alpha1']}, "
        f"gamma1 = {p['gamma1']}, alpha2 = {p['alpha2']:g}, eta = {p['eta']:g}, "
        f"beta = {p['beta']:g}, gamma2 = {p['gamma2']:g}, rho = {p['rho_position']:g}"
    )
    for key in ("given_conditions", "check_conditions"):
        for c in report.get(key, []):
            state = {True: "holds", False: "FAILS", None: "not given"}[c["holds"]]
            print(f"  {key.split('_')[0]}: {c['condition']}: {state}")
    if "written" in report:
        print(f"wrote {report['written']}")
    return 0


def add(commands) -> None:
    design = commands.add_parser(
        "design", help="gain design (seed 000 Eq. 16, Theorem 1; seed 003)"
    )
    sub = design.add_subparsers(dest="design_command", required=True)

    adm = sub.add_parser(
        "admittance", help="PID admittance gains from the human impedance (Eq. 16)"
    )
    adm.add_argument("--km", type=float, required=True, help="human stiffness K_m, N/m")
    adm.add_argument("--tm", type=float, required=True, help="human time constant T_m, s")
    adm.add_argument("--xi", type=float, required=True, help="human damping ratio xi_m")
    adm.add_argument(
        "--rule", choices=["yu2011", "ziegler-nichols", "cohen-coon"], default="yu2011"
    )
    adm.add_argument("--tau-m", type=float, help="dead time tau_m, s (Ziegler-Nichols, Cohen-Coon)")
    adm.add_argument("--zn-a", type=float, default=1.2, help="the constant a of the ZN form")
    adm.add_argument("--axes", type=int, default=6, help="admittance axes written to --out")
    adm.add_argument("--out", "-o", help="write the gains TOML here")
    adm.add_argument("--figures", help="folder for step-response and Bode PNG figures")
    adm.add_argument("--json", action="store_true")
    adm.set_defaults(run=_design_admittance)

    ident = sub.add_parser("identify", help="human impedance K_m, T_m, xi_m from a log")
    ident.add_argument("log", help="CSV (time,target,position,force) or exoctl HDF5 log")
    ident.add_argument("--sensor", help="HDF5: sensor under /sensors (default: the first)")
    ident.add_argument("--axis", help="HDF5: x, y or z (default: the largest target motion)")
    ident.add_argument("--out", "-o", help="write Eq. 16 admittance gains for the estimate here")
    ident.add_argument("--json", action="store_true")
    ident.set_defaults(run=_design_identify)

    t1 = sub.add_parser("theorem1", help="certified task-space PID gains (seed 000, Eq. 21)")
    t1.add_argument("--robot", required=True, help="shipped model name or MJCF or URDF path")
    t1.add_argument("--frame", help="task frame (default: site end_effector)")
    t1.add_argument("--samples", type=int, default=100_000)
    t1.add_argument("--seed", type=int, default=0)
    t1.add_argument("--threads", type=int, default=2)
    t1.add_argument("--margin", type=float, default=0.05, help="joint-limit margin of the box, rad")
    t1.add_argument("--lower", help="box lower bounds, comma-separated rad (replaces the limits)")
    t1.add_argument("--upper", help="box upper bounds, comma-separated rad")
    t1.add_argument("--around", help="working pose, comma-separated rad: certify the box around it")
    t1.add_argument(
        "--radius", type=float, help="half width of that box, rad (cut to the joint limits)"
    )
    t1.add_argument(
        "--b",
        help="Eq. (4)'s b of the augmented row, comma-separated (default: the null "
        "vector of J_1 at the box centre); a scenario runs the b of the gains file",
    )
    t1.add_argument(
        "--singularity-fraction",
        type=float,
        default=0.25,
        help="exclude sigma_min(J) < fraction * its max over the box",
    )
    t1.add_argument("--safety-margin", type=float, default=0.1, help="relative margin on estimates")
    t1.add_argument("--kp", type=float, help="proposed Kp (default: kp-factor * 1.5 k_g)")
    t1.add_argument("--kp-factor", type=float, default=2.0)
    t1.add_argument(
        "--mass-scale",
        type=float,
        default=0.9,
        help="Remark 2: the gravity model's masses are this times the true ones",
    )
    t1.add_argument("--no-refine", action="store_true", help="skip the local optimisation")
    t1.add_argument(
        "--check",
        help="gains TOML whose [task_pid] is checked; with --around, the largest "
        "region where they satisfy Eq. (21) when they fail on the given one",
    )
    t1.add_argument("--out", "-o", help="write the proposed gains TOML here")
    t1.add_argument("--json", action="store_true")
    t1.set_defaults(run=_design_theorem1)

    st = sub.add_parser(
        "stability",
        help="coupled stability with the person: margins, critical K_m, stability map",
    )
    st.add_argument("scenario", help="shipped admittance scenario name or TOML file")
    st.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="override a value, as for exoctl run"
    )
    st.add_argument("--out", "-o", help="folder for stability.json and stability_map.png")
    st.add_argument("--json", action="store_true")
    st.set_defaults(run=_design_stability)

    sm = sub.add_parser("sliding-mode", help="sliding-mode gains by seed 003 Remark 4.2")
    sm.add_argument("--joints", type=int, default=4)
    sm.add_argument("--alpha1", default="25", help="alpha_1 per joint (comma-separated or one)")
    sm.add_argument("--kd", help="K_d to check (comma-separated or one)")
    sm.add_argument("--gamma1", help="gamma_1 to check")
    sm.add_argument("--alpha2", type=float, default=4.0)
    sm.add_argument("--gamma2", type=float)
    sm.add_argument("--eta", type=float, default=3.1)
    sm.add_argument("--beta", type=float, default=0.8)
    sm.add_argument("--rho", type=float, default=200.0, help="rho_1 = rho_2")
    sm.add_argument("--much", type=float, default=10.0, help="factor read for '>>'")
    sm.add_argument("--check", help="gains TOML whose [sliding_mode] is checked")
    sm.add_argument("--out", "-o", help="write the proposed gains TOML here")
    sm.add_argument("--json", action="store_true")
    sm.set_defaults(run=_design_sliding_mode)
