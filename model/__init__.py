"""The formation model: identical agents that self-organise into a line, column or wedge."""

__version__ = "0.1.0"

from model import params
from model.engine.engines import ENGINES, check_engine
from model.engine.messages import MessageEngine
from model.engine.rest import Rest
from model.engine.waves import WaveEngine
from model.model import FormationModel
from model.modes.script import ARRIVAL_POLICIES, DEPARTURE_TARGETS, FORMATIONS
from model.modes.timeline import Timeline
from model.params import KEYWORDS, Params
from model.protocol.controller import ProtocolError
from model.protocol.state import Formation
from model.world import invariants
from model.world.frame import Frame

__all__ = [
    "ARRIVAL_POLICIES",
    "DEPARTURE_TARGETS",
    "ENGINES",
    "FORMATIONS",
    "KEYWORDS",
    "Formation",
    "FormationModel",
    "Frame",
    "MessageEngine",
    "Params",
    "ProtocolError",
    "Rest",
    "Timeline",
    "WaveEngine",
    "__version__",
    "check_engine",
    "invariants",
    "params",
]
