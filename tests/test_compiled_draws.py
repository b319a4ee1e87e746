"""The compiled engine's latency draws leave the model's generator as the per-message engine
does (model/engine/compiled/draws.py): drawn ahead by a twin, taken by the model's own
generator as the kernel uses them, and drawn again when something else drew in between."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import assert_same, both

from model import FormationModel
from model.engine.compiled import draws as draws_module
from model.engine.compiled.draws import LatencyDraws
from model.engine.compiled.generate import DRAW_MARGIN


@pytest.mark.parametrize(("code", "scalar"), [(1, "random"), (2, "exponential")])
def test_the_kernel_reads_the_values_the_generator_would_give_one_by_one(code, scalar):
    rng, reference = np.random.default_rng(7), np.random.default_rng(7)
    draws = LatencyDraws(rng, code, 0.7)

    def draw_one() -> float:
        return reference.random() if scalar == "random" else reference.exponential(0.7)

    values = draws.before(10)
    assert [values[k] for k in range(5)] == [draw_one() for _ in range(5)]
    draws.after(5)  # the kernel used five
    assert rng.bit_generator.state == reference.bit_generator.state
    rng.random(3), reference.random(3)  # something else draws (an arrival's spot)
    values = draws.before(10)
    assert values[draws.used] == draw_one()  # the twin follows the model's generator again
    draws.after(draws.used + 1)
    assert rng.bit_generator.state == reference.bit_generator.state


def test_constant_latency_draws_nothing():
    rng = np.random.default_rng(1)
    before = rng.bit_generator.state
    draws = LatencyDraws(rng, 0, 1.0)
    assert len(draws.before(DRAW_MARGIN)) == 0
    draws.after(0)
    assert rng.bit_generator.state == before


def test_a_call_that_runs_short_of_draws_asks_for_more_and_keeps_the_stream(monkeypatch):
    asked: list[int] = []
    before = LatencyDraws.before

    def spy(self: LatencyDraws, need: int) -> np.ndarray:
        asked.append(need)
        return before(self, need)

    monkeypatch.setattr(LatencyDraws, "before", spy)
    monkeypatch.setattr(draws_module, "CHUNK", 1)  # (each call starts with the bare minimum)
    params = dict(
        n_agents=60, formation="wedge", arrival="random", arrival_interval=0.0,
        latency_model="uniform", rng=3,
    )  # fmt: skip
    assert_same(*both("compiled", **params))
    assert max(asked) > 2 * DRAW_MARGIN  # (the kernel stopped short at a safe point, and went on)


@pytest.mark.parametrize("latency_model", ["uniform", "exponential"])
def test_a_generator_replaced_mid_run_is_the_one_drawn_from(latency_model):
    # Regression (found by an outside review): the draws kept the generator the model had when
    # it was built, so after Model.reset_rng the kernel's latencies came from the old stream.
    runs = []
    for engine in ("messages", "compiled"):
        model = FormationModel(
            engine=engine, n_agents=20, arrival_interval=1.0, latency_model=latency_model, rng=3
        )
        model.run_until(5.0)
        model.reset_rng(7)
        model.run_to_rest()
        runs.append(model)
    assert_same(*runs)
