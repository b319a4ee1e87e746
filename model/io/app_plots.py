"""The view's pictures: the formation now (markers sized to N) and the live plot over model time."""

from __future__ import annotations

import time
from typing import Any

import solara
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from model.io.app_session import ViewModel, ViewSession
from model.io.draw import (
    EDGE_WIDTH,
    LINK_WIDTH,
    MARKER_AREA,
    ROLE_COLOURS,
    ROLE_LABELS,
    draw_formation,
)

MESSAGE_COLOUR = "#CC3311"
MARKER_MAX = MARKER_AREA  # draw.py's marker area (points squared), used while agents are few
MARKER_MIN = 9.0  # the floor: at large N markers overlap into a band of their colour
PLOT_INTERVAL = 1.0  # seconds: the live plot is the slowest part of a frame
MARKER_FRACTION = 0.7  # a marker's diameter, as a fraction of the spacing d on screen


def messages_in_flight(model: ViewModel) -> list[tuple[float, float]]:
    """Where each message in flight is now, on the straight line from sender to receiver."""
    points = []
    for msg, due in model.network.in_flight():
        if msg.sender is None or msg.sender.offset is None or msg.receiver.offset is None:
            continue
        span = due - msg.sent_at
        frac = 1.0 if span <= 0 else min(1.0, max(0.0, (model.time - msg.sent_at) / span))
        (sx, sy), (rx, ry) = msg.sender.position, msg.receiver.position
        points.append((sx + frac * (rx - sx), sy + frac * (ry - sy)))
    return points


def fit_markers(ax: Axes) -> float:
    """Size markers, edges and links so that neighbours one spacing apart stay apart; the area."""
    ax.autoscale_view()
    ax.apply_aspect()
    (x0, _), (x1, _) = ax.transData.transform([(0.0, 0.0), (1.0, 0.0)])
    points_per_d = abs(x1 - x0) * 72.0 / ax.figure.dpi
    area = min(MARKER_MAX, max(MARKER_MIN, (MARKER_FRACTION * points_per_d) ** 2))
    diameter = area**0.5
    # markers that must overlap (the floor) lose their edges, which would hide the colours
    edge = min(EDGE_WIDTH, 0.08 * diameter) if diameter < points_per_d else 0.0
    link = min(LINK_WIDTH, 0.15 * diameter)
    for collection in ax.collections:
        if isinstance(collection, LineCollection):  # the neighbour links
            collection.set_linewidths([link])
            continue
        collection.set_sizes([area if collection.get_label() != "message" else area / 4])
        collection.set_linewidths([edge])
    return area


def formation_figure(model: ViewModel) -> Figure:
    """The formation now: roles, links, heading, and the messages in flight."""
    snapshot = model.snapshot()
    fig = Figure(figsize=(4.6, 4.6))
    fig.subplots_adjust(left=0.17, right=0.97, top=0.93, bottom=0.1)
    ax = fig.subplots()
    draw_formation(ax, snapshot)
    d = snapshot["spacing"]
    dots = messages_in_flight(model)
    if dots:
        ax.scatter(
            [x / d for x, _ in dots],
            [y / d for _, y in dots],
            c=MESSAGE_COLOUR,
            marker="s",
            zorder=5,
            label="message",
        )
    fit_markers(ax)
    members = len(model.members)
    ax.set_title(
        f"t = {snapshot['time']:g}   {snapshot['formation']} of {members}   "
        f"{'at rest' if snapshot['at_rest'] else 'running'}",
        fontsize=10,
    )
    return fig


def plot_figure(model: ViewModel) -> Figure:
    """Messages, balance maneuvers and leader reassignments against model time."""
    rows = model.datacollector.get_model_vars_dataframe()
    fig = Figure(figsize=(3.8, 4.6))
    fig.subplots_adjust(left=0.2, right=0.97, top=0.93, bottom=0.11, hspace=0.1)
    top, bottom = fig.subplots(2, 1, sharex=True)
    if len(rows):
        top.plot(rows["time"], rows["messages_total"], color=MESSAGE_COLOUR, label="messages")
        # each balance hands the leader role on, so the two counts often coincide: dashes
        for column, colour, style in (
            ("balance_maneuvers", "#0072B2", "-"),
            ("leader_reassignments", "#009E73", "--"),
        ):
            label = column.replace("_", " ")
            bottom.plot(rows["time"], rows[column], color=colour, ls=style, label=label)
    top.set_ylabel("messages")
    bottom.set_ylabel("count")
    bottom.set_xlabel("model time")
    for ax in (top, bottom):
        ax.grid(True, color="#EEEEEE")
        if ax.lines:
            ax.legend(loc="upper left", fontsize=8)
    return fig


@solara.component
def RoleKey() -> Any:
    """What the colours of the picture mean (kept out of the picture)."""
    keys = [(ROLE_LABELS[role], colour) for role, colour in ROLE_COLOURS.items()]
    keys += [("message", MESSAGE_COLOUR), ("neighbour link", "#555555")]
    with solara.Row(
        classes=["role-key"], style={"flex-wrap": "wrap", "gap": "4px 12px", "max-width": "460px"}
    ):
        for label, colour in keys:
            solara.v.Html(
                tag="span",
                children=[
                    solara.v.Html(
                        tag="span",
                        style_=f"display:inline-block;width:12px;height:12px;margin-right:4px;"
                        f"border-radius:6px;background:{colour};border:1px solid #333",
                    ),
                    label,
                ],
            )


@solara.component
def FormationPicture(session: ViewSession, frame: int) -> Any:
    """The formation picture of this session, redrawn at each frame."""
    model = session.read(lambda m: m)
    fig = solara.use_memo(lambda: session.read(formation_figure), [frame, model])
    with solara.Card("Formation", classes=["formation-picture"]):
        solara.FigureMatplotlib(fig, dependencies=[frame, model], format="png")
        RoleKey()


@solara.component
def LivePlot(session: ViewSession, frame: int, live: bool) -> Any:
    """The live plot of this session: while it runs, redrawn at most once per PLOT_INTERVAL."""
    model = session.read(lambda m: m)
    last = solara.use_ref(None)  # (model, wall time, frame, figure) of the last drawing
    now = time.monotonic()
    drawn = last.current
    if (
        drawn is None
        or drawn[0] is not model
        or not live
        or (drawn[2] != frame and now - drawn[1] >= PLOT_INTERVAL)
    ):
        drawn = last.current = (model, now, frame, session.read(plot_figure))
    with solara.Card("Over model time", classes=["live-plot"]):
        solara.FigureMatplotlib(drawn[3], dependencies=[drawn[2], model], format="png")
