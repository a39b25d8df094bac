"""Loop analysis: sensitivity and complementary sensitivity, margins, inter-sample steady state.

Works on the exact lifted model of a multirate loop (plant with delay, frame timing,
frame-rate feedback in the paper's sign); see :mod:`multirate.analysis.loops`. Metrics of
simulated responses are in :mod:`multirate.metrics`.
"""

from .loops import (
    LoopMargins,
    LoopResponse,
    SteadyStateProfile,
    loop_margins,
    loop_response,
    sinusoidal_steady_state,
)

__all__ = [
    "LoopMargins",
    "LoopResponse",
    "SteadyStateProfile",
    "loop_margins",
    "loop_response",
    "sinusoidal_steady_state",
]
