"""The engines by name, and which keyword combinations each can run."""

from __future__ import annotations

from model.engine.messages import MessageEngine
from model.engine.waves import WaveEngine

ENGINES: dict[str, type[MessageEngine]] = {"messages": MessageEngine, "waves": WaveEngine}


def check_engine(
    engine: object,
    latency_model: str,
    timed_moves: bool,
    trace: bool,
    mode: str = "scripted",
) -> type[MessageEngine]:
    """The engine's class, or a one-line ValueError for an unknown one or a bad combination."""
    if not isinstance(engine, str) or engine not in ENGINES:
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
    return ENGINES[str(engine)]
