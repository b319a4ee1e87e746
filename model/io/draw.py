"""Drawing a snapshot: agents coloured by role, neighbour links, the heading.

Everything is drawn on `matplotlib.figure.Figure` objects: importing this module or writing a
picture never chooses a backend nor touches pyplot's figures (a notebook keeps its own).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle

#: One colour per role, used by every picture of the project (colour-blind safe).
ROLE_COLOURS = {
    "leader": "#000000",
    "right_follower": "#0072B2",
    "left_follower": "#E69F00",
    "free": "#9E9E9E",
}
OBSTACLE_COLOUR = "#D9CBB0"
ROLE_ORDER = {role: i for i, role in enumerate(ROLE_COLOURS)}
LINK_COLOUR = "#555555"
LINK_WIDTH = 1.2  # points, while agents are few (the view thins links at large N)
MARKER_AREA = 110.0  # points squared, while agents are few (the view shrinks it at large N)
EDGE_WIDTH = 0.8
ROLE_LABELS = {
    "leader": "leader",
    "right_follower": "right follower",
    "left_follower": "left follower",
    "free": "free",
}


def draw_formation(ax: Axes, snapshot: dict[str, Any], title: str | None = None) -> None:
    """Draw one snapshot on an axes, in world coordinates in units of the spacing d.

    The agents are one scatter (a face and an edge colour per agent, the roles stacked in
    ROLE_COLOURS order as before) and the neighbour links one LineCollection, so a picture
    costs two artists at any N (one ``ax.plot`` per link took 0.5 s at N = 1,000).
    """
    d = snapshot["spacing"]
    agents = [a for a in snapshot["agents"] if a["role"] in ROLE_COLOURS]
    agents.sort(key=lambda a: ROLE_ORDER[a["role"]])  # later roles on top, as before
    where = {a["id"]: a["pos"] for a in snapshot["agents"]}
    if agents:
        xy = np.array([a["pos"] for a in agents], dtype=float) / d
        ax.scatter(
            xy[:, 0],
            xy[:, 1],
            s=MARKER_AREA,
            c=[ROLE_COLOURS[a["role"]] for a in agents],
            edgecolors=["white" if a["role"] == "leader" else "black" for a in agents],
            linewidths=EDGE_WIDTH,
            zorder=3,
        )
    links = [
        (a["pos"], where[a["right"]])
        for a in snapshot["agents"]
        if a["right"] is not None and a["right"] in where
    ]
    if links:  # added after the agents: ax.collections[0] stays the agents
        segments = np.array(links, dtype=float) / d
        ax.add_collection(
            LineCollection(segments, colors=LINK_COLOUR, linewidths=LINK_WIDTH, zorder=1)
        )
    draw_obstacles(ax, snapshot.get("obstacles", ()), d)
    leaders = [a for a in agents if a["role"] == "leader"]
    if leaders:
        lx, ly = leaders[0]["pos"][0] / d, leaders[0]["pos"][1] / d
        hx, hy = snapshot["heading"]
        ax.plot([lx + 1.8 * hx], [ly + 1.8 * hy], alpha=0)  # keep the arrow inside the view
        ax.annotate(
            "",
            xy=(lx + 1.5 * hx, ly + 1.5 * hy),
            xytext=(lx, ly),
            arrowprops={"arrowstyle": "-|>", "color": "#CC3311", "lw": 2},
            zorder=4,
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.15)
    ax.set_xlabel("x (units of spacing d)")
    ax.set_ylabel("y (units of spacing d)")
    ax.grid(True, color="#EEEEEE", zorder=0)
    if title:
        ax.set_title(title, fontsize=10)


def draw_obstacles(ax: Axes, obstacles: Sequence[dict[str, list[float]]], d: float) -> None:
    """Draw the snapshot's obstacles (circles and rectangles) in units of d."""
    for obstacle in obstacles:
        kind, v = next(iter(obstacle.items()))
        if kind == "circle":
            x, y, r = (c / d for c in v)
            patch = Circle((x, y), r)
            corners = [(x - r, y - r), (x + r, y + r)]
        else:
            x0, y0, x1, y1 = (c / d for c in v)
            patch = Rectangle((x0, y0), x1 - x0, y1 - y0)
            corners = [(x0, y0), (x1, y1)]
        patch.set(facecolor=OBSTACLE_COLOUR, edgecolor="#555555", zorder=0.5)
        ax.add_patch(patch)
        ax.update_datalim(corners)


def legend_handles() -> list[Line2D]:
    """Legend entries for the role colours, the links and the heading."""
    handles = [
        Line2D(
            [], [], marker="o", ls="", color=c, markeredgecolor="black", ms=9, label=ROLE_LABELS[r]
        )
        for r, c in ROLE_COLOURS.items()
    ]
    handles.append(Line2D([], [], color=LINK_COLOUR, lw=LINK_WIDTH, label="neighbour link"))
    handles.append(Line2D([], [], color="#CC3311", lw=2, label="heading"))
    return handles


def save_figure(fig: Figure, path: Path) -> None:
    """Write a figure atomically: a temporary file renamed into place."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def draw_panels(
    snapshots: Sequence[tuple[str, dict[str, Any]]], path: Path, suptitle: str | None = None
) -> None:
    """Draw snapshots side by side with one legend and write the picture."""
    fig = Figure(figsize=(4.6 * len(snapshots), 4.8))
    axes = fig.subplots(1, len(snapshots), squeeze=False)
    for ax, (title, snap) in zip(axes[0], snapshots, strict=True):
        draw_formation(ax, snap, title)
    fig.legend(handles=legend_handles(), loc="lower center", ncol=6, frameon=False)
    if suptitle:
        fig.suptitle(suptitle)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    save_figure(fig, path)
