"""The view's monitors, as in NetLogo: a label and the model's current value, always shown."""

from __future__ import annotations

from typing import Any

import solara

from model.io.app_session import ViewModel, ViewSession

MONITORS = (  # key: label
    ("time", "time"),
    ("members", "members"),
    ("messages", "messages"),
    ("balance_maneuvers", "balance maneuvers"),
    ("leader_reassignments", "leader reassignments"),
    ("formation", "formation"),
    ("state", "state"),
)


def monitor_values(model: ViewModel) -> dict[str, str]:
    """Each monitor's text for the model as it stands now."""
    state = "running" if model.running else "at rest" if model.at_rest() else "stalled"
    return {
        "time": f"{model.time:g}",
        "members": str(len(model.members)),
        "messages": str(model.network.total),
        "balance_maneuvers": str(model.balance_maneuvers),
        "leader_reassignments": str(model.leader_reassignments),
        "formation": str(model.leader_agent.F),
        "state": state,
    }


@solara.component
def Monitors(session: ViewSession, frame: int) -> Any:
    """One box per monitor, its value read afresh at each frame."""
    values = session.read(monitor_values)
    with solara.Row(classes=["monitors"], style={"flex-wrap": "wrap", "gap": "8px"}):
        for key, label in MONITORS:
            solara.v.Html(
                tag="div",
                class_="monitor",
                attributes={"data-monitor": key},
                style_="border:1px solid #999;border-radius:4px;padding:4px 10px;min-width:110px",
                children=[
                    solara.v.Html(
                        tag="div",
                        class_="monitor-label",
                        style_="font-size:12px;color:#555",
                        children=[label],
                    ),
                    solara.v.Html(
                        tag="div",
                        class_="monitor-value",
                        style_="font-size:18px;font-weight:500",
                        children=[values[key]],
                    ),
                ],
            )
