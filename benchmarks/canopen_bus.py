"""The CiA 402 master's bus cycle over the CAN-over-UDP framing on 127.0.0.1, paced by its own
SYNC (SyncClock on CLOCK_MONOTONIC), against exoctl's served drives (canopen_drive.hpp) on a
thread of the same process: SYNC jitter (the cycle's wake-up latency), SYNC to every TPDO in,
the RPDOs encoded and sent, and the frames missed or late.

    .venv/bin/python benchmarks/canopen_bus.py --drives 7 --period 0.001 --seconds 60

7 drives at 1 ms are 2330 bits a period at worst-case stuffing, more than a 1 Mbit/s CAN bus
carries (docs/canopen.md): this measures the master and the UDP transport, not a CAN bus, so the
period is set on the C++ config past the hardware file's bus-load check.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from exoctl import device, hardware


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drives", type=int, default=7)
    parser.add_argument("--period", type=float, default=1e-3)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument(
        "--priority", type=int, default=0, help="SCHED_FIFO priority of both loops (0: none)"
    )
    args = parser.parse_args()
    joints = [f"j{i}" for i in range(args.drives)]
    raw = {
        "bus": {"sync_period": args.period},
        "drive": [
            {"joint": j, "node": i + 1, "gear_ratio": 50.0, "rated_torque": 0.25}
            for i, j in enumerate(joints)
        ],
    }
    refused = []

    def serve(server):
        refused.append(device.enter_realtime(args.priority, -1) if args.priority else "")
        server.serve()

    with hardware.served_bus(hardware.validate(raw), joints, serve) as (link, server):
        if args.priority:
            refused.append(device.enter_realtime(args.priority, -1))
        link.handshake("bench", round(args.period * 1e9))
        cycles = round(args.seconds / args.period)
        out = link.cycles(np.zeros((cycles, len(joints))), paced=True)
    t = out["timing_us"]

    def pct(v):
        return {
            "p50": float(np.percentile(v, 50)),
            "p99": float(np.percentile(v, 99)),
            "max": float(v.max()),
        }

    counters = link.bus_counters()
    print(
        json.dumps(
            {
                "drives": args.drives,
                "period_s": args.period,
                "cycles": cycles,
                "sync_jitter_us": pct(t[:, 0]),
                "sync_to_tpdos_us": pct(t[:, 1]),
                "rpdos_sent_us": pct(t[:, 2]),
                "frames_sent": counters["frames_sent"],
                "frames_received": counters["frames_received"],
                "tpdos_missed": counters["tpdos_missed"],
                "tpdos_late": counters["tpdos_late"],
                "cycles_with_events": int(np.count_nonzero(out["events"][:, 0])),
                "realtime_refused": [r for r in refused if r],
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
