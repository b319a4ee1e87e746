"""One compiled kernel serves every run: its arguments have one type whatever the user passes
(an integer ``arrival_interval`` made ``head_time`` an int64 and compiled a second kernel, two
minutes, once per checkout)."""

from __future__ import annotations

from model import FormationModel
from model.engine.compiled.kernel import kernel_module


def test_integer_and_float_times_use_the_same_compiled_kernel():
    for interval in (3, 3.0, 0, 2.5):
        FormationModel(
            n_agents=6, engine="compiled", arrival_interval=interval, rng=0
        ).run_to_rest()
    FormationModel(n_agents=4, engine="compiled", switches=["line@40"], rng=1).run_to_rest()
    assert len(kernel_module().kernel.signatures) == 1, kernel_module().kernel.signatures
