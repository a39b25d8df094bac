"""multirate: multirate digital servo control (Fujimoto & Hori, 2002).

Exact multirate discretization of delayed plants, perfect tracking control (PTC),
perfect disturbance rejection (PDR), their single-rate baselines, an exact hybrid
simulator and the paper's hard-disk-drive study.

The package is layered; each layer uses only the ones above it in this list:

* :mod:`multirate.models`: frame timing, plants with delay, exact lifting;
* :mod:`multirate.signals`: LTI generators (disturbance models, signals) and trajectories;
* :mod:`multirate.analysis`: loop analysis (S and T, margins, inter-sample steady state);
* :mod:`multirate.designs`: PTC, PDR and the baselines;
* :mod:`multirate.simulation`: open-loop responses, the closed-loop simulator, and
  :mod:`multirate.metrics` of its results;
* :mod:`multirate.hdd`: the paper's drive and its study; :mod:`multirate.cli` on top.

The names most programs need are re-exported here.
"""

import sys as _sys

from . import analysis, designs, hdd, models, signals, simulation
from ._validation import IllConditionedDesignWarning, SingularDesignError
from ._version import __version__ as __version__
from .designs import (
    DisturbanceRejectionController,
    Feedforward,
    MatchContinuous,
    PerfectTrackingController,
    PILeadController,
    PlaceFramePoles,
    PTCFeedforward,
    SettlingController,
    SingleRateDOB,
    ZeroPhaseController,
    ZPETCFeedforward,
    design_pdr,
    design_pi_lead,
    design_ptc,
    design_settling_control,
    design_single_rate_dob,
    design_zpetc,
    desired_state,
)
from .models import FrameTiming, LiftedBatch, LiftedPlant, Plant, PlantLike, lift, lift_batch
from .signals import (
    LTIGenerator,
    Trajectory,
    reference_model_trajectory,
    sampled_trajectory,
    seek_trajectory,
)
from .simulation import (
    Actuator,
    Disturbances,
    OpenLoopResponse,
    SimulationResult,
    UnstableLoopWarning,
    metrics,
    open_loop_response,
    simulate,
)

# ``multirate.metrics`` is the metrics module of the simulation layer under a short name
# (as ``os.path`` is ``posixpath``): ``from multirate.metrics import seek_time`` works.
_sys.modules[__name__ + ".metrics"] = metrics

__all__ = [
    "Actuator",
    "DisturbanceRejectionController",
    "Disturbances",
    "Feedforward",
    "FrameTiming",
    "IllConditionedDesignWarning",
    "LTIGenerator",
    "LiftedBatch",
    "LiftedPlant",
    "MatchContinuous",
    "OpenLoopResponse",
    "PILeadController",
    "PTCFeedforward",
    "PerfectTrackingController",
    "PlaceFramePoles",
    "Plant",
    "PlantLike",
    "SettlingController",
    "SimulationResult",
    "SingleRateDOB",
    "SingularDesignError",
    "Trajectory",
    "UnstableLoopWarning",
    "ZPETCFeedforward",
    "ZeroPhaseController",
    "analysis",
    "design_pdr",
    "design_pi_lead",
    "design_ptc",
    "design_settling_control",
    "design_single_rate_dob",
    "design_zpetc",
    "designs",
    "desired_state",
    "hdd",
    "lift",
    "lift_batch",
    "metrics",
    "models",
    "open_loop_response",
    "reference_model_trajectory",
    "sampled_trajectory",
    "seek_trajectory",
    "signals",
    "simulate",
    "simulation",
]
