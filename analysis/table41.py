"""The report's section "Table 4.1, measured": the thesis's protocol beside the baselines
(docs/baselines.md), every number computed from the runs of a ``baselines`` sweep.

Plain runs (no loss, no switch) give the assembly costs; runs with a switch once assembled give
the cost of a switch; runs with message loss give what loss adds. Growth exponents come from
``analysis.fits.power_law`` over the largest sizes and are named by ``analysis.rule``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.ticker
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from analysis import plots
from analysis.fits import power_law
from analysis.load import Results
from analysis.render import Block
from analysis.rule import RULE, classify

#: The methods in the order of the table, the thesis's first.
METHODS = ("thesis", "assigned", "friends", "templates")
METHOD_COLOURS = {
    "thesis": "#000000",
    "assigned": "#D55E00",
    "friends": "#0072B2",
    "templates": "#009E73",
}
METHOD_STYLE = {"thesis": ("o", "-"), "assigned": ("s", "--"), "friends": ("^", "-."),
                "templates": ("v", ":")}  # fmt: skip
#: Table 4.1 of the thesis, in its words (the family each method stands for).
THESIS_WORDS = {
    "thesis": ("Using self-organization principles", "neighbor state", "neighbor location",
               "allowed", "allowed"),
    "assigned": ("Using local information", "leader", "target assigned by the leader",
                 "allowed", "not allowed"),
    "friends": ("Using local information (ids, [13, 14])", "identifier and formation shape",
                "the place of its id", "not stated", "not stated"),
    "templates": ("Using local templates", "neighbor state", "free attachment points",
                  "not allowed", "not allowed"),
}  # fmt: skip
#: What each rule set needs (docs/baselines.md): a property of the method, not a measurement.
KNOWS = {
    "thesis": ("no", "no", "no: neighbours only"),
    "assigned": ("yes: every id", "yes", "yes: leader to every agent"),
    "friends": ("yes: the ordered id list", "yes", "yes: broadcasts to every agent"),
    "templates": ("no", "no", "no: neighbours only"),
}
#: The main fits use the sizes from this one up (the largest four of the sweep).
MAIN_SIZES = 4
QUANTITIES = (
    ("messages_per_join", "messages per join", "messages"),
    ("messages_total", "messages to assemble", "messages"),
    ("max_messages_per_agent", "busiest agent's load (messages received)", "messages"),
    ("time_to_rest", "time to rest", "time units"),
    ("side_difference_max", "largest side difference during assembly", "followers"),
)


def applies(results: Results) -> bool:
    """Whether the results hold runs of more than one protocol (a baselines sweep)."""
    runs = results.runs
    return "protocol" in runs and runs["protocol"].nunique() > 1


def _no_failure(runs: pd.DataFrame) -> pd.Series:
    return runs["failures"] == 0 if "failures" in runs else pd.Series(True, index=runs.index)


def _plain(runs: pd.DataFrame) -> pd.DataFrame:
    keep = (runs["loss"] == 0) & (runs["switches"].fillna("") == "") & _no_failure(runs)
    return runs[keep].assign(messages_per_join=runs["messages_total"] / (runs["n_agents"] - 1))


def _failed(runs: pd.DataFrame) -> pd.DataFrame:
    """Runs with one failure once assembled (no loss, no switch)."""
    if "failures" not in runs:
        return runs.iloc[0:0]
    return runs[(runs["failures"] > 0) & (runs["loss"] == 0)]


def thesis_only(results: Results) -> Results:
    """The thesis's plain runs (the rest of the report is about the thesis's protocol alone)."""
    runs = results.runs
    if "protocol" in runs:
        runs = runs[runs["protocol"] == "thesis"]
    if "loss" in runs:
        runs = runs[(runs["loss"] == 0) & (runs["switches"].fillna("") == "") & _no_failure(runs)]
    keys = set(runs["run_key"])
    joins = results.joins
    if len(joins):
        joins = joins[joins["run_key"].isin(keys)]
    return Results(runs.reset_index(drop=True), joins.reset_index(drop=True), results.errors)


def _methods(runs: pd.DataFrame) -> list[str]:
    present = set(runs["protocol"])
    return [m for m in METHODS if m in present]


def _exponent(part: pd.DataFrame, column: str, start: int) -> str:
    sel = part[part["n_agents"] >= start]
    values = sel[column].astype(float)
    if (values > 0).sum() < 2 or sel[values > 0]["n_agents"].nunique() < 2:
        return "—"
    fit = power_law(sel["n_agents"], values, sel["seed"])
    return f"{fit.describe()} ({classify(fit.exponent)})"


def _start(runs: pd.DataFrame) -> int:
    sizes = sorted(runs["n_agents"].unique())
    return int(sizes[max(0, len(sizes) - MAIN_SIZES)])


def measured_table(runs: pd.DataFrame, policy: str = "random") -> pd.DataFrame:
    """Per method, at the largest n with this arrival policy: the means and growth exponents."""
    everything = _plain(runs)
    everything = everything[everything["arrival"] == policy]
    top = common_top(everything)
    plain = everything[everything["n_agents"] <= top]
    start = _start(plain)
    switched = runs[(runs["switches"].fillna("") != "") & (runs["loss"] == 0)]
    switched = switched[switched["arrival"] == policy]
    rows = []
    for method in _methods(runs):
        part = plain[plain["protocol"] == method]
        at = part[part["n_agents"] == top]
        row = {"method": method}
        for column, title, _ in QUANTITIES:
            row[f"{title} at n = {top}"] = round(float(at[column].mean()), 1)
            row[f"{title}: growth"] = _exponent(part, column, start)
        row[f"final side difference at n = {top}"] = round(float(at["side_difference"].mean()), 1)
        moves = at["moves"].mean() if "moves" in at else float("nan")
        row[f"slot changes of placed members at n = {top}"] = (
            "not counted" if pd.isna(moves) else round(float(moves), 1)
        )
        sw = switched[switched["protocol"] == method]
        sw_top = sw[sw["n_agents"] == top]
        if sw.empty:
            row[f"switch cost at n = {top}"] = "cannot switch"
            row["switch cost: growth"] = "—"
        else:
            row[f"switch cost at n = {top}"] = round(float(sw_top["switch_messages"].mean()), 1)
            row["switch cost: growth"] = _exponent(sw, "switch_messages", _start(sw))
        beyond = everything[(everything["protocol"] == method)]
        big = int(beyond["n_agents"].max())
        if big > top:  # a method that goes on further (the thesis's, on the wave engine)
            at_big = beyond[beyond["n_agents"] == big]
            for column, title, _ in QUANTITIES[:4]:
                row[f"{title} at n = {big}"] = round(float(at_big[column].mean()), 1)
                row[f"{title}: growth to n = {big}"] = _exponent(beyond, column, _start(beyond))
        rows.append(row)
    return pd.DataFrame(rows).fillna("—")


def common_top(runs: pd.DataFrame) -> int:
    """The largest n that every method present reaches."""
    return int(min(runs[runs["protocol"] == m]["n_agents"].max() for m in _methods(runs)))


def _by_metric(table: pd.DataFrame) -> pd.DataFrame:
    """A table per method turned round: one row per metric, one column per method."""
    turned = table.set_index("method").T.reset_index()
    turned.columns.name = None
    return turned.rename(columns={"index": "measured (random arrivals)"})


def words_table(runs: pd.DataFrame) -> pd.DataFrame:
    """The thesis's Table 4.1 in its words beside what each method must know."""
    rows = []
    for method in _methods(runs):
        family, position, get, balance, switch = THESIS_WORDS[method]
        ids, n, comm = KNOWS[method]
        rows.append(
            {
                "method": method,
                "Table 4.1 family": family,
                "position determined by": position,
                "gets the formation at": get,
                "balance maneuver": balance,
                "switching": switch,
                "knows ids": ids,
                "knows N": n,
                "global communication": comm,
            }
        )
    return pd.DataFrame(rows)


def balance_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Largest and final side difference at the largest n, per method and arrival policy."""
    plain = _plain(runs)
    top = common_top(plain)
    at = plain[plain["n_agents"] == top]
    table = (
        at.groupby(["protocol", "arrival"])[["side_difference_max", "side_difference"]]
        .mean()
        .round(1)
        .reset_index()
    )
    table["protocol"] = pd.Categorical(table["protocol"], [m for m in METHODS])
    table = table.sort_values(["protocol", "arrival"]).reset_index(drop=True)
    return table.rename(
        columns={
            "protocol": "method",
            "side_difference_max": f"largest during assembly (n = {top})",
            "side_difference": f"at rest (n = {top})",
        }
    )


def loss_table(runs: pd.DataFrame) -> pd.DataFrame:
    """What 5% (or the sweep's) message loss does at the largest n: messages, resends, time."""
    lossy = runs[(runs["loss"] > 0) & (runs["switches"].fillna("") == "") & _no_failure(runs)]
    if lossy.empty:
        return pd.DataFrame()
    top = int(lossy["n_agents"].max())
    policies = set(lossy["arrival"])
    clean = _plain(runs)
    clean = clean[clean["arrival"].isin(policies) & (clean["n_agents"] == top)]
    lossy = lossy[lossy["n_agents"] == top]
    rows = []
    for method in _methods(runs):
        a, b = clean[clean["protocol"] == method], lossy[lossy["protocol"] == method]
        if a.empty or b.empty:
            continue
        rows.append(
            {
                "method": method,
                "loss": float(b["loss"].iloc[0]),
                f"messages, no loss (n = {top})": round(float(a["messages_total"].mean()), 1),
                "messages with loss": round(float(b["messages_total"].mean()), 1),
                "resends": round(float(b["resends"].mean()), 1),
                "time to rest, no loss": round(float(a["time_to_rest"].mean()), 1),
                "time to rest with loss": round(float(b["time_to_rest"].mean()), 1),
                "runs valid": f"{int((b['violations'] == '').sum())}/{len(b)}",
            }
        )
    return pd.DataFrame(rows)


def heal_table(runs: pd.DataFrame) -> pd.DataFrame:
    """The cost to heal one failure, of a random member and of the leader, per method."""
    failed = _failed(runs)
    if failed.empty:
        return pd.DataFrame()
    rows = []
    for target in ("random", "leader"):
        part = failed[failed["fail_target"] == target]
        if part.empty:
            continue
        top = int(part["n_agents"].max())
        start = _start(part)
        for method in _methods(part):
            mine = part[part["protocol"] == method]
            at = mine[mine["n_agents"] == top]
            rows.append(
                {
                    "failed member": "the leader" if target == "leader" else "a random member",
                    "method": method,
                    f"heal messages at n = {top}": round(float(at["heal_messages"].mean()), 1),
                    "heal messages: growth": _exponent(mine, "heal_messages", start),
                    f"heal time at n = {top}": round(float(at["heal_time"].mean()), 1),
                    "heal time: growth": _exponent(mine, "heal_time", start),
                    "heals valid": f"{int(mine['heals_valid'].sum())}/{len(mine)}",
                }
            )
    return pd.DataFrame(rows)


def figure(runs: pd.DataFrame, column: str, title: str, unit: str) -> Figure | None:
    """One metric against n, one line per method (random arrivals), log-log, n and n² guides."""
    fig = Figure(figsize=(6.4, 4.4))
    ax = fig.subplots()
    tops = []
    for method in _methods(runs):
        part = runs[runs["protocol"] == method]
        stats = part.groupby("n_agents")[column].agg(["mean", "std", "count"])
        stats = stats[stats["mean"] > 0]
        if stats.empty:
            continue
        half = 1.96 * stats["std"].fillna(0.0) / np.sqrt(stats["count"])
        marker, dash = METHOD_STYLE[method]
        ax.errorbar(stats.index, stats["mean"], yerr=half, marker=marker, ls=dash, ms=6,
                    mfc="none", lw=1.2, capsize=2, color=METHOD_COLOURS[method],
                    label=method)  # fmt: skip
        tops.append(float(stats["mean"].iloc[-1]))
    if not tops:
        return None
    plots.guide_lines(ax, runs["n_agents"].to_numpy(), float(np.exp(np.mean(np.log(tops)))))
    ax.set_xscale("log", base=2)
    ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.set_yscale("log")
    ax.set_xlabel("number of agents n")
    ax.set_ylabel(unit)
    ax.grid(True, which="both", color="#EEEEEE")
    ax.legend(fontsize=8, frameon=False)
    ax.set_title(f"{title} (random arrivals; log-log)", fontsize=10)
    fig.tight_layout()
    return fig


def _compare(title: str, values: dict[str, float], growth: dict[str, str]) -> str | None:
    """One line: the thesis's value against the others' (lower is better for every cost)."""
    if "thesis" not in values:
        return None
    mine = values.pop("thesis")
    wins = sorted((m for m, v in values.items() if v > mine), key=METHODS.index)
    loses = sorted((m for m, v in values.items() if v < mine), key=METHODS.index)
    ties = sorted((m for m, v in values.items() if v == mine), key=METHODS.index)
    text = f"{title}: the thesis's protocol {mine:g} ({growth.get('thesis', '—')})"
    for word, group in (("better than", wins), ("worse than", loses), ("equal to", ties)):
        if group:
            shown = ", ".join(f"{m} {values[m]:g} ({growth.get(m, '—')})" for m in group)
            text += f"; {word} {shown}"
    return text + "."


def verdict(runs: pd.DataFrame) -> list[str]:
    """Where the thesis's protocol wins and loses, from the measured means at the largest n."""
    table = measured_table(runs)
    if "thesis" not in set(table["method"]):
        return []
    random = _plain(runs)
    top = common_top(random[random["arrival"] == "random"])
    out = []
    titles = [(f"{t} at n = {top}", f"{t}: growth") for _, t, _ in QUANTITIES]
    titles.append((f"switch cost at n = {top}", "switch cost: growth"))
    for column, growth_column in titles:
        keep = table[pd.to_numeric(table[column], errors="coerce").notna()]
        values = dict(zip(keep["method"], keep[column].astype(float), strict=True))
        growth = dict(zip(keep["method"], keep[growth_column], strict=True))
        line = _compare(column, values, growth)
        if line is not None:
            out.append(line)
    heals = heal_table(runs)
    for who in ("a random member", "the leader"):
        part = heals[heals["failed member"] == who] if not heals.empty else heals
        if part.empty:
            continue
        column = next(c for c in part.columns if c.startswith("heal messages at"))
        values = dict(zip(part["method"], part[column], strict=True))
        growth = dict(zip(part["method"], part["heal messages: growth"], strict=True))
        line = _compare(f"{column}, {who} failed", values, growth)
        if line is not None:
            out.append(line)
    return out


def blocks(results: Results, out: Path) -> list[Block]:
    """The section's blocks; its figures are written into out."""
    runs = results.runs
    plain = _plain(runs)
    random = plain[plain["arrival"] == "random"]
    found: list[Block] = [
        Block("h2", "Table 4.1, measured"),
        Block(
            "p",
            f"{len(runs)} runs of {', '.join(_methods(runs))} on the same message network, "
            "arrival script and metrics (docs/baselines.md): "
            f"{len(plain)} plain runs (no loss, no switch), "
            f"{int((runs['switches'].fillna('') != '').sum())} with a switch once assembled, "
            f"{int((runs['loss'] > 0).sum())} with message loss, "
            f"{len(_failed(runs))} with a failure once assembled; "
            f"{int((runs['violations'] != '').sum())} broke an invariant that applies to its "
            "method's shape. The thesis's words first, then the numbers.",
        ),
        Block("table", table=words_table(runs)),
        Block(
            "p",
            "Measured, random arrivals, joins one at a time: means at the largest n and growth "
            f"exponents over the largest {MAIN_SIZES} sizes all methods reach; the thesis's "
            "protocol also on the wave engine beyond them, with its exponent over its own "
            f"largest {MAIN_SIZES} sizes. {RULE}",
        ),
        Block("table", table=_by_metric(measured_table(runs))),
        Block("h2", "Table 4.1, measured: where the thesis's protocol wins and loses"),
        Block("list", items=verdict(runs)),
        Block("h2", "Table 4.1, measured: balance per arrival policy"),
        Block("table", table=balance_table(runs)),
    ]
    heals = heal_table(runs)
    if not heals.empty:
        found += [
            Block("h2", "Table 4.1, measured: the cost to heal a failure"),
            Block(
                "p",
                "One member fails once the formation has assembled (random arrivals): its "
                "neighbours notice at the first missed beacon deadline (the same beacons and "
                "timeout for every method), and the heal runs until the formation is at rest "
                "again. templates has no heal and is left out; assigned elects a new leader by "
                "the bully algorithm.",
            ),
            Block("table", table=heals),
        ]
    lossy = loss_table(runs)
    if not lossy.empty:
        found += [Block("h2", "Table 4.1, measured: message loss"), Block("table", table=lossy)]
    for column, title, unit in QUANTITIES:
        fig = figure(random, column, title, unit)
        if fig is not None:
            image = plots.save(fig, out, f"table41_{column}")
            found.append(Block("figure", f"{title} against n, per method", image=image))
    failed = _failed(runs)
    for target, who in (("random", "a random member"), ("leader", "the leader")):
        part = failed[(failed["fail_target"] == target) & (failed["arrival"] == "random")]
        fig = figure(part, "heal_messages", f"heal messages, {who} failed", "messages")
        if fig is not None:
            image = plots.save(fig, out, f"table41_heal_{target}")
            found.append(Block("figure", f"messages to heal when {who} fails", image=image))
    switched = runs[(runs["switches"].fillna("") != "") & (runs["loss"] == 0)]
    fig = figure(switched[switched["arrival"] == "random"], "switch_messages", "switch cost",
                 "messages")  # fmt: skip
    if fig is not None:
        image = plots.save(fig, out, "table41_switch_messages")
        found.append(Block("figure", "messages of one switch against n, per method", image=image))
    return found
