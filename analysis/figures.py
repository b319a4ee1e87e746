"""The thesis's lost figures, redrawn from runs: Figure 4.1 a-d, 4.2, 4.3, the six switches, and
an animation of a whole run.

Each figure is a list of panels (a caption, the snapshot drawn, and what the caption claims),
so that a test can check every panel against its caption; drawing is on
`matplotlib.figure.Figure` objects, without pyplot.
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from model import FormationModel
from model.io.draw import ROLE_COLOURS, draw_formation, legend_handles, save_figure
from model.protocol.state import Formation
from model.world.geometry import ideal_slot, to_world, unit_heading
from model.world.shape import chain_positions

SEED = 3
#: Figure 4.1 b's footnote: why its members are drawn at their slots rather than where they are.
HELD_SLOTS_NOTE = (
    "* b) shows each member at the slot it holds when the leader counts the join that makes one "
    "side two longer. No instant shows them all there: the leader starts the balance maneuver "
    "in the same step as it counts, while the join's forward wave is still moving the other "
    "side up one place."
)


@dataclass(frozen=True)
class Panel:
    """One panel: its caption, the snapshot drawn, and what the caption says of it."""

    caption: str
    snapshot: dict[str, Any]
    shape: str  # "scattered", or the formation every member's slot belongs to
    sides: tuple[int, int] | None  # (left, right) followers the caption claims, if any
    quiet: bool  # no message in flight at that moment
    at_rest: bool  # the model at rest (nothing left to happen)


def _run_until(model: FormationModel, stop: Callable[[FormationModel], bool], limit: float) -> None:
    while model.running and model.time < limit and not stop(model):
        model.step()


def side_counts(snapshot: dict[str, Any]) -> tuple[int, int]:
    """(left, right) followers on the leader's chain."""
    places = chain_positions(snapshot).values()
    return (
        sum(1 for side, _ in places if side == "left"),
        sum(1 for side, _ in places if side == "right"),
    )


def held_slots(before: dict[str, Any], at_count: dict[str, Any]) -> dict[str, Any]:
    """`before` (the last state with the old leader in place) with every member on its slot,
    placed from where the leader stands at the count (`at_count`, one step later)."""
    snap = copy.deepcopy(before)
    places = chain_positions(before)
    leader = next(a for a in before["agents"] if a["role"] == "leader")
    origin = next(a["pos"] for a in at_count["agents"] if a["id"] == leader["id"])
    heading = unit_heading(before["heading"])
    formation = Formation(before["formation"])
    for agent in snap["agents"]:
        if agent["id"] in places:
            side, index = places[agent["id"]]
            slot = ideal_slot(formation, side, index)
            agent["pos"] = [float(v) for v in to_world(slot, origin, heading, before["spacing"])]
    return snap


def _panel(caption: str, model: FormationModel, shape: str, snap: dict | None = None) -> Panel:
    snap = model.snapshot() if snap is None else snap
    sides = None if shape == "scattered" else side_counts(snap)
    return Panel(caption, snap, shape, sides, model.network.idle, model.at_rest())


def figure_4_1_panels() -> list[Panel]:
    """11 agents build a wedge: scattered, unbalanced, after the balance maneuver, final."""
    free = FormationModel(n_agents=11, formation="wedge", arrival_interval=0.0, rng=SEED)
    free.run_until(0.5)
    panels = [_panel("a) agents scattered around the meeting point", free, "scattered")]

    model = FormationModel(n_agents=11, formation="wedge", arrival="random", rng=SEED)
    _run_until(model, lambda m: len(m.members) >= 6, 1000)
    balances = model.balance_maneuvers
    before = model.snapshot()
    while model.running and model.balance_maneuvers == balances:
        before = model.snapshot()  # the last state before the leader counts the join
        model.step()
    at_count = held_slots(before, model.snapshot())
    left, right = side_counts(at_count)
    panels.append(
        Panel(
            f"b) one side two longer ({left} left, {right} right): unbalanced,\n"
            f"at the slots held when the leader counts the join* (t = {model.time:g})",
            at_count,
            "wedge",
            (left, right),
            model.network.idle,
            model.at_rest(),
        )
    )
    _run_until(model, lambda m: m.network.idle, 1000)
    left, right = side_counts(model.snapshot())
    panels.append(
        _panel(
            f"c) after the balance maneuver ({left} left, {right} right; t = {model.time:g})",
            model,
            "wedge",
        )
    )
    final = model.run_to_rest()
    left, right = side_counts(final)
    panels.append(
        _panel(
            f"d) the final wedge ({left} left, {right} right; t = {final['time']:g})",
            model,
            "wedge",
            final,
        )
    )
    return panels


def switch_panels(source: str, target: str) -> list[Panel]:
    """Figures 4.2 and 4.3: 11 agents while switching from source to target, and after."""
    model = FormationModel(n_agents=11, formation=source, arrival="random", rng=SEED)
    model.run_to_rest()
    model.order_switch(target)
    start = model.time
    _run_until(model, lambda m: m.switches > 0 and m.time > start + 12, start + 1000)
    during = _panel(f"a) switching from {source} to {target}", model, "switching")
    after = model.run_to_rest()
    return [during, _panel(f"b) agents in a {target}", model, target, after)]


def _draw_panels(panels: list[Panel], path: Path, title: str, note: str = "") -> Path:
    cols = min(len(panels), 4)
    rows = (len(panels) + cols - 1) // cols
    fig = Figure(figsize=(4.4 * cols, 4.4 * rows + (0.5 if note else 0.0)))
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax, panel in zip(axes.flat, panels, strict=False):
        draw_formation(ax, panel.snapshot, panel.caption)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    fig.legend(handles=legend_handles(), loc="lower center", ncol=6, frameon=False)
    bottom = 0.06
    if note:
        fig.text(0.5, 0.055, note, ha="center", va="bottom", fontsize=8, wrap=True)
        bottom = 0.13
    fig.suptitle(title)
    fig.tight_layout(rect=(0, bottom, 1, 0.97))
    save_figure(fig, path)
    return path


def figure_4_1(out: Path) -> Path:
    """Figure 4.1 a-d, into out/figure_4_1.png."""
    return _draw_panels(
        figure_4_1_panels(),
        out / "figure_4_1.png",
        "Figure 4.1: eleven agents establish a wedge",
        HELD_SLOTS_NOTE,
    )


def _switch_figure(source: str, target: str, out: Path, number: str) -> Path:
    return _draw_panels(
        switch_panels(source, target),
        out / f"figure_{number}.png",
        f"Figure {number.replace('_', '.')}: switching from a {source} to a {target}",
    )


def switches_panels() -> list[tuple[Panel, dict[str, Any], int]]:
    """Each of the six switches of 9 agents: the panel after it, the state before, its cost."""
    out = []
    for source, target in itertools.permutations(["wedge", "line", "column"], 2):
        model = FormationModel(n_agents=9, formation=source, arrival="alternate_ends", rng=SEED)
        before = model.run_to_rest()
        model.order_switch(target)
        after = model.run_to_rest()
        cost = model.network.by_cause[("switch", 0)]
        panel = _panel(f"{source} → {target} ({cost} messages)", model, target, after)
        out.append((panel, before, cost))
    return out


def figure_switches(out: Path) -> Path:
    """One panel per switch: where each member was (hollow) and where it went (filled)."""
    fig = Figure(figsize=(14, 9.5))
    axes = fig.subplots(2, 3)
    for ax, (panel, before, _) in zip(axes.flat, switches_panels(), strict=True):
        after = panel.snapshot
        d = after["spacing"]
        old = {a["id"]: a["pos"] for a in before["agents"]}
        for a in after["agents"]:
            x0, y0 = (v / d for v in old[a["id"]])
            x1, y1 = (v / d for v in a["pos"])
            colour = ROLE_COLOURS[a["role"]]
            ax.scatter([x0], [y0], s=90, facecolors="none", edgecolors="#888888", zorder=2)
            if (x0, y0) != (x1, y1):
                ax.annotate(
                    "",
                    xy=(x1, y1),
                    xytext=(x0, y0),
                    arrowprops={"arrowstyle": "->", "color": colour, "lw": 1, "alpha": 0.7},
                )
        draw_formation(ax, after, panel.caption)
    hollow = Line2D([], [], marker="o", ls="", mfc="none", mec="#888888", ms=9, label="before")
    fig.legend(handles=[*legend_handles(), hollow], loc="lower center", ncol=7, frameon=False)
    fig.suptitle("the six switches (9 agents): hollow, where each member was; filled, where it is")
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    path = out / "switches.png"
    save_figure(fig, path)
    return path


def animation(out: Path, frames_every: float = 2.0) -> Path:
    """An animated GIF of 11 agents building a wedge, switching to a line and back."""
    model = FormationModel(
        n_agents=11,
        formation="wedge",
        arrival="random",
        switches=["line@230", "wedge@290"],
        rng=SEED,
    )
    snaps = []
    while model.running and model.time < 2000:
        snaps.append(model.snapshot())
        model.run_for(frames_every)
    snaps.append(model.snapshot())
    xs = [a["pos"][0] for s in snaps for a in s["agents"]]
    ys = [a["pos"][1] for s in snaps for a in s["agents"]]
    fig = Figure(figsize=(6, 6))
    ax = fig.subplots()

    def draw(i: int) -> None:
        ax.clear()
        snap = snaps[i]
        m = snap["metrics"]
        draw_formation(
            ax,
            snap,
            f"t = {snap['time']:g}   {snap['formation']}   joins {m['joins']}   "
            f"balances {m['balance_maneuvers']}   messages {m['messages_total']}",
        )
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(min(xs) - 1.5, max(xs) + 1.5)
        ax.set_ylim(min(ys) - 1.5, max(ys) + 2.5)

    anim = FuncAnimation(fig, draw, frames=len(snaps))
    path = out / "run.gif"
    anim.save(path, writer=PillowWriter(fps=8))
    return path


#: The report's caption of each picture write_figures makes.
CAPTIONS = {
    "figure_4_1.png": "Figure 4.1 a-d: eleven agents establish a wedge (b: the members at the "
    "slots they hold when the leader counts the join that unbalances it; no instant shows "
    "them all there, as the balance starts while that join's wave still moves the other side)",
    "figure_4_2.png": "Figure 4.2: switching from a wedge to a line",
    "figure_4_3.png": "Figure 4.3: switching from a line to a wedge",
    "switches.png": "the six switches: where each member was and where it went",
    "run.gif": "a whole run (11 agents, a wedge, a line, a wedge again)",
}


def write_figures(out: str | Path, frames_every: float = 2.0) -> list[Path]:
    """Every figure, into out (the animation has a frame every `frames_every` time units)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return [
        figure_4_1(out),
        _switch_figure("wedge", "line", out, "4_2"),
        _switch_figure("line", "wedge", out, "4_3"),
        figure_switches(out),
        animation(out, frames_every),
    ]
