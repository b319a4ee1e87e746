"""Exhaustive exploration of message delivery orders (issue 15).

The explorer drives the real controller (``model.controller``) inside a real
``FormationModel``; only the network is swapped for per-link FIFO channels whose next
delivery the explorer chooses. The seams it relies on, to be kept by the restructure:

- ``FormationModel.network``: read by every send (``controller.model.network.send``); the
  explorer puts a ``FifoNetwork`` (a ``model.network.Network`` subclass) there.
- ``FormationModel.controller.deliver(msg)`` then ``FormationModel._after_batch()``: one
  delivery, exactly as the event loop does it.
- ``FormationModel.discover(agent, member)``, ``resolve(selector)`` and ``order_switch``: the
  scripted arrivals and switch orders.
- ``FormationModel.snapshot()`` and ``model.invariants.violations``: the at-rest checks.
- the agents' ``__dict__`` (every field but motion and accounting is protocol state) and the
  model's account fields listed in ``world.MODEL_FIELDS``, saved and restored per state.

Deliveries are untimed: latency, timed moves and spatial mode do not apply here. Failures
and message loss are not explored yet.
"""
