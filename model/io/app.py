"""The browser view: watch a formation assemble and switch, in the NetLogo tradition.

Run: ``./scripts/app``, then open http://127.0.0.1:8765. Each browser session has its own
model. Reset builds a new one from the sliders and menus; go runs it until it is at rest,
step advances one time unit, go until at rest runs it there as fast as it can; adding an
agent or ordering a switch resumes a run that was at rest.
"""

from __future__ import annotations

import threading
import traceback
from typing import Any

import solara

from model.io.app_controls import (
    SPEED,
    FormationButtons,
    ParameterInputs,
    RunControls,
    default_params,
)
from model.io.app_monitors import Monitors
from model.io.app_plots import FormationPicture, LivePlot
from model.io.app_session import ViewModel, ViewSession

__all__ = ["Page", "ViewModel"]

TITLE = "Self-organizing formation"
FRAME_INTERVAL = 0.1  # seconds between frames while it goes
REST_PAUSE = 0.02  # seconds between frames while it goes until at rest
REST_BUDGET = 0.5  # seconds of stepping per frame while it goes until at rest
DRAW_TIMEOUT = 30.0


@solara.component
def Page() -> Any:
    """The page of one browser session."""
    session = solara.use_memo(lambda: ViewSession(default_params()), [])
    params = solara.use_reactive(default_params())
    frame = solara.use_reactive(0)
    playing = solara.use_reactive(None)  # None, "go" (a frame at a time) or "rest" (fast)
    speed = solara.use_reactive(SPEED.value)
    note = solara.use_reactive(None)
    error = solara.use_reactive(None)

    def redraw() -> int:
        shown = next(session.frames)
        frame.set(shown)
        return shown

    def runner(cancel: threading.Event) -> None:
        # The next frame is stepped only once the page has drawn this one: a thread that
        # changes state faster than the page draws keeps the page from ever being sent.
        mode, generation = playing.value, session.generation
        if mode is None:
            return
        try:
            while not cancel.is_set():
                steps = speed.value if mode == "go" else None  # the speed slider acts at once
                if not session.advance(generation, steps, REST_BUDGET):
                    break
                session.wait_drawn(redraw(), DRAW_TIMEOUT)
                cancel.wait(FRAME_INTERVAL if mode == "go" else REST_PAUSE)
        except Exception as exc:  # a model defect: say so on the page and in the server log
            traceback.print_exc()
            error.set(f"the run stopped: {type(exc).__name__}: {exc}")
        if not cancel.is_set():  # it stopped by itself: the buttons first, then the last frame
            playing.set(None)
        redraw()

    solara.use_thread(runner, dependencies=[playing.value], intrusive_cancel=False)
    solara.use_effect(lambda: session.mark_drawn(frame.value), [frame.value])

    def reset() -> None:
        playing.set(None)
        try:
            session.reset(params.value)
        except ValueError as exc:
            error.set(f"cannot reset: {exc}")
            return
        error.set(None)
        note.set(None)
        redraw()

    def step() -> None:
        session.step()
        redraw()

    def resume(was_at_rest: bool) -> None:
        redraw()
        if was_at_rest and playing.value is None:
            playing.set("go")

    def add_agent() -> None:
        try:
            was_at_rest = session.add_agent()
        except ValueError as exc:
            note.set(str(exc))
            return
        note.set(None)
        resume(was_at_rest)

    def switch(target: str) -> None:
        try:
            was_at_rest = session.switch(target)
        except ValueError as exc:
            note.set(str(exc))
            return
        note.set(f"ordered: {target}")
        resume(was_at_rest)

    running = session.read(lambda m: m.running)
    solara.Title(TITLE)
    with solara.AppBar():
        solara.AppBarTitle(TITLE)
    with solara.Sidebar():
        with solara.Card("Run"):
            RunControls(running, playing.value, reset, playing.set, step, speed)
        with solara.Card("Formation"):
            FormationButtons(add_agent, switch, note.value)
        with solara.Card("Model parameters", subtitle="they take effect at Reset"):
            ParameterInputs(params)
    with solara.Column():
        if error.value:
            solara.Error(error.value)
        Monitors(session, frame.value)
        with solara.Row(style={"flex-wrap": "wrap"}):
            FormationPicture(session, frame.value)
            LivePlot(session, frame.value, live=playing.value is not None)
