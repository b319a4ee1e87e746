"""One browser session of the view: its own model, and what its buttons do to it."""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

from mesa import DataCollector
from mesa.experimental.scenarios import Scenario

from model.model import FormationModel


class ViewModel(FormationModel):
    """FormationModel for the view: a data row every time unit, and Mesa's reset contract.

    In spatial mode the arrival controls do not apply. Mesa's SolaraViz reset calls the model
    class with the parameters and ``scenario=Scenario(rng=seed)``: the seed is taken from it.
    """

    def __init__(
        self,
        mode: str = "scripted",
        arrival: str = "random",
        scenario: Scenario | None = None,
        **kwargs: Any,
    ) -> None:
        if scenario is not None:
            if kwargs.get("rng") is not None and kwargs["rng"] != scenario.rng:
                raise ValueError(
                    f"rng {kwargs['rng']!r} and scenario.rng {scenario.rng!r}: give one seed"
                )
            kwargs["rng"] = scenario.rng
        if mode == "spatial":
            kwargs.pop("arrival_interval", None)
        super().__init__(mode=mode, arrival=None if mode == "spatial" else arrival, **kwargs)
        self.datacollector = DataCollector(
            model_reporters={"time": "time", **self.datacollector.model_reporters}
        )

    def step(self) -> None:
        """The model's tick, then a row for the live plot if the tick recorded none."""
        times = self.datacollector.model_vars["time"]
        before = len(times)
        super().step()
        if len(times) == before:
            self.datacollector.collect(self)


class ViewSession:
    """A browser session's model and the lock its runner thread and its buttons share."""

    def __init__(self, params: Mapping[str, Any]) -> None:
        self.lock = threading.RLock()
        self.model = ViewModel(**params)
        self.generation = 0  # a run started before the last reset steps nothing
        self.frames = itertools.count(1)  # frame numbers, drawn by any thread
        self.drawn = 0  # the last frame the page has drawn
        self._drawing = threading.Condition()

    def mark_drawn(self, frame: int) -> None:
        """The page has drawn this frame."""
        with self._drawing:
            self.drawn = max(self.drawn, frame)
            self._drawing.notify_all()

    def wait_drawn(self, frame: int, timeout: float) -> bool:
        """Wait until the page has drawn this frame (or a later one); False on timeout."""
        with self._drawing:
            return self._drawing.wait_for(lambda: self.drawn >= frame, timeout)

    def read[T](self, look: Callable[[ViewModel], T]) -> T:
        """What ``look`` reads from the model, with no step under way."""
        with self.lock:
            return look(self.model)

    def reset(self, params: Mapping[str, Any]) -> None:
        """A new model from these parameters; on a ValueError the old one stays."""
        model = ViewModel(**params)
        with self.lock:
            self.model = model
            self.generation += 1

    def step(self) -> bool:
        """One time unit (if the run is not at rest); whether it still runs."""
        with self.lock:
            if self.model.running:
                self.model.step()
            return self.model.running

    def add_agent(self) -> bool:
        """A free agent arrives now at a random member; whether the run was at rest."""
        with self.lock:
            was_at_rest = not self.model.running
            self.model.arrive_now("random")
            return was_at_rest

    def switch(self, target: str) -> bool:
        """Order the leader to switch now; whether the run was at rest (ValueError if refused)."""
        with self.lock:
            was_at_rest = not self.model.running
            self.model.order_switch(target)
            return was_at_rest

    def advance(self, generation: int, steps: int | None, budget: float = 0.25) -> bool:
        """``steps`` time units, or (None) as many as fit in ``budget`` seconds; whether it runs on.

        A run started before the last reset (another ``generation``) steps nothing.
        """
        deadline = time.perf_counter() + budget
        with self.lock:
            if generation != self.generation:
                return False
            model = self.model
            done = 0
            while model.running and (
                done < steps if steps is not None else time.perf_counter() < deadline
            ):
                model.step()
                done += 1
            return model.running
