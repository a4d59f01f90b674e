"""`exoctl device check`: the bring-up report a lab runs before a patient (docs/bring-up.md).

Three parts, each a list of lines with a verdict against one threshold below:
- the PC: the kernel's preemption model, idle states, frequency governor, isolated CPUs,
  real-time throttling, the memlock limit, SCHED_FIFO, and cyclictest at the control period
  with the loop's CPU idling and polled (--poll-idle). System facts are read under a root
  directory (default "/"), so a test can point it at a fake tree.
- the bus: each CiA 402 node's presence, device type (0x1000), identity (0x1018), motor rated
  torque (0x6076), supported modes (0x6502) and the PDO mapping the master writes and reads
  back (the C++ master, exoctl._core.device.canopen); or, for a device of the exoctl protocol,
  its handshake; and each force sensor's stream rate and status.
- a communication test at the control period with the drives disabled (CiA 402: controlword 0,
  disable voltage; the exoctl protocol: the robot's gravity at its start pose, which holds it
  there), like libfranka's communication_test.

A line is a dict: part, name, value (text), ok, threshold (text), fix (what to change, when it
fails), data (the numbers, for --json).
"""

from __future__ import annotations

import gzip
import os
import re
import shutil
import subprocess
import threading
from pathlib import Path

import numpy as np

from exoctl import _core, device, hardware
from exoctl.errors import ConfigError
from exoctl.sim.log import Log

# The thresholds, each named once (docs/bring-up.md says what each protects).
LATE_WAKEUP_MAX = 0.001  # cyclictest: fraction of wake-ups later than one period
MISSED_SYNC_MAX = 0.001  # communication test: fraction of cycles that woke a period late
SUCCESS_RATE_MIN = 0.999  # communication test: cycles with every record in time and sent
LOST_RECORDS_MAX = 0.001  # communication test: fraction of records that never came in time
LATE_RECORDS_MAX = 0.001  # communication test: fraction of records that came after their cycle
ROUND_TRIP_P99_MAX = 0.5  # communication test: round trip p99, fraction of the period
SENSOR_RATE_MIN = 0.999  # a sensor's new readings per control period
# A Net F/T box's counts per unit (the hardware file's) against the ATI Mini40 SI-40-2 the
# EXO-UL7 carries (REFERENCE.md): int32 counts must span its full scale, one count resolve its
# resolution.
NETFT_FORCE_RANGE_MIN_N = 120.0  # Fz full scale
NETFT_TORQUE_RANGE_MIN_NM = 2.0
NETFT_FORCE_COUNT_MAX_N = 0.01  # Fx, Fy resolution
NETFT_TORQUE_COUNT_MAX_NM = 0.00025
NETFT_START_TIMEOUT_S = 1.0  # a box's first record after the start request [E]
CSTATE_EXIT_MAX = 0.05  # deepest enabled C-state's exit latency, fraction of the period [E]
RT_RUNTIME_MIN = 0.95  # sched_rt_runtime_us / sched_rt_period_us (-1: no throttling)
MEMLOCK_MIN_BYTES = 1 << 30  # RLIMIT_MEMLOCK the runner's mlockall needs [E]
CAP_IPC_LOCK = 14  # capability bit: mlock beyond the limit

# cyclictest at the runner's own priority.
CYCLICTEST_PRIORITY = _core.device.RunnerParams().realtime.priority


def line(part, name, value, ok, threshold, fix="", **data) -> dict:
    return {
        "part": part,
        "name": name,
        "value": value,
        "ok": bool(ok),
        "threshold": threshold,
        "fix": "" if ok else fix,
        "data": data,
    }


def _read(root: Path, path: str) -> str | None:
    try:
        return (root / path).read_text().strip()
    except OSError:
        return None


def _pct(x: float) -> str:
    return f"{100 * x:.3g} %"


# ------------------------------------------------------------------------------------ the PC


def kernel_config(root: Path) -> dict:
    """CONFIG_* = value of /proc/config.gz, {} when the kernel does not expose it."""
    try:
        text = gzip.decompress((root / "proc/config.gz").read_bytes()).decode()
    except OSError:
        return {}
    return dict(re.findall(r"^(CONFIG_\w+)=(.*)$", text, re.M))


def _cpus(root: Path) -> list[Path]:
    base = root / "sys/devices/system/cpu"
    found = [p for p in base.glob("cpu*") if re.fullmatch(r"cpu\d+", p.name)]
    return sorted(found, key=lambda p: int(p.name[3:]))


def preemption(root: Path) -> dict:
    version = _read(root, "proc/sys/kernel/version") or ""  # what `uname -v` prints
    config = kernel_config(root)
    dynamic = _read(root, "sys/kernel/debug/sched/preempt")  # e.g. "none voluntary (full)"
    rt = (
        _read(root, "sys/kernel/realtime") == "1"
        or "PREEMPT_RT" in version
        or config.get("CONFIG_PREEMPT_RT") == "y"
    )
    model = next(
        (
            m
            for m in ("PREEMPT_RT", "PREEMPT_DYNAMIC", "PREEMPT", "VOLUNTARY")
            if re.search(rf"\b{m}\b", version)
        ),
        "none",
    )
    if rt:
        model = "PREEMPT_RT"
    text = f"{model} (uname -v: {version})"
    if dynamic:
        text += f", sched/preempt: {dynamic}"
    return line(
        "pc",
        "preemption",
        text,
        rt,
        "PREEMPT_RT",
        "boot a PREEMPT_RT kernel (Debian: linux-image-rt-amd64); without it a wake-up can wait "
        "for a non-preemptible kernel section",
        realtime=rt,
        version=version,
    )


def cpuidle(root: Path, period_s: float) -> dict:
    driver = _read(root, "sys/devices/system/cpu/cpuidle/current_driver")
    cmdline = _read(root, "proc/cmdline") or ""
    limit_us = CSTATE_EXIT_MAX * period_s * 1e6
    threshold = f"idle exit at most {CSTATE_EXIT_MAX:g} of the period ({limit_us:g} us)"
    if driver in (None, "none"):
        polled = re.search(r"(^|\s)idle=poll(\s|$)", cmdline) is not None
        return line(
            "pc",
            "cpuidle",
            "no cpuidle driver" + (", idle=poll" if polled else ": an idle CPU halts"),
            polled,
            threshold,
            "an idle CPU executes hlt (in a VM the host takes the CPU back): run the loops with "
            "--poll-idle (see the cyclictest lines), or boot with idle=poll",
            driver=driver,
            states=[],
        )
    states: list[dict] = []
    deepest: dict | None = None
    for cpu in _cpus(root):
        for state in sorted((cpu / "cpuidle").glob("state*")):
            latency = int(_read(root, str(state.relative_to(root) / "latency")) or 0)
            disabled = _read(root, str(state.relative_to(root) / "disable")) == "1"
            name = _read(root, str(state.relative_to(root) / "name")) or state.name
            states.append(
                {"cpu": cpu.name, "state": state.name, "name": name, "latency_us": latency}
                | {"disabled": disabled}
            )
            if not disabled and (deepest is None or latency > deepest["latency_us"]):
                deepest = states[-1]
    worst = deepest["latency_us"] if deepest else 0
    names = sorted({f"{s['name']} {s['latency_us']} us" for s in states if not s["disabled"]})
    return line(
        "pc",
        "cpuidle",
        f"driver {driver}, enabled C-states: {', '.join(names) or 'none'}",
        worst <= limit_us,
        threshold,
        f"disable the deeper states: echo 1 > /sys/devices/system/cpu/{deepest['cpu']}/cpuidle/"
        f"{deepest['state']}/disable on the loop's CPU (or boot with processor.max_cstate=1 "
        "intel_idle.max_cstate=1)"
        if deepest
        else "",
        driver=driver,
        states=states,
        deepest_enabled_latency_us=worst,
    )


def governor(root: Path) -> dict:
    governors = {}
    for cpu in _cpus(root):
        g = _read(root, str(cpu.relative_to(root) / "cpufreq/scaling_governor"))
        if g is not None:
            governors[cpu.name] = g
    ok = all(g == "performance" for g in governors.values())
    text = (
        ", ".join(f"{c} {g}" for c, g in governors.items())
        if governors
        else "no cpufreq policy (the firmware or the host sets the frequency)"
    )
    return line(
        "pc",
        "governor",
        text,
        ok,
        "performance on every CPU",
        "cpupower frequency-set -g performance (or echo performance > "
        "/sys/devices/system/cpu/cpu*/cpufreq/scaling_governor): a CPU that ramps its clock up "
        "after each sleep runs the cycle slowly",
        governors=governors,
    )


def _cmdline_value(cmdline: str, key: str) -> str | None:
    m = re.search(rf"(?:^|\s){key}=(\S+)", cmdline)
    return m.group(1) if m else None


def isolation(root: Path, cpu: int) -> list[dict]:
    cmdline = _read(root, "proc/cmdline") or ""
    out = []
    for name, sys_file in (("isolcpus", "isolated"), ("nohz_full", "nohz_full")):
        cpus = _read(root, f"sys/devices/system/cpu/{sys_file}")
        ok = bool(cpus)
        value = f"{cpus}" if cpus else "none"
        if cpus and cpu >= 0:
            ok = cpu in _cpu_list(cpus)
            value += f" (the loop's CPU {cpu} {'is' if ok else 'is not'} among them)"
        out.append(
            line(
                "pc",
                name,
                value,
                ok,
                "the loop's CPU listed" if cpu >= 0 else "at least one CPU",
                f"boot with {name}=N (a CPU kept for the loop"
                + ("; the kernel needs CONFIG_NO_HZ_FULL" if name == "nohz_full" else "")
                + ") and run the loop with --cpu N",
                cpus=cpus,
                cmdline=_cmdline_value(cmdline, name),
            )
        )
    return out


def _cpu_list(text: str) -> set[int]:
    cpus = set()
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            cpus |= set(range(int(a), int(b) + 1))
        elif part.strip().isdigit():
            cpus.add(int(part))
    return cpus


def rt_throttling(root: Path) -> dict:
    runtime_text = _read(root, "proc/sys/kernel/sched_rt_runtime_us")
    period_text = _read(root, "proc/sys/kernel/sched_rt_period_us")
    if runtime_text is None or period_text is None:
        return line("pc", "sched_rt_runtime", "not readable", False, "", "mount /proc")
    runtime, period = int(runtime_text), int(period_text)
    ok = runtime < 0 or runtime >= RT_RUNTIME_MIN * period
    return line(
        "pc",
        "sched_rt_runtime",
        f"{runtime} of {period} us" + (" (no throttling)" if runtime < 0 else ""),
        ok,
        f"at least {RT_RUNTIME_MIN:g} of the period, or -1",
        f"echo {int(RT_RUNTIME_MIN * period)} > /proc/sys/kernel/sched_rt_runtime_us: real-time "
        "threads are stopped for the rest of every period",
        runtime_us=runtime,
        period_us=period,
    )


def memlock(root: Path) -> dict:
    limits = _read(root, "proc/self/limits") or ""
    m = re.search(r"^Max locked memory\s+(\S+)\s+(\S+)", limits, re.M)
    soft = None if m is None else (-1 if m.group(1) == "unlimited" else int(m.group(1)))
    status = _read(root, "proc/self/status") or ""
    cap = re.search(r"^CapEff:\s*([0-9a-f]+)", status, re.M)
    ipc_lock = cap is not None and bool(int(cap.group(1), 16) >> CAP_IPC_LOCK & 1)
    ok = ipc_lock or soft == -1 or (soft is not None and soft >= MEMLOCK_MIN_BYTES)
    text = "unknown" if soft is None else ("unlimited" if soft < 0 else f"{soft} bytes")
    return line(
        "pc",
        "memlock",
        text + (", CAP_IPC_LOCK (the limit does not apply)" if ipc_lock else ""),
        ok,
        f"at least {MEMLOCK_MIN_BYTES} bytes, unlimited, or CAP_IPC_LOCK",
        "raise the limit (ulimit -l unlimited, or memlock in /etc/security/limits.conf): "
        "without mlockall a page the kernel reclaimed stalls the loop when touched",
        soft_bytes=soft,
        cap_ipc_lock=ipc_lock,
    )


def sched_fifo_allowed() -> tuple[bool, str]:
    """Tried on a thread of its own (Linux: the policy is per thread), which then ends."""
    result = {}

    def attempt():
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
            result["ok"] = (True, "granted")
        except OSError as e:
            result["ok"] = (False, f"refused ({e.strerror})")

    t = threading.Thread(target=attempt)
    t.start()
    t.join()
    return result["ok"]


def sched_fifo(tried: tuple[bool, str]) -> dict:
    ok, why = tried
    return line(
        "pc",
        "SCHED_FIFO",
        why,
        ok,
        "granted",
        "run as root, give the user rtprio 99 in /etc/security/limits.conf, or "
        "setcap cap_sys_nice+ep on the interpreter",
    )


def cyclictest_command(period_us: int, seconds: float, cpu: int) -> list[str]:
    return [
        "cyclictest",
        "-m",
        "-p",
        str(CYCLICTEST_PRIORITY),
        "-t",
        "1",
        "-a",
        str(max(cpu, 0)),
        "-i",
        str(period_us),
        "-l",  # loops, not -D: cyclictest's -D takes whole seconds, and 0 runs forever
        str(max(1, round(seconds * 1e6 / period_us))),
        "-q",
        "-h",
        str(histogram_us(period_us)),
    ]


def histogram_us(period_us: int) -> int:
    """cyclictest's histogram range: past the period, so every overflow is a late wake-up."""
    return max(20000, period_us + 1)


def parse_cyclictest(text: str, period_us: int) -> dict:
    """Latency percentiles (us) from cyclictest's histogram (-h, past the period), and the
    wake-ups later than the period (the histogram's overflows among them). An overflow counts at
    cyclictest's max in the percentiles: an upper bound."""
    histogram = [
        (int(a), int(b)) for a, b in re.findall(r"^(\d+)\s+(\d+)$", text, re.M) if int(b) > 0
    ]
    overflow = re.search(r"# Histogram Overflows: (\d+)", text)
    maximum = re.search(r"# Max Latencies: (\d+)", text)
    if overflow is None or maximum is None:
        raise ConfigError("cyclictest printed no histogram (it needs -h and -q)")
    values = np.repeat([v for v, _ in histogram], [c for _, c in histogram])
    overflows = int(overflow.group(1))
    samples = int(values.size + overflows)
    if samples == 0:
        raise ConfigError("cyclictest measured no wake-up")
    # Overflows are above the histogram's range: they take the top of the percentiles.
    values = np.concatenate([values, np.full(overflows, float(maximum.group(1)))])
    return {
        "samples": samples,
        "p50": float(np.percentile(values, 50)),
        "p99": float(np.percentile(values, 99)),
        "p999": float(np.percentile(values, 99.9)),
        "max": float(maximum.group(1)),
        "later_than_period": int(np.count_nonzero(values > period_us)),
    }


def cyclictest_line(name: str, result: dict | str, period_us: int, fix: str) -> dict:
    threshold = f"late wake-ups (> {period_us} us) at most {_pct(LATE_WAKEUP_MAX)}"
    if isinstance(result, str):
        return line("pc", name, result, False, threshold, "install rt-tests and run as root")
    late = result["later_than_period"] / result["samples"]
    value = (
        f"p99 {result['p99']:.0f} us, p99.9 {result['p999']:.0f} us, max {result['max']:.0f} us, "
        f"late {result['later_than_period']} of {result['samples']} ({_pct(late)})"
    )
    return line("pc", name, value, late <= LATE_WAKEUP_MAX, threshold, fix, **result)


def run_cyclictest(period_us: int, seconds: float, cpu: int) -> dict | str:
    """cyclictest's result, or why it did not run (one line)."""
    if shutil.which("cyclictest") is None:
        return "cyclictest not found (Debian: rt-tests)"
    proc = subprocess.run(
        cyclictest_command(period_us, seconds, cpu), capture_output=True, text=True
    )
    if proc.returncode != 0:
        why = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[0]
        return f"cyclictest failed: {why}"
    return parse_cyclictest(proc.stdout, period_us)


def pc_lines(
    period_s: float, cpu: int, seconds: float, root: Path = Path("/"), tried=None, floor=None
) -> list[dict]:
    """The PC's lines. `tried` is sched_fifo_allowed()'s answer and `floor` a function (period_us,
    polled) -> cyclictest's result: both measured here unless given (the tests give both)."""
    root = Path(root)
    period_us = int(round(period_s * 1e6))
    lines = [
        preemption(root),
        cpuidle(root, period_s),
        governor(root),
        *isolation(root, cpu),
        rt_throttling(root),
        memlock(root),
        sched_fifo(tried if tried is not None else sched_fifo_allowed()),
    ]
    if floor is None:
        floor = lambda us, polled: _measured_floor(us, seconds, cpu, polled)  # noqa: E731
    idle = floor(period_us, False)
    polled = floor(period_us, True)
    lines.append(
        cyclictest_line(
            "cyclictest",
            idle,
            period_us,
            "the loop's CPU idles badly: run exoctl run and exoctl device sim with --poll-idle"
            if isinstance(polled, dict) and cyclictest_line("", polled, period_us, "")["ok"]
            else "the machine cannot hold the period: isolate a CPU for the loop (isolcpus, "
            "nohz_full), a PREEMPT_RT kernel, or a longer period",
        )
    )
    lines.append(
        cyclictest_line(
            "cyclictest --poll-idle",
            polled,
            period_us,
            "even with its CPU polled the loop wakes late: isolate a CPU for it (isolcpus, "
            "nohz_full), a PREEMPT_RT kernel, or a longer period",
        )
    )
    return lines


def _measured_floor(period_us: int, seconds: float, cpu: int, polled: bool):
    poller = None
    if polled:
        poller, warning = device.idle_poller(max(cpu, 0))
        if warning:
            poller.stop()
            return f"--poll-idle refused: {warning}"
    try:
        return run_cyclictest(period_us, seconds, cpu)
    finally:
        if poller is not None:
            poller.stop()


# --------------------------------------------------------------------------- the bus: CiA 402


def _hex(v: int) -> str:
    return f"0x{v:08X}"


def _u32(link, node, index, sub) -> int:
    return int.from_bytes(link.sdo_upload(node, index, sub), "little")


def _node_lines(link, d, cfg) -> tuple[list[dict], bool]:
    """One node's presence, device type, identity, rated torque and modes; whether all pass."""
    co = _core.device.canopen
    who = f"node {d['node']} ({d['joint']})"
    fix = "correct the hardware file, or the drive on this node id"

    def read(index, sub):  # (value, None) or (None, the SDO's one-line error)
        try:
            return _u32(link, d["node"], index, sub), None
        except RuntimeError as e:
            return None, str(e)

    device_type, absent = read(0x1000, 0)
    if absent:
        return [
            line(
                "bus",
                f"{who} present",
                absent,
                False,
                "answers SDO",
                "check the drive's power, node id, bitrate, wiring and termination",
            )
        ], False
    lines = [line("bus", f"{who} present", "answers SDO", True, "answers SDO")]
    ident = {k: read(0x1018, sub) for k, sub in (("vendor", 1), ("product", 2))}
    ident |= {k: read(0x1018, sub) for k, sub in (("revision", 3), ("serial", 4))}
    rated, rated_error = read(0x6076, 0)
    modes, modes_error = read(0x6502, 0)
    vendor, product = (ident[k][0] or 0 for k in ("vendor", "product"))
    shown = ", ".join(
        f"{k} {_hex(v) if k in ('vendor', 'product') else v}"
        for k, (v, _) in ident.items()
        if v is not None
    )
    for name, value, why, threshold, data in (
        (
            "device type",
            _hex(device_type),
            co.device_type_refusal(cfg, device_type),
            _hex(d["device_type"]) if d["device_type"] else "a CiA 402 drive (0x....0192)",
            {"device_type": device_type},
        ),
        (
            "identity",
            shown or "0x1018 not readable",
            co.identity_refusal(cfg, vendor, product),
            f"vendor {_hex(d['vendor_id']) if d['vendor_id'] else 'any'}, product "
            f"{_hex(d['product_code']) if d['product_code'] else 'any'}",
            {k: v for k, (v, _) in ident.items()},
        ),
        (
            "rated torque",
            f"0x6076 {rated} mN m" if rated_error is None else rated_error,
            rated_error or co.rated_torque_refusal(cfg, rated),
            f"{round(d['rated_torque'] * 1000)} mN m",
            {"rated_torque_mnm": rated},
        ),
        (
            "modes",
            f"0x6502 {_hex(modes)}" if modes_error is None else modes_error,
            modes_error or co.modes_refusal(cfg, modes),
            f"has {d['mode']}",
            {"supported_modes": modes},
        ),
    ):
        ok = not why
        text = value if ok or why == value else f"{value}: {why}"
        lines.append(line("bus", f"{who} {name}", text, ok, threshold, fix, **data))
    return lines, all(x["ok"] for x in lines)


def _mapping_value(link, d) -> str:
    parts = []
    for pdo, index in (("rpdo1", 0x1600), ("tpdo1", 0x1A00), ("tpdo2", 0x1A01)):
        count = _u32(link, d["node"], index, 0)
        read = [_u32(link, d["node"], index, k) for k in range(1, count + 1)]
        parts.append(f"{pdo} " + " + ".join(f"0x{e >> 16:04X}:{e >> 8 & 0xFF:02X}" for e in read))
    return "; ".join(parts)


def canopen_lines(hw: dict, seconds: float, priority: int, cpu: int) -> list[dict]:
    """The bus's lines and the communication test over the C++ master on the file's bus."""
    joints = [d["joint"] for d in hw["drive"]]
    cst = [i for i, d in enumerate(hw["drive"]) if d["mode"] == "cst"]
    link = hardware.open_link(hw, joints, cst)
    _, configs = hardware.to_cpp(hw, joints, cst)
    lines, ready = [], True
    for d, cfg in zip(hw["drive"], configs, strict=True):
        node, ok = _node_lines(link, d, cfg)
        lines += node
        ready = ready and ok
    period = hw["bus"]["sync_period"]
    mapping_threshold = "the master's mapping reads back"
    if not ready:
        return lines + [
            line(
                "bus",
                "pdo mapping",
                "not written: a node above failed",
                False,
                mapping_threshold,
                "fix the lines above first",
            ),
            line("comm", "communication test", "not run", False, "", "fix the lines above first"),
        ]
    try:
        link.bring_up_disabled()
    except RuntimeError as e:
        return lines + [
            line(
                "bus",
                "pdo mapping",
                str(e),
                False,
                mapping_threshold,
                "the drive keeps another mapping: check its PDO settings (some fix a mapping)",
            ),
            line("comm", "communication test", "not run", False, "", "fix the lines above first"),
        ]
    for d in hw["drive"]:
        lines.append(
            line(
                "bus",
                f"node {d['node']} ({d['joint']}) pdo mapping",
                _mapping_value(link, d),
                True,
                mapping_threshold,
            )
        )
    sensors, sensor_lines = _netft_start(hw)
    before = link.bus_counters()
    cycles = max(1, int(round(seconds / period)))
    out = _paced(link, np.zeros((cycles, len(cst))), priority, cpu, hw["bus"]["lockstep"], sensors)
    after = link.bus_counters()
    delta = {k: after[k] - before[k] for k in after}
    events = out["events"][:, 0].astype(np.int64)
    bits = _core.device.LINK_EVENTS
    timing = out["timing_us"]
    paced = not hw["bus"]["lockstep"]
    late_wake = timing[:, 0] > period * 1e6 if paced else np.zeros(cycles, bool)
    faults = [e for e in link.events() if e["kind"] not in ("missed-tpdo", "late-tpdo")]
    for j, (s, _) in enumerate(sensors):
        sensor_lines += netft_lines(
            s["name"],
            period,
            (out["sensor_events"][:, j].astype(np.int64) & bits["silent"]) == 0,
            out["sensor_status"][:, j].astype(np.int64),
            out["sensor_peak_counts"][:, j],
            s["counts_per_force"],
            s["counts_per_torque"],
        )
    for _, sensor in sensors:
        sensor.stop()
    return (
        lines
        + sensor_lines
        + comm_lines(
            {
                "cycles": cycles,
                "period_s": period,
                "paced": paced,
                "missed_syncs": int(np.count_nonzero(late_wake)),
                "records": 2 * len(hw["drive"]) * cycles,  # TPDO frames
                "late_records": int(delta["tpdos_late"]),
                "lost_of": len(hw["drive"]) * cycles,  # drive-cycles
                "lost_records": int(delta["tpdos_missed"]),
                "successful_cycles": int(
                    np.count_nonzero(((events & bits["silent"]) == 0) & ~late_wake)
                ),
                "round_trip_us": list(timing[:, 1]),
                "faults": [f"node {e['node']} {e['kind']} 0x{e['code']:X}" for e in faults],
            },
            record="TPDO",
        )
    )


def _paced(link, tau, priority: int, cpu: int, lockstep: bool, sensors=()) -> dict:
    """link.cycles on a thread of its own at the loop's real-time settings (which end with it),
    each cycle reading the Net F/T links of `sensors` ((entry, link) pairs) after the TPDOs."""
    result = {}

    def run():
        params = _core.device.RealTimeParams()
        params.priority, params.cpu, params.lock_memory = priority, cpu, priority > 0
        _core.device.enter_realtime(params)
        result["out"] = link.cycles(tau, paced=not lockstep, sensors=[s for _, s in sensors])

    t = threading.Thread(target=run)
    t.start()
    t.join()
    return result["out"]


# ----------------------------------------------------------------- the communication test


def _stats(values) -> dict:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"min": None, "median": None, "p99": None, "max": None}
    return {
        "min": float(v.min()),
        "median": float(np.median(v)),
        "p99": float(np.percentile(v, 99)),
        "max": float(v.max()),
    }


def comm_lines(result: dict, record: str) -> list[dict]:
    """The communication test's lines from its counts: cycles, period_s, paced, missed_syncs,
    records, late_records (of records), lost_records (of lost_of: CiA 402 counts a drive-cycle
    missing a TPDO), successful_cycles, round_trip_us (per cycle), faults."""
    n, records, lost_of = result["cycles"], result["records"], result["lost_of"]
    period_us = result["period_s"] * 1e6
    rt = _stats(result["round_trip_us"])
    success = result["successful_cycles"] / n

    def fraction(name, count, total, limit, what, fix, **data):
        return line(
            "comm",
            name,
            f"{count} of {total}{what}",
            count <= limit * total,
            f"at most {_pct(limit)}",
            fix,
            **data,
        )

    lines = [
        fraction(
            "missed SYNCs" if record == "TPDO" else "missed cycles",
            result["missed_syncs"],
            n,
            MISSED_SYNC_MAX,
            (" cycles woke a period late" if record == "TPDO" else " cycles past their deadline")
            if result["paced"]
            else " (lockstep: not timed)",
            "the loop's thread wakes late: see the cyclictest lines",
            missed=result["missed_syncs"],
            cycles=n,
        ),
        fraction(
            f"late {record}s",
            result["late_records"],
            records,
            LATE_RECORDS_MAX,
            "",
            "answers come after the cycle's window: a loaded bus or gateway, or a slow device",
            late=result["late_records"],
            records=records,
        ),
        fraction(
            f"lost {record}s",
            result["lost_records"],
            lost_of,
            LOST_RECORDS_MAX,
            " drive-cycles" if record == "TPDO" else "",
            "records do not arrive: wiring, termination, bitrate, or the network between",
            lost=result["lost_records"],
            of=lost_of,
        ),
        line(
            "comm",
            "success rate",
            f"{_pct(success)} of {n} cycles at {period_us:g} us",
            success >= SUCCESS_RATE_MIN,
            f"at least {_pct(SUCCESS_RATE_MIN)}",
            "see the lines above: a cycle fails on a late wake-up or a record not in time",
            rate=success,
            cycles=n,
        ),
        line(
            "comm",
            "round trip",
            "no answer"
            if rt["p99"] is None
            else "min/median/p99/max " + "/".join(f"{rt[k]:.0f}" for k in rt) + " us",
            rt["p99"] is not None and rt["p99"] <= ROUND_TRIP_P99_MAX * period_us,
            f"p99 at most {ROUND_TRIP_P99_MAX:g} of the period ({ROUND_TRIP_P99_MAX * period_us:g}"
            " us)",
            "the answer takes most of the period: a slower period, a less loaded bus or network",
            **rt,
        ),
        line(
            "comm",
            "faults",
            ", ".join(result["faults"]) or "none",
            not result["faults"],
            "none",
            "clear the drive's fault (its EMCY code) before a run",
            faults=result["faults"],
        ),
    ]
    return lines


# ----------------------------------------------------------------- sensors


def sensor_line(name: str, rate_hz: float, period_s: float, status: str) -> dict:
    """One force sensor: new readings per second against the control rate, and its status
    ("ok", or what is wrong). A link of its own (ATI Net F/T) gives the same two numbers."""
    rate_min = SENSOR_RATE_MIN / period_s
    return line(
        "sensor",
        name,
        f"{rate_hz:.1f} readings/s, {status}",
        rate_hz >= rate_min and status == "ok",
        f"at least {rate_min:g} readings/s, status ok",
        "a silent or frozen sensor: check its cable, power and stream settings",
        rate_hz=rate_hz,
        status=status,
    )


def sensor_stream(wrench: np.ndarray, period_s: float, full_scale) -> tuple[float, str]:
    """Readings/s that differ from the one before (a live sensor's noise changes every sample),
    and the status: finite and within the full scale."""
    w = np.asarray(wrench, dtype=float)
    if len(w) < 2:
        return 0.0, "no readings"
    new = int(np.count_nonzero(np.any(w[1:] != w[:-1], axis=1)))
    rate = new / ((len(w) - 1) * period_s)
    if not np.isfinite(w).all():
        return rate, "non-finite readings"
    if (np.abs(w) >= np.asarray(full_scale)).any():
        return rate, "saturated"
    return rate, "ok"


# ----------------------------------------------------------------- Net F/T sensors

INT32_MAX = 2**31 - 1


def _netft_start(hw: dict) -> tuple[list, list[dict]]:
    """Each [[sensors]] entry's Net F/T link (the C++ NetFtLink) with its stream started, and the
    presence lines: ([(entry, link)] of the boxes that stream, [line])."""
    names = [s["name"] for s in hw["sensors"]]
    started, lines = [], []
    for s, config in zip(hw["sensors"], hardware.sensors_to_cpp(hw, names), strict=True):
        sensor = _core.device.canopen.NetFtLink(config, len(names))
        try:
            sensor.handshake(NETFT_START_TIMEOUT_S)
        except RuntimeError as e:
            value, ok = str(e), False
        else:
            value, ok = f"streams from {s['address']}", True
            started.append((s, sensor))
        lines.append(
            line(
                "sensor",
                f"{s['name']} present",
                value,
                ok,
                f"a record within {NETFT_START_TIMEOUT_S:g} s of the start request",
                "check the box's power, address (its web page), network and that no other "
                "client streams from it",
            )
        )
    return started, lines


def netft_lines(
    name: str,
    period_s: float,
    fresh,
    status,
    peak_counts,
    counts_per_force: float,
    counts_per_torque: float,
) -> list[dict]:
    """A streaming Net F/T sensor's lines from its communication test, one entry per cycle:
    `fresh` (a new record that cycle), `status` (the newest record's status word) and
    `peak_counts` (its largest |count|); then its counts per unit against the Mini40's range and
    resolution."""
    fresh, status = np.asarray(fresh, bool), np.asarray(status, np.int64)
    peak = np.asarray(peak_counts, float)
    n = len(fresh)
    rate = float(np.count_nonzero(fresh)) / (n * period_s)
    rate_min = SENSOR_RATE_MIN / period_s
    bad = np.flatnonzero(fresh & (status != 0))
    saturated = np.flatnonzero(fresh & (peak >= INT32_MAX))
    if bad.size:
        word = f"0x{int(status[bad[0]]):08X} in {bad.size} of {n} cycles (first in cycle {bad[0]})"
    elif saturated.size:
        word = (
            f"0x00000000, but counts at the int32 limit in {saturated.size} of {n} cycles "
            f"(first in cycle {saturated[0]}): saturated"
        )
    else:
        word = f"0x00000000 in every record of {n} cycles"
    force_range, torque_range = INT32_MAX / counts_per_force, INT32_MAX / counts_per_torque
    force_count, torque_count = 1 / counts_per_force, 1 / counts_per_torque
    return [
        line(
            "sensor",
            f"{name} stream rate",
            f"{rate:.1f} records/s",
            rate >= rate_min,
            f"at least {rate_min:g} records/s ({_pct(SENSOR_RATE_MIN)} of the control rate)",
            "set the box's RDT output rate (its web page) at or above the control rate; check "
            "the network between",
            rate_hz=rate,
        ),
        line(
            "sensor",
            f"{name} status word",
            word,
            bad.size == 0 and saturated.size == 0,
            "0 in every record, counts inside the int32 range",
            "the box reports an error (its status bits: ATI manual 9620-05-NET FT) or a "
            "saturated gauge: unload the sensor, check its cable, reset the box",
            cycles_with_error=int(bad.size),
            cycles_saturated=int(saturated.size),
        ),
        line(
            "sensor",
            f"{name} counts per unit",
            f"{counts_per_force:g} counts/N, {counts_per_torque:g} counts/N m: one count "
            f"{force_count:.3g} N, {torque_count:.3g} N m; int32 range {force_range:.4g} N, "
            f"{torque_range:.4g} N m",
            force_range >= NETFT_FORCE_RANGE_MIN_N
            and torque_range >= NETFT_TORQUE_RANGE_MIN_NM
            and force_count <= NETFT_FORCE_COUNT_MAX_N
            and torque_count <= NETFT_TORQUE_COUNT_MAX_NM,
            f"range at least {NETFT_FORCE_RANGE_MIN_N:g} N, {NETFT_TORQUE_RANGE_MIN_NM:g} N m; "
            f"one count at most {NETFT_FORCE_COUNT_MAX_N:g} N, {NETFT_TORQUE_COUNT_MAX_NM:g} N m "
            "(ATI Mini40 SI-40-2)",
            "give the file's counts_per_force and counts_per_torque as the box's calibration "
            "says (its web page: Counts per Force, Counts per Torque)",
            force_range_n=force_range,
            torque_range_nm=torque_range,
        ),
    ]


# ----------------------------------------------------------------- the exoctl protocol


class CheckOnDevice:
    """`execute` of the scenario runners that runs the communication test against a device of the
    exoctl protocol with the robot's gravity at its start pose as a fixed torque (the protocol has
    no disabled state; this holds the plant still, as disabled drives on their brakes), on the
    first plant only."""

    def __init__(self, url: str, seconds: float, priority: int, cpu: int, lockstep: bool = False):
        self.ip, self.port = device.parse_address(url, "--device")
        self.url, self.seconds, self.priority, self.cpu = url, seconds, priority, cpu
        self.lockstep = lockstep
        self.lines: list[dict] = []

    def __call__(self, config, label, plant, controller, duration, progress):
        if self.lines:
            return None, []
        dt = plant.config.control_period
        params = _core.device.RunnerParams()
        params.period = dt
        params.realtime.priority, params.realtime.cpu = self.priority, self.cpu
        params.realtime.lock_memory = self.priority > 0
        params.lockstep = self.lockstep
        robot = plant.robot
        sensors = [s.name for s in robot.sensors]
        expected = device.description(plant, config, self.lockstep)
        try:
            runner = _core.device.DeviceRunner(
                self.ip, self.port, expected, plant.actuated, sensors, params
            )
        except RuntimeError as e:
            self.lines = [
                line(
                    "bus",
                    "device",
                    str(e),
                    False,
                    "welcome",
                    "start the device (exoctl device sim) with the same scenario and --set values",
                )
            ]
            return None, []
        self.lines.append(
            line(
                "bus",
                "device",
                f"{self.url}: welcome, robot {expected.robot}, "
                f"{expected.joints} joints, {expected.actuators} actuators, "
                f"{expected.sensors} sensors",
                True,
                "welcome",
            )
        )
        cycles = max(1, int(round(self.seconds / dt)))
        # The robot's gravity at its start pose: the plant stays where it starts, as a lab's arm
        # held by its brakes; with no torque it falls onto the person's hand and the cuff sensors
        # read its weight, not the sensor's health (tests/test_bringup.py).
        q0 = plant.exo_joint_angles()
        gravity = _core.model_gravity(str(robot.mjcf_path), q0)
        hold = _core.ConstantTorque(np.asarray(gravity)[list(plant.actuated)], dt)
        result = runner.run(hold, cycles)
        log = Log.from_simulation(runner.log(), runner.channels(hold), _NoSteps())
        events = log["link/events"].astype(np.int64)
        bits = _core.device.LINK_EVENTS
        fresh = (events & bits["silent"]) == 0
        on_time = log["loop/deadline_miss"] == 0
        self.lines += comm_lines(
            {
                "cycles": len(events),
                "period_s": dt,
                "paced": not self.lockstep,
                "missed_syncs": int(np.count_nonzero(~on_time)),
                "records": len(events),
                "lost_of": len(events),
                "late_records": int(np.count_nonzero(events & bits["late"])),
                "lost_records": int(runner.link()["lost"]),
                "successful_cycles": int(np.count_nonzero(fresh & on_time)),
                "round_trip_us": log["link/device_round_trip_us"],
                "faults": ["the link was lost"] if result.link_lost else [],
            },
            record="state",
        )
        for s in sensors:
            rate, status = sensor_stream(
                log[f"sensors/{s}/wrench_measured"], dt, plant.config.sensors.full_scale
            )
            self.lines.append(sensor_line(s, rate, dt, status))
        return None, []


class _NoSteps:
    steps = time = wall_seconds = 0
    diverged = False


# ----------------------------------------------------------------- the report


def summary(lines: list[dict]) -> dict:
    failed = [f"{x['part']}.{x['name']}" for x in lines if not x["ok"]]
    text = (
        f"all {len(lines)} lines pass"
        if not failed
        else f"{len(failed)} of {len(lines)} lines fail: {', '.join(failed)}"
    )
    return {"ok": not failed, "failed": failed, "text": text}


def format_report(lines: list[dict]) -> str:
    width = max(len(x["name"]) for x in lines)
    out = []
    for x in lines:
        verdict = "pass" if x["ok"] else "FAIL"
        out.append(f"{verdict}  {x['part']:6s} {x['name']:{width}s}  {x['value']}")
        out.append(f"{'':6s} {'':6s} {'':{width}s}  threshold: {x['threshold']}")
        if x["fix"]:
            out.append(f"{'':6s} {'':6s} {'':{width}s}  fix: {x['fix']}")
    s = summary(lines)
    out.append(f"{'PASS' if s['ok'] else 'FAIL'}: {s['text']}")
    return "\n".join(out)
