"""The report's section "Table 4.1, measured": the thesis's protocol beside the baselines
(docs/baselines.md), every number computed from the runs of a ``baselines`` sweep.

Plain runs (no loss, no switch) give the assembly costs, under each arrival regime (joins one
at a time, and concurrent arrivals); runs with a switch once assembled give the cost of a
switch; runs with message loss give what loss adds. Every method is charged by the same meter
(model/protocol/baselines/meter.py). Growth exponents come from ``analysis.fits.power_law``
over the largest sizes and are named by ``analysis.rule``.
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
#: The meter's quantities (model/protocol/baselines/meter.py), as (column, title, unit).
QUANTITIES = (
    ("messages_per_join", "messages per join (point to point)", "messages"),
    ("messages_total", "messages to assemble (point to point; = receptions)", "messages"),
    ("transmissions", "transmissions to assemble (a broadcast is one)", "transmissions"),
    ("max_sent_per_agent", "busiest agent by messages sent (point to point)", "messages"),
    ("max_transmissions_per_agent", "busiest agent by transmissions", "transmissions"),
    ("max_messages_per_agent", "busiest agent by receptions", "messages"),
    ("slot_changes", "slot changes of placed members", "slot changes"),
    ("max_slot_changes_per_agent", "busiest agent by slot changes", "slot changes"),
    ("travel", "distance travelled by placed members (d)", "d"),
    ("max_travel_per_agent", "busiest agent by distance travelled (d)", "d"),
    ("time_to_rest", "time to rest", "time units"),
    ("side_difference_max", "largest side difference during assembly", "followers"),
)
#: What the wave engine (the thesis's beyond the common sizes) counts: no meter of motion.
BEYOND = ("messages_per_join", "messages_total", "max_messages_per_agent", "time_to_rest")
#: The figures drawn for concurrent arrivals too (every quantity has one for joins one at a time).
CONCURRENT_FIGURES = ("messages_total", "transmissions", "slot_changes", "time_to_rest")
#: The two arrival regimes, by the sweep's ``sequential`` value.
REGIMES = {
    True: "joins one at a time",
    False: "concurrent arrivals (one per time unit, latency 1)",
}
HEADER = (
    "The baselines are re-implementations from the thesis's summaries of their families "
    "(Table 4.1, sections 2.3.2 and 2.3.3), not their authors' code; docs/baselines.md says, "
    "for each choice, which source says so or that it is silent. Every method is charged by "
    "the same meter: messages point to point (a broadcast to k agents is k), transmissions (a "
    "broadcast is one), receptions, slot changes of members already placed (one move in the "
    "formation frame each, the thesis's balance and shift moves included) and the distance "
    "they travel in units of d, and the busiest agent by each."
)


def applies(results: Results) -> bool:
    """Whether the results hold runs of more than one protocol (a baselines sweep)."""
    runs = results.runs
    return "protocol" in runs and runs["protocol"].nunique() > 1


def _no_failure(runs: pd.DataFrame) -> pd.Series:
    return runs["failures"] == 0 if "failures" in runs else pd.Series(True, index=runs.index)


def _regime(runs: pd.DataFrame, sequential: bool | None) -> pd.Series:
    if sequential is None or "sequential" not in runs:
        return pd.Series(True, index=runs.index)
    return runs["sequential"].astype(bool) == sequential


def _spatial(runs: pd.DataFrame) -> pd.Series:
    if "mode" not in runs:
        return pd.Series(False, index=runs.index)
    return runs["mode"] == "spatial"


def _clean(runs: pd.DataFrame) -> pd.Series:
    return (runs["loss"] == 0) & (runs["switches"].fillna("") == "") & _no_failure(runs)


def _plain(runs: pd.DataFrame, sequential: bool | None = True) -> pd.DataFrame:
    """Scripted runs with no loss, no switch and no failure, in one arrival regime (None: both)."""
    return _per_join(runs[_clean(runs) & _regime(runs, sequential) & ~_spatial(runs)])


def spatial_plain(runs: pd.DataFrame) -> pd.DataFrame:
    """Spatial-mode runs with no loss, no switch and no failure."""
    return _per_join(runs[_clean(runs) & _spatial(runs)])


def _per_join(runs: pd.DataFrame) -> pd.DataFrame:
    # (from the rows kept: assigning a Series to an empty frame would bring its whole index)
    return runs.assign(messages_per_join=runs["messages_total"] / (runs["n_agents"] - 1))


def regimes(runs: pd.DataFrame) -> list[bool]:
    """The arrival regimes the plain runs hold, one at a time first."""
    plain = _plain(runs, None)
    if plain.empty:
        return []
    if "sequential" not in runs:
        return [True]
    return [r for r in REGIMES if (plain["sequential"].astype(bool) == r).any()]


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
    if (~_spatial(runs)).any():  # (the rest of the report: scripted joins one at a time)
        runs = runs[_regime(runs, True) & ~_spatial(runs)]
    return results.subset(runs)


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


def measured_table(
    runs: pd.DataFrame, policy: str = "random", sequential: bool = True
) -> pd.DataFrame:
    """Per method, at the largest n with this arrival policy and regime: means and exponents."""
    everything = _plain(runs, sequential)
    everything = everything[everything["arrival"] == policy]
    top = common_top(everything)
    plain = everything[everything["n_agents"] <= top]
    start = _start(plain)
    switched = runs[(runs["switches"].fillna("") != "") & (runs["loss"] == 0)]
    switched = switched[(switched["arrival"] == policy) & _regime(switched, sequential)]
    rows = []
    for method in _methods(everything):
        part = plain[plain["protocol"] == method]
        at = part[part["n_agents"] == top]
        row = {"method": method}
        for column, title, _ in QUANTITIES:
            if column not in at:
                continue
            row[f"{title} at n = {top}"] = round(float(at[column].mean()), 1)
            row[f"{title}: growth"] = _exponent(part, column, start)
        row[f"final side difference at n = {top}"] = round(float(at["side_difference"].mean()), 1)
        if not switched.empty:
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
            for column, title, _ in QUANTITIES:
                if column in BEYOND:
                    row[f"{title} at n = {big}"] = round(float(at_big[column].mean()), 1)
                    row[f"{title}: growth to n = {big}"] = _exponent(beyond, column, _start(beyond))
        rows.append(row)
    return pd.DataFrame(rows).fillna("—")


def spatial_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per method, spatial mode, at the largest n all reach: the meter's means and exponents."""
    everything = spatial_plain(runs)
    if everything.empty:
        return pd.DataFrame()
    top = common_top(everything)
    plain = everything[everything["n_agents"] <= top]
    start = _start(plain)
    rows = []
    for method in _methods(plain):
        part = plain[plain["protocol"] == method]
        at = part[part["n_agents"] == top]
        row = {"method": method}
        for column, title, _ in QUANTITIES:
            if column in at:
                row[f"{title} at n = {top}"] = round(float(at[column].mean()), 1)
                row[f"{title}: growth"] = _exponent(part, column, start)
        row[f"final side difference at n = {top}"] = round(float(at["side_difference"].mean()), 1)
        rows.append(row)
    return pd.DataFrame(rows).fillna("—")


def common_top(runs: pd.DataFrame) -> int:
    """The largest n that every method present reaches."""
    return int(min(runs[runs["protocol"] == m]["n_agents"].max() for m in _methods(runs)))


def _by_metric(table: pd.DataFrame, sequential: bool = True) -> pd.DataFrame:
    """A table per method turned round: one row per metric, one column per method."""
    turned = table.set_index("method").T.reset_index()
    turned.columns.name = None
    return turned.rename(columns={"index": f"measured (random arrivals, {REGIMES[sequential]})"})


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


def _losses(values: dict[str, float]) -> list[str]:
    """The methods whose value is below the thesis's (lower is better for every cost)."""
    if "thesis" not in values:
        return []
    mine = values["thesis"]
    return sorted((m for m, v in values.items() if v < mine), key=METHODS.index)


def _line(
    table: pd.DataFrame, column: str, growth_column: str, label: str
) -> tuple[str | None, list[str]]:
    """The comparison line over a table's column (the methods with a number there), and the
    methods that beat the thesis's protocol in it."""
    keep = table[pd.to_numeric(table[column], errors="coerce").notna()]
    values = dict(zip(keep["method"], keep[column].astype(float), strict=True))
    growth = dict(zip(keep["method"], keep[growth_column], strict=True))
    losers = _losses(values)
    return _compare(label, values, growth), losers


def _regime_lines(runs: pd.DataFrame, sequential: bool) -> tuple[list[str], list[str]]:
    """The comparison lines of one regime, and the quantities where the thesis's loses."""
    table = measured_table(runs, sequential=sequential)
    if "thesis" not in set(table["method"]):
        return [], []
    plain = _plain(runs, sequential)
    top = common_top(plain[plain["arrival"] == "random"])
    out, lost = [], []
    titles = [(t, f"{t} at n = {top}", f"{t}: growth") for _, t, _ in QUANTITIES]
    titles.append(("switch cost", f"switch cost at n = {top}", "switch cost: growth"))
    for title, column, growth_column in titles:
        if column not in table:
            continue
        label = f"{REGIMES[sequential].capitalize()}, {column}"
        line, losers = _line(table, column, growth_column, label)
        if line is not None:
            out.append(line)
            if losers:
                lost.append(f"{title} (to {', '.join(losers)})")
    return out, lost


def verdict(runs: pd.DataFrame) -> list[str]:
    """Where the thesis's protocol wins and loses, from the measured means at the largest n,
    under each arrival regime, then its heals; last, the list of where it loses."""
    out: list[str] = []
    losses: list[str] = []
    for sequential in regimes(runs):
        lines, lost = _regime_lines(runs, sequential)
        out += lines
        if lost:
            losses.append(f"{REGIMES[sequential]}: {'; '.join(lost)}")
    spatial = spatial_table(runs)
    if not spatial.empty and "thesis" in set(spatial["method"]):
        top = common_top(spatial_plain(runs))
        lost = []
        for _, title, _ in QUANTITIES:
            column = f"{title} at n = {top}"
            if column not in spatial:
                continue
            line, losers = _line(spatial, column, f"{title}: growth", f"Spatial mode, {column}")
            if line is not None:
                out.append(line)
                if losers:
                    lost.append(f"{title} (to {', '.join(losers)})")
        if lost:
            losses.append(f"spatial mode: {'; '.join(lost)}")
    heals = heal_table(runs)
    lost_heals = []
    for who in ("a random member", "the leader"):
        part = heals[heals["failed member"] == who] if not heals.empty else heals
        if part.empty:
            continue
        for kind in ("messages", "time"):
            column = next(c for c in part.columns if c.startswith(f"heal {kind} at"))
            values = dict(zip(part["method"], part[column], strict=True))
            growth = dict(zip(part["method"], part[f"heal {kind}: growth"], strict=True))
            losers = _losses(values)
            line = _compare(f"{column}, {who} failed", values, growth)
            if line is not None:
                out.append(line)
                if losers:
                    lost_heals.append(f"heal {kind}, {who} failed (to {', '.join(losers)})")
    if lost_heals:
        losses.append(f"heals: {'; '.join(lost_heals)}")
    if out:
        where = " | ".join(losses) if losses else "nowhere among these quantities"
        out.append(f"Where the thesis's protocol loses: {where}.")
    return out


def blocks(results: Results, out: Path) -> list[Block]:
    """The section's blocks; its figures are written into out."""
    runs = results.runs
    plain = _plain(runs, None)
    found: list[Block] = [
        Block("h2", "Table 4.1, measured"),
        Block("p", HEADER),
        Block(
            "p",
            f"{len(runs)} runs of {', '.join(_methods(runs))} on the same message network, "
            "arrival script and meter (docs/baselines.md): "
            f"{len(plain)} plain runs (no loss, no switch, no failure; "
            f"{int(_regime(plain, False).sum())} of them with concurrent arrivals), "
            f"{int((runs['switches'].fillna('') != '').sum())} with a switch once assembled, "
            f"{int((runs['loss'] > 0).sum())} with message loss, "
            f"{len(_failed(runs))} with a failure once assembled; "
            f"{int((runs['violations'] != '').sum())} broke an invariant that applies to its "
            "method's shape. The thesis's words first, then the numbers.",
        ),
        Block("table", table=words_table(runs)),
    ]
    for sequential in regimes(runs):
        found += [
            Block(
                "p",
                f"Measured, random arrivals, {REGIMES[sequential]}: means at the largest n "
                f"and growth exponents over the largest {MAIN_SIZES} sizes all methods reach"
                + (
                    "; the thesis's protocol also on the wave engine beyond them, with its "
                    f"exponent over its own largest {MAIN_SIZES} sizes (the wave engine has no "
                    "meter of motion)"
                    if sequential
                    else ""
                )
                + f". {RULE}",
            ),
            Block(
                "table", table=_by_metric(measured_table(runs, sequential=sequential), sequential)
            ),
        ]
    spatial = spatial_table(runs)
    if not spatial.empty:
        found += [
            Block(
                "p",
                f"Measured in spatial mode ({len(spatial_plain(runs))} runs): free agents "
                "scattered in the workspace find the formation by the same HELLO beacons and "
                "join it each by its method (templates at the nearest free attachment point "
                "it senses; assigned and friends by their ids and N); means at the largest n "
                f"all methods reach and growth exponents over the largest {MAIN_SIZES} sizes.",
            ),
            Block("table", table=_by_metric(spatial).rename(
                columns={"measured (random arrivals, joins one at a time)": "measured (spatial)"}
            )),
        ]  # fmt: skip
    found += [
        Block("h2", "Table 4.1, measured: where the thesis's protocol wins and loses"),
        Block("list", items=verdict(runs)),
    ]
    if not plain.empty:
        found += [
            Block("h2", "Table 4.1, measured: balance per arrival policy"),
            Block("table", table=balance_table(runs)),
        ]
    heals = heal_table(runs)
    if not heals.empty:
        found += [
            Block("h2", "Table 4.1, measured: the cost to heal a failure"),
            Block(
                "p",
                "One member fails once the formation has assembled (random arrivals, joins one "
                "at a time): its neighbours notice at the first missed beacon deadline (the "
                "same beacons and timeout for every method), and the heal runs until the "
                "formation is at rest again. templates has no heal and is left out; assigned's "
                "failed leader is succeeded by the highest id, as every agent knows the ids.",
            ),
            Block("table", table=heals),
        ]
    lossy = loss_table(runs)
    if not lossy.empty:
        found += [Block("h2", "Table 4.1, measured: message loss"), Block("table", table=lossy)]
    for sequential in regimes(runs):
        random = _plain(runs, sequential)
        random = random[random["arrival"] == "random"]
        suffix = "" if sequential else "_concurrent"
        for column, title, unit in QUANTITIES:
            if column not in random or not (sequential or column in CONCURRENT_FIGURES):
                continue
            fig = figure(random, column, f"{title}, {REGIMES[sequential]}", unit)
            if fig is not None:
                image = plots.save(fig, out, f"table41_{column}{suffix}")
                found.append(
                    Block("figure", f"{title} against n, per method ({REGIMES[sequential]})",
                          image=image)
                )  # fmt: skip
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
