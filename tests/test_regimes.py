"""Both arrival regimes in one results folder (issue 31): the main sections fit the joins that
came one at a time, and a section of its own fits the concurrent runs."""

from __future__ import annotations

import pytest

BOTH = """
description = "joins one at a time and concurrent"
seeds = 1
[parameters]
n_agents = [16, 32, 64, 128]
formation = ["wedge", "line"]
arrival = ["random", "right_end"]
sequential = [true, false]
arrival_interval = 1.0
"""


@pytest.fixture(scope="module")
def both_regimes_report(tmp_path_factory):
    from analysis.report import write_report
    from batch.runner import run_sweep
    from batch.sweep import parse_sweep

    folder = tmp_path_factory.mktemp("both")
    outcome = run_sweep(parse_sweep(BOTH, "both"), str(folder / "out"), progress=False)
    assert outcome.failed == 0
    write_report(folder / "out", folder / "report")
    return folder, (folder / "report" / "report.md").read_text(encoding="utf-8")


def test_the_concurrent_runs_have_a_section_of_their_own_after_the_main_ones(both_regimes_report):
    from analysis.report import CONCURRENT_TITLE

    _, text = both_regimes_report
    main, _, concurrent = text.partition(f"## {CONCURRENT_TITLE}")
    assert concurrent, "no section for the concurrent runs"
    assert main.index("## Verdict") < len(main)
    assert "16 runs in which a newcomer arrives every 1 time units" in concurrent
    assert "16 runs from" in main  # (the main fits: the 16 runs one at a time, not all 32)
    main_rest = next(line for line in main.splitlines() if line.startswith("- Time to rest"))
    assert "one at a time" in main_rest
    rest = next(line for line in concurrent.splitlines() if line.startswith("- Time to rest"))
    assert "the joins overlap" in rest and "linear, so the claim holds" in rest


def test_one_regime_is_reported_as_before():
    import pandas as pd

    from analysis.load import Results
    from analysis.report import by_regime

    runs = pd.DataFrame({"run_key": ["a", "b"], "sequential": [True, True]})
    results = Results(runs, pd.DataFrame(), pd.DataFrame())
    assert by_regime(results) == (results, None)
    both = Results(runs.assign(sequential=[True, False]), pd.DataFrame(), pd.DataFrame())
    one, other = by_regime(both)
    assert list(one.runs["run_key"]) == ["a"] and list(other.runs["run_key"]) == ["b"]
