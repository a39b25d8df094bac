"""The NSS HDD benchmark: its drive population, disturbances and track-following score.

:mod:`multirate.nss.drive` builds the benchmark's plants, timing and disturbances from its
data; :mod:`multirate.nss.study` designs the controllers on its nominal model and scores
them on every case (``multirate benchmark nss``).
"""

from . import drive
from .drive import cases, disturbance, nominal_model, score, timing

__all__ = ["cases", "disturbance", "drive", "nominal_model", "score", "timing"]
