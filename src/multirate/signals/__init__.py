"""Generators, disturbance models, exogenous signals and desired trajectories.

One type, :class:`LTIGenerator` (``x' = A x``, ``d = c x``), is behind all of them:

* disturbance **models** for perfect rejection have no initial state:
  :func:`step_model`, :func:`sinusoid_model`, :func:`harmonics_model`;
* **signals** for simulation have one: :func:`constant`, :func:`sinusoid`,
  :func:`harmonics`, :func:`random_multisine`;
* desired **trajectories** are signals started at a given instant
  (:func:`seek_trajectory`, :func:`reference_model_trajectory`), or splines through
  samples (:func:`sampled_trajectory`).
"""

from .disturbance import augment, harmonics_model, sinusoid_model, step_model
from .exogenous import constant, harmonics, random_multisine, sinusoid
from .generator import LTIGenerator
from .trajectory import (
    GeneratorTrajectory,
    SampledTrajectory,
    SeekTrajectory,
    Trajectory,
    reference_model_trajectory,
    sampled_trajectory,
    seek_trajectory,
)

__all__ = [
    "GeneratorTrajectory",
    "LTIGenerator",
    "SampledTrajectory",
    "SeekTrajectory",
    "Trajectory",
    "augment",
    "constant",
    "harmonics",
    "harmonics_model",
    "random_multisine",
    "reference_model_trajectory",
    "sampled_trajectory",
    "seek_trajectory",
    "sinusoid",
    "sinusoid_model",
    "step_model",
]
