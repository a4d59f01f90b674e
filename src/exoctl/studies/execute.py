"""Running a study's cases: in local processes or on a Ray cluster, batched, resumable.

Each case runs `scenarios.load` + `scenarios.evaluate` (no run folder, no figures) in a worker
process that lives for the whole study, so what a process keeps between cases (the reference
path's IK, exoctl.ik) is computed once per worker. Its result does not depend on which worker
runs it or on the batch it is in: a case is a scenario with its own seed.

Batches: the first round sends one case per worker; later batches hold about BATCH_S of work at
the measured mean case time (Ray task overhead is ~ms, so a batch of >= 1 s makes it negligible).
Each finished case is written at once to DIR/cases/KEY.json (atomic rename); a later run of the
same study skips every case whose file exists.
"""

from __future__ import annotations

import json
import logging
import math
import os
import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from exoctl.errors import ExoctlError
from exoctl.files import replaced_atomically

if TYPE_CHECKING:
    from ray import ObjectRef
    from ray.actor import ActorHandle

BATCH_S = 1.0
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
# Metrics that measure the machine, not the case: kept out of the per-case metrics so that a
# case's row is the same wherever it ran (its wall time has a column of its own).
MACHINE_METRICS = ("wall_time_s", "realtime_factor")


class WorkerLost(ExoctlError):
    """A worker process or Ray actor died; its cases are not recorded and run again on resume."""


def run_case(scenario: str, case: dict) -> dict:
    """One case in this process: status ok / diverged / failed, metrics, wall and simulation
    time."""
    from exoctl import scenarios
    from exoctl.sim import SimulationDiverged
    from exoctl.sim.plant import run_wall_s

    started, simulated = time.perf_counter(), run_wall_s()
    status, error = "ok", None
    metrics: dict = {}  # the run's metrics.json
    try:
        config = scenarios.load(scenario, case["overrides"], case["faults"])
        _, metrics = scenarios.evaluate(config)
    except SimulationDiverged as e:
        status, error = "diverged", str(e)
    except Exception as e:  # a failing case is recorded with its error and never stops the study
        status, error = "failed", f"{type(e).__name__}: {e}"
    from exoctl.scenarios import _json_ready

    return {
        "key": case["key"],
        "status": status,
        "error": error,
        "wall_time_s": time.perf_counter() - started,
        "sim_wall_s": run_wall_s() - simulated,
        "metrics": _json_ready({k: v for k, v in metrics.items() if k not in MACHINE_METRICS}),
    }


def run_batch(scenario: str, cases: list[dict]) -> list[dict]:
    return [run_case(scenario, case) for case in cases]


class CaseRunner:
    """A Ray actor: one long-lived worker process that runs batches of cases."""

    def run(self, scenario: str, cases: list[dict]) -> list[dict]:
        return run_batch(scenario, cases)


def _leave_ctrl_c_to_the_parent():
    """A worker ignores the terminal's SIGINT: the parent stops handing out batches, the worker
    ends the batch it has and exits (no traceback from every process)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class LocalPool:
    """Worker processes on this machine (spawned: nothing of the parent's state is shared)."""

    def __init__(self, workers: int):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.workers = workers
        # One thread per worker, as Ray sets for its workers: the workers are the parallelism, and
        # a BLAS thread pool in each of them (OpenBLAS spins while waiting) would oversubscribe
        # the cores. Children take the environment when they are spawned.
        for name in THREAD_VARIABLES:
            os.environ.setdefault(name, "1")
        self._executor = ProcessPoolExecutor(
            workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_leave_ctrl_c_to_the_parent,
        )

    def submit(self, scenario, cases):
        return self._executor.submit(run_batch, scenario, cases)

    def wait(self, pending):
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        done, _ = wait(pending, return_when=FIRST_COMPLETED)
        future = next(iter(done))
        try:
            return future, future.result()
        except BrokenProcessPool as e:
            raise WorkerLost(f"a worker process died ({e})") from None

    def close(self):
        self._executor.shutdown(wait=True, cancel_futures=True)


class RayPool:
    """Actors on a Ray cluster: `address` of a running one, "auto", or "local" (started here,
    with `workers` CPUs, and stopped at the end)."""

    def __init__(self, address: str, workers: int | None):
        try:
            import ray
        except ImportError:
            raise ExoctlError("--ray needs Ray: pip install 'exoctl[studies]'") from None
        self._ray = ray
        self._started_here = not ray.is_initialized()
        if self._started_here:
            try:
                if address == "local":
                    # Ray starts its workers at nice 15 (its raylet's worker_niceness), as
                    # background work: here they are the study, and any other work on the machine
                    # would take their share (measured: each case twice as long beside a nice-19
                    # build).
                    os.environ.setdefault("RAY_worker_niceness", "0")
                    ray.init(
                        address="local",
                        num_cpus=workers or os.cpu_count(),
                        include_dashboard=False,
                        _node_ip_address="127.0.0.1",
                        log_to_driver=False,
                        logging_level=logging.ERROR,
                    )
                else:
                    ray.init(address=address, log_to_driver=False, logging_level=logging.ERROR)
            except Exception as e:  # Ray raises ConnectionError, ValueError, RuntimeError, ...
                ray.shutdown()
                raise ExoctlError(
                    f"--ray {address}: cannot start or reach the cluster: "
                    f"{(str(e).strip().splitlines() or [type(e).__name__])[0]}"
                ) from None
        self.workers = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        # A lost actor (a killed worker, a lost node) is restarted and its batch retried by Ray.
        actor = ray.remote(num_cpus=1, max_restarts=2, max_task_retries=2)(CaseRunner)
        self._actors = [actor.remote() for _ in range(self.workers)]
        self._idle = list(self._actors)
        self._busy: dict[ObjectRef, ActorHandle] = {}  # the worker of each batch in flight

    def submit(self, scenario, cases):
        actor = self._idle.pop()  # execute() keeps at most one batch per worker in flight
        ref = actor.run.remote(scenario, cases)
        self._busy[ref] = actor
        return ref

    def wait(self, pending):
        ready, _ = self._ray.wait(list(pending), num_returns=1)
        ref = ready[0]
        self._idle.append(self._busy.pop(ref))
        try:
            return ref, self._ray.get(ref)
        except self._ray.exceptions.RayActorError as e:
            raise WorkerLost(f"a Ray actor died ({str(e).splitlines()[0]})") from None

    def close(self):
        for actor in self._actors:
            self._ray.kill(actor)
        if self._started_here:
            self._ray.shutdown()


def execute(scenario: str, cases: list[dict], cases_dir: Path, pool, progress) -> dict:
    """Run `cases` (dicts with key, overrides, faults) on `pool`; write each result as it comes.

    Returns counts {done, failed, diverged}. Raises WorkerLost after writing every finished case.
    """
    queue = list(cases)
    pending = {}
    means = []
    counts = {"done": 0, "failed": 0, "diverged": 0}
    per_worker_round = [queue.pop(0) for _ in range(min(pool.workers, len(queue)))]
    for case in per_worker_round:
        pending[pool.submit(scenario, [case])] = [case]
    while pending:
        handle, results = pool.wait(pending)
        del pending[handle]
        for result in results:
            write_case(cases_dir, result)
            counts["done"] += 1
            counts[result["status"]] = counts.get(result["status"], 0) + 1
            means.append(result["wall_time_s"])
            progress(counts)
        if queue:
            mean = sum(means) / len(means)
            size = max(
                1, min(math.ceil(BATCH_S / max(mean, 1e-6)), math.ceil(len(queue) / pool.workers))
            )
            batch, queue = queue[:size], queue[size:]
            pending[pool.submit(scenario, batch)] = batch
    return counts


def write_case(cases_dir: Path, result: dict) -> None:
    """DIR/cases/KEY.json, whole or not at all."""
    with replaced_atomically(cases_dir / f"{result['key']}.json") as tmp:
        tmp.write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")


def read_cases(cases_dir: Path) -> dict[str, dict]:
    """Every finished case of a study folder, by key."""
    out = {}
    for path in sorted(cases_dir.glob("*.json")):
        out[path.stem] = json.loads(path.read_text())
    return out


def progress_bar(total: int, already: int, stream=sys.stderr):
    """Cases done / failed and the estimated time left, on one line."""
    started = time.time()

    def show(counts: dict):
        done = counts["done"]
        elapsed = time.time() - started
        left = (total - already - done) * elapsed / done if done else float("nan")
        width = 30
        filled = int(width * (already + done) / total) if total else width
        bad = counts.get("failed", 0) + counts.get("diverged", 0)
        eta = "--" if math.isnan(left) else f"{left:.0f} s"
        stream.write(
            f"\r[{'#' * filled}{'.' * (width - filled)}] {already + done}/{total} done, "
            f"{bad} failed, {elapsed:.0f} s, ETA {eta}   "
        )
        stream.flush()
        if already + done >= total:
            stream.write("\n")

    return show
