"""Reading a results folder into tidy pandas frames (the batch store does the reading)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from batch.store import read_table
from model import ARRIVAL_POLICIES


@dataclass
class Results:
    """The three tables of a sweep, with the derived per-agent columns added to runs."""

    runs: pd.DataFrame
    joins: pd.DataFrame
    errors: pd.DataFrame

    @property
    def policies(self) -> list[str]:
        """Arrival policies present, in the project's fixed order."""
        present = set(self.runs["arrival"]) if len(self.runs) else set()
        return [p for p in ARRIVAL_POLICIES if p in present]

    def subset(self, runs: pd.DataFrame) -> Results:
        """These of the runs, with their joins (and every error)."""
        joins = self.joins
        if len(joins):
            joins = joins[joins["run_key"].isin(set(runs["run_key"]))]
        return Results(runs.reset_index(drop=True), joins.reset_index(drop=True), self.errors)

    @property
    def formations(self) -> list[str]:
        """Formations present, in a fixed order."""
        present = set(self.runs["formation"]) if len(self.runs) else set()
        return [f for f in ("wedge", "line", "column") if f in present]


def load(folder: str | Path) -> Results:
    """The runs, joins and errors of a results folder."""
    runs = read_table(folder, "runs")
    joins = read_table(folder, "joins")
    errors = read_table(folder, "errors")
    if len(runs):
        runs = runs.assign(
            messages_per_agent=runs["messages_total"] / runs["n_agents"],
        )
    if len(joins) and len(runs):
        keys = runs[["run_key", "formation", "arrival", "n_agents", "seed"]]
        joins = joins.merge(keys, on="run_key", how="left")
    return Results(runs, joins, errors)
