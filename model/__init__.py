"""The formation model: identical agents that self-organise into a line, column or wedge."""

__version__ = "0.1.0"

from model import params
from model.model import FormationModel
from model.modes.script import ARRIVAL_POLICIES, DEPARTURE_TARGETS, FORMATIONS
from model.params import KEYWORDS
from model.protocol.controller import ProtocolError
from model.protocol.state import Formation
from model.world import invariants

__all__ = [
    "ARRIVAL_POLICIES",
    "DEPARTURE_TARGETS",
    "FORMATIONS",
    "KEYWORDS",
    "Formation",
    "FormationModel",
    "ProtocolError",
    "__version__",
    "invariants",
    "params",
]
