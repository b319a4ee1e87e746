"""Growth tables: identical replications collapsed, power laws per formation and arrival policy
over the largest sizes, the exponent against the fitted window, and the cost of one join."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from analysis import balance
from analysis.fits import compare_laws, power_law, straight_line
from analysis.load import Results
from analysis.rule import CLASSES, classify, fastest

#: The quantities whose growth with n is fitted: column, title, unit.
QUANTITIES = (
    ("messages_total", "total messages to assemble the formation", "messages"),
    ("messages_per_agent", "messages per agent", "messages per agent"),
    ("max_messages_per_agent", "busiest agent's load", "messages received"),
    ("time_to_rest", "time to rest", "time (message latency = 1)"),
    ("balance_maneuvers", "balance maneuvers", "maneuvers"),
    ("leader_reassignments", "leader reassignments", "reassignments"),
)
TITLES = {column: title for column, title, _ in QUANTITIES}
#: What a run's outcome is, for telling replications that repeat one run.
OUTCOMES = (
    *(q for q, _, _ in QUANTITIES),
    "joins_left",
    "joins_right",
    "shape_error_max",
)
#: How many of the largest sizes the main fit uses, and how many window starts are shown.
MAIN_SIZES = 4
WINDOWS = 4


def identical_groups(runs: pd.DataFrame) -> list[tuple[str, str]]:
    """(formation, arrival) groups whose seeds all gave the same outcome at every n."""
    if runs.empty:
        return []
    columns = [c for c in OUTCOMES if c in runs.columns]
    keys = ["formation", "arrival", "n_agents"]
    distinct = runs.groupby(keys)[columns].nunique(dropna=False).max(axis=1)
    seeds = runs.groupby(keys)["seed"].nunique()
    same = (distinct <= 1) & (seeds >= 2)
    per_group = same.groupby(level=["formation", "arrival"]).all()
    return [key for key, flag in per_group.items() if flag]


def deterministic_policies(results: Results) -> list[str]:
    """Arrival policies whose every formation's replications repeat one run."""
    groups = set(identical_groups(results.runs))
    runs = results.runs
    return [
        p
        for p in results.policies
        if all((f, p) in groups for f in runs.loc[runs["arrival"] == p, "formation"])
    ]


def collapse(results: Results) -> Results:
    """The results with each group of identical replications counted once (its lowest seed)."""
    runs = results.runs
    groups = identical_groups(runs)
    if not groups:
        return results
    index = pd.MultiIndex.from_frame(runs[["formation", "arrival"]])
    repeated = index.isin(groups)
    lowest = runs.groupby(["formation", "arrival", "n_agents"])["seed"].transform("min")
    keep = ~repeated | (runs["seed"] == lowest)
    return results.subset(runs[keep])


def sizes(runs: pd.DataFrame) -> list[int]:
    """The sizes n present, ascending."""
    return sorted(int(n) for n in runs["n_agents"].unique())


def main_start(runs: pd.DataFrame) -> int:
    """The smallest n of the main fits: the largest MAIN_SIZES sizes (lower-order terms bend
    the log-log line at small n)."""
    present = sizes(runs)
    return present[max(0, len(present) - MAIN_SIZES)]


def window_starts(runs: pd.DataFrame) -> list[int]:
    """The smallest n of each window shown: the last WINDOWS sizes that leave two or more."""
    present = sizes(runs)
    return present[:-1][-WINDOWS:]


def _groups(results: Results) -> list[tuple[str, str, pd.DataFrame]]:
    keys = ["formation", "arrival", "n_agents", "seed"]
    runs = results.runs[keys + [q for q, _, _ in QUANTITIES]]
    out = []
    for formation in results.formations:
        part = runs[runs["formation"] == formation]
        for policy in results.policies:
            sel = part[part["arrival"] == policy]
            if len(sel):
                out.append((formation, policy, sel))
    return out


def _fit(part: pd.DataFrame, column: str, start: int, seed: int, interval: bool = True):
    sel = part[part["n_agents"] >= start]
    values = sel[column].astype(float)
    positive = sel[values > 0]
    if positive["n_agents"].nunique() < 2:
        return None
    return power_law(sel["n_agents"], values, sel["seed"], seed=seed, interval=interval)


def fit_growth(results: Results, seed: int = 0) -> pd.DataFrame:
    """Power-law fits of every quantity, per formation and policy, of the collapsed results.

    Columns: the main fit over n >= main_start (exponent, its interval and what the interval is
    over), the growth class and whether it comes from the fit or from a closed form that
    matches every run, and the exponent over each window n >= w as `k(n>=w)`.
    """
    checks = balance.check_closed_forms(results)
    exact = set()
    if len(checks):
        exact = {(f, p) for f, p, ok in checks[["formation", "arrival", "all match"]].values if ok}
    results = collapse(results)
    start = main_start(results.runs)
    starts = window_starts(results.runs)
    rows: list[dict[str, Any]] = []
    for column, title, _ in QUANTITIES:
        for formation, policy, part in _groups(results):
            fit = _fit(part, column, start, seed)
            if fit is None:
                continue
            grown, source = fit.growth, "fit"
            leading = balance.leading_exponent(formation, policy)
            if column in balance.COUNTS and leading is not None and (formation, policy) in exact:
                grown, source = classify(leading), "closed form"
            row = {
                "quantity": column,
                "title": title,
                "formation": formation,
                "arrival": policy,
                "exponent": fit.exponent,
                "low": fit.low,
                "high": fit.high,
                "interval": fit.interval,
                "growth": grown,
                "growth from": source,
                "r2": fit.r2,
                "points": fit.points,
            }
            for w in starts:
                window = _fit(part, column, w, seed, interval=False)
                row[f"k(n>={w})"] = np.nan if window is None else window.exponent
            rows.append(row)
    columns = ["quantity", "title", "formation", "arrival", "exponent", "low", "high"]
    columns += ["interval", "growth", "growth from", "r2", "points"]
    columns += [f"k(n>={w})" for w in starts]
    return pd.DataFrame(rows, columns=columns)  # (the columns even with no group to fit)


def window_columns(fits: pd.DataFrame) -> list[str]:
    """The `k(n>=w)` columns of a fits table, in window order."""
    return [c for c in fits.columns if c.startswith("k(n>=")]


def summarize(fits: pd.DataFrame) -> pd.DataFrame:
    """Per quantity: the exponents' range over the groups, at the main fit and each window, and
    the fastest growth of any group (the worst case, which the verdict judges)."""
    rows = []
    for column, title, _ in QUANTITIES:
        part = fits[fits["quantity"] == column]
        if part.empty:
            continue
        row = {
            "quantity": title,
            "groups": len(part),
            "k lowest": part["exponent"].min(),
            "k highest": part["exponent"].max(),
            "growth (worst case)": fastest(part["growth"]),
            "classes": ", ".join(sorted(set(part["growth"]), key=CLASSES.index)),
        }
        for w in window_columns(fits):
            row[w] = f"{part[w].min():.2f} to {part[w].max():.2f}"
        rows.append(row)
    return pd.DataFrame(rows)


def compare_models(results: Results, fits: pd.DataFrame) -> pd.DataFrame:
    """Per quantity, for its group with the highest exponent: the laws a, a·n and a·n² by
    Akaike's criterion on the main fit's log-log points, beside the growth the rule names."""
    collapsed = collapse(results)
    start = main_start(collapsed.runs)
    rows = []
    for column, title, _ in QUANTITIES:
        part = fits[fits["quantity"] == column]
        if part.empty:
            continue
        worst = part.loc[part["exponent"].idxmax()]
        runs = collapsed.runs
        sel = runs[
            (runs["formation"] == worst["formation"])
            & (runs["arrival"] == worst["arrival"])
            & (runs["n_agents"] >= start)
        ]
        choice = compare_laws(sel["n_agents"], sel[column].astype(float))
        rows.append(
            {
                "quantity": title,
                "group": f"{worst['formation']}, {worst['arrival']}",
                "k": worst["exponent"],
                "ΔAIC a": choice.delta(0),
                "ΔAIC a·n": choice.delta(1),
                "ΔAIC a·n²": choice.delta(2),
                "nearest law": {0: "a", 1: "a·n", 2: "a·n²"}[choice.nearest],
                "growth (the rule)": worst["growth"],
                "growth from": worst["growth from"],
            }
        )
    return pd.DataFrame(rows)


def fit_per_join(results: Results, seed: int = 0) -> pd.DataFrame:
    """Messages of one join against the formation's size m at that join: a line per formation
    (intervals from the regression over joins), and the power of m over the largest eighth of
    the sizes."""
    joins = collapse(results).joins
    rows = []
    if joins.empty:
        return pd.DataFrame(rows)
    for formation in ["all", *results.formations]:
        part = joins if formation == "all" else joins[joins["formation"] == formation]
        if part["size_before"].nunique() < 2:
            continue
        fit = straight_line(part["size_before"], part["messages"])
        big = part[part["size_before"] >= part["size_before"].max() / 8]
        power = power_law(big["size_before"], big["messages"], interval=False)
        rows.append(
            {
                "formation": formation,
                "slope": fit.slope,
                "slope_low": fit.slope_low,
                "slope_high": fit.slope_high,
                "intercept": fit.intercept,
                "intercept_low": fit.intercept_low,
                "intercept_high": fit.intercept_high,
                "r2": fit.r2,
                "exponent": power.exponent,
                "growth": power.growth,
                "joins": fit.points,
            }
        )
    return pd.DataFrame(rows)
