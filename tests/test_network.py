"""Message delivery: every message arrives exactly when its latency says, FIFO on every link."""

from __future__ import annotations

import pytest

from model import FormationModel


def record_deliveries(model: FormationModel) -> list[tuple[float, float, int, int, int]]:
    """(due, delivered_at, sender, receiver, send order) of every message, by wrapping delivery."""
    network = model.network
    dues: dict[int, tuple[float, int]] = {}
    log = []
    sent = iter(range(10**9))
    send, deliver = network.send, network._deliver

    def sending(msg):
        send(msg)
        due = next(due for due, _, queued in network._queue if queued is msg)
        dues[id(msg)] = (due, next(sent))

    def delivering(msg):
        due, order = dues.pop(id(msg))
        log.append((due, model.time, msg.sender.unique_id, msg.receiver.unique_id, order))
        deliver(msg)

    network.send, network._deliver = sending, delivering
    model.controller.send = sending  # the rules send through the controller's own reference
    return log


@pytest.mark.parametrize("latency_model", ["constant", "uniform", "exponential"])
@pytest.mark.parametrize("interval", [0.0, 0.5, 0.3])
def test_every_message_is_delivered_at_its_due_time(latency_model, interval):
    model = FormationModel(
        n_agents=30,
        arrival="random",
        arrival_interval=interval,
        latency_model=latency_model,
        switches=["line@20", "column@25"],
        rng=1,
    )
    log = record_deliveries(model)
    model.run_to_rest()
    assert log, "messages were sent"
    late = [entry for entry in log if entry[1] != entry[0]]
    assert late == []


def test_links_are_first_in_first_out():
    model = FormationModel(n_agents=40, arrival_interval=0.0, latency_model="exponential", rng=7)
    log = record_deliveries(model)
    model.run_to_rest()
    last_order: dict[tuple[int, int], int] = {}
    for _, _, sender, receiver, order in log:
        link = (sender, receiver)
        assert order > last_order.get(link, -1), f"overtaking on link {link}"
        last_order[link] = order


def test_a_payload_copy_keeps_every_value_but_the_first_hop_mark():
    from dataclasses import fields

    from model.protocol.messages import Payload
    from model.protocol.state import Formation

    original = Payload(
        a=1.5,
        b=2.0,
        c=3,
        i_left=4,
        i_right=5,
        counted=True,
        side="left",
        offset=(1.0, 2.0),
        imbalance=-1,
        formation=Formation.COLUMN,
        first=True,
    )
    copy = original.copy()
    for f in fields(Payload):
        expected = False if f.name == "first" else getattr(original, f.name)
        assert getattr(copy, f.name) == expected, f.name
