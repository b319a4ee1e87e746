"""The report's section on the spatial scenario at scale (issue 25): how many runs assemble
and how many agents strand against n, the time to rest, messages per join, beacons, drift and
the largest side difference; the formation at rest for n = 200 and a few searchers' paths.

The two pictures re-run one run of the sweep (same keywords, same seed: the same run bit for
bit), since a sweep stores no positions over time.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from mesa.time import Schedule

from analysis import plots
from analysis.load import Results
from analysis.render import Block
from model import FormationModel
from model.io.draw import draw_formation, draw_obstacles
from model.modes.spatial import MOTION_DT

TITLE = "The spatial scenario at scale"
PICTURED_N = 200  # the formation at rest is drawn for this n (or the largest below it)
TRACKED = 5  # searchers whose paths are drawn
COLUMNS = {
    "at_rest": "at rest",
    "out_of_range": "stranded (mean)",
    "time_to_rest": "time to rest",
    "messages_per_join": "messages per join",
    "beacons": "beacons",
    "leader_drift": "drift (d)",
    "side_difference_max": "largest side difference",
}


def applies(results: Results) -> bool:
    """The sweep holds spatial runs."""
    runs = results.runs
    return "mode" in runs.columns and bool((runs["mode"] == "spatial").any())


def spatial_runs(results: Results) -> pd.DataFrame:
    """The spatial runs, with an obstacles yes/no column and messages per join."""
    runs = results.runs[results.runs["mode"] == "spatial"]
    obstacles = runs.get("obstacles", pd.Series("[]", index=runs.index)).fillna("[]")
    joins = runs["joins"].where(runs["joins"] > 0)
    return runs.assign(
        with_obstacles=obstacles != "[]",
        messages_per_join=runs["messages_total"] / joins,
        leader_drift=runs.get("leader_drift", pd.Series(np.nan, index=runs.index)),
    )


def table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per n, shape and obstacles: runs, share at rest, and the means of the other measures."""
    keys = ["n_agents", "formation", "with_obstacles"]
    grouped = runs.groupby(keys)
    out = grouped[list(COLUMNS)].mean().rename(columns=COLUMNS)
    out.insert(0, "runs", grouped.size())
    out.insert(2, "stranded (max)", grouped["out_of_range"].max())
    return out.reset_index().round(2)


def _params(row: pd.Series) -> dict[str, Any]:
    """The keywords of a stored spatial run (what its row says was asked)."""
    obstacles = json.loads(row["obstacles"]) if isinstance(row.get("obstacles"), str) else []
    return {
        "mode": "spatial",
        "n_agents": int(row["n_agents"]),
        "formation": row["formation"],
        "formation_velocity": float(row["formation_velocity"]),
        "searching_velocity": float(row["searching_velocity"]),
        "obstacles": obstacles,
        "rng": int(row["seed"]),
    }


def _pick(runs: pd.DataFrame) -> pd.Series:
    """The run to draw: the wedge (or first shape) at the size nearest PICTURED_N from below."""
    sizes = sorted(runs["n_agents"].unique())
    n = max([s for s in sizes if s <= PICTURED_N] or sizes[:1])
    part = runs[runs["n_agents"] == n].sort_values(["with_obstacles", "seed"])
    wedge = part[part["formation"] == "wedge"]
    return (wedge if len(wedge) else part).iloc[0]


def pictures(runs: pd.DataFrame) -> tuple[Figure, Figure, str]:
    """The formation at rest and a few searchers' paths, from one re-run; and its label."""
    row = _pick(runs)
    model = FormationModel(**_params(row))
    tracked = list(model.spatial.searchers)[:TRACKED]
    paths: dict[int, list[np.ndarray]] = {a.unique_id: [a.world_pos.copy()] for a in tracked}

    def record() -> None:
        for a in tracked:
            if a.offset is None:  # (still searching)
                paths[a.unique_id].append(a.world_pos.copy())

    model.schedule_recurring(record, Schedule(interval=MOTION_DT, start=MOTION_DT))
    snap = model.run_to_rest()
    label = f"{row['formation']} of {int(row['n_agents'])} agents, seed {int(row['seed'])}"
    at_rest = Figure(figsize=(7.0, 6.0))
    ax = at_rest.subplots()
    draw_formation(ax, snap, f"at rest: {label}")
    trails = Figure(figsize=(7.0, 6.0))
    ax = trails.subplots()
    d = snap["spacing"]
    if snap.get("obstacles"):
        draw_obstacles(ax, snap["obstacles"], d)
    for uid, points in paths.items():
        xy = np.array(points) / d
        ax.plot(xy[:, 0], xy[:, 1], lw=1.0)
        ax.scatter(xy[:1, 0], xy[:1, 1], s=12, marker="o")
        ax.annotate(str(uid), xy[0], fontsize=7)
    ax.scatter([0.0], [0.0], marker="*", s=80, color="#000000", label="meeting point")
    ax.set_aspect("equal")
    ax.set_xlabel("x (d)")
    ax.set_ylabel("y (d)")
    ax.set_title(f"{len(paths)} searchers' paths until they met a member: {label}")
    ax.legend(fontsize=8, frameon=False)
    return at_rest, trails, label


def blocks(results: Results, out: Path) -> list[Block]:
    """The section's blocks (figures are written into out)."""
    runs = spatial_runs(results)
    stranded = runs[~runs["at_rest"].astype(bool)]
    text = (
        f"{len(runs)} spatial runs, n = {runs['n_agents'].min()} to {runs['n_agents'].max()}; "
        f"{int(runs['at_rest'].sum())} came to rest, {len(stranded)} did not "
        f"({int(runs['out_of_range'].sum())} agents stranded in all). Drift is the leader's "
        "distance from the meeting point's track at the end; the side difference the largest "
        "|left - right| among the followers at any join (docs/protocol.md section 10)."
    )
    at_rest, trails, label = pictures(runs)
    return [
        Block("h2", TITLE),
        Block("p", text),
        Block("table", table=table(runs)),
        Block("figure", f"at rest: {label}", image=plots.save(at_rest, out, "spatial_rest")),
        Block(
            "figure", f"searchers' paths: {label}", image=plots.save(trails, out, "spatial_paths")
        ),
    ]
