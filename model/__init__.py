"""The formation model: identical agents that self-organise into a line, column or wedge."""

__version__ = "0.1.0"

from model.model import FormationModel
from model.protocol.controller import ProtocolError
from model.protocol.state import Formation
from model.world import invariants

__all__ = ["Formation", "FormationModel", "ProtocolError", "__version__", "invariants"]
