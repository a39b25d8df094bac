"""Time domain: exact open-loop responses, the closed-loop simulator, and metrics of results.

* :func:`open_loop_response`: a lifted plant driven by frames of held inputs;
* :func:`simulate`: the sampled-data loop with feedforward, feedback, disturbances,
  noise and actuator limits, batched over runs and perturbed plants;
* :mod:`multirate.simulation.metrics` (also ``multirate.metrics``): seek time, tracking
  error and PES statistics of the results.
"""

from . import metrics
from .response import open_loop_response
from .results import OpenLoopResponse, SimulationResult
from .simulator import Actuator, Disturbances, UnstableLoopWarning, simulate

__all__ = [
    "Actuator",
    "Disturbances",
    "OpenLoopResponse",
    "SimulationResult",
    "UnstableLoopWarning",
    "metrics",
    "open_loop_response",
    "simulate",
]
