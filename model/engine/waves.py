"""The wave engine: a join that overlaps nothing is applied to the whole chain at once.

A join (and the balance it triggers) that starts while nothing else is in flight sends a
fixed pattern of messages (docs/protocol.md sections 7 and 9): its relay waves reach every
member once, one hop per latency. This module computes that pattern from the chain's shape,
applies its effect in bulk and counts every message it stands for, exactly as the
per-message engine would. Offsets that a wave changes for a whole side are kept lazily in
numpy arrays (``WaveEngine.owns``); the first look at any agent's offset writes them back
(``release``), after which the per-message engine can go on from the agents' state.
"""

from __future__ import annotations

from collections import defaultdict
from typing import TYPE_CHECKING

import numpy as np

from model.engine.clock import exact_sums
from model.protocol.actions import set_counts
from model.protocol.messages import Message
from model.protocol.state import (
    Alignment,
    Balance,
    Formation,
    NeighbourRole,
    Role,
    Signal,
    Status,
)

if TYPE_CHECKING:
    from model.model import FormationModel
    from model.protocol.agents import FormationAgent

ENGINES = ("messages", "waves")
LEFT, RIGHT = "left", "right"


def check_engine(
    engine: object,
    latency_model: str,
    timed_moves: bool,
    trace: bool,
    mode: str = "scripted",
) -> str:
    """The engine name, or a one-line ValueError for an unknown one or a bad combination."""
    if engine not in ENGINES:
        raise ValueError(f"engine {engine!r}: expected one of {', '.join(ENGINES)}")
    if engine == "waves":
        bad = [
            (latency_model != "constant", f"latency_model {latency_model!r}"),
            (timed_moves, "timed_moves=True"),
            (trace, "trace=True"),
            (mode != "scripted", f"mode {mode!r}"),
        ]
        for is_bad, what in bad:
            if is_bad:
                raise ValueError(
                    f"engine 'waves' with {what}: the wave engine needs scripted arrivals, "
                    "constant latency, instant moves and no message trace; use engine 'messages'"
                )
    return str(engine)


class HopClock:
    """The delivery time after k hops from t0, as the network's float additions give it."""

    def __init__(self, t0: float, latency: float, hops: int) -> None:
        self.t0, self.latency = t0, latency
        self._times: np.ndarray | None = None
        if not exact_sums(t0, latency, hops):
            steps = np.full(hops + 1, latency)
            steps[0] = t0
            self._times = np.add.accumulate(steps)  # sequential, like t = t + latency

    def at(self, k: int) -> float:
        """The time of hop k."""
        if self._times is None:
            return self.t0 + k * self.latency
        return float(self._times[k])


class WaveEngine:
    """Applies non-overlapping joins and their balances in bulk, counting every message."""

    def __init__(self, model: FormationModel) -> None:
        self.model = model
        self.owns = False  # offsets and received counts live here, not in the agents
        self.busy = False  # an episode is applied but its last message is not yet due
        self.end_time = 0.0
        self.episodes = 0
        self.fallbacks = 0
        self._stamp: tuple = ()
        self._end_event = None
        self._walked: tuple[FormationAgent | None, int] = (None, -1)
        # the chain, left end to right end, in a buffer that grows at both ends
        self.chain = np.zeros(0, dtype=np.int32)
        self.lo = self.hi = self.c = 0
        # per agent (indexed by unique_id): lazy offsets and received counts; an agent's chain
        # index is found in the chain when needed, so a shift of the chain touches nothing else
        self.idx0 = np.zeros(0, dtype=np.int64)
        self.side = np.zeros(0, dtype=np.int64)
        self.x0 = np.zeros(0)
        self.y0 = np.zeros(0)
        self.r0 = np.zeros(0, dtype=np.int64)
        self.agent_at: list[FormationAgent | None] = []
        self.y_all = 0.0
        self.y_side = [0.0, 0.0, 0.0]  # left, leader, right
        self.r_all = 0
        self.r_side = [0, 0, 0]
        self.formation = Formation.WEDGE

    # --- ownership of the lazy state ------------------------------------------------------
    def _stamp_now(self) -> tuple:
        m = self.model
        return (m.network.total, m.ledger.switch_orders, m.ledger.balance_maneuvers, len(m.members))

    def _fresh(self) -> bool:
        """True when the arrays describe the formation as it is (nothing ran since)."""
        if self.owns and self._stamp != self._stamp_now():
            self.release()
        return self.owns

    def release(self) -> None:
        """Write the lazy offsets and message counts back into the agents and the network."""
        if not self.owns:
            return
        self.owns = False
        uids = self.chain[self.lo : self.hi]
        x, y, r = self._actual(uids, np.arange(self.lo, self.hi))
        agent_at = self.agent_at
        for uid, xx, yy in zip(uids.tolist(), x.tolist(), y.tolist(), strict=True):
            agent_at[uid]._offset = [xx, yy]
        received = self.model.network.receiver_counts
        for uid, rr in zip(uids.tolist(), r.tolist(), strict=True):
            if rr:
                received[uid] += rr

    def _actual(self, uids: np.ndarray, index: np.ndarray) -> tuple:
        """Offsets x, y and messages received since the load, for agents at chain indexes."""
        side = self.side[uids]
        k = (index - self.idx0[uids]) * side
        f = self.formation
        dx = 0 if f is Formation.COLUMN else side * k
        dy = 0 if f is Formation.LINE else -k
        y_side = np.asarray(self.y_side)[side + 1]
        r_side = np.asarray(self.r_side)[side + 1]
        x = self.x0[uids] + dx
        y = self.y0[uids] + self.y_all + y_side + dy
        r = self.r0[uids] + self.r_all + r_side
        return x, y, r

    def _one(self, uid: int, index: int) -> tuple[float, float, int]:
        """``_actual`` for one agent, in plain Python numbers."""
        side = int(self.side[uid])
        k = (index - int(self.idx0[uid])) * side
        f = self.formation
        dx = 0 if f is Formation.COLUMN else side * k
        dy = 0 if f is Formation.LINE else -k
        x = float(self.x0[uid]) + dx
        y = float(self.y0[uid]) + self.y_all + self.y_side[side + 1] + dy
        r = int(self.r0[uid]) + self.r_all + self.r_side[side + 1]
        return x, y, r

    def _set(self, uid: int, index: int, side: int, x: float, y: float, r: int) -> None:
        """Give an agent actual values on a side (the lazy bases absorb the accumulators)."""
        self.side[uid] = side
        self.idx0[uid] = index
        self.x0[uid] = x
        self.y0[uid] = y - self.y_all - self.y_side[side + 1]
        self.r0[uid] = r - self.r_all - self.r_side[side + 1]

    def _move_side(self, uid: int, index: int, side: int) -> None:
        x, y, r = self._one(uid, index)
        self._set(uid, index, side, x, y, r)

    def _index(self, agent: FormationAgent) -> int:
        """The chain index of a member (a search: indexes shift with every insertion)."""
        hits = np.flatnonzero(self.chain[self.lo : self.hi] == agent.unique_id)
        return self.lo + int(hits[0]) if len(hits) else -1

    def _grow_slots(self, uid: int) -> None:
        size = len(self.idx0)
        if uid < size:
            return
        new = max(2 * size, uid + 1, 64)
        for name in ("idx0", "side", "x0", "y0", "r0"):
            old = getattr(self, name)
            grown = np.zeros(new, dtype=old.dtype)
            grown[:size] = old
            setattr(self, name, grown)
        self.agent_at.extend([None] * (new - size))

    def _load(self) -> None:
        """Take the formation at rest from the agents into the arrays."""
        model = self.model
        leader = model.leader_agent
        lefts, rights = [], []
        a = leader.left_n
        while a is not None:
            lefts.append(a)
            a = a.left_n
        a = leader.right_n
        while a is not None:
            rights.append(a)
            a = a.right_n
        members = [*reversed(lefts), leader, *rights]
        room = 2 * (model.n_arrivals + 2) + 8
        cap = len(members) + 2 * room
        self.chain = np.zeros(cap, dtype=np.int32)
        self.lo = room
        self.hi = room + len(members)
        self.c = room + len(lefts)
        uids = [m.unique_id for m in members]
        self._grow_slots(max(uids))
        self.chain[self.lo : self.hi] = uids
        idx = np.asarray(uids)
        self.idx0[idx] = np.arange(self.lo, self.hi)
        self.side[idx] = [-1] * len(lefts) + [0] + [1] * len(rights)
        self.x0[idx] = [m._offset[0] for m in members]
        self.y0[idx] = [m._offset[1] for m in members]
        self.r0[idx] = 0
        for m in members:
            self.agent_at[m.unique_id] = m
        self.y_all, self.y_side = 0.0, [0.0, 0.0, 0.0]
        self.r_all, self.r_side = 0, [0, 0, 0]
        self.formation = leader.F
        self.owns = True

    def _ensure_room(self) -> int:
        """Recentre the chain in a larger buffer when an end is reached; the index shift."""
        if self.lo > 0 and self.hi < len(self.chain):
            return 0
        n = self.hi - self.lo
        cap = 2 * len(self.chain) + 8
        start = (cap - n) // 2
        shift = start - self.lo
        chain = np.zeros(cap, dtype=np.int32)
        chain[start : start + n] = self.chain[self.lo : self.hi]
        self.idx0[chain[start : start + n]] += shift
        self.chain, self.lo, self.hi, self.c = chain, start, start + n, self.c + shift
        return shift

    def _at(self, index: int) -> FormationAgent | None:
        if self.lo <= index < self.hi:
            return self.agent_at[int(self.chain[index])]
        return None

    # --- hooks called by the model ----------------------------------------------------------
    def walk(self, side: str, steps: int) -> FormationAgent | None:
        """The member ``steps`` from the leader on a side (None: let the model walk)."""
        if self.busy or not self._fresh():
            return None
        if side == LEFT:
            index = self.c - min(steps, self.c - self.lo)
        else:
            index = self.c + min(steps, self.hi - 1 - self.c)
        found = self._at(index)
        self._walked = (found, index)
        return found

    def place_of(self, member: FormationAgent) -> tuple[str, int] | None:
        """A member's side and hops to the leader from the chain (None: walk the links)."""
        if self.busy or not self._fresh():
            return None
        walked, index = self._walked
        if walked is not member or self._at(index) is not member:
            index = self._index(member)
            if index < 0:
                return None
            self._walked = (member, index)
        if index == self.c:
            return ("leader", 0)
        return ("left" if index < self.c else "right", abs(index - self.c))

    def check_idle(self, what: str) -> None:
        """Refuse an outside call while an applied episode is still in flight."""
        if self.busy:
            raise ValueError(
                f"{what} at t={self.model.time:g} while engine 'waves' has a join in flight "
                f"until t={self.end_time:g}: give it as a scenario event or use engine 'messages'"
            )

    def _finish(self) -> None:
        """The last message of the applied episode is due now."""
        model = self.model
        self.busy = False
        self._end_event = None
        model.network.last_delivery = model.time
        model._after_batch()

    # --- a join ---------------------------------------------------------------------------
    def try_join(self, newcomer: FormationAgent, member: FormationAgent) -> bool:
        """Apply the newcomer's join in bulk if nothing overlaps it; False: send messages."""
        self.check_idle("a join")
        walked, self._walked = self._walked, (None, -1)  # where walk() found the member
        model = self.model
        leader = model.leader_agent
        quiet = (
            model.network.idle
            and not model._pending_orders
            and leader.is_leader
            and leader.ready
            and not leader.switching
            and not leader.held
            and not leader.orders
            and member.SF is Status.IN_FORMATION
        )
        if quiet and not self._fresh():
            self._load()
        plan = self._plan(member, walked) if quiet else None
        if plan is None or not self._clear_until(plan["end_time"]):
            self.fallbacks += 1
            self.release()
            return False
        self._apply(newcomer, member, plan)
        self.episodes += 1
        self._stamp = self._stamp_now()
        self.busy = True
        self.end_time = plan["end_time"]
        model.note_motion(self.end_time)  # the next sequential arrival waits for it
        self._end_event = model.schedule_event(self._finish, at=self.end_time)
        return True

    def _clear_until(self, end: float) -> bool:
        """True when no other Mesa event (arrival, switch, delivery) falls before ``end``."""
        model = self.model
        if model._script and model._script[0].t <= end:
            return False
        try:
            ahead = model._event_list.peek_ahead(2)
        except IndexError:
            return True
        tick = model._default_schedule._current_event
        return all(e.time > end for e in ahead if e is not tick)

    def _plan(self, member: FormationAgent, walked: tuple) -> dict | None:
        """Hop counts, sizes and the balance of the episode; None if it is not a plain one."""
        f = self.formation
        if member.F is not f or self.model.leader_agent.F is not f:
            return None
        c, lo, hi = self.c, self.lo, self.hi
        walked, i_met = walked
        if walked is not member or self._at(i_met) is not member:
            i_met = self._index(member)
        if i_met < 0:
            return None
        js = -1 if i_met < c else 1  # the join side: right of the leader and right followers
        s = 1 if self._at(i_met + js) is not None else 0
        a = 2 + 2 * s
        j = abs(i_met - c)
        q, other = (hi - 1 - c, c - lo) if js > 0 else (c - lo, hi - 1 - c)
        outer = q - j
        t_lead = a + 1 + j
        end = max(a + outer, t_lead + other)
        leader = self.model.leader_agent
        balance = None
        if f is not Formation.COLUMN:
            d0 = leader.left_count - leader.right_count
            if abs(d0) > 1:
                return None
            d1 = d0 + (1 if js < 0 else -1)
            if abs(d1) >= 2:
                hs = 1 if d1 < 0 else -1  # the heavy side: right-unbalanced sends right
                imbalance = d1 - 2 if d1 > 0 else d1 + 2
                if abs(imbalance) >= 2:
                    return None
                h = (q + 1) if hs == js else other
                light = other if hs == js else (q + 1)
                # the balance wave (h hops in a wedge, 1 in a line), LR-Update, Update
                end_b = max(t_lead + (h if f is Formation.WEDGE else 1), t_lead + 2)
                if light >= 1 or h >= 3:
                    end_b = max(end_b, t_lead + 3)
                end = max(end, end_b)
                balance = {"hs": hs, "h": h, "imbalance": imbalance}
        else:
            d1 = 0
        clock = HopClock(self.model.time, self.model.latency, end)
        return {
            "i_met": i_met,
            "js": js,
            "s": s,
            "a": a,
            "j": j,
            "q": q,
            "other": other,
            "outer": outer,
            "d1": d1,
            "balance": balance,
            "clock": clock,
            "end_time": clock.at(end),
        }

    def _apply(self, newcomer: FormationAgent, member: FormationAgent, plan: dict) -> None:
        """Every effect, count and record of the planned join, as if delivered one by one."""
        model = self.model
        fired = model.controller.fired_counts
        f = self.formation
        js, s, j, other, outer = plan["js"], plan["s"], plan["j"], plan["other"], plan["outer"]
        i_met = plan["i_met"]
        met_is_leader = member.R is Role.LEADER
        met_left = js < 0
        cause = ("join", newcomer.join_index)
        x_met, y_met, _ = self._one(member.unique_id, i_met)
        outer_nb = self._at(i_met + js)

        # --- messages and rows of the join (docs/protocol.md section 7) -----------------
        answer = (
            Signal.ANSWER_B if met_is_leader else (Signal.ANSWER_D if met_left else Signal.ANSWER_C)
        )
        row = "c" if met_is_leader else ("e" if met_left else "d")
        fired["b"] += 1
        if s:
            fired["x5"] += 1
            fired["x6"] += 1
            fired[row + "'"] += 1
        else:
            fired[row] += 1
        fired["f" if met_is_leader else ("h" if met_left else "g")] += 1
        inner = max(j - 1, 0)
        if met_left:
            forward, move = Signal.R_FORWARD, Signal.L_MOVE
            rows = (("q", 0 if met_is_leader else 1), ("l", inner), ("m", 1), ("p", other))
            move_row = "t"
        else:
            forward, move = Signal.L_FORWARD, Signal.R_MOVE
            rows = (("q", 0 if met_is_leader else 1), ("i", inner), ("j", 1), ("o", other))
            move_row = "s"
        for label, k in (*rows, (move_row, outer)):
            _add(fired, label, k)
        sent = [(Signal.REQUEST_INFO, 1), (answer, 1), (forward, j + 1 + other), (move, outer)]
        if s:
            sent += [(Signal.SPLIT, 1), (Signal.SPLIT_ACK, 1)]
        self._count(sent, cause)

        # --- the newcomer takes its place --------------------------------------------
        join_side, inward = (LEFT, RIGHT) if met_left else (RIGHT, LEFT)
        newcomer.F = member.F
        model.ledger.record_join(newcomer, Message(answer, member, newcomer, cause))
        model.joins[newcomer.join_index]["time"] = plan["clock"].at(plan["a"])
        newcomer.SF = Status.IN_FORMATION
        newcomer.R = Role.FOLLOWER
        newcomer.A = Alignment.LEFT if met_left else Alignment.RIGHT
        newcomer.RN = NeighbourRole.LEADER if met_is_leader else NeighbourRole.FOLLOWER
        member.set_neighbour(join_side, newcomer)
        newcomer.set_neighbour(inward, member)
        newcomer.set_neighbour(join_side, outer_nb)
        if outer_nb is not None:
            outer_nb.set_neighbour(inward, newcomer)
            outer_nb.RN = NeighbourRole.FOLLOWER

        # --- the waves: every member forward one in a wedge, the outer ones shift out -----
        if f is Formation.WEDGE:
            self.y_all += 1.0
        self.r_all += 1
        self.r0[member.unique_id] += 1 + s
        if outer_nb is not None:
            self.r0[outer_nb.unique_id] += s
        if f is Formation.COLUMN:
            place = (x_met, y_met - 1.0)
        else:
            place = (x_met + (-1.0 if met_left else 1.0), y_met)
        uid = newcomer.unique_id
        self._grow_slots(uid)
        self.agent_at[uid] = newcomer
        i_met += self._ensure_room()
        chain = self.chain
        if met_left:
            if outer:
                seg = slice(self.lo - 1, i_met - 1)
                chain[seg] = chain[self.lo : i_met].copy()
            self.lo -= 1
            i_new = i_met - 1
        else:
            if outer:
                seg = slice(i_met + 2, self.hi + 1)
                chain[seg] = chain[i_met + 1 : self.hi].copy()
            self.hi += 1
            i_new = i_met + 1
        chain[i_new] = uid
        self._set(uid, i_new, js, place[0], place[1], 1)

        # --- the leader counts the join --------------------------------------------------
        leader = model.leader_agent
        if f is Formation.COLUMN:
            set_counts(leader, 0 if leader.B is Balance.SEMI_BALANCED else 1)
        else:
            set_counts(leader, plan["d1"])
        leader.last_counted_join = newcomer.join_index
        if plan["balance"] is not None:
            self._balance(leader, plan["balance"])

    def _balance(self, leader: FormationAgent, bal: dict) -> None:
        """Table 3.3 k/n, u/w (or the line's), v/x, y/z, r: applied to the heavy side at once."""
        model = self.model
        fired = model.controller.fired_counts
        wedge = self.formation is Formation.WEDGE
        hs, h = bal["hs"], bal["h"]
        c = self.c
        new_leader = self._at(c + hs)
        second = self._at(c + 2 * hs)
        third = self._at(c + 3 * hs)
        first_light = self._at(c - hs)
        cause = model.ledger.record_balance(leader)
        set_counts(leader, 0)
        right = hs > 0
        fired["k" if right else "n"] += 1
        if wedge:
            fired["u" if right else "w"] += 1
            _add(fired, "v" if right else "x", h - 1)
        else:
            fired["u·line" if right else "w·line"] += 1
        fired["z" if right else "y"] += 1
        _add(fired, "y" if right else "z", 1 if second is not None else 0)
        _add(fired, "r", (first_light is not None) + (third is not None))
        sent = [
            (Signal.R_BALANCE if right else Signal.L_BALANCE, h if wedge else 1),
            (Signal.LR_UPDATE, 1 + (second is not None)),
            (Signal.UPDATE, (first_light is not None) + (third is not None)),
        ]
        self._count(sent, cause)
        # received: the balance wave, then LR-Update and Update
        if wedge:
            self.r_side[hs + 1] += 1
            self.y_side[hs + 1] += 2.0  # F2 on every heavy-side follower
        else:
            self.r0[new_leader.unique_id] += 1
        self.r0[leader.unique_id] += 1
        for agent in (second, first_light, third):
            if agent is not None:
                self.r0[agent.unique_id] += 1
        # roles: the old leader joins the light side, the first heavy follower leads
        leader.R = Role.FOLLOWER
        leader.A = Alignment.LEFT if right else Alignment.RIGHT
        leader.RN = NeighbourRole.LEADER
        new_leader.R = Role.LEADER
        set_counts(new_leader, bal["imbalance"])
        model.ledger.note_new_leader(new_leader)
        if second is not None:
            second.RN = NeighbourRole.LEADER
        for agent in (first_light, third):
            if agent is not None:
                agent.RN = NeighbourRole.FOLLOWER
        self._move_side(leader.unique_id, c, -hs)
        self._move_side(new_leader.unique_id, c + hs, 0)
        self.c = c + hs

    def _count(self, sent: list[tuple[Signal, int]], cause: tuple[str, int]) -> None:
        """Count messages as the network does at sending."""
        net = self.model.network
        by_signal = net.signal_counts
        total = 0
        for signal, k in sent:
            if k:
                by_signal[signal.value] += k
                total += k
        net.total += total
        net.cause_counts[cause] += total


def _add(counter: defaultdict, key: object, k: int) -> None:
    """Add k to a counter, leaving absent keys absent when k is 0 (as one-by-one counting)."""
    if k:
        counter[key] += k
