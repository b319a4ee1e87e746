"""The verdict on the thesis's linear-complexity claim, quantity by quantity, from the tables."""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from analysis.growth import TITLES
from analysis.rule import at_most_linear, classify, fastest, slowest
from analysis.tables import Tables

#: The thesis's own sentences about its complexity, and where they stand.
THESIS_CLAIMS = (
    ("Computational complexity is linear increased with the number of agents.", "abstract"),
    ("The algorithm has a linear complexity.", "section 5.1, Conclusion"),
)
#: The order in which the verdict takes the quantities.
ORDER = (
    "messages_per_agent",
    "max_messages_per_agent",
    "balance_maneuvers",
    "leader_reassignments",
    "messages_total",
    "time_to_rest",
)


@dataclass(frozen=True)
class Verdict:
    """The quote, one finding per quantity, and the conclusion."""

    quote: str
    findings: list[str]
    conclusion: str
    holds: list[str]  # titles of the quantities for which the claim holds
    fails: list[str]

    def lines(self) -> list[str]:
        """The verdict as lines of text (the report's paragraphs and list items, in order)."""
        return [self.quote, *(f"- {f}" for f in self.findings), self.conclusion]


def _holds(growth: str) -> str:
    return "holds" if at_most_linear(growth) else "does not hold"


def _range(part: pd.DataFrame) -> str:
    low, high = part["exponent"].min(), part["exponent"].max()
    if round(low, 2) == round(high, 2):
        return f"n^{high:.2f}"
    return f"n^{low:.2f} to n^{high:.2f}"


def _groups_phrase(part: pd.DataFrame) -> str:
    count = len(part)
    if count == 1:
        return "the one formation and policy"
    return f"the {count} formation and policy groups"


def _join_finding(tables: Tables) -> tuple[str, str] | None:
    if tables.per_join.empty:
        return None
    join = tables.per_join[tables.per_join["formation"] == "all"]
    if join.empty:
        return None
    j = join.iloc[0]
    growth = classify(float(j["exponent"]))
    text = (
        f"One join into a formation of m members costs {j['slope']:.3f}·m + "
        f"{j['intercept']:.2f} messages (R² {j['r2']:.3f}; m^{j['exponent']:.2f} on log-log "
        f"axes over the largest eighth of m): {growth} in the size of the formation it joins, "
        f"so the claim {_holds(growth)} for a single join."
    )
    return text, growth


def _balance_finding(tables: Tables, column: str) -> tuple[str, str] | None:
    part = tables.fits[tables.fits["quantity"] == column]
    if part.empty:
        return None
    worst = fastest(part["growth"])
    pieces = []
    checks = tables.closed_forms[tables.closed_forms["formation"] != "column"]
    for formula in checks["closed form"].unique():
        rows = checks[checks["closed form"] == formula]
        policies = ", ".join(dict.fromkeys(rows["arrival"]))
        matched = all(rows["all match"])
        count = tables.results.runs["arrival"].isin(rows["arrival"]) & tables.results.runs[
            "formation"
        ].isin(rows["formation"])
        growth = fastest(part.loc[part["arrival"].isin(rows["arrival"]), "growth"])
        pieces.append(
            f"{formula} for {policies} ({growth}; "
            + (f"exactly, in all {int(count.sum())} runs" if matched else "not in every run")
            + ")"
        )
    for policy in part["arrival"].unique():
        if policy in set(checks["arrival"]):
            continue
        sel = part[part["arrival"] == policy]
        row = sel.loc[sel["exponent"].idxmax()]
        interval = (
            ""
            if pd.isna(row["low"])
            else f", exponent {row['low']:.2f} to {row['high']:.2f} at 95%, {row['interval']}"
        )
        pieces.append(f"{_range(sel)} for {policy} ({row['growth']}{interval})")
    column_note = ""
    columns = tables.closed_forms[tables.closed_forms["formation"] == "column"]
    if len(columns) and columns["all match"].all():
        column_note = "; none in a column, in any run"
    same = ""
    if column == "leader_reassignments" and tables.reassignments_equal_balances:
        same = " (one per balance maneuver in every run)"
    text = (
        f"{TITLES[column].capitalize()}{same}: " + "; ".join(pieces) + column_note + "; "
        f"at most {worst}, so the claim {_holds(worst)}."
    )
    return text, worst


def _growth_finding(tables: Tables, column: str) -> tuple[str, str] | None:
    part = tables.fits[tables.fits["quantity"] == column]
    if part.empty:
        return None
    worst, least = fastest(part["growth"]), slowest(part["growth"])
    named = worst if least == worst else f"{least} to {worst}"
    text = (
        f"{TITLES[column].capitalize()}: {_range(part)} over {_groups_phrase(part)} "
        f"(n ≥ {tables.main_start}), {named}, so the claim {_holds(worst)}"
    )
    runs = tables.collapsed.runs
    top = runs["n_agents"].max()
    if column == "messages_total":
        ratio = (runs.loc[runs["n_agents"] == top, column] / (top * top / 2.0)).mean()
        text += (
            f"; each join's wave visits every member, so n joins cost about n²/2 in all "
            f"(at n = {top} the total is {ratio:.2f} times n²/2)"
        )
    if column == "time_to_rest" and bool(runs["sequential"].all()):
        text += "; the joins come one at a time, each after the previous one's waves are done"
    elif column == "time_to_rest" and not bool(runs["sequential"].any()):
        text += "; the joins overlap (a newcomer arrives whatever is in flight), so waves pipeline"
    return text + ".", worst


def verdict(tables: Tables) -> Verdict:
    """The verdict: the thesis's sentence, what holds quantity by quantity, and the sum."""
    quote = (
        "The thesis claims: "
        + " and ".join(f"“{text}” ({where})" for text, where in THESIS_CLAIMS)
        + ". It does not say which cost it means. Read as at most linear growth in the number "
        "of agents n (the rule under 'How growth is named'), here is what holds for each cost "
        "measured."
    )
    findings, holds, fails = [], [], []
    join = _join_finding(tables)
    if join is not None:
        findings.append(join[0])
        (holds if at_most_linear(join[1]) else fails).append("a single join")
    for column in ORDER:
        balance = column in ("balance_maneuvers", "leader_reassignments")
        found = (_balance_finding if balance else _growth_finding)(tables, column)
        if found is None:
            continue
        findings.append(found[0])
        (holds if at_most_linear(found[1]) else fails).append(TITLES[column])
    if holds and fails:
        conclusion = (
            f"So the claim of linear complexity holds for {', '.join(holds)}, and not for "
            f"{' and '.join(fails)}."
        )
    elif holds:
        conclusion = "So the claim of linear complexity holds for every cost measured."
    else:
        conclusion = "So the claim of linear complexity holds for none of the costs measured."
    return Verdict(quote, findings, conclusion, holds, fails)
