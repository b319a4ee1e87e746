"""The agent of the wave engine: its offset may sit in the engine's arrays until it is read."""

from __future__ import annotations

from model.protocol.agents import FormationAgent


class WaveAgent(FormationAgent):
    """A FormationAgent whose first look at its offset writes the engine's lazy state back."""

    stored_offset: list[float] | None = None

    @property
    def offset(self) -> list[float] | None:
        """The frame offset (x, y) in units of d; None while free."""
        engine = self.model.engine
        if engine.store.owns:
            engine.release()
        return self.stored_offset

    @offset.setter
    def offset(self, value: list[float] | None) -> None:
        engine = self.model.engine
        if engine.store.owns:
            engine.release()
        self.stored_offset = value
