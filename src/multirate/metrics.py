"""Metrics of simulated responses (the short name of :mod:`multirate.simulation.metrics`).

``from multirate.metrics import seek_time`` and ``multirate.metrics.seek_time`` are the
functions of :mod:`multirate.simulation.metrics` themselves.
"""

from .simulation.metrics import (
    ErrorStats,
    PESStatistics,
    SeekTime,
    pes_statistics,
    seek_time,
    settling_time,
    tracking_error,
)

__all__ = [
    "ErrorStats",
    "PESStatistics",
    "SeekTime",
    "pes_statistics",
    "seek_time",
    "settling_time",
    "tracking_error",
]
