"""The view's controls: parameter sliders and menus, the run buttons, the formation buttons."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import solara
from mesa.visualization import Slider

from model.modes.script import ARRIVAL_POLICIES, FORMATIONS
from model.modes.spatial import MODES

#: The model's parameters a user sets before Reset, in Mesa's model_params convention.
#: N goes to 1,000 in both modes (benchmarks/view.py: about 3 frames a second at N = 500 and
#: 1,000 in spatial mode). Scripted, N agents arrive one per arrival interval: at N = 1,000 and
#: interval 20 the run lasts about 21,000 time units, hours of ▶ go at speed 1, while go until
#: at rest gets there in a few seconds.
MODEL_PARAMS: dict[str, Slider | dict[str, Any]] = {
    "n_agents": Slider("agents N", 11, 1, 1000, 1),
    "formation": {
        "type": "Select",
        "value": "wedge",
        "values": list(FORMATIONS),
        "label": "formation",
    },
    "arrival": {
        "type": "Select",
        "value": "random",
        "values": list(ARRIVAL_POLICIES),
        "label": "arrival policy",
    },
    "arrival_interval": Slider("arrival interval", 20.0, 0.0, 60.0, 1.0),
    "mode": {
        "type": "Select",
        "value": "scripted",
        "values": list(MODES),
        "label": "mode (spatial: agents search the workspace)",
    },
    "formation_velocity": Slider("formation velocity", 0.0, 0.0, 0.5, 0.05),
    "latency": Slider("latency", 1.0, 0.2, 5.0, 0.1),
    "rng": Slider("seed", 0, 0, 99, 1),
}
SPEED = Slider("speed (time units per frame)", 1, 1, 50, 1)


def default_params() -> dict[str, Any]:
    """Each parameter's starting value."""
    return {name: spec.get("value") for name, spec in MODEL_PARAMS.items()}


def shown(value: Any) -> str:
    """A parameter value as a slider label shows it."""
    return f"{value:g}" if isinstance(value, float) else str(value)


@solara.component
def ValueSlider(spec: Slider, value: Any, on_value: Callable[[Any], None]) -> Any:
    """A slider whose label shows its value at all times."""
    widget = solara.SliderFloat if spec.is_float_slider else solara.SliderInt
    widget(
        f"{spec.label}: {shown(value)}",
        value=value,
        on_value=on_value,
        min=spec.min,
        max=spec.max,
        step=spec.step,
    )


@solara.component
def ParameterInputs(params: solara.Reactive[dict[str, Any]]) -> Any:
    """One slider or menu per model parameter; the values take effect at Reset."""
    for name, spec in MODEL_PARAMS.items():

        def change(value: Any, name: str = name) -> None:
            params.set({**params.value, name: value})

        if isinstance(spec, Slider):
            ValueSlider(spec, params.value[name], change)
        else:
            solara.Select(
                spec["label"], values=spec["values"], value=params.value[name], on_value=change
            )


@solara.component
def RunControls(
    running: bool,
    playing: str | None,
    on_reset: Callable[[], None],
    on_run: Callable[[str | None], None],
    on_step: Callable[[], None],
    speed: solara.Reactive[int],
) -> Any:
    """Reset, go / pause, step and go until at rest, as NetLogo's setup, go and go-once."""
    with solara.Row(style={"flex-wrap": "wrap", "gap": "6px"}):
        solara.Button("Reset", color="primary", on_click=on_reset)
        if playing:
            solara.Button("❚❚ pause", color="primary", on_click=lambda: on_run(None))
        else:
            solara.Button(
                "▶ go", color="primary", on_click=lambda: on_run("go"), disabled=not running
            )
        solara.Button(
            "step", color="primary", on_click=on_step, disabled=bool(playing) or not running
        )
        solara.Button(
            "go until at rest",
            color="primary",
            on_click=lambda: on_run("rest"),
            disabled=bool(playing) or not running,
        )
    ValueSlider(SPEED, speed.value, speed.set)


@solara.component
def FormationButtons(
    on_add: Callable[[], None], on_switch: Callable[[str], None], note: str | None
) -> Any:
    """Bring an agent in, order a switch; either resumes a run that was at rest."""
    solara.Button("add agent", on_click=on_add)
    solara.Text("switch to:")
    with solara.Row():
        for target in FORMATIONS:
            solara.Button(target, on_click=lambda t=target: on_switch(t))
    if note:
        solara.Text(note, classes=["formation-note"])
