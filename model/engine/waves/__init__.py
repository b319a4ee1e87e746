"""The wave engine: a join that overlaps nothing is applied to the whole chain at once.

A join (and the balance it triggers) that starts while nothing else is in flight sends a
fixed pattern of messages (docs/protocol.md sections 7 and 9): its relay waves reach every
member once, one hop per latency. ``plan`` computes that pattern from the chain's shape,
``apply`` applies its effect in bulk and counts every message it stands for, exactly as the
per-message engine would; ``store`` keeps the offsets a wave changes for a whole side lazily in
numpy arrays, written back at the first look at any agent's offset (``agent``); ``engine``
decides when a join may be applied (nothing else due before its last message) and hands the
run back to the per-message path otherwise; ``hops`` times each hop as the network would.
"""

from model.engine.waves.engine import WaveEngine
from model.engine.waves.hops import HopClock
from model.engine.waves.store import ChainStore

__all__ = ["ChainStore", "HopClock", "WaveEngine"]
