"""The report: growth of each cost with n, the fits, and the verdict on the linear-complexity claim.

Everything in it is computed from the results folder; no number or sentence is written in by
hand.
"""

from __future__ import annotations

import html
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np
import pandas as pd

from analysis.fits import linear_or_quadratic, power_law, straight_line
from analysis.load import Results, load

#: One colour per arrival policy, kept across every figure (colour-blind safe).
POLICY_COLOURS = {
    "random": "#0072B2",
    "leader": "#000000",
    "left_end": "#E69F00",
    "right_end": "#009E73",
    "alternate_ends": "#CC79A7",
}
#: The quantities whose growth with n the report fits: column, title, unit.
QUANTITIES = (
    ("messages_total", "total messages to assemble the formation", "messages"),
    ("messages_per_agent", "messages per agent", "messages per agent"),
    ("max_messages_per_agent", "busiest agent's load", "messages received"),
    ("time_to_rest", "time to rest", "time (message latency = 1)"),
    ("balance_maneuvers", "balance maneuvers", "maneuvers"),
    ("leader_reassignments", "leader reassignments", "reassignments"),
)
#: Markers and dashes per policy, so that series that coincide stay visible.
POLICY_STYLE = {
    "random": ("o", "-"),
    "leader": ("s", "--"),
    "left_end": ("^", "-."),
    "right_end": ("v", ":"),
    "alternate_ends": ("D", "-"),
}
VERDICT_QUANTITIES = (
    "messages_total",
    "messages_per_agent",
    "max_messages_per_agent",
    "time_to_rest",
)


@dataclass
class Block:
    """One piece of the report: a heading, a paragraph, a table or a figure."""

    kind: str  # h1, h2, p, table, figure
    text: str = ""
    table: pd.DataFrame | None = None
    image: str = ""


def upper_sizes(runs: pd.DataFrame, keep: int = 4) -> int:
    """The smallest n of the fits: the largest `keep` sizes (lower-order terms bias small n)."""
    sizes = sorted(runs["n_agents"].unique())
    return int(sizes[max(0, len(sizes) - keep)])


def fit_growth(results: Results, seed: int = 0) -> pd.DataFrame:
    """Power-law fits of every quantity against n (largest sizes): per formation and policy."""
    rows: list[dict[str, Any]] = []
    runs = results.runs[results.runs["n_agents"] >= upper_sizes(results.runs)]
    for column, title, _ in QUANTITIES:
        groups = [("all", "all", runs)]
        for formation in results.formations:
            part = runs[runs["formation"] == formation]
            groups.append((formation, "all", part))
            for policy in results.policies:
                groups.append((formation, policy, part[part["arrival"] == policy]))
        for formation, policy, part in groups:
            values = part[column].astype(float)
            if (values > 0).sum() < 2 or part.loc[values > 0, "n_agents"].nunique() < 2:
                continue
            fit = power_law(part["n_agents"], values, part["seed"], seed=seed)
            rows.append(
                {
                    "quantity": column,
                    "title": title,
                    "formation": formation,
                    "arrival": policy,
                    "exponent": fit.exponent,
                    "low": fit.low,
                    "high": fit.high,
                    "growth": fit.growth,
                    "r2": fit.r2,
                    "points": fit.points,
                }
            )
    return pd.DataFrame(rows)


def fit_per_join(results: Results, seed: int = 0) -> pd.DataFrame:
    """Messages of one join against the formation's size at that join: a line per formation."""
    rows = []
    joins = results.joins
    for formation in ["all", *results.formations]:
        part = joins if formation == "all" else joins[joins["formation"] == formation]
        if part["size_before"].nunique() < 2:
            continue
        fit = straight_line(part["size_before"], part["messages"], part["seed"], seed=seed)
        big = part[part["size_before"] >= part["size_before"].max() / 8]
        power = power_law(big["size_before"], big["messages"], big["seed"], seed=seed)
        rows.append(
            {
                "formation": formation,
                "exponent": power.exponent,
                "exponent_low": power.low,
                "exponent_high": power.high,
                "slope": fit.slope,
                "slope_low": fit.slope_low,
                "slope_high": fit.slope_high,
                "intercept": fit.intercept,
                "intercept_low": fit.intercept_low,
                "intercept_high": fit.intercept_high,
                "r2": fit.r2,
                "joins": fit.points,
            }
        )
    return pd.DataFrame(rows)


def compare_models(results: Results) -> pd.DataFrame:
    """Linear against quadratic in n for the pooled verdict quantities (per-n means)."""
    rows = []
    for column in VERDICT_QUANTITIES:
        means = results.runs.groupby("n_agents")[column].mean()
        if len(means) < 3:
            continue
        choice = linear_or_quadratic(means.index.to_numpy(), means.to_numpy())
        rows.append(
            {
                "quantity": column,
                "aic_linear": choice.aic_linear,
                "aic_quadratic": choice.aic_quadratic,
                "better": choice.better,
                "n² coefficient": choice.quadratic_coefficient,
            }
        )
    return pd.DataFrame(rows)


def _pooled(fits: pd.DataFrame, column: str) -> pd.Series | None:
    rows = fits[(fits["quantity"] == column) & (fits["formation"] == "all")]
    return None if rows.empty else rows.iloc[0]


def _fit_text(row: pd.Series) -> str:
    return f"n^{row['exponent']:.2f} (95% CI {row['low']:.2f} to {row['high']:.2f})"


def verdict(fits: pd.DataFrame, per_join: pd.DataFrame) -> list[str]:
    """The verdict on 'computational complexity is linear in the number of agents', from fits."""
    names = {q: t for q, t, _ in QUANTITIES}
    linear, other = [], []
    for column in VERDICT_QUANTITIES:
        row = _pooled(fits, column)
        if row is None:
            continue
        phrase = f"{names[column]} grows as {_fit_text(row)}, {row['growth']}"
        (linear if row["growth"] == "linear" else other).append(phrase)
    sentences = []
    join = per_join[per_join["formation"] == "all"]
    if not join.empty:
        j = join.iloc[0]
        line_is_linear = j["slope_low"] > 0 and j["r2"] > 0.9
        sentences.append(
            f"One join into a formation of m members costs {j['slope']:.3f}·m + "
            f"{j['intercept']:.2f} messages (slope 95% CI {j['slope_low']:.3f} to "
            f"{j['slope_high']:.3f}, R² {j['r2']:.3f}; on log-log axes m^{j['exponent']:.2f}, "
            f"95% CI {j['exponent_low']:.2f} to {j['exponent_high']:.2f}): "
            + ("linear in the formation's size." if line_is_linear else "not a clean line.")
        )
    if linear:
        sentences.append("Linear in the number of agents n: " + "; ".join(linear) + ".")
    if other:
        sentences.append("Not linear in n: " + "; ".join(other) + ".")
    holds = [p.split(" grows")[0] for p in linear]
    fails = [p.split(" grows")[0] for p in other]
    if holds and fails:
        sentences.append(
            "So the thesis's claim that the computational complexity is linear in the number "
            f"of agents holds for {', '.join(holds)}"
            + (" and for a single join" if not join.empty else "")
            + f", but not for {', '.join(fails)}."
        )
    elif holds:
        sentences.append("So the claim of linear complexity holds for every quantity measured.")
    elif fails:
        sentences.append(
            "So the claim of linear complexity holds for none of the whole-formation "
            "quantities measured" + (", only for a single join." if not join.empty else ".")
        )
    return sentences


def _save(fig: plt.Figure, out: Path, stem: str) -> str:
    for suffix in (".png", ".svg"):
        fd, tmp = tempfile.mkstemp(suffix=suffix, dir=out)
        os.close(fd)
        fig.savefig(tmp, dpi=120, bbox_inches="tight")
        os.replace(tmp, out / f"{stem}{suffix}")
    plt.close(fig)
    return f"{stem}.png"


def _formation_panels(formations: list[str]) -> tuple[plt.Figure, np.ndarray]:
    """One panel per formation, side by side, sharing the y axis."""
    fig, axes = plt.subplots(1, len(formations), figsize=(4.6 * len(formations), 4.0), sharey=True)
    return fig, np.atleast_1d(axes)


def figure_growth(results: Results, column: str, title: str, unit: str, out: Path) -> str | None:
    """Per-n means with 95% intervals over seeds, log-log, one panel per formation."""
    runs = results.runs
    formations = [f for f in results.formations if (runs[runs["formation"] == f][column] > 0).any()]
    if not formations:
        return None
    fig, axes = _formation_panels(formations)
    for ax, formation in zip(axes, formations, strict=True):
        part = runs[runs["formation"] == formation]
        for policy in results.policies:
            sel = part[part["arrival"] == policy]
            stats = sel.groupby("n_agents")[column].agg(["mean", "std", "count"])
            stats = stats[stats["mean"] > 0]
            if stats.empty:
                continue
            half = 1.96 * stats["std"].fillna(0) / np.sqrt(stats["count"])
            marker, dash = POLICY_STYLE[policy]
            ax.errorbar(
                stats.index,
                stats["mean"],
                yerr=half,
                marker=marker,
                ls=dash,
                ms=6,
                mfc="none",
                lw=1.2,
                capsize=2,
                color=POLICY_COLOURS[policy],
                label=policy.replace("_", " "),
            )
        ax.set_xscale("log", base=2)
        ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.set_yscale("log")
        ax.set_title(formation)
        ax.set_xlabel("number of agents n")
        ax.grid(True, which="both", color="#EEEEEE")
    axes[0].set_ylabel(unit)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=5, frameon=False, title="arrival policy")
    fig.suptitle(f"{title} (means, 95% intervals over seeds)")
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    return _save(fig, out, f"growth_{column}")


def figure_per_join(results: Results, per_join: pd.DataFrame, out: Path) -> str | None:
    """Messages of each join against the formation's size at that join, with the fitted line."""
    joins = results.joins
    if joins.empty:
        return None
    formations = results.formations
    fig, axes = _formation_panels(formations)
    for ax, formation in zip(axes, formations, strict=True):
        part = joins[joins["formation"] == formation]
        for policy in results.policies:
            sel = part[part["arrival"] == policy]
            means = sel.groupby("size_before")["messages"].mean()
            ax.plot(
                means.index,
                means.to_numpy(),
                POLICY_STYLE[policy][0],
                ms=3,
                mfc="none",
                color=POLICY_COLOURS[policy],
                label=policy.replace("_", " "),
            )
        row = per_join[per_join["formation"] == formation]
        if not row.empty:
            r = row.iloc[0]
            xs = np.array([part["size_before"].min(), part["size_before"].max()])
            ax.plot(
                xs,
                r["intercept"] + r["slope"] * xs,
                color="#CC3311",
                lw=1.5,
                label=f"fit {r['slope']:.2f}·m + {r['intercept']:.1f}",
            )
        ax.set_title(formation)
        ax.set_xlabel("formation size m at the join (members)")
        ax.grid(True, color="#EEEEEE")
        ax.legend(fontsize=7, frameon=False)
    axes[0].set_ylabel("messages caused by the join")
    fig.suptitle("the cost of one join against the size of the formation it joins")
    fig.tight_layout()
    return _save(fig, out, "per_join")


def summary_table(results: Results) -> pd.DataFrame:
    """Mean of every quantity per formation, arrival policy and n."""
    columns = [q for q, _, _ in QUANTITIES] + ["joins_left", "joins_right", "shape_error_max"]
    table = (
        results.runs.groupby(["formation", "arrival", "n_agents"])[columns]
        .mean()
        .reset_index()
        .round(2)
    )
    table.insert(
        3, "seeds", results.runs.groupby(["formation", "arrival", "n_agents"]).size().values
    )
    return table


def build(folder: str | Path, out: Path) -> list[Block]:
    """Compute everything and return the report's blocks (figures are written into out)."""
    results = load(folder)
    if results.runs.empty:
        raise ValueError(f"{str(folder)!r} holds no finished runs yet")
    fits = fit_growth(results)
    per_join = fit_per_join(results)
    blocks = [
        Block("h1", "Balance counts, leader reassignments and message complexity"),
        Block(
            "p",
            f"{len(results.runs)} runs from {str(folder)!r}"
            f" ({len(results.errors)} failed, {int((results.runs['violations'] != '').sum())} "
            f"with an invariant broken), n = {results.runs['n_agents'].min()} to "
            f"{results.runs['n_agents'].max()}, formations {', '.join(results.formations)}, "
            f"arrival policies {', '.join(results.policies)}, "
            f"{results.runs['seed'].nunique()} seeds.",
        ),
        Block("h2", "Verdict"),
        *[Block("p", s) for s in verdict(fits, per_join)],
        Block("h2", "Growth exponents"),
        Block(
            "p",
            "Least squares of log y on log n over the largest sizes, n >= "
            f"{upper_sizes(results.runs)} (at small n the lower-order terms of the costs bend "
            "the log-log line); 95% intervals from a bootstrap that redraws whole seeds. "
            "'growth' names the integer exponent the interval (widened by 0.1) holds.",
        ),
    ]
    pooled = fits[fits["arrival"] == "all"].drop(columns=["title", "arrival"]).round(3)
    blocks.append(Block("table", table=pooled))
    if not per_join.empty:
        blocks += [
            Block("h2", "Messages per join against the formation size"),
            Block("table", table=per_join.round(3)),
        ]
        image = figure_per_join(results, per_join, out)
        if image:
            blocks.append(Block("figure", "messages per join against the size m", image=image))
    choice = compare_models(results)
    if not choice.empty:
        blocks += [
            Block("h2", "Linear or quadratic in n (per-n means, Akaike's criterion)"),
            Block("table", table=choice.round(2)),
        ]
    blocks.append(Block("h2", "Growth with n, by arrival policy"))
    for column, title, unit in QUANTITIES:
        image = figure_growth(results, column, title, unit, out)
        if image:
            blocks.append(Block("figure", title, image=image))
    from analysis.figures import write_figures

    blocks.append(Block("h2", "The thesis's figures, redrawn from runs of this model"))
    captions = {
        "figure_4_1.png": "Figure 4.1 a-d: eleven agents establish a wedge",
        "figure_4_2.png": "Figure 4.2: switching from a wedge to a line",
        "figure_4_3.png": "Figure 4.3: switching from a line to a wedge",
        "switches.png": "the six switches: where each member was and where it went",
        "run.gif": "a whole run (11 agents, a wedge, a line, a wedge again)",
    }
    for path in write_figures(out / "thesis", frames_every=4.0):
        blocks.append(Block("figure", captions[path.name], image=f"thesis/{path.name}"))
    blocks += [
        Block("h2", "Exponents per formation and arrival policy"),
        Block("table", table=fits[fits["arrival"] != "all"].drop(columns=["title"]).round(3)),
        Block("h2", "Means per formation, arrival policy and n"),
        Block("table", table=summary_table(results)),
    ]
    return blocks


def to_markdown(blocks: list[Block]) -> str:
    """The report as Markdown."""
    parts = []
    for b in blocks:
        if b.kind == "h1":
            parts.append(f"# {b.text}")
        elif b.kind == "h2":
            parts.append(f"## {b.text}")
        elif b.kind == "p":
            parts.append(b.text)
        elif b.kind == "table":
            parts.append(b.table.to_markdown(index=False))
        elif b.kind == "figure":
            parts.append(f"![{b.text}]({b.image})")
    return "\n\n".join(parts) + "\n"


def to_html(blocks: list[Block]) -> str:
    """The report as a standalone HTML page (figures beside it)."""
    body = []
    for b in blocks:
        if b.kind in ("h1", "h2"):
            body.append(f"<{b.kind}>{html.escape(b.text)}</{b.kind}>")
        elif b.kind == "p":
            body.append(f"<p>{html.escape(b.text)}</p>")
        elif b.kind == "table":
            body.append(b.table.to_html(index=False, border=0, classes="t"))
        elif b.kind == "figure":
            body.append(
                f'<figure><img src="{b.image}" alt="{html.escape(b.text)}">'
                f"<figcaption>{html.escape(b.text)}</figcaption></figure>"
            )
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.45}"
        "table.t{border-collapse:collapse;font-size:12px}table.t td,table.t th{padding:2px 8px;"
        "border-bottom:1px solid #ddd;text-align:right}img{max-width:100%}"
    )
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>report</title>"
        f"<style>{style}</style></head><body>{''.join(body)}</body></html>\n"
    )


def write_report(folder: str | Path, out: str | Path) -> Path:
    """Write report.md, report.html and the figures into out; return the Markdown's path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    blocks = build(folder, out)
    for name, text in (("report.md", to_markdown(blocks)), ("report.html", to_html(blocks))):
        fd, tmp = tempfile.mkstemp(dir=out)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, out / name)
    return out / "report.md"
