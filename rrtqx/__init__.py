"""rrtqx: the RRT-Q-infinity-X framework (RRT^X planning + robust intermittent Q-learning).

The implementation is model-free where the paper says so: :mod:`rrtqx.learning` never sees
the plant matrices; only :mod:`rrtqx.sim.plant` (the simulator) holds them.
"""

from rrtqx.errors import (
    DimensionError,
    NoSaddlePoint,
    ParameterError,
    RrtqxError,
    ScenarioError,
    SolverFailure,
)

__version__ = "0.1.0"

__all__ = [
    "RrtqxError",
    "DimensionError",
    "ParameterError",
    "ScenarioError",
    "SolverFailure",
    "NoSaddlePoint",
    "__version__",
]
