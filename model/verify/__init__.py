"""Exhaustive exploration of message delivery orders (issue 15).

The explorer drives the real controller (``model.protocol.controller``) inside a real
``FormationModel``; only the network is swapped for per-link FIFO channels whose next
delivery the explorer chooses. The seams it relies on, to be kept by the restructure:

- ``Controller.send``: every message the rules send goes through it; the explorer puts a
  ``FifoNetwork``'s ``send`` there (and the network itself at ``FormationModel.network``,
  whose setter hands it to the model's rest: "no message in flight" asks the FIFO channels).
- ``FormationModel.controller.deliver(msg)`` then ``FormationModel.after_batch()``: one
  delivery, exactly as the event loop does it.
- ``FormationModel.discover(agent, member)``, ``resolve(selector)`` and ``order_switch``: the
  scripted arrivals and switch orders.
- ``FormationModel.snapshot()`` and ``model.invariants.violations``: the at-rest checks.
- the agents' ``__dict__`` (every field but motion and accounting is protocol state), the
  ledger's fields (``world.LEDGER_FIELDS``) and the timeline's (its orders waiting and
  ``world.TIMELINE_FIELDS``), saved and restored per state (``world.Saved``: a tuple per
  agent, its containers frozen to tuples; message and firing tallies are not restored).

States merge by ``fingerprint``: a 128-bit hash of the state with agents as canonical labels.

Deliveries are untimed: latency, timed moves and spatial mode do not apply here. With
``Case.faults`` a failure or leave may strike at every state (``model.failures``), and the
failures' timed events (beacon deadlines and instants) run as transitions in time order.
Message loss is not explored.
"""
