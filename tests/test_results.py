"""The README's results table is the one benchmarks/results.py last wrote (issue 26, part 6): the
table is rendered again from docs/results.json (the command's output file, no scenario is run)
and compared with README.md, so a number typed into the table by hand, or a table left behind
by a newer run, fails."""

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _results_module():
    spec = importlib.util.spec_from_file_location("results", ROOT / "benchmarks" / "results.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_table_is_the_one_results_py_wrote():
    results = _results_module()
    written = json.loads(results.RESULTS.read_text())
    assert written["commit"] and written["date"]
    assert set(written["scenarios"]) == set(results.SCENARIOS)
    assert results.readme_block(results.README.read_text()) == results.table(written)


def test_a_changed_number_is_seen():
    results = _results_module()
    written = json.loads(results.RESULTS.read_text())
    before = results.table(written)
    written["scenarios"]["lexos-reaching"]["position_rmse_mm"] *= 1.01
    assert results.table(written) != before


def test_the_readme_shows_the_figures_results_py_copied():
    results = _results_module()
    block = results.readme_block(results.README.read_text())
    for _, _, target, _ in results.FIGURES:
        assert f"(docs/figures/{target})" in block
        assert (ROOT / "docs" / "figures" / target).is_file()
