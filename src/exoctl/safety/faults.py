"""Safety supervision and fault injection for the simulated plant (exoctl.safety).

The C++ `SafetySupervisor` (exoctl/safety.hpp; its limits are one patient's, the configuration's
safety table, filled by exoctl.core_params.safety_params) sits between the controller and the
actuators: running -> degraded -> safe stop (damped
hold with gravity compensation, tau = g(q) - D dq, yielding to the cuff forces,
+ k J^T F, after an interaction-force trip) -> emergency stop (zero torque, the drives' motor phases
shorted, their holding brakes engaged after the robot's delay), latched.
`FaultSpec` is one injected fault, `KIND@TIME[:PARAM[:DURATION]]` on the command line.
`fault_report` reads a run log and says, per injected fault, when it was detected, what the
supervisor did and how large the interaction force got.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from exoctl import _core
from exoctl.errors import ConfigError
from exoctl.params import FAULT_KIND_NAMES, HARDWARE_FAULT_KIND_NAMES, by_sensor

#: ISO/TS 15066 quasi-static contact limits (REFERENCE.md), N: the ceiling, not the default.
ISO_TS_15066_N = {"hand": 140.0, "forearm": 160.0, "upper_arm": 150.0}

Kind = _core.sim.FaultInjection.Kind

#: What each injectable kind does by default, keyed by the C++ enum FaultInjection::Kind:
#: (default param, default duration s, meaning of param). Every kind needs an entry.
_DEFAULTS = {
    Kind.sensor_nan: (0.0, math.inf, "unused (index: sensor)"),
    Kind.encoder_nan: (0.0, math.inf, "unused (index: joint)"),
    Kind.stuck_sensor: (0.0, math.inf, "unused"),
    Kind.force_spike: (60.0, math.inf, "N added to Fz of the sensor"),
    Kind.encoder_jump: (0.2, math.inf, "rad added to the joint"),
    Kind.bias_drift: (20.0, math.inf, "N/s of drift on Fz"),
    Kind.actuator_saturation: (2.0, math.inf, "x the actuator's torque range"),
    Kind.command_loss: (0.0, math.inf, "unused"),
    Kind.loop_overrun: (1e-3, math.inf, "s added to every cycle"),
    Kind.spasm: (10.0, 0.3, "N m on the human elbow (index: human joint)"),
    Kind.co_contraction: (12.0, math.inf, "x the voluntary person's K_m"),
}
#: name -> (C++ kind, default param, default duration s, meaning of param); the names are the
#: C++ enum's, with hyphens ("actuator-saturation").
FAULT_KINDS = {
    name: (kind, *_DEFAULTS[kind]) for name, kind in zip(FAULT_KIND_NAMES, Kind, strict=True)
}
#: The hardware's faults (exoctl.params.HARDWARE_FAULT_KIND_NAMES), injected by the device sim on a
#: hardware file: name -> (None, default param, default duration s, meaning of param).
HARDWARE_FAULT_KINDS = {
    name: (
        None,
        1.0,
        math.inf,
        "node id" if name in ("drive-fault", "heartbeat-loss") else "sensor index",
    )
    for name in HARDWARE_FAULT_KIND_NAMES
}
#: The supervisor's levels, lowest first (the C++ enum SafetyLevel).
LEVELS = tuple(level.name for level in sorted(_core.SafetyLevel, key=lambda level: level.value))


@dataclass(frozen=True)
class FaultSpec:
    kind: str
    time: float
    param: float | None = None  # None: the kind's default
    duration: float | None = None  # s; None: the kind's default
    index: int = 0

    def __post_init__(self):
        if self.kind not in FAULT_KINDS and self.kind not in HARDWARE_FAULT_KINDS:
            raise ConfigError(
                f"fault kind '{self.kind}' is unknown "
                f"(known: {', '.join([*FAULT_KINDS, *HARDWARE_FAULT_KINDS])})"
            )
        if not (math.isfinite(self.time) and self.time >= 0):
            raise ConfigError(f"fault {self.kind}: time must be >= 0 s, got {self.time}")
        if self.param is not None and not math.isfinite(self.param):
            raise ConfigError(f"fault {self.kind}: param must be finite, got {self.param}")
        if self.duration is not None and not (self.duration > 0):
            raise ConfigError(f"fault {self.kind}: duration must be > 0 s, got {self.duration}")

    @classmethod
    def parse(cls, text: str) -> FaultSpec:
        """`KIND@TIME[:PARAM[:DURATION]]`, e.g. `spasm@1.0:12:0.2`."""
        kind, at, rest = text.partition("@")
        if not at or not rest:
            raise ConfigError(f"--fault {text}: expected KIND@TIME[:PARAM[:DURATION]]")
        parts = rest.split(":")
        if len(parts) > 3:
            raise ConfigError(f"--fault {text}: expected KIND@TIME[:PARAM[:DURATION]]")
        try:
            numbers = [float(p) for p in parts]
        except ValueError:
            raise ConfigError(f"--fault {text}: TIME, PARAM and DURATION must be numbers") from None
        param = numbers[1] if len(numbers) > 1 else None
        duration = numbers[2] if len(numbers) > 2 else None
        return cls(kind.strip(), numbers[0], param, duration)

    @property
    def hardware(self) -> bool:
        """A fault of the hardware (a drive, a heartbeat, a Net F/T box): the device sim's."""
        return self.kind in HARDWARE_FAULT_KINDS

    def hardware_tuple(self) -> tuple[str, float, int, float]:
        """(C++ kind name, time s, node or sensor index, duration s) for the device sim."""
        _, param, duration, _ = HARDWARE_FAULT_KINDS[self.kind]
        index = int(param if self.param is None else self.param)
        duration = duration if self.duration is None else self.duration
        return self.kind.replace("-", "_"), self.time, index, min(duration, 1e300)

    def injection(self, index: int | None = None):
        if self.hardware:
            raise ConfigError(
                f"fault {self.kind} is the hardware's: the device sim injects it "
                "(exoctl device sim SCENARIO --hardware FILE --fault ...)"
            )
        kind, param, duration, _ = FAULT_KINDS[self.kind]
        f = _core.sim.FaultInjection()
        f.kind, f.time = kind, self.time
        f.param = param if self.param is None else self.param
        f.duration = duration if self.duration is None else self.duration
        f.index = self.index if index is None else index
        return f

    def as_dict(self) -> dict:
        """JSON-ready: a fault that lasts to the end of the run has duration_s null."""
        kind, param, duration, _ = {**FAULT_KINDS, **HARDWARE_FAULT_KINDS}[self.kind]
        duration = duration if self.duration is None else self.duration
        return {
            "kind": self.kind,
            "time_s": self.time,
            "param": param if self.param is None else self.param,
            "duration_s": duration if math.isfinite(duration) else None,
        }


#: The onset of an interaction oscillation, read offline from a log (oscillation_onset): the
#: band of the supervisor's monitor, and an envelope above the largest in-band envelope of a
#: voluntary reach (0.8 N) and of a 1 N m tremor at 4-6 Hz (4.88 N) in exoul7-admittance.
ONSET_BAND_HZ = (1.5, 8.0)
ONSET_ENVELOPE_N = 5.0
ONSET_SKIP_S = 0.5  # the start's settling, and the zero-phase filter's edge


def oscillation_onset(
    log, after_s: float = ONSET_SKIP_S, until_s: float | None = None
) -> float | None:
    """When a growing oscillation of the cuff forces begins, read from the true forces
    independently of the supervisor: the first time after `after_s` that the envelope (Hilbert)
    of any cuff's force, band-passed by a zero-phase second-order Butterworth, exceeds
    ONSET_ENVELOPE_N; None when it never does. Only the samples up to `until_s` (the detection)
    are read: the zero-phase filter would spread what the supervisor did after it backwards."""
    from scipy.signal import butter, hilbert, sosfiltfilt

    t = log.time
    end = len(t) if until_s is None else int(np.searchsorted(t, until_s + 1e-9))
    if end < 16:
        return None
    t = t[:end]
    sos = butter(2, ONSET_BAND_HZ, "bandpass", fs=1 / (t[1] - t[0]), output="sos")
    envelope = np.max(
        [
            np.max(np.abs(hilbert(sosfiltfilt(sos, log[name][:end, :3], axis=0), axis=0)), axis=1)
            for name in log.channels
            if name.endswith("/wrench_true")
        ],
        axis=0,
    )
    above = (envelope > ONSET_ENVELOPE_N) & (t >= after_s)
    return float(t[np.argmax(above)]) if above.any() else None


def level_of(code: float) -> str:
    return LEVELS[int(code)]


def fault_report(log, faults: list[FaultSpec], force_limit_n, dt: float) -> list[dict]:
    """Per injected fault: detection latency, action, time to the safe state, peak force.

    Read from the log: detection is the first control step at or after the injection whose
    supervisor/active mask is not empty (latency 0 = detected in the cycle the fault appears);
    a spasm becomes a fault only when the measured cuff force exceeds its limit, so its latency
    counts from that step (`limit_crossed_s`); a co-contraction only when the cuff forces begin to
    oscillate, so its latency counts from that onset (`oscillation_onset_s`, oscillation_onset
    from the injection on; negative: caught before it);
    the safe state is safe stop or emergency stop, or degraded for faults that only degrade.
    `force_limit_n` is the configuration's safety.force_limit_n: a number, or one per sensor.
    The peak interaction force is the largest true cuff force from the injection to the end;
    `peak_force_in_safe_state_n` the largest from the cycle after the safe stop was reached
    (when its torque first acts); `yielded`: the safe stop yielded to the cuff forces;
    `oscillation_hold`: the safe stop held against an interaction oscillation.
    """
    t = log.time
    level = log["supervisor/level"] if "supervisor/level" in log else np.zeros_like(t)
    active = (log["supervisor/active"] if "supervisor/active" in log else np.zeros_like(t)).astype(
        np.int64
    )
    names = list(_core.FAULT_KINDS)
    sensors = [name.split("/")[1] for name in log.channels if name.endswith("/wrench_true")]
    limits = by_sensor("safety.force_limit_n", force_limit_n, sensors)
    out = []
    for fault in faults:
        after = np.nonzero(t >= fault.time - 1e-9)[0]
        entry: dict[str, object] = {
            **fault.as_dict(),
            "detected": False,
            "detection_latency_s": None,
            "detected_as": [],
            "action": "none",
            "safe_state_latency_s": None,
        }
        if len(after) == 0:
            entry["action"] = "not reached (run ended first)"
            out.append(entry)
            continue
        first = after[0]
        # A fault already latched before this one: the device is in its safe state already.
        already = level[first - 1] >= 2 if first > 0 else False
        if fault.kind == "spasm":
            # Each cuff against its own limit.
            over = np.any(
                [
                    np.linalg.norm(log[f"sensors/{s}/wrench_measured"][:, :3], axis=1) > limits[s]
                    for s in sensors
                ],
                axis=0,
            )
            crossed = after[over[after]]
            entry["limit_crossed_s"] = float(t[crossed[0]]) if len(crossed) else None
            if len(crossed):
                after, first = after[after >= crossed[0]], crossed[0]
        searched = after
        if fault.kind == "co-contraction":
            oscillating = after[active[after] >> names.index("interaction_oscillation") & 1 == 1]
            until = float(t[oscillating[0]]) if len(oscillating) else None
            onset = oscillation_onset(log, fault.time, until)
            entry["oscillation_onset_s"] = onset
            if onset is not None:
                first = int(np.searchsorted(t, onset - 1e-9))
        spasm_within_limit = (fault.kind == "spasm" and entry["limit_crossed_s"] is None) or (
            fault.kind == "co-contraction" and entry["oscillation_onset_s"] is None
        )
        # A spasm that never loads a cuff past its limit, or a co-contraction that leaves the
        # loop stable, is no fault: a later detection belongs to whatever else was injected.
        hits = searched[active[searched] != 0] if not spasm_within_limit else after[:0]
        if len(hits):
            k = hits[0]
            entry.update(
                detected=True,
                detection_latency_s=float(t[k] - t[first]),
                detected_as=[names[b] for b in range(len(names)) if active[k] >> b & 1],
            )
        top = int(level[after].max()) if not spasm_within_limit else 0
        entry["action"] = (
            "already latched: " + level_of(level[first - 1]) if already else level_of(top)
        )
        if spasm_within_limit:
            entry["action"] = (
                "none: the cuff force stayed within its limit"
                if fault.kind == "spasm"
                else "none: the cuff forces did not oscillate"
            )
        target = 2 if top >= 2 else 1
        reached = after[level[after] >= target]
        if len(reached) and top >= 1:
            entry["safe_state_latency_s"] = float(t[reached[0]] - t[first])
        peak = {
            s: float(np.linalg.norm(log[f"sensors/{s}/wrench_true"][after, :3], axis=1).max())
            for s in sensors
        }
        entry["peak_interaction_force_n"] = peak
        # What the safe state lets through: from the first cycle its torque acts (the one after
        # it is reached) to the end.
        held = reached[1:] if len(reached) and top >= 2 else after[:0]
        entry["peak_force_in_safe_state_n"] = (
            max(
                float(np.linalg.norm(log[f"sensors/{s}/wrench_true"][held, :3], axis=1).max())
                for s in sensors
            )
            if len(held) and sensors
            else None
        )
        for flag, channel in (("yielded", "yielding"), ("oscillation_hold", "oscillation_hold")):
            entry[flag] = bool(
                f"supervisor/{channel}" in log and log[f"supervisor/{channel}"][after].max() > 0
            )
        entry["force_limit_n"] = force_limit_n
        entry["force_within_limit"] = all(v <= limits[s] for s, v in peak.items())
        out.append(entry)
    return out
