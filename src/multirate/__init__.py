"""multirate: multirate digital servo control (Fujimoto & Hori, 2002).

Exact multirate discretization of delayed plants, perfect tracking control (PTC),
perfect disturbance rejection (PDR), their single-rate baselines, an exact hybrid
simulator and the paper's hard-disk-drive study.
"""

from . import hdd
from ._validation import SingularDesignError
from .discretize import held_input_gains, zoh_blocks
from .lifting import LiftedPlant, lift
from .plant import Plant
from .response import OpenLoopResponse, open_loop_response
from .timing import FrameTiming

__all__ = [
    "FrameTiming",
    "LiftedPlant",
    "OpenLoopResponse",
    "Plant",
    "SingularDesignError",
    "hdd",
    "held_input_gains",
    "lift",
    "open_loop_response",
    "zoh_blocks",
]

__version__ = "0.1.0"
