"""The formation model: identical agents that self-organise into a line, column or wedge."""

__version__ = "0.1.0"

from model import invariants
from model.controller import ProtocolError
from model.model import FormationModel
from model.state import Formation

__all__ = ["Formation", "FormationModel", "ProtocolError", "__version__", "invariants"]
