"""The browser view: watch a formation assemble and switch, in the NetLogo tradition.

Run: ``.venv/bin/solara run model.io.app --host 127.0.0.1 --port 8765 --no-open``
(or ``./scripts/app``), then open http://127.0.0.1:8765.
"""

from __future__ import annotations

from typing import Any

import solara
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from mesa.visualization import Slider, SolaraViz, make_plot_component
from mesa.visualization.utils import update_counter

from model.io.draw import draw_formation, legend_handles
from model.model import FormationModel
from model.modes.script import ARRIVAL_POLICIES, FORMATIONS
from model.modes.spatial import MODES


class ViewModel(FormationModel):
    """FormationModel for the view: in spatial mode the arrival controls do not apply."""

    def __init__(self, mode: str = "scripted", arrival: str = "random", **kwargs: Any) -> None:
        if mode == "spatial":
            kwargs.pop("arrival_interval", None)
        super().__init__(mode=mode, arrival=None if mode == "spatial" else arrival, **kwargs)


def messages_in_flight(model: FormationModel) -> list[tuple[float, float]]:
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


def FormationView(model: FormationModel):
    """The formation now: roles, links, heading, and messages in flight."""
    update_counter.get()
    snapshot = model.snapshot()
    fig = Figure(figsize=(6.4, 6.0))
    ax = fig.subplots()
    draw_formation(ax, snapshot)
    d = snapshot["spacing"]
    dots = messages_in_flight(model)
    if dots:
        ax.scatter(
            [x / d for x, _ in dots],
            [y / d for _, y in dots],
            s=14,
            c="#CC3311",
            marker="s",
            zorder=5,
            label="message in flight",
        )
    members = sum(a["role"] != "free" for a in snapshot["agents"])
    ax.set_title(
        f"t = {snapshot['time']:g}   {snapshot['formation']} of {members}   "
        f"{'at rest' if snapshot['at_rest'] else 'running'}",
        fontsize=10,
    )
    handles = legend_handles()
    if dots:
        handles.append(Line2D([], [], marker="s", ls="", color="#CC3311", label="message"))
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.85)
    solara.FigureMatplotlib(fig, format="png")


def Controls(model: FormationModel):
    """Buttons: bring an agent in, switch the formation while it runs."""
    update_counter.get()
    message = solara.use_reactive("")

    def add_agent() -> None:
        model.arrive_now("random")
        update_counter.set(update_counter.value + 1)

    def switch(target: str) -> None:
        try:
            model.order_switch(target)
            message.set(f"ordered: {target}")
        except ValueError as exc:
            message.set(str(exc))
        update_counter.set(update_counter.value + 1)

    with solara.Card("Formation"):
        solara.Button("add agent", on_click=add_agent)
        solara.Text("switch to:")
        with solara.Row():
            for target in FORMATIONS:
                solara.Button(target, on_click=lambda t=target: switch(t))
        solara.Markdown(f"leader's formation: **{model.leader_agent.F}**")
        if message.value:
            solara.Markdown(message.value)


model_params = {
    "n_agents": Slider("agents N", 11, 1, 60, 1),
    "formation": {
        "type": "Select",
        "value": "wedge",
        "values": list(FORMATIONS),
        "label": "formation",
    },
    "arrival": {
        "type": "Select",
        "value": "random",
        "values": list(ARRIVAL_POLICIES),
        "label": "arrival policy",
    },
    "arrival_interval": Slider("arrival interval", 20.0, 0.0, 60.0, 1.0),
    "mode": {
        "type": "Select",
        "value": "scripted",
        "values": list(MODES),
        "label": "mode (spatial: agents search the workspace)",
    },
    "formation_velocity": Slider("formation velocity", 0.0, 0.0, 0.5, 0.05),
    "latency": Slider("latency", 1.0, 0.2, 5.0, 0.1),
    "rng": Slider("seed", 0, 0, 99, 1),
}

plots = make_plot_component(
    ["messages_total", "balance_maneuvers", "leader_reassignments"]
)  # (component, page)

page = SolaraViz(
    ViewModel(n_agents=11, rng=0),
    components=[(FormationView, 0), (Controls, 0), plots],
    model_params=model_params,
    name="Self-organizing formation",
)
page  # noqa: B018 - Solara shows the last expression
