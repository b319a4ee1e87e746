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
        # (an agent being built has no offset in the arrays: nothing to write back for it;
        # releasing then would make every arrival reload the whole chain)
        if "stored_offset" in self.__dict__ and self.model.engine.store.owns:
            self.model.engine.release()
        self.stored_offset = value
