"""multirate: multirate digital servo control (Fujimoto & Hori, 2002).

Exact multirate discretization of delayed plants, perfect tracking control (PTC),
perfect disturbance rejection (PDR), their single-rate baselines, an exact hybrid
simulator and the paper's hard-disk-drive study.
"""

from . import analysis, disturbance, hdd, signals
from ._validation import SingularDesignError
from .discretize import held_input_gains, response_from_rest, zoh_blocks
from .dob import SingleRateDOB, design_single_rate_dob
from .lifting import LiftedPlant, lift
from .pdr import (
    DisturbanceRejectionController,
    MatchContinuous,
    PlaceFramePoles,
    design_pdr,
)
from .pilead import PILeadController, design_pi_lead
from .plant import Plant
from .ptc import PerfectTrackingController, PTCFeedforward, design_ptc
from .response import OpenLoopResponse, open_loop_response
from .settling import SettlingController, SettlingFeedforward, design_settling_control
from .simulation import Actuator, Disturbances, Feedforward, SimulationResult, simulate
from .systems import DiscreteSystem
from .timing import FrameTiming
from .trajectory import (
    ReferenceModelTrajectory,
    SampledTrajectory,
    SeekTrajectory,
    Trajectory,
    desired_state,
    reference_model_trajectory,
    sampled_trajectory,
    seek_trajectory,
)
from .zpetc import ZeroPhaseController, ZPETCFeedforward, design_zpetc

__all__ = [
    "Actuator",
    "DiscreteSystem",
    "DisturbanceRejectionController",
    "Disturbances",
    "Feedforward",
    "FrameTiming",
    "LiftedPlant",
    "MatchContinuous",
    "OpenLoopResponse",
    "PILeadController",
    "PTCFeedforward",
    "PerfectTrackingController",
    "PlaceFramePoles",
    "Plant",
    "ReferenceModelTrajectory",
    "SampledTrajectory",
    "SeekTrajectory",
    "SettlingController",
    "SettlingFeedforward",
    "SimulationResult",
    "SingleRateDOB",
    "SingularDesignError",
    "Trajectory",
    "ZPETCFeedforward",
    "ZeroPhaseController",
    "analysis",
    "design_pdr",
    "design_pi_lead",
    "design_ptc",
    "design_settling_control",
    "design_single_rate_dob",
    "design_zpetc",
    "desired_state",
    "disturbance",
    "hdd",
    "held_input_gains",
    "lift",
    "open_loop_response",
    "reference_model_trajectory",
    "response_from_rest",
    "sampled_trajectory",
    "seek_trajectory",
    "signals",
    "simulate",
    "zoh_blocks",
]

__version__ = "0.1.0"
