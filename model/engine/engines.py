"""The engines by name, and which keyword combinations each can run."""

from __future__ import annotations

from model.engine.compiled import CompiledEngine, refuse
from model.engine.messages import MessageEngine
from model.engine.waves import WaveEngine

ENGINES: dict[str, type[MessageEngine]] = {
    "messages": MessageEngine,
    "waves": WaveEngine,
    "compiled": CompiledEngine,
}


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
    if engine == "compiled":
        bad = [
            (timed_moves, "timed_moves=True"),
            (trace, "trace=True"),
            (mode != "scripted", f"mode {mode!r}"),
        ]
        for is_bad, what in bad:
            if is_bad:
                raise refuse(what)
    return ENGINES[str(engine)]


def check_compiled_covers(
    protocol: str,
    loss: float,
    failures: int,
    leaves: int,
    departures: int,
    balance_first: bool = False,
) -> None:
    """A one-line ValueError for a keyword of a compiled-engine run that its kernel lacks."""
    bad = [
        (protocol != "thesis", f"protocol {protocol!r}"),
        (loss > 0, f"loss {loss!r}"),
        (failures > 0, f"failures {failures!r}"),
        (leaves > 0, f"leaves {leaves!r}"),
        (departures > 0, "fail or leave events"),
        (balance_first, "balance_first=True"),
    ]
    for is_bad, what in bad:
        if is_bad:
            raise refuse(what)
