"""Population studies: many simulated users, controllers and faults (`exoctl study`).

A study file declares a base scenario, factors and a design (exoctl.studies.design); `run`
expands the cases, runs the ones not yet done (local processes or Ray, exoctl.studies.execute)
and writes the study folder:

    study.json      what the study is (a folder holds one study; rerunning it resumes)
    cases/KEY.json  one finished case: status, error, wall time, its full metrics
    cases.parquet   one row per case: factors, scalar metrics, status, wall time, seed, command
    report.html     distributions, factor importance, worst cases, projected cluster time
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from exoctl.errors import ConfigError
from exoctl.files import TEMPORARY_SUFFIX, replaced_atomically
from exoctl.studies.design import Case, Study, expand, list_studies, load
from exoctl.studies.execute import LocalPool, RayPool, WorkerLost, execute, progress_bar, read_cases

__all__ = ["Case", "Study", "expand", "list_studies", "load", "run", "WorkerLost"]


def run(
    study: Study,
    out: Path,
    workers: int | None = None,
    ray: str | None = None,
    progress: bool = True,
) -> dict:
    """Run every case of `study` not yet in `out`; write the table and the report.

    Returns {"cases", "ran", "skipped", "counts", "parquet", "report"}. Raises WorkerLost (after
    writing every finished case and the table of them) when a worker died.
    """
    from exoctl.studies import report

    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    out = Path(out)
    _prepare(out, study)
    cases = expand(study)
    finished = read_cases(out / "cases")
    todo = [c for c in cases if c.key not in finished]
    counts = {"done": 0, "failed": 0, "diverged": 0}
    lost = None
    started = time.perf_counter()
    if todo:
        show = (
            progress_bar(len(cases), len(cases) - len(todo)) if progress else (lambda counts: None)
        )
        pool = RayPool(ray, workers) if ray else LocalPool(workers or os.cpu_count() or 1)
        try:
            counts = execute(study.scenario, [_job(c) for c in todo], out / "cases", pool, show)
        except WorkerLost as e:
            lost = e
        finally:
            pool.close()
    elapsed = time.perf_counter() - started
    results = read_cases(out / "cases")
    table = report.write_table(study, cases, results, out / "cases.parquet")
    path = report.write_html(study, cases, results, table, out / "report.html")
    if lost is not None:
        raise lost
    ran = [results[c.key] for c in todo if c.key in results]
    wall = sum(r["wall_time_s"] for r in ran)
    return {
        "cases": len(cases),
        "ran": len(todo),
        "skipped": len(cases) - len(todo),
        "counts": counts,
        "elapsed_s": elapsed,
        "case_wall_s": wall,
        "overhead_fraction": 1.0 - sum(r["sim_wall_s"] for r in ran) / wall if wall > 0 else None,
        "modelled_stability": sum(1 for r in table if r["outside_stability"] is not None),
        "outside_stability": report.outside_rows(table),
        "parquet": out / "cases.parquet",
        "report": path,
    }


def _job(case: Case) -> dict:
    return {"key": case.key, "overrides": list(case.overrides), "faults": list(case.faults)}


def _prepare(out: Path, study: Study) -> None:
    """The study folder, created or checked to hold this same study."""
    parent = out.parent if str(out.parent) else Path(".")
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder")
    if not parent.is_dir():
        raise ConfigError(f"--out {out}: folder {parent} does not exist")
    identity = json.dumps(study.identity(), indent=1, sort_keys=True) + "\n"
    marker = out / "study.json"
    if out.is_dir() and any(out.iterdir()):
        if not marker.is_file() or marker.read_text() != identity:
            raise ConfigError(
                f"--out {out}: holds another study or other files; choose an empty or new folder"
            )
    try:
        (out / "cases").mkdir(parents=True, exist_ok=True)
        for stale in (out / "cases").glob(f".*{TEMPORARY_SUFFIX}"):  # a case killed while written
            stale.unlink()
        if not marker.is_file():
            with replaced_atomically(marker) as tmp:
                tmp.write_text(identity)
    except OSError as e:
        raise ConfigError(f"--out {out}: {e.strerror}") from None
