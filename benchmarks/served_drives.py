"""A hardware file's CiA 402 drives served on CAN-over-UDP on 127.0.0.1, for `exoctl device check`
without hardware (the way tests/test_canopen.py serves them: exoctl's DriveServer, a rigid joint
[E] per drive stepped once per SYNC).

    .venv/bin/python benchmarks/served_drives.py lexos --out served-lexos.toml &  # CPU 0, FIFO 80
    exoctl device check --hardware served-lexos.toml                                 # CPU 1

Writes the file with bus.gateway and bus.local_port set to this bus's two ends, prints its path,
and serves until SIGINT/SIGTERM.
"""

from __future__ import annotations

import argparse
import signal
import socket
import threading

import tomli_w

from exoctl import _core, hardware


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("hardware", help="a hardware file or a shipped one's name (lexos, exoul7)")
    parser.add_argument("--out", required=True, help="the hardware file to write for the check")
    parser.add_argument(
        "--priority", type=int, default=80, help="SCHED_FIFO of the drives' thread (0: none)"
    )
    parser.add_argument("--cpu", type=int, default=0, help="its CPU (-1: not pinned)")
    args = parser.parse_args()
    hw = hardware.load(args.hardware)
    joints = [d["joint"] for d in hw["drive"]]
    _, drives = hardware.to_cpp(hw, joints, [])
    server = _core.device.canopen.DriveServer(
        gateway_port=0, drives=drives, period=hw["bus"]["sync_period"]
    )
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:  # a free port for the master
        s.bind(("127.0.0.1", 0))
        master_port = s.getsockname()[1]
    server.connect(master_port)
    hw["bus"] |= {"gateway": f"udp://127.0.0.1:{server.port}", "local_port": master_port}
    with open(args.out, "wb") as f:
        tomli_w.dump(hw, f)
    print(args.out, flush=True)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())

    def serve():  # as exoctl device sim runs: real-time, pinned, memory locked
        params = _core.device.RealTimeParams()
        params.priority, params.cpu = args.priority, args.cpu
        warning = _core.device.enter_realtime(params)
        if warning:
            print(f"served_drives: {warning}; it runs without", flush=True)
        server.serve()

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    stop.wait()
    server.stop()
    thread.join(timeout=5)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
