"""The network of the compiled engine: the Network interface over the kernel's heap and tallies.

The event loop sees one delivery event as before (``event_time``, ``event_id``, virtual or
real); when it comes, ``deliver_due`` hands the kernel the delivery instants it may take in a
row before anything else the loop runs (``run_ahead``: the next Mesa event, the loop's stop),
with the step ticks between them counted and their data-collection rows written as ``step()``
would. What the kernel recorded (joins, balances, rows, firings) then reaches the ledger, the
data collector and the controller's tallies, in order.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import TYPE_CHECKING

import numpy as np

from model.engine.compiled.draws import LatencyDraws
from model.engine.compiled.generate import DRAW_MARGIN, MARGIN
from model.engine.compiled.layout import (
    CAUSES,
    CONSTANTS,
    COUNTER_OF,
    ERR_DRAWS,
    ERR_INTERNAL,
    ERR_NO_ROW,
    ERR_ROOM,
    ERR_ROWS,
    ERR_UNSUPPORTED,
    LATENCY_CODES,
    LOG_JOIN,
    MET_ROLES,
    OK,
    SIDE_NAMES,
)
from model.engine.compiled.state import C_, T_, KernelState
from model.engine.mesa_compat import collect_row, time_setter
from model.engine.network import Network
from model.protocol.controller import ProtocolError
from model.protocol.ledger import REPORTED, TALLIES
from model.protocol.messages import Message, Payload
from model.protocol.rules import TABLE
from model.protocol.state import NOT_MESSAGES, Formation, Signal

if TYPE_CHECKING:
    from model.model import FormationModel

SIGNALS = tuple(Signal)
_NAMES = [str(s) for s in SIGNALS]
_COUNTED = np.array([s not in NOT_MESSAGES for s in SIGNALS])
_MP = {name: CONSTANTS[name] for name in CONSTANTS if name.startswith(("P", "M"))}
#: The ledger's members and tallies, as the kernel's counters (in this order).
_BOOKS = np.array([C_[COUNTER_OF[name]] for name in ("members", *TALLIES)])
_OBSERVED = np.array([C_[name] for name in ("OBS_MEMBERS", "OBS_BAL", "OBS_SWITCHES",
                                             "OBS_RUNNING")])  # fmt: skip


class KernelError(RuntimeError):
    """The kernel met a row it has no code for: a gap the engine's checks should have refused."""


class CompiledNetwork(Network):
    """Messages in flight and their tallies, kept in the kernel's arrays."""

    def __init__(self, model: FormationModel, state: KernelState, latency_model: str) -> None:
        self._model = model
        self.state = state
        self.latency_model = LATENCY_CODES[latency_model]
        self.draws = LatencyDraws(model.rng, self.latency_model, state.T[T_["LATENCY"]])
        self._event = None
        self.event_time = math.inf
        self.event_id = 0
        self._virtual = False
        self.trace = None
        self.reliable = None
        self.run_ahead = True  # the event loop may let the kernel take several instants
        self.calls = 0  # kernel calls (for the benchmarks)
        self._fired_seen = np.zeros(len(TABLE), dtype=np.int64)

    # --- the Network interface ----------------------------------------------------------
    @property
    def total(self) -> int:
        """Messages sent (counted ones)."""
        return int(self.state.C[C_["TOTAL"]])

    @property
    def last_delivery(self) -> float:
        """The time of the last delivery instant."""
        return float(self.state.T[T_["LAST_DELIVERY"]])

    @last_delivery.setter
    def last_delivery(self, value: float) -> None:
        self.state.T[T_["LAST_DELIVERY"]] = value

    @property
    def idle(self) -> bool:
        """True when no message is in flight."""
        return bool(self.state.C[C_["HN"]] == 0)

    @property
    def by_signal(self) -> Counter[str]:
        """Messages sent, by signal name (a copy)."""
        sigc = self.state.SIGC
        return Counter({_NAMES[k]: int(v) for k, v in enumerate(sigc) if v and _COUNTED[k]})

    @property
    def by_cause(self) -> Counter[tuple[str, int]]:
        """Messages sent, by cause (a copy)."""
        out: Counter[tuple[str, int]] = Counter()
        for kind, counts in (("join", self.state.CJ), ("balance", self.state.CB),
                             ("switch", self.state.CS)):  # fmt: skip
            for k in np.flatnonzero(counts):
                out[(kind, int(k))] = int(counts[k])
        return out

    @property
    def received(self) -> Counter[int]:
        """Messages sent to each agent, by unique_id (a copy)."""
        state = self.state
        return Counter(
            {state.agents[k].unique_id: int(state.RECV[k]) for k in np.flatnonzero(state.RECV)}
        )

    def in_flight(self) -> list[tuple[Message, float]]:
        """Every message in flight with its delivery time, rebuilt from the heap (for drawing)."""
        state = self.state
        head, size = int(state.C[C_["QH"]]), len(state.HD)
        slots = [(head + k) % size for k in range(int(state.C[C_["HN"]]))]
        return [(self._message(int(state.HM[i])), float(state.HD[i])) for i in slots]

    def _message(self, slot: int) -> Message:
        """A message row as a Message (addresses and the cause; the payload's numbers)."""
        row, agent = self.state.MP[slot], self.state.agent
        form = int(row[_MP["PFORM"]])
        payload = Payload(
            a=float(row[_MP["PA"]]), b=float(row[_MP["PB"]]), c=int(row[_MP["PC"]]),
            i_left=int(row[_MP["PIL"]]), i_right=int(row[_MP["PIR"]]),
            offset=(float(row[_MP["POX"]]), float(row[_MP["POY"]]))
            if row[_MP["PHASOFF"]] else None,
            first=bool(row[_MP["PFIRST"]]),
            counted=bool(row[_MP["PCOUNTED"]]), side=SIDE_NAMES.get(int(row[_MP["PSIDE"]]), ""),
            ln=agent(int(row[_MP["PLN"]])), rn=agent(int(row[_MP["PRN"]])),
            address=agent(int(row[_MP["PADDR"]])), imbalance=int(row[_MP["PIMB"]]),
            formation=None if form < 0 else tuple(Formation)[form],
            epoch=int(row[_MP["PEPOCH"]]),
        )  # fmt: skip
        cause = (CAUSES[int(row[_MP["MCK"]])], int(row[_MP["MCN"]]))
        if cause[0] == "internal":
            cause = ("internal", -1)
        message = Message(
            SIGNALS[int(row[_MP["MSIG"]])],
            agent(int(row[_MP["MSND"]])),
            agent(int(row[_MP["MRCV"]])),  # type: ignore[arg-type]
            cause,
            payload,
        )
        message.sent_at = float(row[_MP["MSENT"]])
        return message

    def send(self, message: Message) -> None:
        """Refused: in this engine every message is sent by the kernel."""
        raise KernelError(
            f"engine 'compiled': a {message.signal} sent from Python; the compiled engine "
            "sends its messages in the kernel only"
        )

    def head_due(self) -> float:
        """When the next message is due (inf if none)."""
        state = self.state
        return float(state.HD[state.C[C_["QH"]]]) if state.C[C_["HN"]] else math.inf

    def _wake_to_head(self) -> None:
        """The delivery event follows the heap's head (Network._wake_at)."""
        head = self.head_due()
        if head < self.event_time:
            self._wake_at(head)

    # --- the kernel calls -----------------------------------------------------------------
    def fire_now(self, receiver: int, sender: int, signal: Signal, cause: tuple[str, int]) -> None:
        """Fire one input at an agent now, as ``Controller.fire`` (a Discovered agent)."""
        state = self.state
        nfree = C_["NFREE"]
        while state.C[nfree] < 2 * MARGIN:
            state.grow_messages(self._model.engine.grow)
        state.C[nfree] -= 1
        slot = int(state.FREE[state.C[nfree]])
        row = state.MP[slot]
        row[: CONSTANTS["NP"]] = state.PDEF
        row[_MP["MSIG"]] = SIGNALS.index(signal)
        row[_MP["MSND"]] = sender
        row[_MP["MRCV"]] = receiver
        row[_MP["MCK"]] = CAUSES.index(cause[0])
        row[_MP["MCN"]] = cause[1]
        row[_MP["MNEXT"]] = -1
        self._call(0, slot, self._model.time)
        self._wake_to_head()

    def run_internal(self, agent: int) -> None:
        """The internal rows of an agent, now (``Controller.run_internal``)."""
        self._call(2, agent, self._model.time)
        self._wake_to_head()

    def deliver_due(self) -> None:
        """Deliver every message due now (one instant: outside the event loop's run-ahead)."""
        now = self._model.time
        self.deliver_ahead(now, now, math.inf, False, math.inf)

    def deliver_ahead(
        self, now: float, stop: float, head_time: float, head_after: bool, tick: float
    ) -> tuple[float, int, int]:
        """Deliver the instants due from ``now`` up to ``stop`` and before Mesa's next event.

        ``head_after``: that event comes after a delivery at its own time (lower priority).
        The step ticks from ``tick`` on that fall before the last instant are counted, and
        the rows ``step()`` would collect are collected; returns the next tick's time, the
        ticks counted and the ticks that would have run (``EventLoop.ticks_run``).
        """
        self._event = None
        self.event_time = math.inf
        state = self.state
        if self._model.timeline.orders:
            stop = now  # (orders wait for a leader: after_batch must look after each instant)
        if self.head_due() <= now:
            state.T[T_["LAST_DELIVERY"]] = now
        state.T[T_["TICK"]] = tick
        steps, run = int(state.C[C_["STEPS"]]), int(state.C[C_["TICKS_RUN"]])
        self._call(1, -1, now, stop, head_time, head_after)
        last = float(state.T[T_["NOW"]])
        if last != now:
            time_setter(self._model)(last)  # (the loop runs this only when no one observes it)
        self._wake_to_head()
        self._model.after_batch()
        steps = int(state.C[C_["STEPS"]]) - steps
        return float(state.T[T_["TICK"]]), steps, int(state.C[C_["TICKS_RUN"]]) - run

    def _call(
        self,
        mode: int,
        inject: int,
        now: float,
        stop: float = -math.inf,
        head_time: float = math.inf,
        head_after: bool = False,
    ) -> None:
        """One kernel call, then what it recorded passed on to the model."""
        state, model = self.state, self._model
        state.ensure(len(state.agents) + 1, model.ledger.switch_orders + state.orders_given)
        state.T[T_["NOW"]] = now
        state.C[C_["NLOG"]] = 0
        state.C[C_["NROWS"]] = 0
        ledger = model.ledger
        state.C[_BOOKS] = (len(ledger.members), *ledger.tallies())
        observed = model.last_observed
        if observed:
            state.C[_OBSERVED] = observed
        else:
            state.C[C_["OBS_MEMBERS"]] = -1  # (no row yet: the first tick writes one)
        engine, draws, need = model.engine, self.draws, 2 * DRAW_MARGIN
        draws.rng = model.rng  # (Model.reset_rng, or an assignment, may have replaced it)
        while True:
            while state.C[C_["NFREE"]] < 2 * MARGIN:
                state.grow_messages(engine.grow)
            values = draws.before(need)
            state.C[C_["NDRAWN"]] = draws.used
            status = engine.kernel(  # (each argument of one type: one compiled kernel serves all)
                int(mode), int(inject), float(stop), float(head_time), bool(head_after),
                int(bool(model.running)),
                state.G, state.X, state.MP, state.FREE, state.HD, state.HS, state.HM, state.C,
                state.T, state.SIGC, state.CJ, state.CB, state.CS, state.RECV, state.FIRED,
                state.LOG, state.LOGT, state.ROWS, state.ROWT, state.PDEF, state.ORDQ,
                state.LINK, values, self.latency_model,
            )  # fmt: skip
            draws.after(int(state.C[C_["NDRAWN"]]))
            if status == ERR_DRAWS:  # (at a safe point: before a delivery)
                need = 2 * max(need, len(values) - draws.used)
            elif status == ERR_ROOM:
                state.grow_messages(engine.grow)  # (at a safe point: before a delivery)
            elif status == ERR_ROWS:
                state.grow_records()  # (at a safe point: before a delivery)
            else:
                break
        self.calls += 1
        self._record()
        if status != OK:
            self._raise(status)

    def _record(self) -> None:
        """Joins, balances, data rows and firings of the last call, into the model's books."""
        state, model = self.state, self._model
        ledger = model.ledger
        C = state.C
        nlog = int(C[C_["NLOG"]])
        for (kind, x, size, role, side, _), at in zip(
            state.LOG[:nlog].tolist(), state.LOGT[:nlog].tolist(), strict=True
        ):
            if kind == LOG_JOIN:
                assert size == len(ledger.members)
                ledger.record_place(state.agents[x], SIDE_NAMES[side], MET_ROLES[role], at=at)
            else:
                ledger.mark_balanced(x)
        ledger.set_tallies(tuple(C[_BOOKS[1:]].tolist()))
        leader = int(C[C_["LEADER"]])
        if leader >= 0:
            ledger.leader = state.agents[leader]
        rows = int(C[C_["NROWS"]])
        if rows:
            collector = model.datacollector
            written = state.ROWS[:rows].tolist()
            for row, at in zip(written, state.ROWT[:rows].tolist(), strict=True):
                values = dict(zip(REPORTED, row, strict=True))
                values["time_to_rest"] = model.time_to_rest
                collect_row(collector, at, values)
            last = written[-1]
            model.last_observed = (last[0], last[2], last[4], model.running)
        fired = state.FIRED
        changed = np.flatnonzero(fired != self._fired_seen)
        if len(changed):
            counts = model.controller.fired_counts
            for r in changed:
                counts[TABLE[r].label] += int(fired[r] - self._fired_seen[r])
            self._fired_seen = fired.copy()

    def _raise(self, status: int) -> None:
        """The kernel's error, as the per-message engine would raise it."""
        state = self.state
        agent = state.agent(int(state.C[C_["ERR_AGENT"]]))
        if status == ERR_NO_ROW:
            sender = state.agent(int(state.C[C_["ERR_SENDER"]]))
            signal = SIGNALS[int(state.C[C_["ERR_SIGNAL"]])]
            raise ProtocolError(
                f"no rule for {signal} at agent {agent.unique_id} "
                f"(SF={agent.SF}, R={agent.R}, A={agent.A}, RN={agent.RN}, F={agent.F}, "
                f"B={agent.B}) from {None if sender is None else sender.unique_id}"
            )
        if status == ERR_INTERNAL:
            raise ProtocolError(f"internal rows of agent {agent.unique_id} do not settle")
        if status == ERR_UNSUPPORTED:
            row = TABLE[int(state.C[C_["ERR_SIGNAL"]])]
            raise KernelError(f"engine 'compiled': row {row.label} has no kernel form")
        raise KernelError(f"engine 'compiled': kernel status {status}")
