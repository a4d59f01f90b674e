"""Every block benchmarks/results.py writes (issue 26, part 6) is the one it last wrote: each is
rendered again from docs/results.json (the command's output file, no scenario is run) and
compared with its document, so a number typed into the README's table, its seed-000 claims or
BENCHMARKS.md's E1-E4 tables by hand, or a block left behind by a newer run, fails."""

import copy
import importlib.util
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _module(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def results():
    return _module("results")


@pytest.fixture(scope="module")
def written(results):
    return json.loads(results.RESULTS.read_text())


def test_every_block_is_the_one_results_py_wrote(results, written):
    assert written["commit"] and written["date"]
    assert set(written["scenarios"]) == set(results.SCENARIOS)
    assert set(written["variants"]) == set(results.VARIANTS) == set(written["variants_provenance"])
    assert len(results.BLOCKS) == 6
    for (document, begin, end), render in results.BLOCKS:
        assert results.block(document.read_text(), begin, end) == render(written), document.name


def test_every_premise_and_experiment_was_run(results, written):
    seed000 = written["seed000"]
    assert set(seed000["experiments"]) == set(results.premise.EXPERIMENTS)
    for runs in seed000["experiments"].values():
        assert set(runs) == set(results.premise.PREMISES)
    assert set(seed000["mechanisms"]) == set(results.premise.MECHANISMS)


def test_a_changed_number_is_seen(results, written):
    before = results.table(written)
    changed = copy.deepcopy(written)
    changed["scenarios"]["lexos-reaching"]["position_rmse_mm"] *= 1.01
    assert results.table(changed) != before


@pytest.mark.parametrize(
    "experiment, path",
    [
        ("steady", ("steady", "pid-admittance", -1, "fused_force_n")),
        ("offsets", ("offset_slope", "impedance-filter", "slope_n_per_m")),
        ("tuning", ("designs", "yu2011-stiffness", "peak_fused_force_n")),
        ("matched", ("sweep", "pid-admittance", 2, "force_rms_motion_n")),
    ],
)
def test_a_changed_seed000_number_is_seen_in_the_benchmarks_tables(
    results, written, experiment, path
):
    seed000 = copy.deepcopy(written["seed000"])
    before = results.seed000_tables(seed000)
    node = seed000["experiments"][experiment]["mass-1.2"]  # a row of BENCHMARKS.md only
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] *= 1.5
    assert results.seed000_tables(seed000) != before


def _seed000_with(written, pid_fused, hold_fused):
    seed000 = copy.deepcopy(written["seed000"])
    for method, value in (("pid-admittance", pid_fused), ("position-hold", hold_fused)):
        entries = seed000["experiments"]["steady"]["plain"]["steady"][method]
        max(entries, key=lambda e: e["offset_m"])["fused_force_n"] = value
    return seed000


def test_e1_is_reproduced_just_under_1_percent_of_the_hold_and_not_at_it(results, written):
    assert "**reproduced** for the fused force" in results.seed000_readme(
        _seed000_with(written, 0.0999, 10.0)
    )
    assert "**not reproduced** (1 % of the position hold's" in results.seed000_readme(
        _seed000_with(written, 0.1001, 10.0)
    )


def _seed000_with_slopes(written, pid_slope, filter_slope):
    seed000 = copy.deepcopy(written["seed000"])
    fits = seed000["experiments"]["offsets"]["plain"]["offset_slope"]
    fits["position-hold"]["predicted_n_per_m"] = 100.0
    fits["impedance-filter"]["predicted_n_per_m"] = 50.0
    fits["pid-admittance"]["slope_n_per_m"] = pid_slope
    fits["impedance-filter"]["slope_n_per_m"] = filter_slope
    return seed000


@pytest.mark.parametrize(
    "pid_slope, filter_slope, verdict",
    [
        (0.99, 5.01, "| **reproduced** (criterion"),
        (-0.99, 5.01, "| **reproduced** (criterion"),
        (1.01, 5.01, "| **not reproduced** (criterion"),
        (-1.01, 5.01, "| **not reproduced** (criterion"),
        (0.99, 4.99, "| **not reproduced** (criterion"),
    ],
)
def test_e2_criterion_on_both_sides_of_its_bounds(
    results, written, pid_slope, filter_slope, verdict
):
    assert verdict in results.seed000_readme(_seed000_with_slopes(written, pid_slope, filter_slope))


def test_the_readme_shows_the_figures_results_py_copied(results):
    document, begin, end = results.TABLE
    text = results.block(document.read_text(), begin, end)
    for _, _, target, _ in results.FIGURES:
        assert f"(docs/figures/{target})" in text
        assert (ROOT / "docs" / "figures" / target).is_file()


def test_write_blocks_replaces_only_the_blocks(results, written, tmp_path, monkeypatch):
    documents = {}
    blocks = []
    for (document, begin, end), render in results.BLOCKS:
        copy_path = tmp_path / document.name
        if copy_path not in documents.values():
            copy_path.write_text(f"before\n{begin}\nstale 1.23 N\n{end}\nafter\n")
        else:
            copy_path.write_text(copy_path.read_text() + f"{begin}\nstale\n{end}\n")
        documents[document] = copy_path
        blocks.append(((copy_path, begin, end), render))
    monkeypatch.setattr(results, "BLOCKS", tuple(blocks))
    results.write_blocks(written)
    for (path, begin, end), render in blocks:
        text = path.read_text()
        assert text.startswith("before\n") and "stale" not in text
        assert results.block(text, begin, end) == render(written)
    assert not list(tmp_path.glob("*.partial"))


def test_a_premise_run_is_reused_written_whole_and_lost_on_failure(tmp_path):
    premise = _module("admittance_premise")
    calls = []

    def evaluate():
        calls.append(1)
        return {"never": float("inf"), "force_n": 1.5}

    first = premise.cached(tmp_path / "a", False, evaluate)
    assert set(first["provenance"]) == {"commit", "date"}
    assert {k: v for k, v in first.items() if k != "provenance"} == {"never": None, "force_n": 1.5}
    assert premise.cached(tmp_path / "a", True, lambda: pytest.fail("reran")) == first
    premise.cached(tmp_path / "a", False, evaluate)
    assert len(calls) == 2

    def stopped():
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        premise.cached(tmp_path / "b", False, stopped)
    assert not (tmp_path / "b" / "metrics.json").exists()


def test_the_premise_command_refuses_an_unknown_premise(capsys):
    premise = _module("admittance_premise")
    assert premise.main(["--premises", "plain,masses-0.8"]) == 2
    err = capsys.readouterr().err
    assert err == "admittance_premise: unknown experiment or premise masses-0.8\n"


@pytest.mark.parametrize("on_mm, verdict", [(2.49, "**reproduced**"), (2.51, "**not reproduced**")])
def test_the_feedthrough_claim_on_both_sides_of_its_bound(results, written, on_mm, verdict):
    seed000 = copy.deepcopy(written["seed000"])
    runs = seed000["mechanisms"]["exoul7-admittance-feedthrough"]
    runs["on"]["task_position_error_max_m"]["position-hold"] = on_mm / 1000
    runs["off"]["task_position_error_max_m"]["position-hold"] = 0.025
    assert f"{verdict} (our criterion: under 10 % of the distance without it)" in (
        results.seed000_readme(seed000)
    )


# The README's results section with every block taken out: what is left is typed by hand. A
# measured number there (a value with a unit) would go stale; the Safety bullet's numbers are
# `exoctl safety sweep`'s (BENCHMARKS.md), not this command's.
MEASURED = re.compile(r"(?<![\w.])\d+(\.\d+)?(e-?\d+)? ?(N m|N|mm|ms|s|J|N/m|%|Hz|rad/s)(?![\w/])")


def _hand_typed_results_section(results) -> str:
    text = results.README.read_text()
    section = text[
        text.index("## Results of the shipped scenarios") : text.index("## What is here")
    ]
    theorem1 = results.THEOREM1_README[1]
    section = section[: section.index("- **Safety.**")] + section[section.index(theorem1) :]
    for (document, begin, end), _ in results.BLOCKS:
        if document == results.README:
            section = section[: section.index(begin)] + section[section.index(end) + len(end) :]
    return section


def test_no_measured_number_in_the_readmes_results_is_typed_by_hand(results):
    left = _hand_typed_results_section(results)
    assert MEASURED.findall(left) == []
    # the check sees one: the same text with a number typed in
    assert MEASURED.search(left + " the hold moved 22.2 mm") is not None
    assert MEASURED.search(left + " 0.05 N") is not None


def test_a_changed_variant_number_is_seen_in_each_prose_block(results, written):
    for render, key, field in (
        (results.seed003_readme, "fp-offset", "force_rmse_n"),
        (results.seed003_readme, "fp-model-observer", "force_rmse_n"),
        (results.seed003_readme, "reaching-model-gravity", "position_rmse_mm"),
    ):
        changed = copy.deepcopy(written)
        changed["variants"][key][field] *= 1.5
        assert render(changed) != render(written), key
    changed = copy.deepcopy(written)
    changed["variants"]["admittance-x10"]["force_rms_n"]["pid-admittance"]["handle_sensor"] *= 1.5
    assert results.interaction_readme(changed) != results.interaction_readme(written)
    changed = copy.deepcopy(written)
    changed["workspace_gains"]["exo-ul7"]["Kp"] *= 1.5
    assert results.theorem1_readme(changed) != results.theorem1_readme(written)


@pytest.mark.parametrize(
    "time_s, verdict", [(0.999, "meets t_b"), (1.0, "meets t_b"), (1.001, "misses t_b by 0.001 s")]
)
def test_the_finite_time_verdict_on_both_sides_of_t_b(results, written, time_s, verdict):
    changed = copy.deepcopy(written)
    assert changed["settings"]["lexos-force-position.controller.tbg_convergence_time_s"] == 1.0
    changed["variants"]["fp-offset"]["position_convergence_time_s"] = time_s
    assert f"it {verdict}" in results.seed003_readme(changed)


@pytest.mark.parametrize("force_n, word", [(0.0499, "within"), (0.0501, "over")])
def test_the_offset_start_force_on_both_sides_of_the_target(results, written, force_n, word):
    changed = copy.deepcopy(written)
    assert changed["settings"]["lexos-force-position.targets.force_rmse_n"] == 0.05
    changed["variants"]["fp-offset-L3"]["force_rmse_n"] = force_n
    assert f"{word} the 0.05 N target" in results.seed003_readme(changed)


def test_the_ranking_of_the_pid_admittance_at_each_cuff(results):
    forces = {
        "pid-admittance": {"upper_arm_sensor": 2.0, "forearm_sensor": 1.0, "handle_sensor": 1.5},
        "impedance-filter": {"upper_arm_sensor": 1.0, "forearm_sensor": 2.0, "handle_sensor": 1.0},
        "position-hold": {"upper_arm_sensor": 1.5, "forearm_sensor": 3.0, "handle_sensor": 2.0},
    }
    assert results._ranking(forces, "pid-admittance") == (
        "highest of the 3 at the upper-arm cuff; lowest of the 3 at the forearm cuff; "
        "middle of the 3 at the handle cuff"
    )
