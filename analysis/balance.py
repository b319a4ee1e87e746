"""Balance maneuvers and leader reassignments per arrival policy: the closed forms the arrival
order pins down, checked against every run, and the fits where no closed form exists.

A leader balances when one side has two more joins than the other since its last count, and
the maneuver leaves the sides even (the heavy side's first follower leads, the old leader joins
the light side). So:

- one-sided arrivals (``leader``, ``right_end``, ``left_end``): every join lands on the heavier
  side (a newcomer that meets the leader takes the right slot; ``left_end`` meets the lone
  leader twice, then the left end), so every second join balances: ⌊(n - 1)/2⌋;
- ``alternate_ends``: the first two newcomers both meet the lone leader and go right, which
  balances once; from then on the sides alternate and never differ by two: 1 for n ≥ 3;
- a column is never balanced (section 3.2.1 of the thesis): 0;
- ``random``: no closed form; fitted.

Every balance hands the leader role on once, so without failures or leaves the leader
reassignments equal the balance maneuvers.
"""

from __future__ import annotations

import pandas as pd

from analysis.load import Results

ONE_SIDED = ("leader", "right_end", "left_end")
COUNTS = ("balance_maneuvers", "leader_reassignments")


def closed_form(formation: str, arrival: str, n: int) -> int | None:
    """The balance maneuvers of n agents joining one at a time, or None where none is known."""
    if formation == "column":
        return 0
    if arrival in ONE_SIDED:
        return (n - 1) // 2
    if arrival == "alternate_ends":
        return 1 if n >= 3 else 0
    return None


def leading_exponent(formation: str, arrival: str) -> float | None:
    """The power of n in the closed form's leading term (None: no closed form, or always 0)."""
    if formation == "column" or (arrival not in ONE_SIDED and arrival != "alternate_ends"):
        return None
    return 1.0 if arrival in ONE_SIDED else 0.0


def formula(formation: str, arrival: str) -> str | None:
    """The closed form in words."""
    if formation == "column":
        return "0 (a column is never balanced)"
    if arrival in ONE_SIDED:
        return "⌊(n - 1)/2⌋"
    if arrival == "alternate_ends":
        return "1 for n ≥ 3 (0 for n = 2)"
    return None


def check_closed_forms(results: Results) -> pd.DataFrame:
    """Per formation and policy with a closed form: how many runs it matches, for both counts."""
    runs = results.runs
    rows = []
    for formation in results.formations:
        for policy in results.policies:
            sel = runs[(runs["formation"] == formation) & (runs["arrival"] == policy)]
            text = formula(formation, policy)
            if sel.empty or text is None:
                continue
            expected = sel["n_agents"].map(lambda n, f=formation, p=policy: closed_form(f, p, n))
            row = {"formation": formation, "arrival": policy, "closed form": text}
            for count in COUNTS:
                row[f"{count} matching"] = f"{int((sel[count] == expected).sum())} of {len(sel)}"
            row["all match"] = all(bool((sel[c] == expected).all()) for c in COUNTS)
            rows.append(row)
    return pd.DataFrame(rows)


def reassignments_equal_balances(results: Results) -> bool:
    """Whether every run reassigned the leader exactly once per balance maneuver."""
    runs = results.runs
    return bool((runs["leader_reassignments"] == runs["balance_maneuvers"]).all())


def per_policy(fits: pd.DataFrame, checks: pd.DataFrame) -> pd.DataFrame:
    """Balance maneuvers per arrival policy (wedge and line): the closed form, or the fit."""
    rows = []
    part = fits[fits["quantity"] == "balance_maneuvers"]
    for policy in part["arrival"].unique():
        sel = part[part["arrival"] == policy]
        check = checks[(checks["arrival"] == policy) & (checks["formation"] != "column")]
        worst = sel.loc[sel["exponent"].idxmax()]
        rows.append(
            {
                "arrival": policy,
                "formations": ", ".join(sel["formation"]),
                "closed form": check["closed form"].iloc[0] if len(check) else "none",
                "runs matching": ", ".join(check["balance_maneuvers matching"])
                if len(check)
                else "",
                "k": worst["exponent"],
                "low": worst["low"],
                "high": worst["high"],
                "interval": worst["interval"],
                "growth": worst["growth"],
                "growth from": worst["growth from"],
            }
        )
    return pd.DataFrame(rows)
