"""The compiled engine's arrays: agents as rows of integers, messages as rows of floats.

``KernelState`` owns every array the kernel reads and writes, grows them before a call needs
more room (the message arrays also grow inside the kernel) and hands them to the kernel in one
call. ``CompiledAgent`` is the Mesa agent whose state variables are these rows.
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from model.engine.compiled.generate import LOG_MARGIN, MARGIN
from model.engine.compiled.layout import (
    AGENT_FIELDS,
    CONSTANTS,
    COUNTERS,
    NOSIDE,
    PAYLOAD_FIELDS,
    SIDE_NAMES,
    SIDES,
    TIMES,
)
from model.protocol.agents import FormationAgent
from model.protocol.ledger import REPORTED
from model.protocol.rules import TABLE
from model.protocol.state import Alignment, Balance, Formation, NeighbourRole, Role, Signal, Status

if TYPE_CHECKING:
    from model.model import FormationModel

NG, NMF, NP = CONSTANTS["NG"], CONSTANTS["NMF"], CONSTANTS["NP"]
#: How many deliveries ahead the kernel asks for the message rows it will read (a FIFO queue
#: only; half as far for the receivers' rows); 0 asks for nothing. Concurrent arrivals at
#: n = 10,000 ran 1.1 to 3 times faster with it (docs/engines.md); one-at-a-time joins showed
#: no difference beyond the machine's own swings.
PREFETCH_AHEAD = 32
ROW_WIDTH = len(REPORTED)  # a data-collection row: the values the data collector reports
LOG_WIDTH = CONSTANTS["LOG_WIDTH"]
G_ = {name: k for k, name in enumerate(AGENT_FIELDS)}
C_ = {name: k for k, name in enumerate(COUNTERS)}
T_ = {name: k for k, name in enumerate(TIMES)}
FORMATIONS = tuple(Formation)


def payload_defaults() -> np.ndarray:
    """A default Payload as a row of floats (no addresses, no side, no formation)."""
    row = np.zeros(NP)
    for name in ("PSIDE", "PLN", "PRN", "PADDR", "PFORM"):
        row[PAYLOAD_FIELDS.index(name)] = -1.0
    return row


def aligned_full(shape: tuple[int, ...], fill: float, dtype: type) -> np.ndarray:
    """A new array set to ``fill`` whose data starts on a 64-byte cache line."""
    nbytes = int(np.prod(shape)) * np.dtype(dtype).itemsize
    raw = np.empty(nbytes + 64, dtype=np.uint8)
    start = -raw.ctypes.data % 64
    out = raw[start : start + nbytes].view(dtype).reshape(shape)
    out.fill(fill)
    return out


def _grown(array: np.ndarray, rows: int, fill: float = 0) -> np.ndarray:
    """The array with at least ``rows`` rows (doubling), new rows set to ``fill``."""
    if array.shape[0] >= rows:
        return array
    size = max(rows, 2 * array.shape[0])
    out = aligned_full((size, *array.shape[1:]), fill, array.dtype)
    out[: array.shape[0]] = array
    return out


class KernelState:
    """Every array the kernel works on, kept across calls."""

    def __init__(self, agents: int, latency: float) -> None:
        rows = max(agents, 8)
        self.G = aligned_full((rows, NG), -1, np.int32)  # (each row starts a cache line)
        self.X = np.zeros((rows, 2))
        self.RECV = np.zeros(rows, dtype=np.int64)
        self.CJ = np.zeros(rows, dtype=np.int64)
        self.CB = np.zeros(rows, dtype=np.int64)
        self.CS = np.zeros(8, dtype=np.int64)
        self.LOG = np.zeros((2 * rows + 8, LOG_WIDTH), dtype=np.int64)
        self.LOGT = np.zeros(2 * rows + 8)
        self.ROWS = np.zeros((2 * rows + 8, ROW_WIDTH), dtype=np.int64)
        self.ROWT = np.zeros(2 * rows + 8)
        messages = max(4 * rows + 64, 2 * MARGIN)
        self.MP = np.zeros((messages, NMF))
        self.FREE = np.arange(messages - 1, -1, -1, dtype=np.int64)
        self.HD = np.zeros(messages)
        self.HS = np.zeros(messages, dtype=np.int64)
        self.HM = np.zeros(messages, dtype=np.int64)
        self.C = np.zeros(len(COUNTERS), dtype=np.int64)
        self.C[C_["NFREE"]] = messages
        self.C[C_["LEADER"]] = -1
        self.C[C_["PREFETCH"]] = PREFETCH_AHEAD
        self.C[C_["PREFETCH_RECEIVER"]] = 1  # (0: the message rows only)
        self.T = np.zeros(len(TIMES))
        self.T[T_["LATENCY"]] = latency
        self.T[T_["FLOOR"]] = latency * 1e-3  # (network.make_latency_sampler's floor)
        self.SIGC = np.zeros(len(Signal), dtype=np.int64)
        self.FIRED = np.zeros(len(TABLE), dtype=np.int64)
        self.PDEF = payload_defaults()
        self.ORDQ = np.zeros(8, dtype=np.int64)  # switch orders handed to leaders, in order
        self.orders_given = 0
        from numba import types  # (numba loads with the first compiled run, not with the model)
        from numba.typed import Dict

        self.LINK = Dict.empty(key_type=types.int64, value_type=types.float64)
        self.agents: list[CompiledAgent] = []
        self._room = (0, 0)  # the agents and switch orders there is room for

    def new_slot(self, agent: CompiledAgent) -> int:
        """A row for a new agent (the arrays indexed by agent grow as needed)."""
        slot = len(self.agents)
        self.agents.append(agent)
        self.ensure(slot + 1)
        return slot

    def ensure(self, agents: int, switch_orders: int = 0) -> None:
        """Room for this many agents, their joins, switch orders, and what one call can log."""
        if agents <= self._room[0] and switch_orders <= self._room[1]:
            return  # (every call asks: most find the room there)
        self._room = (max(agents, self._room[0]), max(switch_orders, self._room[1]))
        self.CS = _grown(self.CS, switch_orders + 8)
        self.G = _grown(self.G, agents, -1)
        self.X = _grown(self.X, agents)
        self.RECV = _grown(self.RECV, agents)
        self.CJ = _grown(self.CJ, agents)
        self.CB = _grown(self.CB, agents)
        records = 2 * agents + 8 + 2 * LOG_MARGIN + 8 * switch_orders  # (a call's own firings)
        self.LOG = _grown(self.LOG, records)
        self.LOGT = _grown(self.LOGT, records)
        self.ROWS = _grown(self.ROWS, 2 * agents + 8)
        self.ROWT = _grown(self.ROWT, 2 * agents + 8)

    def grow_records(self) -> None:
        """Twice the rows for the ledger's records and the data rows (ERR_ROWS)."""
        self.LOG = _grown(self.LOG, 2 * self.LOG.shape[0])
        self.LOGT = _grown(self.LOGT, 2 * self.LOGT.shape[0])
        self.ROWS = _grown(self.ROWS, 2 * self.ROWS.shape[0])
        self.ROWT = _grown(self.ROWT, 2 * self.ROWT.shape[0])

    def grow_messages(self, grow: Callable) -> None:
        """Twice the message rows (the generated ``grow``, which keeps the free list)."""
        self.MP, self.FREE, self.HD, self.HS, self.HM = grow(
            self.MP, self.FREE, self.HD, self.HS, self.HM, self.C
        )

    def give_orders(self, row: int, codes: list[int]) -> None:
        """Append switch orders for the agent in this row (the one leader that holds any)."""
        C, G = self.C, self.G
        held = np.flatnonzero(G[: len(self.agents), G_["NORD"]] > 0)
        if len(held) and (len(held) > 1 or held[0] != row):
            raise RuntimeError("engine 'compiled': switch orders held by two agents at once")
        tail = int(C[C_["ORDT"]])
        self.ORDQ = _grown(self.ORDQ, tail + len(codes))
        self.ORDQ[tail : tail + len(codes)] = codes
        C[C_["ORDT"]] = tail + len(codes)
        G[row, G_["NORD"]] += len(codes)
        self.orders_given += len(codes)

    def agent(self, slot: int) -> CompiledAgent | None:
        """The agent in a row, or None for -1."""
        return None if slot < 0 else self.agents[slot]


def _enum_column(name: str, enum: tuple) -> property:
    k = G_[name]

    def get(self: CompiledAgent) -> Any:
        return enum[self._state.G[self.kernel_row, k]]

    def put(self: CompiledAgent, value: Any) -> None:
        self._state.G[self.kernel_row, k] = enum.index(value)

    return property(get, put, doc=f"{name}, kept in the engine's arrays.")


def _int_column(name: str, kind: type = int) -> property:
    k = G_[name]

    def get(self: CompiledAgent) -> Any:
        return kind(self._state.G[self.kernel_row, k])

    def put(self: CompiledAgent, value: Any) -> None:
        self._state.G[self.kernel_row, k] = int(value)

    return property(get, put, doc=f"{name}, kept in the engine's arrays.")


def _address_column(name: str) -> property:
    k = G_[name]

    def get(self: CompiledAgent) -> Any:
        return self._state.agent(int(self._state.G[self.kernel_row, k]))

    def put(self: CompiledAgent, value: Any) -> None:
        self._state.G[self.kernel_row, k] = -1 if value is None else value.kernel_row

    return property(get, put, doc=f"{name}, an address kept in the engine's arrays.")


class CompiledAgent(FormationAgent):
    """A FormationAgent whose state variables, addresses and offset are rows of the arrays."""

    F = _enum_column("F", tuple(Formation))
    R = _enum_column("R", tuple(Role))
    SF = _enum_column("SF", tuple(Status))
    A = _enum_column("A", tuple(Alignment))
    RN = _enum_column("RN", tuple(NeighbourRole))
    B = _enum_column("B", tuple(Balance))
    left_n = _address_column("LN")
    right_n = _address_column("RT")
    busy_with = _address_column("BUSY")
    left_count = _int_column("LC")
    right_count = _int_column("RC")
    last_counted_join = _int_column("LCJ")
    held = _int_column("HELD", bool)
    switching = _int_column("SWITCHING", bool)
    epoch = _int_column("EPOCH")
    link_from = _address_column("LINKFROM")

    def __init__(self, model: FormationModel, world_pos: np.ndarray) -> None:
        state: KernelState = model.engine.state
        self._state = state
        self.kernel_row = state.new_slot(self)
        state.G[self.kernel_row, G_["DQH"] : G_["DQN"] + 1] = (-1, -1, 0)
        state.G[self.kernel_row, G_["HASOFF"]] = 0
        for name in ("AWL", "AWR", "NORD", "CENSUS", "EPOCH"):
            state.G[self.kernel_row, G_[name]] = 0
        super().__init__(model, world_pos)

    @property
    def orders(self) -> deque[Formation]:
        """The switch orders this agent holds (a copy of the engine's queue)."""
        state = self._state
        head, count = int(state.C[C_["ORDH"]]), int(state.G[self.kernel_row, G_["NORD"]])
        return deque(FORMATIONS[int(c)] for c in state.ORDQ[head : head + count])

    @orders.setter
    def orders(self, value: deque) -> None:
        if value:
            raise ValueError("engine 'compiled': switch orders are handed through the engine")

    @property
    def awaiting(self) -> Counter[str]:
        """Held answers still due, per side (a copy of the engine's columns)."""
        row = self._state.G[self.kernel_row]
        return Counter(
            {s: int(row[G_[k]]) for s, k in (("left", "AWL"), ("right", "AWR")) if row[G_[k]]}
        )

    @awaiting.setter
    def awaiting(self, value: Counter) -> None:
        self._state.G[self.kernel_row, G_["AWL"]] = value.get("left", 0)
        self._state.G[self.kernel_row, G_["AWR"]] = value.get("right", 0)

    @property
    def census(self) -> dict[str, int | None]:
        """A new leader's side counts still due: none in the runs this engine covers."""
        if self._state.G[self.kernel_row, G_["CENSUS"]]:
            raise RuntimeError("engine 'compiled': a census under way has no Python view")
        return {}

    @census.setter
    def census(self, value: dict) -> None:
        if value:
            raise ValueError("engine 'compiled': a census lives in the kernel's arrays")

    @property
    def switch_target(self) -> Formation | None:
        """The formation the switch under way goes to (None before any)."""
        code = int(self._state.G[self.kernel_row, G_["TARGET"]])
        return None if code < 0 else FORMATIONS[code]

    @switch_target.setter
    def switch_target(self, value: Formation | None) -> None:
        self._state.G[self.kernel_row, G_["TARGET"]] = (
            -1 if value is None else FORMATIONS.index(value)
        )

    @property
    def switch_cause(self) -> tuple[str, int]:
        """The cause the switch wave is accounted to."""
        return ("switch", int(self._state.G[self.kernel_row, G_["SCK"]]))

    @switch_cause.setter
    def switch_cause(self, value: tuple[str, int]) -> None:
        self._state.G[self.kernel_row, G_["SCK"]] = value[1]

    @property
    def pending_side(self) -> str | None:
        """The side waiting for a LINK (None if none), kept in the engine's arrays."""
        return SIDE_NAMES.get(int(self._state.G[self.kernel_row, G_["PEND"]]))

    @pending_side.setter
    def pending_side(self, value: str | None) -> None:
        self._state.G[self.kernel_row, G_["PEND"]] = SIDES.get(value, NOSIDE)

    @property
    def offset(self) -> list[float] | None:
        """The frame offset (x, y) in units of d, a copy of the engine's row; None while free."""
        if not self._state.G[self.kernel_row, G_["HASOFF"]]:
            return None
        x, y = self._state.X[self.kernel_row]
        return [float(x), float(y)]

    @offset.setter
    def offset(self, value: list[float] | None) -> None:
        state, slot = self._state, self.kernel_row
        state.G[slot, G_["HASOFF"]] = value is not None
        if value is not None:
            state.X[slot] = value

    @property
    def deferred(self) -> list:
        """The message rows of the mail this agent keeps, in order (read only)."""
        state = self._state
        out, m = [], int(state.G[self.kernel_row, G_["DQH"]])
        while m >= 0:
            out.append(m)
            m = int(state.MP[m, CONSTANTS["MNEXT"]])
        return out

    @deferred.setter
    def deferred(self, value: list) -> None:
        if value:
            raise ValueError("engine 'compiled': deferred mail lives in the kernel's arrays")
