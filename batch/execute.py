"""Running one sweep run anywhere (this process, a worker process, a Dask worker)."""

from __future__ import annotations

import json
import math
import re
import time
import traceback
from typing import Any

from batch.sweep import PARAMETER_KEYS, RunSpec
from model import FormationModel, __version__
from model.protocol.baselines import BaselineSignal, side_difference, violations
from model.protocol.baselines.meter import Meter
from model.protocol.state import NOT_MESSAGES, Alignment, Role, Signal

MESSAGE_COLUMNS = {
    sig.value: "msg_" + re.sub(r"[^a-z0-9]+", "_", sig.value.lower()).strip("_")
    for sig in (*Signal, *BaselineSignal)
    if sig not in NOT_MESSAGES
}
METRIC_COLUMNS = (
    "joins",
    "joins_left",
    "joins_right",
    "balance_maneuvers",
    "leader_reassignments",
    "switches",
    "messages_total",
    "max_messages_per_agent",
    "time_to_rest",
    "shape_error_max",
    "shape_error_mean",
    "failures",
    "leaves",
    "heal_time",
    "heal_time_max",
    "heal_messages",
    "heals_valid",
    "resends",
    "acks",
    # faults at any moment (issue 17): rejoins of dissolved pieces, and partitions reported
    "dissolved",
    "reseeds",
    "rejoin_messages",
    "partitions",
    # spatial mode (docs/protocol.md section 10); zero / null in scripted runs
    "avoidance_episodes",
    "recovery_error_max",
    "lost_to_timeout",
    "rejoin_time",
    "out_of_range",
    "beacons",
)
#: A metric named like a parameter keeps the parameter's column (what was asked: the switch
#: script, the failures and leaves ordered) and is stored as what happened, NAME_done.
STORED_AS = {name: f"{name}_done" if name in PARAMETER_KEYS else name for name in METRIC_COLUMNS}


def _param_columns(spec: RunSpec) -> dict[str, Any]:
    out = {}
    for key, value in spec.params:
        if key == "switches":
            out[key] = ",".join(value)
        elif key in ("heading", "obstacles"):
            out[key] = json.dumps(list(value))
        else:
            out[key] = value
    return out


def side_meter(model: FormationModel) -> list[int]:
    """The largest |left - right| among the followers at any join so far (a one-item list)."""
    worst = [0]

    def at_join(agent: Any) -> None:
        left = right = 0
        for member in (*model.members, agent):
            if member.R is Role.FOLLOWER:
                if member.A is Alignment.LEFT:
                    left += 1
                else:
                    right += 1
        worst[0] = max(worst[0], abs(left - right))

    model.ledger.on_join.append(at_join)
    return worst


def cause_totals(model: FormationModel) -> dict[str, int]:
    """Messages sent for switches and for balance maneuvers (by the Network's causes)."""
    totals = {"switch_messages": 0, "balance_messages": 0}
    for (kind, _), count in model.network.by_cause.items():
        if f"{kind}_messages" in totals:
            totals[f"{kind}_messages"] += count
    return totals


def heal_columns(heals: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-run columns from the snapshot's heal records: when each fault struck, how it healed."""
    return {
        "fault_time": heals[0]["time"] if heals else math.nan,
        "heal_during": ";".join(str(h["during"]) for h in heals),
        "repair": ";".join(str(h["repair"]) for h in heals),
        "heals": len(heals),
        "heals_local": sum(1 for h in heals if h["repair"] == "heal"),
        "heals_reassembly": sum(1 for h in heals if h["repair"] == "reassembly"),
    }


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run one spec to rest: its runs row and join rows, or its error row. Never raises."""
    started = time.perf_counter()
    try:
        model = FormationModel(rng=spec.seed, **spec.kwargs)
        worst = side_meter(model)
        meter = Meter(model)  # (issue 31: every method's costs counted the same way)
        snapshot = model.run_to_rest(max_time=spec.max_time, time_limit=spec.time_limit)
        problems = violations(snapshot, spec.kwargs.get("protocol", "thesis"))
    except Exception as exc:  # a run that raises is recorded, and the sweep goes on
        return {
            "key": spec.key,
            "error": {
                "run_key": spec.key,
                "seed": spec.seed,
                "params": json.dumps(dict(_param_columns(spec))),
                "error": f"{type(exc).__name__}: {exc}".splitlines()[0],
                "traceback": traceback.format_exc(),
                "wall_time": time.perf_counter() - started,
            },
        }
    metrics = snapshot["metrics"]
    row: dict[str, Any] = {"run_key": spec.key, "seed": spec.seed, **_param_columns(spec)}
    for name in METRIC_COLUMNS:
        row[STORED_AS[name]] = metrics[name]
    by_signal = metrics["messages_by_signal"]
    for signal, column in MESSAGE_COLUMNS.items():
        row[column] = by_signal.get(signal, 0)
    row.update(
        {
            "members": sum(1 for a in snapshot["agents"] if a["role"] != "free"),
            "side_difference": side_difference(snapshot),
            "side_difference_max": max(worst[0], side_difference(snapshot)),
            # spatial mode: how far the leader ended from the meeting point's track, in d (not
            # "drift": that column is the keyword's value, the rule the run followed)
            "leader_drift": math.nan if model.spatial is None else model.spatial.drift(),
            "moves": float(getattr(model.controller, "moves", math.nan)),  # baselines only
            **cause_totals(model),
            **meter.columns(),
            **heal_columns(snapshot["heals"]),
            "final_formation": snapshot["formation"],
            "end_time": snapshot["time"],
            "at_rest": snapshot["at_rest"],
            "violations": "; ".join(problems),
            "wall_time": time.perf_counter() - started,
            "version": __version__,
        }
    )
    joins = [{"run_key": spec.key, "join": k, **j} for k, j in enumerate(snapshot["joins"])]
    return {"key": spec.key, "run": row, "joins": joins}
