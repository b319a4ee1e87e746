"""The compiled engine: the per-message path as one numba kernel generated from the rule table.

``layout`` names every column and code, ``helpers`` the small functions the kernel forms call,
``translate`` derives each action's and predicate's kernel form from its Python source in
``model.protocol.actions``, ``generate`` writes the kernel's source from ``model.protocol.rules``
and those forms, ``kernel`` loads it (numba-cached), ``state`` keeps the arrays and
the agent class over them, ``network`` is the Network interface over the kernel, ``engine``
the engine the model runs (docs/engines.md).
"""

from model.engine.compiled.engine import CompiledEngine, refuse

__all__ = ["CompiledEngine", "refuse"]
