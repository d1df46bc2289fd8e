"""limbtwin: design legs that move and load the body exactly like the healthy leg."""

from limbtwin._toml import FileFormatError
from limbtwin.coefficients import (
    COEFFICIENT_NAMES,
    FULL,
    KINEMATIC,
    Coefficients,
    coefficient_values,
    coefficient_vector,
)
from limbtwin.design import DesignResult, DesignRun, solve
from limbtwin.leg import PARAMETER_NAMES, Leg, LegError, read_leg
from limbtwin.model import (
    STANDARD_GRAVITY,
    DynamicsModel,
    coefficient_model,
    physical_model,
)
from limbtwin.objectives import OBJECTIVES
from limbtwin.pareto import ParetoFront, pareto
from limbtwin.problem import DesignProblem

__version__ = "0.1.0"

__all__ = [
    "COEFFICIENT_NAMES",
    "FULL",
    "KINEMATIC",
    "OBJECTIVES",
    "PARAMETER_NAMES",
    "STANDARD_GRAVITY",
    "Coefficients",
    "DesignProblem",
    "DesignResult",
    "DesignRun",
    "DynamicsModel",
    "FileFormatError",
    "Leg",
    "LegError",
    "ParetoFront",
    "coefficient_model",
    "coefficient_values",
    "coefficient_vector",
    "pareto",
    "physical_model",
    "read_leg",
    "solve",
]
