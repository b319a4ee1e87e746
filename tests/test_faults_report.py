"""The faults section of the report (issue 17): it renders from a small real sweep, the numbers
on the page are the runs', and its verdict says what its tables say."""

from __future__ import annotations

import io
import re
from pathlib import Path

import pandas as pd
import pytest

import analysis.report
from analysis import faults
from analysis.load import Results, load
from analysis.render import Block, to_markdown
from analysis.report import write_report
from batch import parse_sweep, run_sweep
from batch.sweep import load_sweep

ROOT = Path(__file__).resolve().parents[1]
# The shipped sweep's grid, at sizes small enough to run in seconds.
TINY = """
seeds = 1
time_limit = 60.0
[parameters]
n_agents = [4, 8]
formation = ["wedge", "line", "column"]
arrival = "random"
arrival_interval = 2.0
latency_model = "uniform"
failures = [0, 1]
fail_target = ["random", "leader", "left_end", "right_end", "newcomer"]
fail_at = ["rest", "assembly"]
loss = [0.0, 0.1]

[[exclude]]
failures = 0
fail_target = ["leader", "left_end", "right_end", "newcomer"]

[[exclude]]
failures = 0
fail_at = "assembly"
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """A tiny faults sweep, run here."""
    out = tmp_path_factory.mktemp("faults")
    outcome = run_sweep(parse_sweep(TINY, "tiny"), out, workers=1, progress=False)
    assert outcome.failed == 0
    return out


#: What the report's growth part was given (it is tested in tests/test_analysis.py; here the
#: a quick stand-in takes its place, so that this file runs in seconds).
GIVEN: list[Results] = []


def growth_part(results: Results, folder: str | Path, out: Path) -> list[Block]:
    """The stand-in for analysis.report.build: a title and what it was given."""
    GIVEN.append(results)
    return [Block("h1", "growth"), Block("p", f"{len(results.runs)} runs from {folder}")]


@pytest.fixture(scope="module")
def page(folder, tmp_path_factory) -> str:
    """The report of the tiny sweep, as Markdown."""
    out = tmp_path_factory.mktemp("report")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(analysis.report, "build", growth_part)
        return write_report(folder, out).read_text(encoding="utf-8")


def section_table(page: str, heading: str) -> pd.DataFrame:
    """The Markdown table under a heading of the page, read back into a frame."""
    lines = page.split(f"## {heading}\n", 1)[1].strip().splitlines()
    rows = []
    for line in lines:
        if not line.startswith("|"):
            break
        if not re.fullmatch(r"\|[-:| ]+\|", line):  # (the rule under the header)
            rows.append("|".join(cell.strip() for cell in line.strip("|").split("|")))
    return pd.read_csv(io.StringIO("\n".join(rows)), sep="|", na_values=["—"])


def expected_cells(runs: pd.DataFrame) -> pd.DataFrame:
    """The per-cell numbers computed straight from the runs (not by analysis.faults)."""
    faulty = runs[runs["failures"] > 0]
    healed = faulty["at_rest"] & (faulty["violations"] == "") & (faulty["partitions"] == 0)
    faulty = faulty.assign(healed=healed)
    grouped = faulty.groupby(faults.CELL)
    table = pd.DataFrame(
        {
            "runs": grouped.size(),
            "healed": grouped["healed"].sum(),
            "heal time, mean": grouped["heal_time"].mean(),
            "messages, mean": grouped["messages_total"].mean(),
        }
    ).reset_index()
    rest = table[table["fail_at"] == "rest"].drop(columns="fail_at")
    table = table.merge(rest, on=[k for k in faults.CELL if k != "fail_at"], suffixes=("", "_r"))
    table["extra messages against rest"] = table["messages, mean"] - table["messages, mean_r"]
    return table


def test_the_shipped_sweep_covers_every_target_both_moments_and_both_losses():
    sweep = load_sweep(ROOT / "batch/sweeps/faults.toml")
    points = [dict(spec.params) for spec in sweep.runs()]
    faulty = [p for p in points if p["failures"] > 0]
    assert {p["fail_target"] for p in faulty} == set(faults.TARGETS)
    assert {p["fail_at"] for p in faulty} == {"rest", "assembly"}
    assert {p["loss"] for p in faulty} == {0.0, 0.1}
    assert max(p["n_agents"] for p in points) == 256
    assert {p["formation"] for p in points} == set(faults.SHAPES)


def test_the_section_renders_from_a_real_sweep_with_the_runs_numbers(folder, page):
    assert "## Faults at any moment: verdict" in page
    runs = load(folder).runs
    shown = section_table(page, "Faults at any moment: per target, shape, loss, moment and n")
    want = expected_cells(runs)
    assert len(shown) == len(want) == 2 * 3 * 2 * 2 * len(faults.TARGETS)
    merged = shown.merge(want, on=faults.CELL, suffixes=("", "_want"))
    assert len(merged) == len(want)
    for column in ("runs", "healed", "heal time, mean", "messages, mean"):
        assert merged[column].to_numpy() == pytest.approx(
            merged[f"{column}_want"].to_numpy(), abs=1e-3, nan_ok=True
        ), column
    extra = merged["extra messages against rest"]
    assert extra.to_numpy() == pytest.approx(
        merged["extra messages against rest_want"].to_numpy(), abs=2e-3
    )
    assert (merged.loc[merged["fail_at"] == "rest", "extra messages against rest"] == 0).all()


def test_the_verdict_on_the_page_is_the_one_the_tables_give(folder, page):
    results = load(folder)
    found = faults.verdict(results)
    for line in found.lines():
        assert line in page
    summary = faults.summary_table(results)
    assembly = summary[summary["fail_at"] == "assembly"]
    assert found.runs == assembly["runs"].sum() == 2 * 3 * len(faults.TARGETS) * 2
    assert found.healed == assembly["healed"].sum()
    assert found.partitions == assembly["partitions"].sum()
    assert found.silently_wrong == assembly["silently wrong"].sum()
    said = f"{found.healed} of {found.runs} runs healed"
    assert said in found.findings[0]
    if found.silently_wrong == 0 and found.errors == 0:
        assert found.conclusion.startswith("So no run ended silently wrong")
    else:
        assert found.conclusion.startswith(f"So {found.silently_wrong} runs ended wrong")


def test_the_rest_of_the_report_is_about_the_fault_free_runs(folder, page):
    (given,) = GIVEN
    runs = given.runs
    assert len(runs) == 2 * 3  # the fault-free runs without loss: sizes and shapes, one seed
    assert (runs["failures"] == 0).all() and (runs["loss"] == 0).all()
    assert set(given.joins["run_key"]) == set(runs["run_key"])
    assert page.index("# growth") < page.index("## Faults at any moment")


def synthetic(outcome: str) -> Results:
    """Two cells of made-up runs, the assembly run ending as told: healed, partition or wrong."""
    rows = []
    for fail_at, messages in (("rest", 100.0), ("assembly", 130.0)):
        rows.append(
            {
                "run_key": fail_at,
                "seed": 0,
                "fail_target": "leader",
                "formation": "wedge",
                "loss": 0.0,
                "fail_at": fail_at,
                "n_agents": 8,
                "failures": 1,
                "leaves": 0,
                "at_rest": True,
                "violations": "",
                "partitions": 0,
                "heal_time": 4.0,
                "heal_time_max": 4.0,
                "messages_total": messages,
                "heal_messages": 9,
                "rejoin_messages": 0,
                "dissolved": 0,
                "heals": 1,
                "heals_local": 1,
                "heals_reassembly": 0,
                "heal_during": "rest" if fail_at == "rest" else "join",
                "repair": "heal",
            }
        )
    if outcome == "partition":
        rows[1].update(partitions=2, violations="one_leader: 2 leaders")
    elif outcome == "wrong":
        rows[1].update(violations="one_leader: 2 leaders")
    return Results(pd.DataFrame(rows), pd.DataFrame(), pd.DataFrame())


@pytest.mark.parametrize(
    ("outcome", "healed", "partitions", "wrong", "opening"),
    [
        ("healed", 1, 0, 0, "So no run ended silently wrong"),
        ("partition", 0, 1, 0, "So no run ended silently wrong"),
        ("wrong", 0, 0, 1, "So 1 runs ended wrong without reporting a partition"),
    ],
)
def test_each_outcome_is_counted_where_it_belongs(outcome, healed, partitions, wrong, opening):
    results = synthetic(outcome)
    found = faults.verdict(results)
    assert (found.healed, found.partitions, found.silently_wrong) == (healed, partitions, wrong)
    assert found.conclusion.startswith(opening)
    cells = faults.cell_table(results).set_index("fail_at")
    assert cells.loc["assembly", "extra messages against rest"] == 30.0
    assert cells.loc["assembly", "silently wrong"] == wrong


def test_a_results_folder_without_faults_during_assembly_has_no_faults_section():
    results = synthetic("healed")
    assert faults.applies(results)
    at_rest = results.runs.assign(fail_at="rest")
    assert not faults.applies(Results(at_rest, results.joins, results.errors))


def test_a_cell_without_its_baseline_at_rest_shows_a_dash_not_a_number():
    results = synthetic("healed")
    alone = Results(
        results.runs[results.runs["fail_at"] == "assembly"], results.joins, results.errors
    )
    cells = faults.cell_table(alone)
    assert cells["extra messages against rest"].isna().all()
    found = faults.verdict(alone)
    assert found.runs == 1 and "the largest difference" not in " ".join(found.findings)
    text = to_markdown(faults.blocks(alone))
    shown = section_table(text, "Faults at any moment: per target, shape, loss, moment and n")
    assert shown["extra messages against rest"].isna().all()  # (the page's dash, read back)
    assert shown["messages, mean"].tolist() == [130.0]
