"""Table 4.1, measured in spatial mode (issue 31): the baselines-spatial sweep's section."""

from __future__ import annotations

TINY_SPATIAL = """
description = "a tiny spatial baselines sweep"
seeds = 1
[parameters]
mode = "spatial"
protocol = ["thesis", "assigned", "friends", "templates"]
n_agents = [4, 6]
"""


def test_the_spatial_table_is_the_runs_means(tmp_path):
    from analysis import table41
    from analysis.load import load
    from analysis.render import to_markdown
    from batch.runner import run_sweep
    from batch.sweep import parse_sweep

    outcome = run_sweep(parse_sweep(TINY_SPATIAL, "tiny"), str(tmp_path / "out"), progress=False)
    assert outcome.failed == 0
    results = load(tmp_path / "out")
    runs = results.runs
    table = table41.spatial_table(runs)
    assert set(table["method"]) == set(table41.METHODS)
    for method in table41.METHODS:
        row = table[table["method"] == method].iloc[0]
        mine = runs[(runs["protocol"] == method) & (runs["n_agents"] == 6)]
        for column, title, _ in table41.QUANTITIES[1:]:
            assert row[f"{title} at n = 6"] == round(mine[column].mean(), 1), column
    lines = table41.verdict(runs)
    assert any(line.startswith("Spatial mode, ") for line in lines)
    assert lines[-1].startswith("Where the thesis's protocol loses: ")
    text = to_markdown(table41.blocks(results, tmp_path))
    assert "Measured in spatial mode" in text
    assert table41.thesis_only(results).runs["protocol"].eq("thesis").all()


def test_the_whole_report_is_written_for_a_spatial_results_folder(tmp_path):
    """It raised KeyError 'quantity': spatial runs have no arrival policy, so no growth fit."""
    from analysis.report import write_report
    from batch.runner import run_sweep
    from batch.sweep import parse_sweep

    outcome = run_sweep(parse_sweep(TINY_SPATIAL, "tiny"), str(tmp_path / "out"), progress=False)
    assert outcome.failed == 0
    write_report(tmp_path / "out", tmp_path / "report")
    text = (tmp_path / "report" / "report.md").read_text(encoding="utf-8")
    assert "Measured in spatial mode" in text and "## Verdict" in text
