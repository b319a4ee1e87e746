"""The report's section "Faults at any moment" (issue 17), every number computed from the runs
of a ``faults`` sweep (batch/sweeps/faults.toml).

A run with ``fail_at = "assembly"`` has its failure at a time drawn uniformly over the assembly,
whatever is in flight then; the same grid point with ``fail_at = "rest"`` has it once the
formation is at rest, and is the baseline. Per target, shape, loss, moment and n: how many runs
healed (at rest, every invariant holding, one formation), how many were reported as partitions,
how many ended wrong without saying so, the time to heal, and the messages against the baseline.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from pandas.api.typing import DataFrameGroupBy

from analysis.load import Results
from analysis.render import Block

TARGETS = ("random", "leader", "left_end", "right_end", "newcomer")
SHAPES = ("wedge", "line", "column")
MOMENTS = ("assembly", "rest")
#: One cell of the tables: whom the fault hit, the shape, the loss, when it struck, the size.
CELL = ["fail_target", "formation", "loss", "fail_at", "n_agents"]
#: What each outcome column of the tables counts.
OUTCOMES = ("runs", "healed", "partitions", "silently wrong", "errors")


def _faulty(runs: pd.DataFrame) -> pd.Series:
    """Runs with at least one failure or leave ordered."""
    ordered = runs["failures"] if "failures" in runs else pd.Series(0, index=runs.index)
    if "leaves" in runs:
        ordered = ordered + runs["leaves"]
    return ordered > 0


def applies(results: Results) -> bool:
    """Whether the results hold fault runs with a fault drawn during assembly (a faults sweep)."""
    runs = results.runs
    if runs.empty or "fail_at" not in runs:
        return False
    return bool((_faulty(runs) & (runs["fail_at"] == "assembly")).any())


def fault_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs with a fault, each with its outcome: healed, partition, silently wrong."""
    part = runs[_faulty(runs)].copy()
    partitions = part["partitions"].fillna(0).astype(int)
    part["healed"] = part["at_rest"].astype(bool) & (part["violations"] == "") & (partitions == 0)
    part["partition"] = partitions > 0
    part["silently_wrong"] = ~part["healed"] & ~part["partition"]
    part["heal_and_rejoin_messages"] = part["heal_messages"] + part["rejoin_messages"]
    return part


def fault_free(results: Results) -> Results:
    """The runs without a fault or message loss (the rest of the report is about those)."""
    runs = results.runs
    keep = ~_faulty(runs)
    if "loss" in runs:
        keep &= runs["loss"] == 0
    return results.subset(runs[keep])


def error_counts(errors: pd.DataFrame) -> pd.DataFrame:
    """Runs that raised or ran out of time, counted per cell (from their stored parameters)."""
    if errors.empty or "params" not in errors:
        return pd.DataFrame(columns=[*CELL, "errors"])
    params = pd.DataFrame([json.loads(p) for p in errors["params"]])
    if not set(CELL) <= set(params.columns):
        return pd.DataFrame(columns=[*CELL, "errors"])
    params = params[(params["failures"] + params.get("leaves", 0)) > 0]
    return params.groupby(CELL).size().rename("errors").reset_index()


def _order(table: pd.DataFrame) -> pd.DataFrame:
    """Rows in the fixed order of targets, shapes and moments, then loss and n."""
    out = table.copy()
    for column, values in (
        ("fail_target", TARGETS),
        ("formation", SHAPES),
        ("fail_at", MOMENTS),
    ):
        if column in out:
            known = [v for v in values if v in set(out[column])]
            extra = sorted(set(out[column]) - set(known))
            out[column] = pd.Categorical(out[column], [*known, *extra])
    keys = [c for c in CELL if c in out]
    out = out.sort_values(keys).reset_index(drop=True)
    for column in ("fail_target", "formation", "fail_at"):
        if column in out:
            out[column] = out[column].astype(str)
    return out


def _outcomes(grouped: DataFrameGroupBy) -> dict[str, pd.Series]:
    """The columns every fault table opens with: runs, outcomes and heal time."""
    return {
        "runs": grouped.size(),
        "healed": grouped["healed"].sum().astype(int),
        "partitions": grouped["partition"].sum().astype(int),
        "silently wrong": grouped["silently_wrong"].sum().astype(int),
        "heal time, mean": grouped["heal_time"].mean(),
        "heal time, max": grouped["heal_time_max"].max(),
    }


def cell_table(results: Results, keys: list[str] | None = None) -> pd.DataFrame:
    """Per cell (target, shape, loss, moment, n by default): outcomes, heal time and messages,
    and the messages against the same cell with the fault at rest and without a fault."""
    keys = CELL if keys is None else keys
    runs = results.runs
    faults = fault_runs(runs)
    grouped = faults.groupby(keys)
    table = pd.DataFrame(
        {
            **_outcomes(grouped),
            "messages, mean": grouped["messages_total"].mean(),
            "heal + rejoin messages, mean": grouped["heal_and_rejoin_messages"].mean(),
            "repaired locally": grouped["heals_local"].sum() / grouped["heals"].sum(),
            "members dissolved, mean": grouped["dissolved"].mean(),
        }
    ).reset_index()
    errors = error_counts(results.errors)
    errors = errors.groupby(keys)["errors"].sum().reset_index() if len(errors) else errors
    table = table.merge(errors[[*keys, "errors"]], on=keys, how="left")
    table["errors"] = table["errors"].fillna(0).astype(int)
    at_rest = table[table["fail_at"] == "rest"]
    same = [k for k in keys if k != "fail_at"]
    baseline = at_rest[[*same, "messages, mean", "heal + rejoin messages, mean"]].rename(
        columns={
            "messages, mean": "_rest_messages",
            "heal + rejoin messages, mean": "_rest_heal",
        }
    )
    table = table.merge(baseline, on=same, how="left")
    table["extra messages against rest"] = table["messages, mean"] - table["_rest_messages"]
    table["extra heal + rejoin against rest"] = (
        table["heal + rejoin messages, mean"] - table["_rest_heal"]
    )
    clean = runs[~_faulty(runs)]
    plain = [k for k in same if k != "fail_target"]
    if len(clean) and plain:
        free = clean.groupby(plain)["messages_total"].mean().rename("_free").reset_index()
        table = table.merge(free, on=plain, how="left")
        table["extra messages against no fault"] = table["messages, mean"] - table["_free"]
    table = table.drop(columns=[c for c in table if c.startswith("_")])
    order = [*keys, *OUTCOMES, *(c for c in table if c not in (*keys, *OUTCOMES))]
    return _order(table[order]).round(3)


def summary_table(results: Results) -> pd.DataFrame:
    """Per target, moment and loss, pooled over the shapes and sizes (so no message totals,
    which grow with n)."""
    table = cell_table(results, ["fail_target", "loss", "fail_at"])
    return table.drop(columns=[c for c in table if c.startswith("extra") or c == "messages, mean"])


def size_table(results: Results) -> pd.DataFrame:
    """Per size, loss and moment, pooled over the targets and shapes."""
    return cell_table(results, ["n_agents", "loss", "fail_at"])


def during_table(results: Results) -> pd.DataFrame:
    """Per what was in flight when the fault struck (runs with one heal record): outcomes,
    heal time and the share repaired locally."""
    faults = fault_runs(results.runs)
    faults = faults[faults["heals"] == 1]
    grouped = faults.groupby(["fail_at", "heal_during"])
    table = pd.DataFrame(
        {
            **_outcomes(grouped),
            "heal + rejoin messages, mean": grouped["heal_and_rejoin_messages"].mean(),
            "repaired locally": grouped["heals_local"].mean(),
        }
    ).reset_index()
    table = table.rename(columns={"heal_during": "in flight when it struck"})
    table["fail_at"] = pd.Categorical(table["fail_at"], [m for m in MOMENTS])
    table = table.sort_values(["fail_at", "runs"], ascending=[True, False])
    table["fail_at"] = table["fail_at"].astype(str)
    return table.reset_index(drop=True).round(3)


@dataclass(frozen=True)
class Verdict:
    """What the fault tables say: totals, then one finding per aspect and the conclusion."""

    findings: list[str]
    conclusion: str
    runs: int  # runs with a fault during assembly
    healed: int
    partitions: int
    silently_wrong: int
    errors: int

    def lines(self) -> list[str]:
        """The verdict as lines of text (the report's list items and paragraph, in order)."""
        return [*(f"- {f}" for f in self.findings), self.conclusion]


def _mean(values: pd.Series) -> float:
    return float(values.mean()) if values.notna().any() else float("nan")


def _g(value: float) -> str:
    return "—" if np.isnan(value) else f"{value:.2f}"


def _signed(value: float) -> str:
    return "—" if np.isnan(value) else f"{value:+.2f}"


def verdict(results: Results) -> Verdict:
    """The verdict on faults at any moment, from the tables of this section."""
    summary = summary_table(results)
    cells = cell_table(results)
    findings = []
    totals: dict[str, dict[str, int]] = {}
    for moment in MOMENTS:
        part = summary[summary["fail_at"] == moment]
        totals[moment] = {name: int(part[name].sum()) for name in OUTCOMES}
        t = totals[moment]
        if t["runs"] == 0:
            continue
        where = "drawn uniformly over the assembly" if moment == "assembly" else "once at rest"
        findings.append(
            f"A fault {where}: {t['healed']} of {t['runs']} runs healed to one valid formation "
            f"(every invariant at the end), {t['partitions']} were reported as partitions, "
            f"{t['silently wrong']} ended wrong without reporting it"
            + (f"; {t['errors']} more runs did not finish (errors)" if t["errors"] else "")
            + "."
        )
    assembly = cells[cells["fail_at"] == "assembly"]
    rest = cells[cells["fail_at"] == "rest"]
    for loss in sorted(set(cells["loss"])):
        a, r = assembly[assembly["loss"] == loss], rest[rest["loss"] == loss]
        if a.empty:
            continue
        extra = a["extra messages against rest"].abs()
        worst = a.loc[extra.idxmax()] if extra.notna().any() else None
        text = (
            f"Loss {loss:g}: time to heal {_g(_mean(a['heal time, mean']))} on average over "
            f"the cells (the longest {_g(float(a['heal time, max'].max()))}) against "
            f"{_g(_mean(r['heal time, mean']))} (longest {_g(float(r['heal time, max'].max()))}) "
            "with the fault at rest; messages against the same cell at rest "
            f"{_signed(_mean(a['extra messages against rest']))} on average "
            f"({_signed(float(a['extra messages against rest'].min()))} to "
            f"{_signed(float(a['extra messages against rest'].max()))}), of which heal and "
            f"rejoin messages {_signed(_mean(a['extra heal + rejoin against rest']))}"
        )
        if worst is not None:
            text += (
                f"; the largest difference {_signed(float(worst['extra messages against rest']))}"
                f" is {worst['fail_target']} in a {worst['formation']} of {worst['n_agents']}"
            )
        findings.append(text + ".")
    sizes = size_table(results)
    top = sizes[
        (sizes["n_agents"] == sizes["n_agents"].max()) & (sizes["loss"] == sizes["loss"].min())
    ]
    if set(top["fail_at"]) == set(MOMENTS):
        a, r = (top[top["fail_at"] == m].iloc[0] for m in ("assembly", "rest"))
        findings.append(
            f"At n = {a['n_agents']} (loss {a['loss']:g}) a fault during assembly dissolved "
            f"{_g(float(a['members dissolved, mean']))} members on average and cost "
            f"{_g(float(a['heal + rejoin messages, mean']))} heal and rejoin messages, against "
            f"{_g(float(r['heal + rejoin messages, mean']))} for the same fault at rest; "
            f"{_signed(float(a['extra messages against rest']))} messages in all."
        )
    local = {}
    for moment in MOMENTS:
        part = fault_runs(results.runs)
        part = part[part["fail_at"] == moment]
        if part["heals"].sum():
            local[moment] = float(part["heals_local"].sum() / part["heals"].sum())
    if "assembly" in local:
        text = (
            f"Repaired locally (the heal rows) {local['assembly']:.1%} of the faults during "
            f"assembly, the rest by dissolving and rejoining"
        )
        if "rest" in local:
            text += f"; at rest {local['rest']:.1%}"
        findings.append(text + ".")
    during = during_table(results)
    moving = during[(during["fail_at"] == "assembly") & during["heal time, mean"].notna()]
    if len(moving):
        slowest = moving.loc[moving["heal time, mean"].idxmax()]
        findings.append(
            f"What was in flight when the fault struck: {len(moving)} kinds of moment; the "
            f"slowest to heal was '{slowest['in flight when it struck']}' "
            f"({_g(float(slowest['heal time, mean']))} on average over {slowest['runs']} runs)."
        )
    t = totals["assembly"]
    if t["runs"] == 0:
        conclusion = "No run had a fault during assembly."
    elif t["silently wrong"] == 0 and t["errors"] == 0:
        conclusion = (
            "So no run ended silently wrong: every fault during assembly either healed to one "
            f"valid formation ({t['healed']} runs) or was reported as a partition "
            f"({t['partitions']} runs)."
        )
    else:
        wrong = assembly[(assembly["silently wrong"] > 0) | (assembly["errors"] > 0)]
        named = ", ".join(
            f"{w['fail_target']}/{w['formation']}/loss {w['loss']:g}/n = {w['n_agents']}"
            for _, w in wrong.iterrows()
        )
        conclusion = (
            f"So {t['silently wrong']} runs ended wrong without reporting a partition and "
            f"{t['errors']} did not finish, in the cells {named}: faults at any moment are "
            "not yet always healed or reported."
        )
    return Verdict(
        findings,
        conclusion,
        t["runs"],
        t["healed"],
        t["partitions"],
        t["silently wrong"],
        t["errors"],
    )


def _shown(table: pd.DataFrame) -> pd.DataFrame:
    """A table as the page shows it: a missing number is a dash."""
    return table.astype(object).where(table.notna(), "—")


def blocks(results: Results) -> list[Block]:
    """The section's blocks."""
    faults = fault_runs(results.runs)
    found = verdict(results)
    sizes = ", ".join(str(n) for n in sorted(set(faults["n_agents"])))
    return [
        Block("h2", "Faults at any moment"),
        Block(
            "p",
            f"{len(faults)} runs with a fault (n = {sizes}; targets "
            f"{', '.join(t for t in TARGETS if t in set(faults['fail_target']))}): with "
            "fail_at = assembly the failure strikes at a time drawn uniformly over [0, T], T "
            "the last arrival's time plus n latencies, whatever is in flight; with fail_at = "
            "rest the same failure waits until the formation is at rest, the baseline. Healed: "
            "at rest with every at-rest invariant holding and one chain; partitions: the model "
            "reported more than one piece; silently wrong: neither. Time to heal runs from the "
            "fault to rest again (per run the mean over its heals; max: the longest heal). "
            "Messages against rest: the cell's mean messages_total minus that of the same cell "
            "with the fault at rest; heal + rejoin: the messages of the heals and of the "
            "rejoins of dissolved pieces. Repaired locally: the share of heals that the heal "
            "rows closed, the rest by dissolving the piece and rejoining.",
        ),
        Block("h2", "Faults at any moment: verdict"),
        Block("list", items=found.findings),
        Block("p", found.conclusion),
        Block("h2", "Faults at any moment: per target, moment and loss"),
        Block("table", table=_shown(summary_table(results))),
        Block("h2", "Faults at any moment: per size, loss and moment"),
        Block("table", table=_shown(size_table(results))),
        Block("h2", "Faults at any moment: what was in flight when it struck"),
        Block("table", table=_shown(during_table(results))),
        Block("h2", "Faults at any moment: per target, shape, loss, moment and n"),
        Block("table", table=_shown(cell_table(results))),
    ]


def describe(results: Results, folder: str | Path) -> str:
    """One paragraph: what the results folder holds."""
    runs = results.runs
    return (
        f"{len(runs)} runs from {str(folder)!r} ({len(results.errors)} failed), "
        f"{int(_faulty(runs).sum())} with a fault; formations {', '.join(results.formations)}, "
        f"n = {runs['n_agents'].min()} to {runs['n_agents'].max()}, "
        f"seeds: {runs['seed'].nunique()}. Without two sizes of fault-free runs there is no "
        "growth to fit: this report is the faults section alone."
    )
