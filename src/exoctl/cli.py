"""The `exoctl` command line. Bad input gives one line on stderr and exit status 2."""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import sys

from exoctl.errors import ExoctlError
from exoctl.safety.faults import FAULT_KINDS


def _print_listing(descriptions: dict, width: int) -> int:
    """One line per name: the name padded to `width`, then its description."""
    for name, description in descriptions.items():
        print(f"{name:{width}s} {description}")
    return 0


def _models_list(args) -> int:
    from exoctl import models

    return _print_listing(models.shipped(), 10)


def _models_show(args) -> int:
    from exoctl import models

    robot = models.load(args.model)
    print(f"model {robot.name}: {robot.mjcf_path}")
    print(
        f"total moving mass {robot.total_mass:.3f} kg, {robot.nq} joints "
        f"({len(robot.actuated_joints)} actuated, {len(robot.passive_joints)} passive)"
    )
    print(f"  {'joint':20s} {'kind':8s} {'range (deg)':>20s} {'torque limit (N m)':>19s}")
    for j in robot.joints:
        lo, hi = (math.degrees(v) for v in j.range)
        limit = (
            "-"
            if not j.actuated
            else ("unlimited" if math.isinf(j.torque_limit) else f"{j.torque_limit:g}")
        )
        print(
            f"  {j.name:20s} {'actuated' if j.actuated else 'passive':8s} "
            f"{f'[{lo:.1f}, {hi:.1f}]':>20s} {limit:>19s}"
        )
    print("sensors:" if robot.sensors else "sensors: none")
    for s in robot.sensors:
        print(
            f"  {s.name:20s} {s.axes}-axis "
            f"{'force/torque' if s.axes == 6 else 'force'} on body {s.body}"
        )
    print("sites: " + ", ".join(robot.sites))
    return 0


def _models_check(args) -> int:
    from exoctl import models
    from exoctl.models.robot import largest_gap

    if args.configurations < 1:
        raise ExoctlError(f"--configurations must be >= 1, got {args.configurations}")
    for name in args.model:
        gap, what, _ = largest_gap(models.load(name), configurations=args.configurations, seed=1)
        print(
            f"{name}: largest difference {gap:.3g} ({what}) "
            f"over {args.configurations} configurations"
        )
    return 0


def _models_human_arm(args) -> int:
    from exoctl import models

    params = models.HumanArmParams(
        height_m=args.height,
        mass_kg=args.mass,
        sex=args.sex,
        joint_stiffness=args.stiffness,
        joint_damping=args.damping,
    )
    if args.out is None:
        sys.stdout.write(models.human_arm_mjcf(params))
    else:
        path = models.write_human_arm(params, args.out)
        print(f"wrote {path}")
    return 0


def _scenarios(args) -> int:
    from exoctl import scenarios

    return _print_listing(scenarios.list_scenarios(), 22)


def _scenarios_describe(args) -> int:
    from exoctl import scenarios

    rows = scenarios.describe(args.scenario)
    if args.json:
        _print_json(rows)
        return 0

    def text(value, width=32):
        value = "" if value is None else str(value)
        return value if len(value) <= width else value[: width - 3] + "..."  # the JSON has it whole

    def bounds(row):
        if row["type"] in ("str", "strs"):
            return "|".join(row["bounds"]) if row["bounds"] and row["bounds"][0] is not None else ""
        low, high = row["bounds"]
        if low is None and high is None:
            return ""
        return f"[{'' if low is None else f'{low:g}'}, {'' if high is None else f'{high:g}'}]"

    table = [("key", "value", "default", "unit", "bounds", "description")]
    for r in rows:
        origin = f" [C++ {r['cpp_default']}]" if r["cpp_default"] else ""
        default = "" if r["value"] == r["default"] else text(r["default"])
        table.append(
            (r["key"], text(r["value"]), default, r["unit"], bounds(r), r["description"] + origin)
        )
    widths = [max(len(row[i]) for row in table) for i in range(5)]
    for row in table:
        print(
            "  ".join(cell.ljust(width) for cell, width in zip(row[:5], widths, strict=True))
            + "  "
            + row[5]
        )
    return 0


def _run(args) -> int:
    from pathlib import Path

    from exoctl import scenarios

    if args.lockstep and args.device is None:
        raise ExoctlError("--lockstep needs --device: it paces a device run by the device's states")
    config = scenarios.load(args.scenario, args.set or [], args.fault or [])
    on_device = None
    if args.device is not None:
        from exoctl import device

        device.check_kind(config)
        on_device = device.OnDevice(
            args.device,
            priority=args.priority,
            cpu=args.cpu,
            link_tolerance_s=args.link_tolerance_ms * 1e-3,
            poll_idle=args.poll_idle,
            lockstep=args.lockstep,
        )
    out = Path(args.out) if args.out else Path("runs") / Path(args.scenario).stem
    if args.out is None:
        out.parent.mkdir(exist_ok=True)
    video = None
    if args.video:
        from exoctl.video import VideoOptions

        video = VideoOptions()
    metrics = scenarios.run(
        config, out, progress=not args.quiet and on_device is None, device=on_device, video=video
    )
    print(
        f"wrote {out}/ (config.toml, log.h5, metrics.json, "
        f"figures, {'video, ' if video else ''}report.html)"
    )
    for key in (
        "position_rmse_m",
        "force_rmse_n",
        "constraint_max_m",
        "user_force_max_n",
        "convergence_time_s",
        "realtime_factor",
    ):
        if key in metrics and not isinstance(metrics[key], dict):
            value = metrics[key]
            print(f"  {key:22s} {'never' if value is None else f'{value:.6g}'}")
    for f in metrics.get("faults", []):
        latency = f["detection_latency_s"]
        if f["source"] == "injected":
            print(
                f"  fault {f['kind']}@{f['time_s']:g} s ({f['run']}): "
                + (
                    f"detected in {latency * 1000:.3g} ms as {', '.join(f['detected_as'])}"
                    if f["detected"]
                    else "not detected"
                )
                + f", action {f['action']}"
            )
        else:
            cause = "on its own" if f["injection"] is None else f"injected fault {f['injection']}"
            print(
                f"  supervisor: {f['kind']} at {f['time_s']:g} "
                f"s ({f['run']}, {cause}), action {f['action']}"
            )
    print(f"report: {(out / 'report.html').resolve()}")
    if on_device is not None and on_device.stopped:
        print(
            "exoctl: interrupted: the device was sent its hold; "
            "the run folder has the log up to it",
            file=sys.stderr,
        )
        return 130
    return 0


def _report(args) -> int:
    from exoctl import scenarios

    path = scenarios.rebuild_report(args.folder)
    print(f"wrote {path}")
    return 0


def _render(args) -> int:
    from exoctl import scenarios
    from exoctl.video import VideoOptions

    path = scenarios.render_video(args.folder, VideoOptions(args.width, args.height, args.fps))
    print(f"wrote {path} and {path.parent / 'report.html'}")
    return 0


def _add_render(commands) -> None:
    from exoctl.video import VideoOptions

    defaults = VideoOptions()
    render = commands.add_parser(
        "render",
        help="RUN/video.webm: the run replayed from its log (MuJoCo, EGL), "
        "embedded in RUN/report.html",
    )
    render.add_argument("folder", metavar="RUN", help="run folder of a simulation (with log.h5)")
    render.add_argument(
        "--width", type=int, default=defaults.width, help="pixels (even; default %(default)s)"
    )
    render.add_argument(
        "--height", type=int, default=defaults.height, help="pixels (even; default %(default)s)"
    )
    render.add_argument(
        "--fps", type=int, default=defaults.fps, help="frames per second (default %(default)s)"
    )
    render.set_defaults(run=_render)


def _compare(args) -> int:
    import json
    from pathlib import Path

    from exoctl.scenarios.schema import ConfigError

    columns = []
    for folder in args.folders:
        path = Path(folder) / "metrics.json"
        if not path.is_file():
            raise ConfigError(f"{folder}: not a run folder (no metrics.json)")
        columns.append(json.loads(path.read_text()))
    keys = sorted({k for m in columns for k, v in m.items() if not isinstance(v, (dict, list))})
    width = max(len(k) for k in keys) if keys else 10
    print(f"{'metric':{width}s} " + " ".join(f"{Path(f).name[:18]:>18s}" for f in args.folders))
    for key in keys:
        cells = []
        for m in columns:
            value = m.get(key)
            cells.append(
                f"{value:18.6g}"
                if isinstance(value, (int, float)) and not isinstance(value, bool)
                else f"{str(value):>18s}"
            )
        print(f"{key:{width}s} " + " ".join(cells))
    return 0


def _bench(args) -> int:
    from exoctl import bench

    if args.what == "sim":
        return _bench_sim(bench, args.json)
    if args.steps < 1000:
        raise ExoctlError(f"--steps must be at least 1000, got {args.steps}")
    try:
        return bench.main(args.steps, args.json, args.cpu)
    except ValueError as e:
        raise ExoctlError(str(e)) from None


def _bench_sim(bench, as_json: bool) -> int:
    import json

    report = bench.run_sim()
    if as_json:
        print(json.dumps(report, indent=2))
        return 0
    print(
        f"{report['scene']}: timestep {report['timestep_s']} s, {report['substeps']} "
        f"sub-steps per {report['control_period_s']} s control period, nv = {report['nv']}"
    )
    for r in report["runs"]:
        print(
            f"  raw mj_step {r['raw_steps_per_s']:10.0f} steps/s   closed loop "
            f"{r['loop_steps_per_s']:10.0f} steps/s   ratio {r['ratio']:.3f}"
        )
    print(
        f"median ratio {report['median_ratio']:.3f}; the closed loop runs "
        f"{report['realtime_factor']:.1f}x faster than real time"
    )
    return 0


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def _floats(text: str, name: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ExoctlError(f"{name} must be comma-separated numbers, got '{text}'") from None
    if not values:
        raise ExoctlError(f"{name} must list at least one number")
    return values


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, default=float))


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
        _print_json(report)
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
        _print_json(report)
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
    lower = _floats(args.lower, "--lower") if args.lower else None
    upper = _floats(args.upper, "--upper") if args.upper else None
    around = _floats(args.around, "--around") if args.around else None
    if (around is None) != (args.radius is None):
        raise ExoctlError("--around and --radius go together (a joint box around a working pose)")
    if around is not None and (lower is not None or upper is not None):
        raise ExoctlError("--around/--radius or --lower/--upper, not both")
    center = around
    if lower is not None and upper is not None and len(lower) == len(upper):
        center = [0.5 * (a + b) for a, b in zip(lower, upper, strict=True)]
    b = _floats(args.b, "--b") if args.b else None
    task = theorem1.make_task(robot, frame=args.frame, b=b, center=center)
    if around is not None:
        workspace = theorem1.box_around(
            robot, task, around, args.radius, singularity_fraction=args.singularity_fraction
        )
    else:
        workspace = theorem1.make_workspace(
            robot,
            task,
            margin=args.margin,
            lower=lower,
            upper=upper,
            singularity_fraction=args.singularity_fraction,
        )
    if args.threads < 1:
        raise ExoctlError(f"--threads must be >= 1, got {args.threads}")
    check = None
    if args.check:
        table = gains.load(args.check).get("task_pid")
        if table is None:
            raise ExoctlError(f"{args.check}: no [task_pid] table to check")
        check = table
    estimate = theorem1.estimate(
        task,
        workspace,
        samples=args.samples,
        seed=args.seed,
        threads=args.threads,
        refine=not args.no_refine,
        safety_margin=args.safety_margin,
    )
    report = theorem1.report(
        estimate, kp=args.kp, kp_factor=args.kp_factor, mass_scale=args.mass_scale, check=check
    )
    if check is not None:
        report["check"]["margin"] = theorem1.margin(report["check"]["conditions"])
        if around is not None and not report["check"]["all_hold"]:
            report["check"]["largest_region"] = theorem1.largest_region(
                robot,
                task,
                around,
                check,
                args.radius,
                seed=args.seed,
                safety_margin=args.safety_margin,
            )
    if args.out:
        table = {"Kp": report["Kp"], "Ki": report["Ki"], "Kd": report["Kd"]}
        if task.b is not None:
            table["b"] = task.b.tolist()
        g = gains.make(
            {
                "robot": robot.name,
                "rule": "theorem1",
                "task": task.kind,
                "frame": task.frame,
                "joints": list(task.joint_names),
                "source": "exoctl " + shlex.join(sys.argv[1:]),
            },
            task_pid=table,
            certificate=theorem1.certificate_table(estimate),
        )
        report["written"] = str(gains.write(g, args.out))
    if args.json:
        _print_json(report)
        return 0
    ws = report["workspace"]["singularity_exclusion"]
    print(
        f"{robot.name}: {task.kind} task at {task.frame}, {task.n} coordinates"
        f"{' (augmented, Eqs. 3-4)' if task.augmented else ''}; {report['samples']} samples in "
        f"{report['sampling_seconds']:.2f} s ({report['threads']} threads)"
    )
    region = (
        f"+- {args.radius:g} rad around {_fmt(around)} (cut to the joint limits)"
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
                    f"rad (lower {_fmt(region['lower'])}, upper {_fmt(region['upper'])})"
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
        _print_json(result)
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
    for path in written:
        print(f"wrote {path}")
    return 0


def _design_sliding_mode(args) -> int:
    from exoctl.design import gains, sliding_mode

    if args.joints < 1:
        raise ExoctlError(f"--joints must be >= 1, got {args.joints}")
    alpha1 = _floats(args.alpha1, "--alpha1")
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
        given["Kd"] = _floats(args.kd, "--kd")
    if args.gamma1:
        given["gamma1"] = _floats(args.gamma1, "--gamma1")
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
        _print_json(report)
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


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2."""

    def error(self, message):
        self.exit(2, f"exoctl: error: {message}\n")


def _add_design(commands) -> None:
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


def _safety_sweep(args) -> int:
    from exoctl import safety_sweep as sweep

    if args.figure and (
        args.spasm_grid == "none"
        or not os.access(os.path.dirname(os.path.abspath(args.figure)), os.W_OK)
    ):
        raise ExoctlError(f"--figure {args.figure}: needs --spasm-grid and a writable folder")
    report = sweep.run(time=args.time, duration=args.duration)
    if args.spasm_grid != "none":
        report["spasm_grid"] = sweep.spasm_grid(
            sweep.FULL_GRID if args.spasm_grid == "full" else sweep.SHORT_GRID, time=args.time
        )
        if args.figure:
            sweep.grid_figure(report["spasm_grid"], args.figure)
    if args.json:
        _print_json(report)
    else:
        sweep.print_table(report)
        if "spasm_grid" in report:
            sweep.print_grid(report["spasm_grid"])
    # The grid maps where the rule can be met; the exit status holds the sweep's own rows.
    return 0 if report["all_targets_met"] else 1


def _safety_fuzz(args) -> int:
    from exoctl import safety_sweep as sweep

    if args.inputs < 1:
        raise ExoctlError(f"--inputs must be >= 1, got {args.inputs}")
    report = sweep.fuzz(args.inputs, args.seed)
    _print_json(report)
    return 0 if not any(report["violations"].values()) else 1


def _add_safety(commands) -> None:
    safety = commands.add_parser(
        "safety", help="fault-injection sweep and fuzzing of the safety supervisor"
    )
    sub = safety.add_subparsers(dest="safety_command", required=True)
    sweep = sub.add_parser(
        "sweep", help="inject every fault class into a short EXO-UL7 run; check the targets"
    )
    sweep.add_argument("--time", type=float, default=0.3, help="injection time, s")
    sweep.add_argument(
        "--duration",
        type=float,
        default=0.5,
        help="run length, s (the spasm's run: to 0.6 s after it)",
    )
    sweep.add_argument(
        "--spasm-grid",
        choices=["none", "short", "full"],
        default="none",
        help="also the spasm grid: magnitude x duration x rom margin (full: 48 runs)",
    )
    sweep.add_argument("--figure", help="with --spasm-grid: write its heat map (PNG) here")
    sweep.add_argument("--json", action="store_true")
    sweep.set_defaults(run=_safety_sweep)
    fuzz = sub.add_parser(
        "fuzz", help="random, NaN, Inf, 1e15, denormal, out-of-order inputs (C++)"
    )
    fuzz.add_argument("--inputs", type=int, default=1_000_000)
    fuzz.add_argument("--seed", type=int, default=0)
    fuzz.set_defaults(run=_safety_fuzz)


def _studies(args) -> int:
    from exoctl import studies

    return _print_listing(studies.list_studies(), 32)


def _study(args) -> int:
    from pathlib import Path

    from exoctl import studies

    if args.cases is not None and args.cases < 1:
        raise ExoctlError(f"--cases must be >= 1, got {args.cases}")
    study = studies.load(args.study, args.cases)
    try:
        summary = studies.run(
            study, Path(args.out), workers=args.workers, ray=args.ray, progress=not args.quiet
        )
    except KeyboardInterrupt:
        print(
            "exoctl: interrupted; the finished cases are kept in "
            f"{args.out}/cases, run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    except studies.WorkerLost as e:
        print(
            f"exoctl: {e}; the finished cases are kept, run the same command again to resume",
            file=sys.stderr,
        )
        return 1
    counts = summary["counts"]
    print(
        f"{summary['cases']} cases: {summary['ran']} run now ({counts.get('failed', 0)} failed, "
        f"{counts.get('diverged', 0)} diverged), {summary['skipped']} already done"
    )
    if summary["ran"]:
        print(
            f"  {summary['elapsed_s']:.1f} s for {summary['ran']} cases: "
            f"{3600 * summary['ran'] / summary['elapsed_s']:.0f} cases/hour; mean case "
            f"{summary['case_wall_s'] / summary['ran']:.3f} s, "
            f"{100 * summary['overhead_fraction']:.1f} % of it outside the simulation loop"
        )
    print(f"wrote {summary['parquet']}")
    print(f"report: {summary['report'].resolve()}")
    return 0


def _add_studies(commands) -> None:
    listing = commands.add_parser("studies", help="list the shipped population studies")
    listing.set_defaults(run=_studies)
    study = commands.add_parser(
        "study", help="run a population study: many users, controllers and faults"
    )
    study.add_argument("study", help="shipped study name or study TOML file")
    study.add_argument("--out", required=True, help="study folder (rerunning into it resumes)")
    study.add_argument(
        "--cases", type=int, help="number of cases (overrides the file's design.cases)"
    )
    study.add_argument(
        "--workers",
        type=int,
        help="local worker processes (default: the machine's cores); "
        "with --ray, the number of actors (default: the cluster's CPUs)",
    )
    study.add_argument(
        "--ray",
        metavar="ADDRESS|auto|local",
        help="run on a Ray cluster: its address, 'auto', or 'local' (started and stopped here)",
    )
    study.add_argument("--quiet", action="store_true", help="no progress bar")
    study.set_defaults(run=_study)


def _export(args) -> int:
    from exoctl import export

    if not args.mcap:
        raise ExoctlError("choose a format: --mcap")
    print(f"wrote {export.write_mcap(args.folder)}")
    return 0


def _controller_export(args) -> int:
    from exoctl import device, scenarios
    from exoctl.scenarios.kinds import RUNNERS

    config = scenarios.load(args.scenario, args.set or [])
    RUNNERS[config["scenario"]["kind"]](
        config, lambda fraction: None, execute=device.ExportController(args.output)
    )
    print(f"wrote {args.output}")
    return 0


def _add_controller(commands) -> None:
    controller = commands.add_parser(
        "controller", help="a scenario's controller for a C++ program (examples/device_runner)"
    )
    sub = controller.add_subparsers(dest="controller_command", required=True)
    export = sub.add_parser(
        "export",
        help="write seed 003's controller as the scenario resolves it (TOML: its SlidingModeSetup "
        "by field, and what the device handshake describes)",
    )
    export.add_argument("scenario", help="shipped scenario name or TOML file")
    export.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="override a value, as for exoctl run"
    )
    export.add_argument("-o", "--output", required=True, metavar="FILE", help="the TOML to write")
    export.set_defaults(run=_controller_export)


def _device_sim(args) -> int:
    import json

    from exoctl import device, scenarios
    from exoctl.scenarios.kinds import RUNNERS

    config = scenarios.load(args.scenario, args.set or [], args.fault or [])
    device.check_kind(config)
    link = {
        "loss": args.link_loss,
        "duplicate": args.link_duplicate,
        "reorder": args.link_reorder,
        "corrupt": args.link_corrupt,
        "delay": args.link_delay_us * 1e-6,
    }
    for name in ("loss", "duplicate", "reorder", "corrupt"):
        if not 0 <= link[name] <= 1:
            raise ExoctlError(f"--link-{name} must be a probability in [0, 1], got {link[name]}")
    if args.lockstep and link["delay"] != 0:
        raise ExoctlError("--link-delay-us has no meaning with --lockstep (no wall clock)")
    if args.link_drop_at is not None:
        try:
            at, duration = (float(x) for x in args.link_drop_at.split(":"))
        except ValueError:
            raise ExoctlError(
                f"--link-drop-at '{args.link_drop_at}': expected TIME:DURATION in s, e.g. 1.0:0.05"
            ) from None
        if at < 0 or duration <= 0:
            raise ExoctlError(
                f"--link-drop-at '{args.link_drop_at}': TIME must be >= 0 and DURATION > 0"
            )
        link.update(drop_at=at, drop_duration=duration)
    poller, warning = device.idle_poller(args.cpu) if args.poll_idle else (None, "")
    try:
        warning = "; ".join(
            w for w in (device.enter_realtime(args.priority, args.cpu), warning) if w
        )
        if warning:
            print(f"exoctl: warning: device sim: {warning}; it runs without", file=sys.stderr)
        serve = device.ServeAsDevice(
            args.listen,
            link,
            watchdog_s=args.watchdog_ms * 1e-3,
            lockstep=args.lockstep,
            announce=lambda line: print(line, flush=True),
        )
        RUNNERS[config["scenario"]["kind"]](config, lambda fraction: None, execute=serve)
    finally:
        if poller is not None:
            poller.stop()
    for label, session in serve.sessions.items():
        print(json.dumps({"session": label, **session}), flush=True)
    return 130 if serve.stopped else 0


POLL_IDLE_HELP = (
    "keep the {what}'s CPU (--cpu) out of idle: a SCHED_IDLE thread "
    "spins on it between cycles, the user-space form of idle=poll for "
    "that CPU (it costs the CPU's power; see docs/device-protocol.md)"
)


LOCKSTEP_HELP = (
    "no wall clock: the {what} steps once per exchange of a state and its command, as fast as "
    "the two processes go (the device sim and the runner both need it)"
)


def _add_device(commands) -> None:
    dev = commands.add_parser("device", help="serve a scenario's plant as a device (UDP protocol)")
    sub = dev.add_subparsers(dest="device_command", required=True)
    serve = sub.add_parser(
        "sim",
        help="the scenario's plant, paced to the wall clock (or in lockstep), as a device for "
        "exoctl run --device",
    )
    serve.add_argument("scenario", help="shipped scenario name or TOML file")
    serve.add_argument(
        "--listen",
        required=True,
        metavar="IP:PORT",
        help="address to serve on; port 0 picks a free one (printed on the first line)",
    )
    serve.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="override a value, as for exoctl run"
    )
    serve.add_argument(
        "--fault",
        action="append",
        metavar="KIND@TIME[:PARAM[:DURATION]]",
        help="inject a fault into the plant, as for exoctl run",
    )
    from exoctl import _core

    serve.add_argument(
        "--watchdog-ms",
        type=float,
        default=_core.device.EndpointParams().watchdog * 1e3,
        help="ms without a valid command before the device's damped hold (default %(default)s)",
    )
    for name, what in (
        ("loss", "lost"),
        ("duplicate", "sent twice"),
        ("reorder", "sent after the next one"),
        ("corrupt", "sent with one bit flipped"),
    ):
        serve.add_argument(
            f"--link-{name}",
            type=float,
            default=0.0,
            metavar="P",
            help=f"probability of a state packet {what}",
        )
    serve.add_argument(
        "--link-delay-us", type=float, default=0.0, metavar="D", help="us before each state is sent"
    )
    defaults = _core.device.RunnerParams().realtime
    serve.add_argument(
        "--priority",
        type=int,
        default=defaults.priority,
        help="SCHED_FIFO priority of the device sim, 0: an ordinary process (default %(default)s)",
    )
    serve.add_argument(
        "--cpu",
        type=int,
        default=defaults.cpu,
        help="CPU the device sim is pinned to, -1: not pinned (default %(default)s)",
    )
    serve.add_argument(
        "--poll-idle",
        action="store_true",
        default=defaults.poll_idle,
        help=POLL_IDLE_HELP.format(what="device sim"),
    )
    serve.add_argument(
        "--link-drop-at",
        metavar="TIME:DURATION",
        help="silence in both directions for DURATION s from device time TIME s",
    )
    serve.add_argument("--lockstep", action="store_true", help=LOCKSTEP_HELP.format(what="plant"))
    serve.set_defaults(run=_device_sim)


def _hardware_describe(args) -> int:
    from exoctl import hardware

    rows = hardware.describe(hardware.load(args.file))
    if args.json:
        _print_json(rows)
        return 0

    def text(v, hexed):
        if v is None:
            return ""
        if hexed:  # CiA identities and device types, as the manuals print them
            return f"0x{v:08X}"
        return str(v) if isinstance(v, int) else f"{v:g}"

    def bounds(r, hexed):
        if not r["bounds"] or r["bounds"] == [None, None]:
            return ""
        if isinstance(r["bounds"][0], str):
            return "|".join(r["bounds"])
        return f"[{text(r['bounds'][0], hexed)}, {text(r['bounds'][1], hexed)}]"

    table = [("key", "value", "unit", "bounds", "description")]
    for r in rows:
        hexed = r["key"].rsplit(".", 1)[-1] in ("device_type", "vendor_id", "product_code")
        shown = text(r["value"], hexed) if not isinstance(r["value"], str | bool) else r["value"]
        table.append((r["key"], str(shown), r["unit"], bounds(r, hexed), r["description"]))
    widths = [max(len(row[i]) for row in table) for i in range(4)]
    for row in table:
        print("  ".join(c.ljust(w) for c, w in zip(row[:4], widths, strict=True)) + "  " + row[4])
    return 0


def _add_hardware(commands) -> None:
    hw = commands.add_parser("hardware", help="hardware files: CiA 402 drives on a CAN bus")
    sub = hw.add_subparsers(dest="hardware_command", required=True)
    describe = sub.add_parser(
        "describe", help="every key of a hardware file with its value, unit and bounds"
    )
    describe.add_argument("file", help="hardware TOML file, or a shipped one (lexos, exoul7)")
    describe.add_argument("--json", action="store_true", help="the rows as JSON")
    describe.set_defaults(run=_hardware_describe)


def _add_export(commands) -> None:
    exp = commands.add_parser("export", help="a run folder's log in formats other tools open")
    exp.add_argument("folder", metavar="RUN", help="run folder (with log.h5)")
    exp.add_argument(
        "--mcap",
        action="store_true",
        help="RUN/log.mcap with ROS 2 schemas (JointState, WrenchStamped, ...), sim time",
    )
    exp.set_defaults(run=_export)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="exoctl",
        description="Control and simulation of upper-limb rehabilitation exoskeletons.",
    )
    commands = parser.add_subparsers(dest="command", required=True)

    models_parser = commands.add_parser("models", help="list, inspect and generate models")
    models_parser.set_defaults(run=_models_list)
    models_commands = models_parser.add_subparsers(dest="models_command")
    show = models_commands.add_parser("show", help="joints, limits, sensors and mass of a model")
    show.add_argument("model", help="shipped model name or MJCF or URDF path")
    show.set_defaults(run=_models_show)
    check = models_commands.add_parser(
        "check", help="largest difference between the controllers' pinocchio model and MuJoCo"
    )
    check.add_argument("model", nargs="+", help="shipped model names or MJCF or URDF paths")
    check.add_argument(
        "--configurations", type=int, default=1000, help="random configurations per model"
    )
    check.set_defaults(run=_models_check)
    arm = models_commands.add_parser("human-arm", help="generate a human-arm MJCF (de Leva 1996)")
    arm.add_argument("--height", type=float, required=True, help="body height, m")
    arm.add_argument("--mass", type=float, required=True, help="body mass, kg")
    arm.add_argument("--sex", choices=["male", "female"], default="male")
    arm.add_argument(
        "--stiffness", type=float, default=0.0, help="passive joint stiffness, N m/rad"
    )
    arm.add_argument("--damping", type=float, default=0.0, help="passive joint damping, N m s/rad")
    arm.add_argument("--out", "-o", help="output file (default: standard output)")
    arm.set_defaults(run=_models_human_arm)

    listing = commands.add_parser("scenarios", help="list the shipped scenarios, or describe one")
    listing.set_defaults(run=_scenarios)
    describe = listing.add_subparsers(dest="scenarios_command").add_parser(
        "describe", help="every parameter of a scenario: value, default, unit, bounds, description"
    )
    describe.add_argument("scenario", help="shipped scenario name or TOML file")
    describe.add_argument("--json", action="store_true", help="print the table as JSON")
    describe.set_defaults(run=_scenarios_describe)
    run = commands.add_parser("run", help="simulate a scenario and write its run folder")
    run.add_argument("scenario", help="shipped scenario name or TOML file")
    run.add_argument("--out", help="run folder (default: runs/SCENARIO)")
    run.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a value, e.g. task.repetitions=2",
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument(
        "--video",
        action="store_true",
        help="also render video.webm (as exoctl render RUN with its defaults), embedded in the "
        "report",
    )
    run.add_argument(
        "--fault",
        action="append",
        metavar="KIND@TIME[:PARAM[:DURATION]]",
        help="inject a fault (repeatable), e.g. sensor-nan@0.5, spasm@1.0:12:0.2; "
        "kinds: " + ", ".join(FAULT_KINDS),
    )
    run.add_argument(
        "--device",
        metavar="udp://IP:PORT",
        help="run the controller in the real-time runner against this device (e.g. exoctl device "
        "sim)",
    )
    from exoctl import _core

    defaults = _core.device.RunnerParams()
    run.add_argument(
        "--priority",
        type=int,
        default=defaults.realtime.priority,
        help="SCHED_FIFO priority of the device loop, 0: an ordinary thread (default %(default)s)",
    )
    run.add_argument(
        "--cpu",
        type=int,
        default=defaults.realtime.cpu,
        help="CPU the device loop is pinned to, -1: not pinned (default %(default)s)",
    )
    run.add_argument(
        "--poll-idle",
        action="store_true",
        default=defaults.realtime.poll_idle,
        help=POLL_IDLE_HELP.format(what="device loop"),
    )
    run.add_argument(
        "--link-tolerance-ms",
        type=float,
        default=defaults.link_tolerance * 1e3,
        help="ms of silent cycles in a row before the link is lost (default %(default)g)",
    )
    run.add_argument("--lockstep", action="store_true", help=LOCKSTEP_HELP.format(what="loop"))
    run.set_defaults(run=_run)
    rep = commands.add_parser(
        "report", help="rebuild a run folder's figures and report.html from its log"
    )
    rep.add_argument("folder")
    rep.set_defaults(run=_report)
    compare = commands.add_parser("compare", help="metrics of several run folders side by side")
    compare.add_argument("folders", nargs="+")
    compare.set_defaults(run=_compare)

    bench = commands.add_parser(
        "bench",
        help="per-step time of the control core (C++, Python, numpy), or the simulation's "
        "throughput",
    )
    bench.add_argument("what", nargs="?", choices=["core", "sim"], default="core")
    bench.add_argument("--steps", type=int, default=100_000, help="steps per measurement")
    bench.add_argument("--json", action="store_true", help="print the report as JSON")
    bench.add_argument("--cpu", type=int, help="CPU to pin to (default: the quietest one)")
    bench.set_defaults(run=_bench)
    _add_design(commands)
    _add_safety(commands)
    _add_studies(commands)
    _add_export(commands)
    _add_render(commands)
    _add_device(commands)
    _add_controller(commands)
    _add_hardware(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.run(args)
    except (ExoctlError, OSError) as e:
        print(f"exoctl: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("exoctl: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
