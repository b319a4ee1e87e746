"""The report: growth of each cost with n, the fits, and the verdict on the linear-complexity claim.

Everything in it is computed from the results folder; no number or sentence is written in by
hand. The report is built in a staging folder and moved into place only once it is whole, so a
failure leaves nothing behind and an earlier report stays as it was.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from analysis import faults, plots, spatial, table41
from analysis.figures import CAPTIONS, write_figures
from analysis.fits import LEVEL
from analysis.growth import QUANTITIES
from analysis.load import Results, load
from analysis.render import Block, to_html, to_markdown
from analysis.rule import RULE
from analysis.tables import Tables, compute
from analysis.verdict import verdict

TITLE = "Balance counts, leader reassignments and message complexity"
CONCURRENT_TITLE = "Concurrent arrivals: the same costs when joins overlap"
FAULTS_TITLE = "Faults: healed, time to heal, messages and partitions"
WINDOW_QUANTITIES = (
    "messages_total",
    "messages_per_agent",
    "max_messages_per_agent",
    "time_to_rest",
)


def summary_table(results: Results) -> pd.DataFrame:
    """Mean of every quantity per formation, arrival policy and n."""
    columns = [q for q, _, _ in QUANTITIES] + ["joins_left", "joins_right", "shape_error_max"]
    keys = ["formation", "arrival", "n_agents"]
    table = results.runs.groupby(keys)[columns].mean().reset_index().round(2)
    table.insert(3, "seeds", results.runs.groupby(keys).size().values)
    return table


def _describe(tables: Tables, folder: str | Path) -> str:
    runs = tables.results.runs
    text = (
        f"{len(runs)} runs from {str(folder)!r} ({len(tables.results.errors)} failed, "
        f"{int((runs['violations'] != '').sum())} with an invariant broken), n = "
        f"{runs['n_agents'].min()} to {runs['n_agents'].max()}, formations "
        f"{', '.join(tables.results.formations)}, arrival policies "
        f"{', '.join(tables.results.policies)}, {runs['seed'].nunique()} seeds."
    )
    if tables.deterministic:
        text += (
            f" Arrival policies {', '.join(tables.deterministic)} gave the same outcome for "
            "every seed (only random arrivals draw which member a newcomer meets; the seed "
            "otherwise only places each newcomer at its first contact, which no cost depends "
            "on), so each of their runs is counted once: their exponents come from one run per "
            "n, with the regression's interval over n, not an interval over repeated copies."
        )
    return text


def _figure(fig: Figure | None, out: Path, stem: str, caption: str) -> list[Block]:
    if fig is None:
        return []
    return [Block("figure", caption, image=plots.save(fig, out, stem))]


def _window_figure(tables: Tables) -> Figure | None:
    if tables.fits.empty:
        return None  # (no growth was fitted: spatial runs have no arrival policy to group by)
    fig = Figure(figsize=(7.5, 4.6))
    ax = fig.subplots()
    plots.draw_windows(ax, tables.fits, list(WINDOW_QUANTITIES))
    ax.legend(fontsize=8, frameon=False)
    ax.set_title("the exponent settles as the fit moves to larger n")
    fig.tight_layout()
    return fig


def build(results: Results, folder: str | Path, out: Path) -> list[Block]:
    """Compute everything and return the report's blocks (figures are written into out)."""
    tables = compute(results)
    found = verdict(tables)
    blocks = [
        Block("h1", TITLE),
        Block("p", _describe(tables, folder)),
        Block("h2", "Verdict"),
        Block("p", found.quote),
        Block("list", items=found.findings),
        Block("p", found.conclusion),
        Block("h2", "How growth is named"),
        Block(
            "p",
            f"{RULE} The main fits use n ≥ {tables.main_start} (the largest sizes: at small n "
            "the lower-order terms of the costs bend the log-log line), one fit per formation "
            f"and arrival policy. Their {LEVEL:.0%} intervals are a bootstrap that redraws whole "
            "seeds where the seeds differ, and the regression's interval over n where one run "
            "stands for all seeds. The same rule names every growth in this report and in the "
            "notebooks.",
        ),
        Block("h2", "Growth exponents"),
        Block(
            "p",
            "Per quantity: the exponent k over n ≥ "
            f"{tables.main_start}, lowest and highest over the formations and arrival policies, "
            "the fastest growth among them (the worst case, which the verdict judges), and k "
            "over each window n ≥ w, so that one sees where it settles.",
        ),
        Block("table", table=tables.summary.round(3)),
        *_figure(_window_figure(tables), out, "windows", "the exponent against the window"),
        Block("h2", "Balance maneuvers and leader reassignments, per arrival policy"),
        Block(
            "p",
            "The arrival order decides the balance counts, so they are fitted per policy "
            "(pooled, one-sided and alternating arrivals would mix a linear and a constant "
            "count). Where the order pins the count down, the closed form is checked against "
            "every run. "
            + (
                "Every run reassigned the leader once per balance maneuver."
                if tables.reassignments_equal_balances
                else "Some runs reassigned the leader without a balance (failures or leaves)."
            ),
        ),
        Block("table", table=tables.balance.round(3)),
        Block("table", table=tables.closed_forms),
        *_figure(
            plots.balance_figure(results), out, "balance", "balance counts against n, per policy"
        ),
    ]
    if not tables.per_join.empty:
        blocks += [
            Block("h2", "Messages per join against the formation size"),
            Block("table", table=tables.per_join.round(3)),
            *_figure(
                plots.per_join_figure(tables.collapsed, tables.per_join),
                out,
                "per_join",
                "messages per join against the size m",
            ),
        ]
    blocks += [
        Block("h2", "The laws a, a·n and a·n² compared"),
        Block(
            "p",
            "For each quantity's formation and policy with the highest k, Akaike's criterion of "
            "y = a, y = a·n and y = a·n² on the main fit's log-log points (ΔAIC: above the "
            "best law). On log axes the criterion always prefers the law whose exponent is "
            "nearest k, so it agrees with the rule: where k lies within the rule's tolerance of "
            "that law, they name the same growth.",
        ),
        Block("table", table=tables.laws.round(2)),
        Block("h2", "Growth with n, by arrival policy"),
        Block(
            "p",
            "Log-log axes with guide lines ∝ n and ∝ n² through the policies' mean at the "
            "largest n: a cost that runs parallel to a guide grows as that power.",
        ),
    ]
    for column, title, unit in QUANTITIES:
        figure = plots.growth_figure(results, column, unit)
        blocks += _figure(figure, out, f"growth_{column}", title)
    blocks.append(Block("h2", "The thesis's figures, redrawn from runs of this model"))
    for path in write_figures(out / "thesis", frames_every=4.0):
        blocks.append(Block("figure", CAPTIONS[path.name], image=f"thesis/{path.name}"))
    blocks += [
        Block("h2", "Exponents per formation, arrival policy and window"),
        Block("table", table=tables.fits.drop(columns=["title"]).round(3)),
        Block("h2", "Means per formation, arrival policy and n"),
        Block("table", table=summary_table(results)),
    ]
    return blocks


def _nearest_existing(path: Path) -> Path:
    path = path.absolute()
    while not path.exists():
        path = path.parent
    return path


def _move_into(staging: Path, out: Path) -> None:
    """Move what staging holds into out, file by file (atomic renames), keeping other files;
    the files get the permissions of any new file (temporary files are private)."""
    mask = os.umask(0)
    os.umask(mask)
    out.mkdir(parents=True, exist_ok=True)
    for source in sorted(staging.rglob("*")):
        if source.is_dir():
            continue
        target = out / source.relative_to(staging)
        target.parent.mkdir(parents=True, exist_ok=True)
        os.chmod(source, 0o666 & ~mask)
        os.replace(source, target)


def by_regime(results: Results) -> tuple[Results, Results | None]:
    """The runs the main sections fit (joins one at a time, where there are any) and, when the
    sweep holds both arrival regimes, the concurrent runs apart (issue 31)."""
    runs = results.runs
    if "sequential" not in runs or runs["sequential"].nunique() < 2:
        return results, None
    one_at_a_time = runs["sequential"].astype(bool)
    return results.subset(runs[one_at_a_time]), results.subset(runs[~one_at_a_time])


def concurrent_blocks(results: Results) -> list[Block]:
    """The section of the concurrent runs: their own fits and verdict, beside the main ones."""
    tables = compute(results)
    found = verdict(tables)
    runs = results.runs
    intervals = ", ".join(f"{v:g}" for v in sorted(runs["arrival_interval"].unique()))
    return [
        Block("h2", CONCURRENT_TITLE),
        Block(
            "p",
            f"{len(runs)} runs in which a newcomer arrives every {intervals} time units "
            "whatever is in flight, so joins, balances and their waves overlap. The main "
            "sections above fit the joins that came one at a time; here the same fits and the "
            "same rule, over these runs alone.",
        ),
        Block("list", items=found.findings),
        Block("p", found.conclusion),
        Block("table", table=tables.summary.round(3)),
    ]


def _blocks(results: Results, folder: str | Path, staging: Path) -> list[Block]:
    """The report of a scripted sweep: growth and fits, with the baselines' and faults' parts."""
    measured = table41.blocks(results, staging) if table41.applies(results) else []
    rest = table41.thesis_only(results) if measured else results
    rest, concurrent = by_regime(rest)
    faulty = faults.applies(results)
    if faulty:  # (issue 17: the fault runs have a section of their own)
        measured += faults.blocks(results)
        rest = faults.fault_free(rest)
    if faulty and rest.runs["n_agents"].nunique() < 2:  # no growth to fit: the section
        blocks = [Block("h1", FAULTS_TITLE), Block("p", faults.describe(results, folder))]
    else:
        blocks = build(rest, folder, staging)
    blocks[2:2] = measured  # (issue 16: after the title and the description)
    if concurrent is not None:
        blocks += concurrent_blocks(concurrent)
    return blocks


def write_report(folder: str | Path, out: str | Path) -> Path:
    """Write report.md, report.html and the figures into out; return the Markdown's path.

    Nothing is written when the folder holds no results or anything fails on the way.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} is a file, not a folder")
    results = load(folder)
    if results.runs.empty:
        raise ValueError(f"{str(folder)!r} holds no finished runs yet")
    staging = Path(tempfile.mkdtemp(prefix=".report-", dir=_nearest_existing(out)))
    try:
        # (issue 25: a spatial sweep of the thesis's protocol has a report of its own; a
        # spatial sweep of the baselines is Table 4.1's, measured in spatial mode)
        if spatial.applies(results) and not table41.applies(results):
            blocks = [Block("h1", spatial.TITLE), *spatial.blocks(results, staging)[1:]]
        else:
            blocks = _blocks(results, folder, staging)
        (staging / "report.md").write_text(to_markdown(blocks), encoding="utf-8")
        (staging / "report.html").write_text(to_html(blocks), encoding="utf-8")
        _move_into(staging, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return out / "report.md"
