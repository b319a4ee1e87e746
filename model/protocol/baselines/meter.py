"""One meter for every method (issue 31): messages point to point, transmissions, receptions,
slot changes and distance travelled by members already placed, and the busiest agent by each.

A broadcast to k agents is k messages point to point, one transmission and k receptions
(``BaselineController.broadcast`` notes the k - 1); every other message is one of each. A slot
change is one move of a placed member in the formation frame (``FormationAgent.move_by``, the
thesis's rule actions and the baselines' ``take_slot`` alike); its distance is in units of d.
The wave and compiled engines move members in bulk, outside ``move_by``: their columns are NaN.
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import TYPE_CHECKING, Any

from model.protocol.agents import FormationAgent

if TYPE_CHECKING:
    from model.model import FormationModel

#: The meter's columns of the runs table, in order.
COLUMNS = (
    "messages_p2p",
    "max_sent_per_agent",
    "transmissions",
    "max_transmissions_per_agent",
    "receptions",
    "max_receptions_per_agent",
    "slot_changes",
    "max_slot_changes_per_agent",
    "travel",
    "max_travel_per_agent",
)


class Meter:
    """Counts a run's costs the same way whatever its protocol; attach before the run."""

    def __init__(self, model: FormationModel) -> None:
        self.model = model
        self.metered = model.engine.agent_class is FormationAgent  # (the message engine)
        self.changes: defaultdict[int, int] = defaultdict(int)
        self.travel: defaultdict[int, float] = defaultdict(float)
        if self.metered:
            model.motion_meter = self.moved

    def moved(self, agent: Any, dx: float, dy: float) -> None:
        """A placed member changed slot by (dx, dy), in units of d."""
        self.changes[agent.unique_id] += 1
        self.travel[agent.unique_id] += math.hypot(dx, dy)

    def columns(self) -> dict[str, float]:
        """The meter's columns (NaN on an engine that moves members outside move_by)."""
        if not self.metered:
            return dict.fromkeys(COLUMNS, math.nan)
        network = self.model.network
        sent, received = network.sender_counts, network.receiver_counts
        shared = getattr(self.model.controller, "shared", {})
        transmitted = {uid: count - shared.get(uid, 0) for uid, count in sent.items()}
        return {
            "messages_p2p": float(sum(sent.values())),
            "max_sent_per_agent": float(max(sent.values(), default=0)),
            "transmissions": float(sum(transmitted.values())),
            "max_transmissions_per_agent": float(max(transmitted.values(), default=0)),
            "receptions": float(sum(received.values())),
            "max_receptions_per_agent": float(max(received.values(), default=0)),
            "slot_changes": float(sum(self.changes.values())),
            "max_slot_changes_per_agent": float(max(self.changes.values(), default=0)),
            "travel": round(float(sum(self.travel.values())), 9),
            "max_travel_per_agent": round(float(max(self.travel.values(), default=0.0)), 9),
        }
