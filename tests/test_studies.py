"""exoctl.studies: design against scipy.stats.qmc, bad study files, identical cases whichever way
they run (one process, two, a real local Ray cluster), resume, failing cases."""

from __future__ import annotations

import math
import os
import textwrap
from pathlib import Path

import numpy as np
import pytest

from exoctl import cli, studies
from exoctl.studies import design

# Eight short cases: 2 methods x 4 people; one reach of 0.25 s and a 0.05 s hold each.
SMALL = """
[study]
description = "test"
scenario = "exoul7-admittance"
set = ["task.targets_mm=[[40.0, 20.0, 30.0]]", "task.move_time_s=0.25", "task.hold_s=0.05"]

[design]
sampling = "lhs"
cases = 8
seed = 11

[[factors]]
name = "method"
key = "task.methods"
values = [["pid-admittance"], ["position-hold"]]

[[factors]]
name = "height_percentile"
key = "human.height_percentile"
uniform = [5.0, 95.0]

[[factors]]
name = "co_contraction"
key = "human.co_contraction"
uniform = [0.0, 1.0]

[[factors]]
name = "Kp_scale"
key = "controller.Kp"
scale = true
uniform = [0.8, 1.2]

[report]
group_by = "method"
metrics = ["interaction_force_rms_n.{method}.forearm_sensor"]
"""
MACHINE_COLUMNS = ("wall_time_s", "sim_wall_s")


def write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def table(folder: Path) -> list[dict]:
    import pyarrow.parquet as pq

    rows = pq.read_table(folder / "cases.parquet").to_pylist()
    return [{k: v for k, v in r.items() if k not in MACHINE_COLUMNS} for r in rows]


# ----------------------------------------------------------------------------- the design
def test_lhs_samples_are_scipys_and_map_through_the_population(tmp_path):
    from scipy.stats import norm, qmc

    study = studies.load(str(write(tmp_path, SMALL)))
    expected = qmc.LatinHypercube(d=3, seed=11).random(4)
    np.testing.assert_array_equal(design.unit_samples(study), expected)
    cases = studies.expand(study)
    assert [c.factors["method"] for c in cases] == [["pid-admittance"], ["position-hold"]] * 4
    for case in cases:
        u = expected[case.sample]
        percentile = 5.0 + 90.0 * u[0]
        assert case.factors["height_percentile"] == pytest.approx(percentile, abs=1e-9)
        sets = dict(s.split("=", 1) for s in case.overrides)
        # de Leva scaled by a male stature of mean 1.75 m, SD 0.07 m (REFERENCE.md), by hand:
        assert float(sets["plant.human.height_m"]) == pytest.approx(
            1.75 + 0.07 * norm.ppf(percentile / 100), abs=1e-9
        )
        c = u[1]
        k, b = 100.0 * 10.0**c, 5.0 * 10.0**c
        assert float(sets["plant.human.K_m"]) == pytest.approx(k, rel=1e-10)
        assert float(sets["plant.human.T_m"]) == pytest.approx(math.sqrt(0.554 / k), rel=1e-10)
        assert float(sets["plant.human.xi_m"]) == pytest.approx(
            b / (2 * math.sqrt(0.554 * k)), rel=1e-10
        )
        scale = 0.8 + 0.4 * u[2]
        kp = [float(v) for v in sets["controller.Kp"].strip("[]").split(",")]
        np.testing.assert_allclose(
            kp, np.array([2000.0] * 3 + [60.0] * 3 + [30.0]) * scale, rtol=1e-10
        )
    # The two methods of one sample meet the same person with the same seed.
    assert cases[0].seed == cases[1].seed != cases[2].seed
    assert len({c.key for c in cases}) == 8


def test_sobol_samples_are_scipys(tmp_path):
    from scipy.stats import qmc

    study = studies.load(str(write(tmp_path, SMALL.replace('"lhs"', '"sobol"'))))
    np.testing.assert_array_equal(
        design.unit_samples(study), qmc.Sobol(d=3, scramble=True, seed=11).random(4)
    )


def test_shipped_studies_load_and_expand():
    assert set(studies.list_studies()) == {
        "exoul7-admittance-population",
        "lexos-force-position-faults",
    }
    lexos = studies.load("lexos-force-position-faults")
    cases = studies.expand(lexos)
    assert len(cases) == 64
    faults = {c.factors["fault"]: c.faults for c in cases[:8]}
    assert faults["none"] == ()
    spike = [c for c in cases if c.factors["fault"] == "force-spike"][0]
    assert spike.faults == (f"force-spike@{spike.factors['fault_time_s']!r}",)
    sets = dict(s.split("=", 1) for s in spike.overrides)
    assert float(sets["controller.Kd"]) == pytest.approx(
        10.0 * spike.factors["Kd_scale"], rel=1e-11
    )
    assert spike.command("lexos-force-position").startswith(
        "exoctl run lexos-force-position --set task.repetitions=1 --set "
    )


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda s: s.replace("seed = 11", "seed = 11\nbogus = 1"), "design.bogus: unknown key"),
        (lambda s: s.replace("cases = 8", "cases = 7"), "7 cases is not a multiple of the 2"),
        (lambda s: s.replace('"lhs"', '"sobol"').replace("cases = 8", "cases = 6"), "power of 2"),
        (
            lambda s: s.replace("uniform = [5.0, 95.0]", "uniform = [5.0, 100.0]"),
            "strictly between 0 and 100",
        ),
        (lambda s: s.replace("uniform = [0.8, 1.2]", "uniform = [1.2, 0.8]"), "low < high"),
        (
            lambda s: s.replace('key = "controller.Kp"', 'key = "controller.Kq"'),
            "controller.Kq is not a key of the scenario",
        ),
        (
            lambda s: s.replace('"human.co_contraction"', '"human.stubbornness"'),
            "unknown derived key",
        ),
        (
            lambda s: s.replace(
                'values = [["pid-admittance"], ["position-hold"]]',
                'values = [["pid-admittance"], ["none"]]',
            ),
            "task.methods: expected items from",
        ),
        (
            lambda s: s.replace('"task.move_time_s=0.25"', '"task.move_time_s=0.01"'),
            "must be >= 0.1",
        ),
        (
            lambda s: (
                s
                + "\n[[factors]]\nname = 'method'\nkey = 'plant.human.tremor_hz'\nvalues = [1.0]\n"
            ),
            "unique",
        ),
        (lambda s: s.replace("[design]", "[desing]"), "desing: unknown table"),
        (lambda s: s.replace("[[factors]]", "[[factors]", 1), "malformed TOML"),
    ],
)
def test_bad_study_file_one_line_exit_2(tmp_path, capsys, edit, message):
    path = write(tmp_path, edit(SMALL))
    assert cli.main(["study", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "out").exists()


def test_the_unedited_small_study_is_valid(tmp_path):
    assert len(studies.expand(studies.load(str(write(tmp_path, SMALL))))) == 8


def test_bad_command_line_exit_2(tmp_path, capsys):
    path = write(tmp_path, SMALL)
    assert cli.main(["study", str(path), "--out", str(tmp_path / "o"), "--cases", "0"]) == 2
    assert cli.main(["study", "no-such-study", "--out", str(tmp_path / "o")]) == 2
    assert cli.main(["study", str(path), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "x").write_text("")
    assert cli.main(["study", str(path), "--out", str(tmp_path / "other")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 4 and all(line.startswith("exoctl: error: ") for line in lines)


# ----------------------------------------------------------------------------- running
@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("one")
    path = write(tmp, SMALL)
    assert (
        cli.main(["study", str(path), "--out", str(tmp / "out"), "--workers", "1", "--quiet"]) == 0
    )
    return path, tmp / "out"


def test_one_worker_writes_every_case(one_worker):
    path, out = one_worker
    rows = table(out)
    assert [r["case"] for r in rows] == list(range(8))
    assert all(r["status"] == "ok" and r["error"] is None for r in rows)
    # Each case's row has its metric and the line that reproduces it.
    first = rows[0]
    assert first["metric.interaction_force_rms_n.pid-admittance.forearm_sensor"] > 0
    assert first["metric.interaction_force_rms_n.position-hold.forearm_sensor"] is None
    assert first["command"].startswith(
        "exoctl run exoul7-admittance --set 'task.targets_mm=[[40.0, 20.0, 30.0]]'"
    )
    assert len(list((out / "cases").glob("*.json"))) == 8
    html = (out / "report.html").read_text()
    assert (
        "Worst cases" in html and "projected" in html.lower() and "data:image/png;base64," in html
    )


def test_a_worst_case_reruns_to_the_same_metric(one_worker, tmp_path):
    """The reproduction line of a case, run by `exoctl run`, gives the case's metric."""
    import json
    import shlex

    path, out = one_worker
    row = table(out)[3]
    words = shlex.split(row["command"])
    assert words[:3] == ["exoctl", "run", "exoul7-admittance"]
    assert cli.main(words[1:] + ["--out", str(tmp_path / "rerun"), "--quiet"]) == 0
    metrics = json.loads((tmp_path / "rerun" / "metrics.json").read_text())
    method = json.loads(row["factor.method"])[0]
    assert (
        metrics["interaction_force_rms_n"][method]["forearm_sensor"]
        == row[f"metric.interaction_force_rms_n.{method}.forearm_sensor"]
    )


def test_two_workers_give_identical_rows(one_worker, tmp_path):
    path, out = one_worker
    assert (
        cli.main(["study", str(path), "--out", str(tmp_path / "two"), "--workers", "2", "--quiet"])
        == 0
    )
    assert table(tmp_path / "two") == table(out)


def test_resume_runs_only_the_missing_cases(one_worker, tmp_path, capsys):
    import shutil

    path, out = one_worker
    copy = tmp_path / "resumed"
    shutil.copytree(out, copy)
    files = sorted((copy / "cases").glob("*.json"))
    for f in files[:3]:
        f.unlink()  # as if the study had been interrupted before these three
    half_written = (
        copy / "cases" / f".{files[0].name}.k1ll3d.tmp"
    )  # as a SIGKILL mid-write leaves it
    half_written.write_text('{"key": ')
    kept = {f.name: f.stat().st_mtime_ns for f in files[3:]}
    capsys.readouterr()
    assert cli.main(["study", str(path), "--out", str(copy), "--workers", "1", "--quiet"]) == 0
    assert "8 cases: 3 run now (0 failed, 0 diverged), 5 already done" in capsys.readouterr().out
    assert {f.name: f.stat().st_mtime_ns for f in files[3:]} == kept
    assert not half_written.exists()
    assert table(copy) == table(out)
    assert cli.main(["study", str(path), "--out", str(copy), "--workers", "1", "--quiet"]) == 0
    assert "0 run now" in capsys.readouterr().out


def test_a_raising_case_is_recorded_as_failed(tmp_path):
    # A start at (0.9, 0.9, 0.9) m passes the scenario's validation but lies far beyond the L-Exos's
    # reach (its reaching points are ~0.5 m from the shoulder): the path's inverse kinematics
    # raises.
    path = write(
        tmp_path,
        """
        [study]
        scenario = "lexos-reaching"
        set = ["task.repetitions=1", "task.move_time_s=0.2", "task.hold_s=0.0", "task.settle_s=0.1"]
        [design]
        cases = 4
        [[factors]]
        name = "start_mm"
        key = "task.start_mm"
        values = [[225.0, 663.0, 117.0], [900.0, 900.0, 900.0]]
        """,
    )
    assert (
        cli.main(["study", str(path), "--out", str(tmp_path / "out"), "--workers", "2", "--quiet"])
        == 0
    )
    rows = table(tmp_path / "out")
    assert [r["factor.start_mm"] for r in rows] == [
        "[225.0, 663.0, 117.0]",
        "[900.0, 900.0, 900.0]",
    ] * 2
    assert [r["status"] for r in rows] == ["ok", "failed"] * 2
    assert rows[1]["error"].startswith(
        "IKError: point 0 [0.9, 0.9, 0.9] m of the path is out of reach"
    ), rows[1]
    assert rows[0]["metric.position_rmse_m"] > 0 and rows[1]["metric.position_rmse_m"] is None
    assert "2 failed" in (tmp_path / "out" / "report.html").read_text()


@pytest.fixture
def no_ray_left():
    """Whatever happens, no Ray process of this test outlives it."""
    import psutil
    import ray

    before = {p.pid for p in psutil.Process().children(recursive=True)}
    try:
        yield
    finally:
        ray.shutdown()
        # shutdown() asks the processes to end and returns; on a loaded machine the raylet took
        # longer than that to go (CI under two other builds). What is still there after 30 s
        # was left behind: killed, and the test fails.
        started = [p for p in psutil.Process().children(recursive=True) if p.pid not in before]
        _, survivors = psutil.wait_procs(started, timeout=30)
        for p in survivors:
            p.kill()
        assert not survivors, f"Ray processes left behind: {[p.name() for p in survivors]}"


def test_a_local_ray_cluster_gives_identical_rows(one_worker, tmp_path, no_ray_left):
    path, out = one_worker
    assert (
        cli.main(
            [
                "study",
                str(path),
                "--out",
                str(tmp_path / "ray"),
                "--ray",
                "local",
                "--workers",
                "2",
                "--quiet",
            ]
        )
        == 0
    )
    assert table(tmp_path / "ray") == table(out)
    import ray

    assert not ray.is_initialized()  # --ray local stops the cluster it started
    assert os.path.isfile(tmp_path / "ray" / "report.html")


def test_a_local_ray_cluster_runs_its_cases_at_the_callers_priority(no_ray_left, monkeypatch):
    # Ray's own default starts workers 15 nice levels down: beside any other work they lost half
    # their time (BENCHMARKS.md, issue 15).
    import ray

    from exoctl.studies.execute import RayPool

    monkeypatch.delenv("RAY_worker_niceness", raising=False)
    pool = RayPool("local", 1)
    try:
        niceness = ray.remote(num_cpus=0)(lambda: os.nice(0))
        assert ray.get(niceness.remote()) == os.nice(0)
    finally:
        pool.close()


def _default_sigint():
    """SIGINT unblocked and at its default disposition, as a shell starts a command: the child
    would otherwise inherit whatever the libraries of earlier tests left in this process (in the
    full suite, the interrupted study once ran to its end)."""
    import signal

    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_keeps_the_finished_cases_and_a_rerun_resumes(tmp_path):
    """A real interruption: SIGINT to the running `exoctl study` once some cases are written."""
    import signal
    import subprocess
    import sys
    import time

    # Longer cases than SMALL's, and 16 of them: batches hold ~1 s of work (execute.BATCH_S), and
    # the batch in flight when the signal lands is finished, so on an idle machine (0.3 s a case,
    # batches of 4) the 8 cases of SMALL were all done before the parent stopped.
    total = 16
    path = write(
        tmp_path,
        SMALL.replace('"task.move_time_s=0.25"', '"task.move_time_s=1.5"').replace(
            "cases = 8", f"cases = {total}"
        ),
    )
    folder = tmp_path / "interrupted"
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "exoctl.cli",
            "study",
            str(path),
            "--out",
            str(folder),
            "--workers",
            "1",
            "--quiet",
        ],
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=_default_sigint,
    )
    try:
        deadline = time.time() + 120
        while len(list((folder / "cases").glob("*.json"))) < 2 and time.time() < deadline:
            time.sleep(0.02)
        os.killpg(process.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the process group
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    kept = {p.name: p.stat().st_mtime_ns for p in (folder / "cases").glob("*.json")}
    assert process.returncode == 130, err
    assert "interrupted; the finished cases are kept" in err and err.count("\n") == 1, err
    assert 2 <= len(kept) < total
    summary = studies.run(studies.load(str(path)), folder, workers=1, progress=False)
    assert (summary["ran"], summary["skipped"]) == (total - len(kept), len(kept))
    assert {name: (folder / "cases" / name).stat().st_mtime_ns for name in kept} == kept
    assert [r["status"] for r in table(folder)] == ["ok"] * total


def test_the_people_outside_their_gains_stability_boundary_are_named(tmp_path, capsys):
    """Two people on the PID admittance: the nominal arm (critical K_m 1016 N/m, 7.5x its
    135 N/m) and one of 3000 N/m, beyond that boundary (exoctl design stability)."""
    path = write(
        tmp_path,
        """
        [study]
        description = "stability"
        scenario = "exoul7-admittance"
        set = ["task.methods=['pid-admittance']", "task.targets_mm=[[40.0, 20.0, 30.0]]",
               "task.move_time_s=0.1", "task.hold_s=0.05"]

        [design]
        sampling = "lhs"
        cases = 2
        seed = 1

        [[factors]]
        name = "K_m"
        key = "plant.human.K_m"
        values = [135.0, 3000.0]
        """,
    )
    out = tmp_path / "out"
    assert cli.main(["study", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "coupled stability: 1 of 2 modelled cases outside their gains' boundary" in printed
    rows = table(out)
    assert [r["outside_stability"] for r in rows] == [False, True]
    assert f"  case 1: {rows[1]['command']}" in printed and "K_m=3000.0" in rows[1]["command"]
    assert rows[0]["metric.coupled_stability.K_m_margin"] > 1
    page = (out / "report.html").read_text()
    assert "1 of 2 modelled cases" in page
    # The person beyond the boundary has no critical K_m above its own, hence no margin: said in
    # words, never "nan".
    assert rows[1]["metric.coupled_stability.K_m_margin"] is None
    outside = page.split("<h2>Coupled stability</h2>")[1].split("</ul>")[0]
    assert (
        "<li>case 1 (" in outside
        and "K_m margin: beyond the boundary: unstable at this person&#x27;s own K_m: " in outside
    )
    assert "nan" not in outside
