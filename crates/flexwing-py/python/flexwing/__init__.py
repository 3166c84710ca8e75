"""flexwing: nonlinear aeroelasticity of very flexible aircraft, from Python.

The same Rust library as the ``flexwing`` command line: a deck, an analysis, a result whose
arrays are numpy arrays and whose ``to_dict()`` is the command's ``--json``::

    import flexwing
    r = flexwing.flutter(flexwing.models.patil_wing(), speeds=(20, 40, 1), linear=True)
    r.flutter_speed  # 32.19 m/s (Patil, Hodges & Cesnik 2001, Table 3: 32.21)
"""

from . import models
from ._native import version as _version
from .analyses import (
    FlightModesResult,
    FlutterResult,
    ModesResult,
    Result,
    SimulationResult,
    StaticResult,
    TrimResult,
    flight_modes,
    flutter,
    modes,
    simulate,
    speed_grid,
    static,
    trim,
)
from .deck import Deck
from .errors import AnalysisRefused, DeckError, FlexwingError, SolveError, StudyError
from .study import Study

__version__ = _version()

__all__ = [
    "AnalysisRefused",
    "Deck",
    "DeckError",
    "FlexwingError",
    "FlightModesResult",
    "FlutterResult",
    "ModesResult",
    "Result",
    "SimulationResult",
    "SolveError",
    "StaticResult",
    "Study",
    "StudyError",
    "TrimResult",
    "flight_modes",
    "flutter",
    "models",
    "modes",
    "simulate",
    "speed_grid",
    "static",
    "trim",
]
