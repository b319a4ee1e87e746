"""Messages per second of the model against a bare heapq loop, measured in one process.

The worst case for the message count is the one-sided wedge: every newcomer meets the right
end, so the k-th join's waves cross all k members. At n = 1,000 the whole run is measured;
at n = 10,000 a whole run (about 5e7 messages) would take hours here, so only its first
1,000,000 messages are (about its first 1,400 joins). Each ratio is of
two figures taken in the same run: the model, then the same number of no-op events through
a bare heapq loop (each event scheduling the next, as a wave's hops do). Two more lines
bound the model from below: the message path alone (the network and event loop with a
handler that does nothing) and the floor (``floor_hops``: the least a protocol hop can do in
hand-written CPython).

Run: .venv/bin/python -m benchmarks message_rate   (or benchmarks/message_rate.py [--quick])
"""

from __future__ import annotations

import heapq
import itertools
import sys
import time
from collections.abc import Callable
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from model import FormationModel
from model.engine.network import Network
from model.protocol.messages import Message
from model.protocol.state import Signal


def noop() -> None:
    """The bare loop's event: nothing."""


def bare_heapq(events: int) -> float:
    """Seconds for ``events`` no-op events through a heapq loop, each scheduling the next."""
    queue: list[tuple[float, int, object]] = [(0.0, 0, noop)]
    seq = itertools.count(1)
    done = 0
    t0 = time.perf_counter()
    while queue:
        due, _, fn = heapq.heappop(queue)
        fn()
        done += 1
        if done < events:
            heapq.heappush(queue, (due + 1.0, next(seq), noop))
    return time.perf_counter() - t0


def one_sided_wedge(n: int) -> FormationModel:
    """Joins one at a time, every newcomer at the right end: the most messages per join."""
    return FormationModel(
        n_agents=n, formation="wedge", arrival="right_end", arrival_interval=1.0,
        sequential=True, rng=0,
    )  # fmt: skip


def all_at_once(n: int) -> FormationModel:
    """Every agent arrives at t = 0 at the right end (the leader then): all n agents exist."""
    return FormationModel(
        n_agents=n, formation="wedge", arrival="right_end", arrival_interval=0.0, rng=0
    )


CHUNK = 20_000  # messages between two slices of the bare loop


def run_budget(model: FormationModel, budget: int | None) -> float:
    """Seconds to run to rest, or until ``budget`` messages were sent (checked every step)."""
    t0 = time.perf_counter()
    if budget is None:
        model.run_to_rest()
    elif getattr(model, "event_loop", None) is None:  # code from before the event loop
        while model.running and model.network.total < budget:
            model.step()
    else:
        with model.event_loop as loop:  # as run_to_rest steps, but stopping at the budget
            while model.running and model.network.total < budget:
                loop.advance(model.time + 1)
    return time.perf_counter() - t0


def interleaved(model: FormationModel, budget: int | None) -> tuple[float, float]:
    """Model seconds and bare-loop seconds for the same messages, timed in alternation.

    The model runs CHUNK messages at a time, each followed by as many events of the bare
    loop, so that both see the same load on a shared machine. Without a budget the model runs
    to rest (the same steps as run_to_rest, which the golden tests pin down).
    """
    model_s = bare_s = 0.0
    done = 0
    target = budget if budget is not None else float("inf")
    while model.running and done < target:
        model_s += run_budget(model, min(done + CHUNK, target))
        sent = model.network.total - done
        done = model.network.total
        if sent > 0:
            bare_s += bare_heapq(sent)
    return model_s, bare_s


def model_rate(label: str, model: FormationModel, budget: int | None) -> None:
    """Print the model's messages per second and its cost per message against heapq."""
    seconds, bare = interleaved(model, budget)
    messages = model.network.total
    per = seconds / messages * 1e6
    print(
        f"{label:44} {messages:>10,} msgs {seconds:8.2f} s {messages / seconds:>10,.0f} msg/s "
        f"{per:6.2f} us/msg | heapq {bare / messages * 1e6:5.2f} us/event | "
        f"ratio {seconds / bare:6.1f}"
    )


def network_path(messages: int) -> None:
    """The message path alone: Network.send, its queue and delivery, with a no-op handler."""
    model = FormationModel(n_agents=1, rng=0)
    a = model.leader_agent
    b = type(a)(model, a.position)
    left = [messages]

    def deliver(msg: Message) -> None:
        left[0] -= 1
        if left[0] > 0:
            network.send(Message(Signal.R_MOVE, msg.receiver, msg.sender, ("join", 0)))

    def after_batch() -> None:
        """Nothing to do between deliveries here."""

    # 64 hops per time unit, so that the step tick is a small share.
    network = Network(model, lambda: 1.0 / 64, deliver, after_batch, constant_latency=1.0 / 64)
    model.network = network
    network.send(Message(Signal.R_MOVE, a, b, ("join", 0)))
    seconds = bare = 0.0
    while not network.idle:  # in alternation with the bare loop, as in interleaved()
        sent = network.total
        t0 = time.perf_counter()
        model.run_for(64.0)
        seconds += time.perf_counter() - t0
        bare += bare_heapq(network.total - sent)
    print(
        f"{'message path alone (Network, no-op handler)':44} {messages:>10,} msgs "
        f"{seconds:8.2f} s {messages / seconds:>10,.0f} msg/s "
        f"{seconds / messages * 1e6:6.2f} us/msg | heapq {bare / messages * 1e6:5.2f} "
        f"us/event | ratio {seconds / bare:6.1f}"
    )


class _Member:
    """The least state a member of the floor loop needs."""

    __slots__ = ("R", "SF", "left_n", "received", "right_n", "y")

    def __init__(self) -> None:
        self.SF, self.R, self.y, self.received = 1, 2, 0.0, 0
        self.left_n: _Member | None = None
        self.right_n: _Member | None = None


class _Cause:
    """A join's message count, as one attribute."""

    __slots__ = ("messages",)

    def __init__(self) -> None:
        self.messages = 0


def floor_hops(messages: int, chain: int = 1_000) -> float:
    """Seconds for ``messages`` hops of the least a protocol hop can do in CPython.

    One wave runs along a chain of members, one hop per time unit, as a join's wave does in
    the one-sided wedge. Each hop: the deliveries of one time instant taken in order from a
    time-bucketed queue (cheaper than a heap here), a step tick counted, the row found by the
    signal and tested on two state variables, a move, an address stored, the next message
    queued, and the counts by signal, by cause and by receiver kept as plain increments. No
    Mesa, no rule table, no Message object: a lower bound for any per-message engine in
    pure Python, not a design.
    """
    members = [_Member() for _ in range(chain)]
    for inner, outer in itertools.pairwise(members):
        inner.left_n, outer.right_n = outer, inner
    by_signal = [0] * 8
    fired = [0] * 8
    done = steps = 0

    def forward(agent: _Member, message: tuple, push: Callable[[tuple], None]) -> None:
        if agent.SF == 1 and agent.R == 2:  # the row's guard
            fired[3] += 1
            agent.y += 1.0  # F
            agent.right_n = message[1]  # RNSA
            receiver = agent.left_n
            if receiver is not None:
                cause = message[3]
                push((7, agent, receiver, cause))
                by_signal[7] += 1
                cause.messages += 1
                receiver.received += 1

    rows = [None] * 7 + [forward]
    t0 = time.perf_counter()
    while done < messages:
        buckets = {1.0: [(7, members[0], members[1], _Cause())]}
        times = [1.0]
        tick = 1.0
        while times and done < messages:
            now = heapq.heappop(times)
            while tick <= now:
                steps += 1
                tick += 1.0
            batch = buckets.pop(now)
            later = buckets[now + 1.0] = []
            heapq.heappush(times, now + 1.0)
            for message in batch:
                done += 1
                rows[message[0]](message[2], message, later.append)
            if not later:
                del buckets[now + 1.0]
                times.remove(now + 1.0)
    return time.perf_counter() - t0


def floor_rate(messages: int) -> None:
    """Print the floor loop's cost per hop against the bare heapq loop, timed in alternation."""
    seconds = bare = 0.0
    for _ in range(max(1, messages // CHUNK)):
        seconds += floor_hops(CHUNK)
        bare += bare_heapq(CHUNK)
    total = max(1, messages // CHUNK) * CHUNK
    print(
        f"{'floor: least work per hop in CPython':44} {total:>10,} msgs {seconds:8.2f} s "
        f"{total / seconds:>10,.0f} msg/s {seconds / total * 1e6:6.2f} us/msg | heapq "
        f"{bare / total * 1e6:5.2f} us/event | ratio {seconds / bare:6.1f}"
    )


def main() -> None:
    """Print the rate figures (``--quick``: smaller sizes, for a smoke check)."""
    quick = "--quick" in sys.argv[1:]
    n_full, n_big, budget = (200, 2_000, 50_000) if quick else (1_000, 10_000, 1_000_000)
    print("## message rate: the model against a bare heapq loop (same process, same count)")
    floor_rate(20_000 if quick else 200_000)
    network_path(20_000 if quick else 200_000)
    model_rate(f"one-sided wedge n={n_full:,}, whole run", one_sided_wedge(n_full), None)
    model_rate(
        f"one-sided wedge n={n_big:,}, first {budget:,} msgs", one_sided_wedge(n_big), budget
    )
    print()


if __name__ == "__main__":
    main()
