"""The report's and the notebooks' plots, drawn on axes handed in or on new
`matplotlib.figure.Figure` objects (never pyplot, never a backend choice).

Growth plots are log-log with guide lines ∝ n and ∝ n²; counts that grow linearly or stay
constant (balance maneuvers) are drawn on linear axes, where those shapes read as what they are.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib.ticker
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from analysis import balance
from analysis.growth import TITLES
from analysis.load import Results

#: One colour per arrival policy, kept across every figure (colour-blind safe).
POLICY_COLOURS = {
    "random": "#0072B2",
    "leader": "#000000",
    "left_end": "#E69F00",
    "right_end": "#009E73",
    "alternate_ends": "#CC79A7",
}
#: Markers and dashes per policy, so that series that coincide stay visible.
POLICY_STYLE = {
    "random": ("o", "-"),
    "leader": ("s", "--"),
    "left_end": ("^", "-."),
    "right_end": ("v", ":"),
    "alternate_ends": ("D", "-"),
}
GUIDE_COLOUR = "#999999"


def policy_label(policy: str) -> str:
    """'alternate ends' for 'alternate_ends'."""
    return policy.replace("_", " ")


def _means(runs: pd.DataFrame, column: str) -> pd.DataFrame:
    stats = runs.groupby("n_agents")[column].agg(["mean", "std", "count"])
    stats["half"] = 1.96 * stats["std"].fillna(0.0) / np.sqrt(stats["count"])
    return stats


def guide_lines(ax: Axes, n: np.ndarray, y_ref: float, exponents: tuple[int, ...] = (1, 2)) -> None:
    """Dotted lines ∝ n^j through (max n, y_ref), labelled, for reading a log-log slope."""
    n = np.asarray(sorted(set(n)), dtype=float)
    top = n.max()
    for j, style in zip(exponents, (":", "--", "-."), strict=False):
        label = {0: "constant", 1: "∝ n", 2: "∝ n²"}.get(j, f"∝ n^{j}")
        ax.plot(n, y_ref * (n / top) ** j, ls=style, lw=1.0, color=GUIDE_COLOUR, label=label)


def draw_growth(ax: Axes, runs: pd.DataFrame, column: str, policies: list[str]) -> None:
    """Per-n means of one quantity per policy (95% intervals over seeds), log-log, with the
    guides ∝ n and ∝ n² through the policies' geometric mean at the largest n."""
    tops = []
    for policy in policies:
        stats = _means(runs[runs["arrival"] == policy], column)
        stats = stats[stats["mean"] > 0]
        if stats.empty:
            continue
        marker, dash = POLICY_STYLE[policy]
        ax.errorbar(
            stats.index,
            stats["mean"],
            yerr=stats["half"],
            marker=marker,
            ls=dash,
            ms=6,
            mfc="none",
            lw=1.2,
            capsize=2,
            color=POLICY_COLOURS[policy],
            label=policy_label(policy),
        )
        tops.append(float(stats["mean"].iloc[-1]))
    if tops:
        guide_lines(ax, runs["n_agents"].to_numpy(), float(np.exp(np.mean(np.log(tops)))))
    ax.set_xscale("log", base=2)
    ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.set_yscale("log")
    ax.set_xlabel("number of agents n")
    ax.grid(True, which="both", color="#EEEEEE")


def _formation_panels(count: int) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=(4.6 * count, 4.2))
    return fig, np.atleast_1d(fig.subplots(1, count, sharey=True))


def growth_figure(results: Results, column: str, unit: str) -> Figure | None:
    """One quantity against n, log-log, one panel per formation (None if it is 0 everywhere)."""
    runs = results.runs
    formations = [f for f in results.formations if (runs[runs["formation"] == f][column] > 0).any()]
    if not formations:
        return None
    fig, axes = _formation_panels(len(formations))
    for ax, formation in zip(axes, formations, strict=True):
        draw_growth(ax, runs[runs["formation"] == formation], column, results.policies)
        ax.set_title(formation)
    axes[0].set_ylabel(unit)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=7, frameon=False)
    fig.suptitle(f"{TITLES[column]} (means, 95% intervals over seeds; log-log)")
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return fig


def draw_counts(ax: Axes, runs: pd.DataFrame, column: str, policies: list[str]) -> None:
    """Balance maneuvers (or leader reassignments) against n on linear axes: run means as
    markers, and each policy's closed form as a line where there is one."""
    for policy in policies:
        sel = runs[runs["arrival"] == policy]
        if sel.empty:
            continue
        stats = _means(sel, column)
        marker, dash = POLICY_STYLE[policy]
        colour = POLICY_COLOURS[policy]
        ax.errorbar(
            stats.index,
            stats["mean"],
            yerr=stats["half"],
            marker=marker,
            ls="none",
            ms=6,
            mfc="none",
            capsize=2,
            color=colour,
            label=policy_label(policy),
        )
        formation = str(sel["formation"].iloc[0])
        text = balance.formula(formation, policy)
        if text is not None:
            grid = np.arange(int(stats.index.min()), int(stats.index.max()) + 1)
            values = [balance.closed_form(formation, policy, int(n)) for n in grid]
            ax.plot(grid, values, ls=dash, lw=1.0, color=colour, label=f"{text}")
    ax.set_xlabel("number of agents n")
    ax.grid(True, color="#EEEEEE")


def balance_figure(results: Results) -> Figure | None:
    """Balance maneuvers and leader reassignments against n per policy (wedge; linear axes)."""
    runs = results.runs
    formation = next((f for f in ("wedge", "line") if f in results.formations), None)
    if formation is None:
        return None
    part = runs[runs["formation"] == formation]
    fig = Figure(figsize=(11, 4.6))
    axes = fig.subplots(1, 2, sharey=True)
    for ax, column in zip(axes, balance.COUNTS, strict=True):
        draw_counts(ax, part, column, results.policies)
        ax.set_title(f"{TITLES[column]} ({formation})")
    axes[0].set_ylabel("count per run")
    handles, labels = axes[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    fig.legend(unique.values(), unique.keys(), loc="lower center", ncol=4, frameon=False)
    fig.suptitle("markers: run means (95% intervals over seeds); lines: the closed forms")
    fig.tight_layout(rect=(0, 0.16, 1, 1))
    return fig


def draw_per_join(ax: Axes, joins: pd.DataFrame, fit: pd.Series | None, policies: list[str]):
    """Messages of each join against the formation's size m (linear axes), with the fitted line."""
    for policy in policies:
        means = joins[joins["arrival"] == policy].groupby("size_before")["messages"].mean()
        if means.empty:
            continue
        ax.plot(
            means.index,
            means.to_numpy(),
            POLICY_STYLE[policy][0],
            ms=3,
            mfc="none",
            color=POLICY_COLOURS[policy],
            label=policy_label(policy),
        )
    if fit is not None:
        xs = np.array([joins["size_before"].min(), joins["size_before"].max()])
        ax.plot(
            xs,
            fit["intercept"] + fit["slope"] * xs,
            color="#CC3311",
            lw=1.5,
            label=f"fit {fit['slope']:.3f}·m + {fit['intercept']:.2f}",
        )
    ax.set_xlabel("formation size m at the join (members)")
    ax.grid(True, color="#EEEEEE")


def per_join_figure(results: Results, per_join: pd.DataFrame) -> Figure | None:
    """The cost of one join against the size of the formation it joins, a panel per formation."""
    joins = results.joins
    if joins.empty:
        return None
    fig, axes = _formation_panels(len(results.formations))
    for ax, formation in zip(axes, results.formations, strict=True):
        row = per_join[per_join["formation"] == formation]
        fit = None if row.empty else row.iloc[0]
        draw_per_join(ax, joins[joins["formation"] == formation], fit, results.policies)
        ax.set_title(formation)
        ax.legend(fontsize=7, frameon=False)
    axes[0].set_ylabel("messages caused by the join")
    fig.suptitle("the cost of one join against the size of the formation it joins")
    fig.tight_layout()
    return fig


def draw_windows(ax: Axes, fits: pd.DataFrame, quantities: list[str]) -> None:
    """Each quantity's exponent against the fitted window n ≥ w (lowest to highest over the
    groups), so that one sees it settle."""
    windows = [c for c in fits.columns if c.startswith("k(n>=")]
    xs = np.arange(len(windows))
    for i, column in enumerate(quantities):
        part = fits[fits["quantity"] == column]
        if part.empty:
            continue
        low, high = part[windows].min().to_numpy(), part[windows].max().to_numpy()
        colour = f"C{i}"
        ax.fill_between(xs, low, high, color=colour, alpha=0.25, lw=0)
        ax.plot(xs, (low + high) / 2, marker="o", color=colour, label=TITLES[column])
    for k in (1.0, 2.0):
        ax.axhline(k, color=GUIDE_COLOUR, lw=1.0, ls="--")
    ax.set_xticks(xs, [w.replace("k(n>=", "n ≥ ").rstrip(")") for w in windows])
    ax.set_xlabel("window of the fit")
    ax.set_ylabel("exponent k (band: lowest to highest over formations and policies)")
    ax.grid(True, color="#EEEEEE")


def save(fig: Figure, out: Path, stem: str) -> str:
    """Write fig as stem.png and stem.svg in out, each by an atomic rename; the PNG's name."""
    for suffix in (".png", ".svg"):
        fd, tmp = tempfile.mkstemp(suffix=suffix, dir=out)
        os.close(fd)
        try:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
            os.replace(tmp, out / f"{stem}{suffix}")
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return f"{stem}.png"
