"""The thesis's lost figures, redrawn from runs: Figure 4.1 a-d, 4.2, 4.3, the six switches, and
an animation of a whole run."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.lines import Line2D

from model import FormationModel
from model.io.draw import ROLE_COLOURS, draw_formation, legend_handles, save_figure

SEED = 3


def _run_until(model: FormationModel, stop: Callable[[FormationModel], bool], limit: float) -> None:
    while model.running and model.time < limit and not stop(model):
        model.step()


def _panels(snaps: list[tuple[str, dict[str, Any]]], path: Path, title: str) -> Path:
    cols = min(len(snaps), 4)
    rows = (len(snaps) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 4.4 * rows), squeeze=False)
    for ax, (caption, snap) in zip(axes.flat, snaps, strict=False):
        draw_formation(ax, snap, caption)
    for ax in list(axes.flat)[len(snaps) :]:
        ax.set_visible(False)
    fig.legend(handles=legend_handles(), loc="lower center", ncol=6, frameon=False)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    save_figure(fig, path)
    return path


def figure_4_1(out: Path) -> Path:
    """11 agents build a wedge: scattered, unbalanced, after the balance maneuver, final."""
    model = FormationModel(n_agents=11, formation="wedge", arrival="random", rng=SEED)
    free = FormationModel(n_agents=11, formation="wedge", arrival_interval=0.0, rng=SEED)
    free.run_until(0.5)
    snaps = [("a) agents scattered around the meeting point", free.snapshot())]

    _run_until(model, lambda m: len(m.members) >= 6, 1000)
    balances = model.balance_maneuvers
    before = model.snapshot()
    while model.running and model.balance_maneuvers == balances:
        before = model.snapshot()  # the last state before the leader counts the join
        model.step()
    snaps.append((f"b) one side two longer: unbalanced (t = {before['time']:g})", before))
    _run_until(model, lambda m: m.network.idle, 1000)
    snaps.append((f"c) after the balance maneuver (t = {model.time:g})", model.snapshot()))
    final = model.run_to_rest()
    snaps.append((f"d) the final wedge (t = {final['time']:g})", final))
    return _panels(snaps, out / "figure_4_1.png", "Figure 4.1: eleven agents establish a wedge")


def _switch_figure(source: str, target: str, out: Path, number: str) -> Path:
    model = FormationModel(n_agents=11, formation=source, arrival="random", rng=SEED)
    model.run_to_rest()
    model.order_switch(target)
    start = model.time
    _run_until(model, lambda m: m.switches > 0 and m.time > start + 12, start + 1000)
    during = model.snapshot()
    after = model.run_to_rest()
    return _panels(
        [(f"a) switching from {source} to {target}", during), (f"b) agents in a {target}", after)],
        out / f"figure_{number}.png",
        f"Figure {number.replace('_', '.')}: switching from a {source} to a {target}",
    )


def figure_switches(out: Path) -> Path:
    """One panel per switch: where each member was (hollow) and where it went (filled)."""
    pairs = list(itertools.permutations(["wedge", "line", "column"], 2))
    fig, axes = plt.subplots(2, 3, figsize=(14, 9.5))
    for ax, (source, target) in zip(axes.flat, pairs, strict=True):
        model = FormationModel(n_agents=9, formation=source, arrival="alternate_ends", rng=SEED)
        before = model.run_to_rest()
        model.order_switch(target)
        after = model.run_to_rest()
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
        cost = model.network.by_cause[("switch", 0)]
        draw_formation(ax, after, f"{source} → {target} ({cost} messages)")
    before = Line2D([], [], marker="o", ls="", mfc="none", mec="#888888", ms=9, label="before")
    fig.legend(handles=[*legend_handles(), before], loc="lower center", ncol=7, frameon=False)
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
    fig, ax = plt.subplots(figsize=(6, 6))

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
    plt.close(fig)
    return path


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
