"""The kernel forms are translated from the actions' one Python source (docs/engines.md).

The translated statements are Python syntax over numpy arrays, so they run here without
numba: on random payloads and agent states each action's kernel form must leave the arrays
as its Python form leaves the Payload and the agent. The compiled engine's differential tests
(test_compiled.py) check the whole kernel against ``engine="messages"``.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model.engine.compiled import translate
from model.engine.compiled.generate import row_kernel_source, untranslatable
from model.engine.compiled.layout import CONSTANTS, code_of
from model.engine.compiled.state import payload_defaults
from model.protocol import actions
from model.protocol.actions import Context
from model.protocol.messages import Message, Payload
from model.protocol.rules import TABLE
from model.protocol.state import Alignment, Formation, Signal

ROOT = Path(__file__).resolve().parents[1]
HEAL = {f"x{k}" for k in range(20, 42)}
#: Actions over the outgoing payload and the agent's alignment or formation only.
PAYLOAD_ACTIONS = ("A++", "C++", "A+even", "B+odd", "B:=i", "A:=C", "A:=C-B", "SRC1", "FIRST")


def test_no_kernel_text_is_written_by_hand():
    assert not hasattr(actions, "KERNEL_FORMS") and not hasattr(actions, "KERNEL_PREDICATES")
    source = (ROOT / "model/protocol/actions.py").read_text()
    assert "G[a," not in source and "P[OUT" not in source


def test_every_row_but_the_heal_rows_translates():
    refused = {rule.label for rule in TABLE if untranslatable(rule)}
    assert refused <= HEAL, refused - HEAL


def test_a_refused_row_names_itself_and_what_stopped_it():
    text = row_kernel_source("x20")
    assert "# row x20" in text and "no kernel form: DEPART" in text
    assert "status = ERR_UNSUPPORTED" in text


def _translated(source: str) -> str:
    tree = ast.parse(source).body[0]
    tr = translate.Translator("v_test", {"ctx": translate.CTX})
    tr.block(tree.body, 0)  # type: ignore[attr-defined]
    return "\n".join(tr.lines)


@pytest.mark.parametrize(
    ("source", "met"),
    [
        ("def f(ctx):\n    while True:\n        pass", "While"),
        ("def f(ctx):\n    ctx.agent.nothing = 1", "agent.nothing"),
        ("def f(ctx):\n    print(ctx.out.a)", "a call of print"),
        ("def f(ctx):\n    ctx.out.a = [1]", "List"),
    ],
)
def test_what_is_outside_the_subset_is_refused_with_what_it_met(source, met):
    with pytest.raises(translate.Untranslatable, match=met):
        _translated(source)


def test_an_early_return_makes_the_rest_its_else():
    text = _translated("def f(ctx):\n    if ctx.out.c > 2:\n        return\n    ctx.out.a = 1.0")
    assert text.splitlines() == [
        "if (int(P[OUT, PC]) > 2):",
        "    pass",
        "else:",
        "    P[OUT, PA] = 1.0",
    ]


def _run_kernel_form(action: str, pay: Payload, alignment: Alignment, formation: Formation):
    """The action's kernel form run as plain Python over numpy rows."""
    col = {n: CONSTANTS[n] for n in CONSTANTS}
    P = np.zeros((2, CONSTANTS["NP"]))
    P[0] = payload_defaults()
    for name, column in translate.PAYLOAD_COLUMNS.items():
        value = getattr(pay, name)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            P[0, col[column]] = value
    G = np.full((1, CONSTANTS["NG"]), -1, dtype=np.int64)
    G[0, col["A"]] = code_of(alignment)
    G[0, col["F"]] = code_of(formation)
    env = {**col, "P": P, "G": G, "OUT": 0, "a": 0}
    exec(translate.action_form(action), env)
    return P[0]


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(PAYLOAD_ACTIONS),
    st.floats(-50, 50, allow_nan=False),
    st.floats(-50, 50, allow_nan=False),
    st.integers(-20, 20),
    st.integers(0, 9),
    st.integers(0, 9),
    st.sampled_from(list(Alignment)),
    st.sampled_from(list(Formation)),
)
def test_a_translated_action_does_what_its_python_does(
    action, a, b, c, i_left, i_right, alignment, formation
):
    pay = Payload(a=a, b=b, c=c, i_left=i_left, i_right=i_right)

    class Agent:
        A, F = alignment, formation

    out = pay.copy()
    ctx = Context(
        None, Agent(), Message(Signal.R_FORWARD, None, None, ("join", 0), pay), out, ("join", 0)
    )  # type: ignore[arg-type]
    actions.ACTIONS[action](ctx)
    row = _run_kernel_form(action, pay, alignment, formation)
    for name in ("a", "b", "c", "i_left", "i_right", "first"):
        column = CONSTANTS[translate.PAYLOAD_COLUMNS[name]]
        assert row[column] == float(getattr(ctx.out, name)), (action, name)


def test_importing_the_model_does_not_load_numba():
    code = "import sys, model; print('numba' in sys.modules or 'llvmlite' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_data_rows_and_tallies_have_one_definition():
    from model import FormationModel
    from model.engine.compiled.generate import row_writes
    from model.engine.compiled.layout import COUNTER_OF
    from model.protocol.ledger import REPORTED, TALLIES

    model = FormationModel(n_agents=3, rng=0)
    assert tuple(model.datacollector.model_reporters) == (*REPORTED, "time_to_rest")
    assert set(REPORTED) | set(TALLIES) <= set(COUNTER_OF)
    assert row_writes().splitlines() == [
        f"ROWS[k, {i}] = C[{COUNTER_OF[name]}]" for i, name in enumerate(REPORTED)
    ]
