"""Every table the report, its verdict and the notebooks show, computed once from a results
folder."""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from analysis import balance, growth
from analysis.load import Results


@dataclass
class Tables:
    """The fits and checks of one results folder."""

    results: Results
    collapsed: Results  # identical replications counted once
    deterministic: list[str]  # arrival policies whose seeds all repeat one run
    fits: pd.DataFrame  # growth per quantity, formation and policy
    summary: pd.DataFrame  # growth per quantity, over the groups
    laws: pd.DataFrame  # a, a·n, a·n² by Akaike's criterion, per quantity
    per_join: pd.DataFrame  # one join's messages against the formation's size
    closed_forms: pd.DataFrame  # balance closed forms against the runs
    balance: pd.DataFrame  # balance maneuvers per arrival policy
    reassignments_equal_balances: bool
    main_start: int  # the main fits use n >= main_start


def compute(results: Results, seed: int = 0) -> Tables:
    """Every table, from the results of a sweep."""
    if results.runs.empty:
        raise ValueError("no finished runs to analyse")
    fits = growth.fit_growth(results, seed=seed)
    checks = balance.check_closed_forms(results)
    collapsed = growth.collapse(results)
    return Tables(
        results=results,
        collapsed=collapsed,
        deterministic=growth.deterministic_policies(results),
        fits=fits,
        summary=growth.summarize(fits),
        laws=growth.compare_models(results, fits),
        per_join=growth.fit_per_join(results, seed=seed),
        closed_forms=checks,
        balance=balance.per_policy(fits, checks),
        reassignments_equal_balances=balance.reassignments_equal_balances(results),
        main_start=growth.main_start(collapsed.runs),
    )
