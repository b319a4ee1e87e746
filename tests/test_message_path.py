"""The cheap message path changes nothing: the compiled table picks the row the table's reading
picks, and the event loop runs events in Mesa's own order and hands Mesa back its clock."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mesa import Model
from mesa.experimental.mesa_signals import ObservableSignals

from model import FormationModel
from model.protocol.actions import ACTIONS, KEEPS_PAYLOAD, Context
from model.protocol.agents import FormationAgent
from model.protocol.controller import guard_holds, select
from model.protocol.messages import Message, Payload
from model.protocol.rules import rows_for
from model.protocol.state import Alignment, Balance, Formation, NeighbourRole, Role, Signal, Status


def reference_select(agent: FormationAgent, msg: Message):
    """The table read literally: the first row for the signal whose guard holds."""
    return next((r for r in rows_for(msg.signal) if guard_holds(r, agent, msg)), None)


@st.composite
def agent_and_message(draw):
    """Any combination of the state variables, blocking flags, neighbours and message flags."""
    model = FormationModel(events=[], rng=0)
    agent = FormationAgent(model, model.leader_agent.position)
    other = FormationAgent(model, model.leader_agent.position)
    agent.SF = draw(st.sampled_from(list(Status)))
    agent.R = draw(st.sampled_from(list(Role)))
    agent.A = draw(st.sampled_from(list(Alignment)))
    agent.RN = draw(st.sampled_from(list(NeighbourRole)))
    agent.B = draw(st.sampled_from(list(Balance)))
    agent.F = draw(st.sampled_from(list(Formation)))
    agent.held = draw(st.booleans())
    agent.switching = draw(st.booleans())
    agent.busy_with = draw(st.sampled_from([None, other]))
    agent.pending_side = draw(st.sampled_from([None, "left", "right"]))
    agent.left_n = draw(st.sampled_from([None, other]))
    agent.right_n = draw(st.sampled_from([None, other]))
    if draw(st.booleans()):
        agent.orders.append(draw(st.sampled_from(list(Formation))))
    agent.switch_target = draw(st.sampled_from([None, *Formation]))
    payload = Payload(counted=draw(st.booleans()), first=draw(st.booleans()))
    sender = draw(st.sampled_from([None, other]))
    msg = Message(draw(st.sampled_from(list(Signal))), sender, agent, ("join", 0), payload)
    return agent, msg


@settings(max_examples=400, deadline=None)
@given(agent_and_message())
def test_the_compiled_table_fires_the_row_the_table_says(case):
    agent, msg = case
    assert select(agent, msg) is reference_select(agent, msg)


@settings(max_examples=200, deadline=None)
@given(
    agent_and_message(),
    st.sampled_from(sorted(KEEPS_PAYLOAD)),
    st.floats(-3, 3),
    st.floats(-3, 3),
    st.integers(0, 5),
)
def test_actions_that_keep_the_payload_never_write_it(case, name, a, b, c):
    """A row of these actions alone sends on the payload it received, so none may change it."""
    agent, msg = case
    agent.offset = [0.0, 0.0]
    out = msg.payload
    out.a, out.b, out.c, out.ln, out.rn = a, b, c, agent.left_n, agent.right_n
    before = tuple(getattr(out, field) for field in Payload.__slots__)
    ctx = Context(agent.model.ledger, agent, msg, out, msg.cause)
    ACTIONS[name](ctx)
    assert ctx.out is out
    assert tuple(getattr(out, field) for field in Payload.__slots__) == before


def test_an_interrupted_run_resumes_exactly_where_it_stopped():
    """A time limit stops the loop mid-run; Mesa gets its tick and the pending delivery back."""
    params = dict(n_agents=40, arrival="random", arrival_interval=0.0, rng=4)
    whole = FormationModel(**params).run_to_rest()
    model = FormationModel(**params)
    with pytest.raises(TimeoutError):
        model.run_to_rest(time_limit=1e-9)
    assert model.time < whole["time"]
    for _ in range(5):
        model.step()  # plain Mesa steps in between
    assert model.run_to_rest() == whole


class Marked(FormationModel):
    """A model with outside events scheduled at the same instants as deliveries and ticks."""

    def mark(self) -> None:
        """Record when, and after how many deliveries, this event ran."""
        self.marks.append((self.time, self.network.total, self.steps))


def test_outside_events_interleave_with_deliveries_as_in_mesa():
    runs = []
    for use_loop in (True, False):
        model = Marked(n_agents=12, arrival_interval=1.0, rng=2)
        model.marks = []
        for t in (1.0, 2.0, 2.5, 3.0, 7.0, 12.0, 12.5):
            model.schedule_event(model.mark, at=t)
        if use_loop:
            model.run_until(20.0)
        else:
            Model._advance_time(model, 20.0)  # Mesa's own loop, every event a Mesa event
        runs.append((model.marks, model.network.total, model.steps, model.snapshot()))
    assert runs[0] == runs[1]


class Watched(FormationModel):
    """Subscribes to the clock from inside its own step, as a user's model might."""

    def step(self) -> None:
        super().step()
        if self.steps == 2:
            self.observe("time", ObservableSignals.CHANGED, self.seen)

    def seen(self, signal) -> None:
        """Record every clock change reported."""
        self.times.append(signal.additional_kwargs["new"])


def test_a_clock_subscription_made_mid_run_is_notified_as_in_mesa():
    """The loop sets the clock without the observable only while no one listens."""
    runs = []
    for use_loop in (True, False):
        model = Watched(n_agents=6, arrival_interval=0.0, latency=0.3, rng=1)
        model.times = []
        if use_loop:
            model.run_until(12.0)
        else:
            Model._advance_time(model, 12.0)  # Mesa's own loop, every event a Mesa event
        runs.append(model.times)
    assert len(runs[0]) > 5
    assert runs[0] == runs[1]
