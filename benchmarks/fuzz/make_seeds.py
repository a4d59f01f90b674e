"""Writes the fuzz targets' seed corpora (benchmarks/fuzz/corpus/<target>/) from real runs: a few
logged control cycles of each shipped scenario, in each target's input layout (raw little-endian
doubles, see the target's header). Run from the repository: `.venv/bin/python
benchmarks/fuzz/make_seeds.py`. The supervised step's seeds are zero bytes: its generator reads 0
as the benign choice, so a seed is that many cycles of valid motion for the fuzzer to mutate.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from exoctl import scenarios
from exoctl.scenarios.kinds import kind_of

CORPUS = Path(__file__).parent / "corpus"
CYCLES = 8  # logged cycles per seed: the corpora stay a few kB
SHORT = {  # shortened so that each run takes a second or two
    "exoul7-admittance": ["task.move_time_s=0.2", "task.hold_s=0.05"],
    "exoul7-regulation": ["task.duration_s=0.2"],
    "lexos-force-position": ["task.move_time_s=0.2", "task.hold_s=0.05"],
    "lexos-reaching": ["task.move_time_s=0.2", "task.hold_s=0.05"],
}


def doubles(*arrays) -> bytes:
    return b"".join(struct.pack(f"<{np.size(a)}d", *np.ravel(a, order="F")) for a in arrays)


def write(target: str, name: str, data: bytes) -> None:
    folder = CORPUS / target
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(data)


def sensors(log) -> list[str]:
    return [n.split("/")[1] for n in log.channels if n.endswith("/wrench_measured")]


def main() -> None:
    for scenario, overrides in SHORT.items():
        config = scenarios.load(scenario, overrides)
        result = kind_of(config).run(config, lambda fraction: None)
        for label, log in result["logs"].items():
            rows = np.linspace(len(log.time) // 4, len(log.time) - 1, CYCLES).astype(int)
            wrench = np.stack(
                [log[f"sensors/{s}/wrench_measured"] for s in sensors(log)], axis=1
            )  # (t, sensors, 6)
            q, dq, tau = log["q_measured"], log["dq_measured"], log["tau_applied"]
            stem = f"{scenario}-{label}".replace("/", "_")
            # PID admittance and impedance filter: the handle cuff's measured wrench, 6 axes.
            handle = wrench[:, -1, :]
            for target in ("pid_admittance", "impedance_filter"):
                write(target, stem, doubles(np.zeros(6), *[handle[k] for k in rows]))
            if q.shape[1] == 7 and wrench.shape[1] == 3:  # the EXO-UL7 pipeline
                cycles = [
                    doubles(q[k], dq[k], wrench[k, :, :3].T, wrench[k, :, 3:].T) for k in rows
                ]
                for method in range(3):
                    write(
                        "pipeline",
                        f"{stem}-method{method}",
                        bytes([method]) + doubles(q[rows[0]]) + b"".join(cycles),
                    )
            if (
                q.shape[1] == 5
            ):  # the L-Exos: observer (5 joints, handle force) and sliding mode (4 joints)
                cycles = [
                    doubles(
                        q[k], tau[k] if tau.shape[1] == 5 else np.r_[tau[k], 0], wrench[k, -1, :3]
                    )
                    for k in rows
                ]
                write("velocity_observer", stem, doubles(q[rows[0]]) + b"".join(cycles))
                dt = float(log.time[1] - log.time[0])
                lam = np.linalg.norm(wrench[:, -1, :3], axis=1)
                cycles = [
                    doubles(
                        dt, q[k, :4], dq[k, :4], q[k, :4], dq[k, :4], lam[k], 2.5, np.full(4, 0.3)
                    )
                    for k in rows
                ]
                for tbg in range(2):
                    write("sliding_mode", f"{stem}-tbg{tbg}", bytes([tbg]) + b"".join(cycles))
    for cycles in (16, 256):
        write("supervised_step", f"benign-{cycles}", bytes(16 * cycles))


if __name__ == "__main__":
    main()
