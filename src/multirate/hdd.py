"""The 3.5-in hard disk drive of the paper's section 3 (Table 1), in tracks and volts.

Units: position in tracks (track pitch ``T_p`` = 3.608 um), input in volts, time in
seconds. The nominal design model is ``P_c(s) = K e^{-s T_d} / s^2`` (eq. 35) with
``K = K_f K_a / (M_p T_p)`` and ``T_d = T_calc + T_equiv``.

The "actual plant" used for simulation adds the first mechanical resonance, which the
paper only places "around 2.7 kHz". Its parameters are this project's documented
assumption (``../shared/NOTES.md``): ``w_r = 2 pi 2700``, ``zeta = 0.05``,
``kappa = -0.3``; every function takes them as arguments so that their effect can be
studied.
"""

from __future__ import annotations

from .plant import Plant
from .timing import FrameTiming

__all__ = [
    "AMPLIFIER_GAIN",
    "CALC_DELAY",
    "EQUIV_DELAY",
    "FORCE_CONSTANT",
    "GAIN",
    "INPUT_MULTIPLICITY",
    "MASS",
    "SAMPLING_PERIOD",
    "TOTAL_DELAY",
    "TRACK_PITCH",
    "actual_plant",
    "nominal_plant",
    "timing",
]

AMPLIFIER_GAIN = 1.996  #: K_a, A/V
FORCE_CONSTANT = 2.95  #: K_f, N/A
MASS = 6.983e-3  #: M_p, kg
TRACK_PITCH = 3.608e-6  #: T_p, m/trk
SAMPLING_PERIOD = 138.54e-6  #: T_s, s
CALC_DELAY = 38e-6  #: T_calc, s
EQUIV_DELAY = 38.7e-6  #: T_equiv, s
TOTAL_DELAY = CALC_DELAY + EQUIV_DELAY  #: T_d, s
INPUT_MULTIPLICITY = 4  #: N
GAIN = FORCE_CONSTANT * AMPLIFIER_GAIN / (MASS * TRACK_PITCH)  #: K, trk/(V s^2)


def nominal_plant(*, delay: float = TOTAL_DELAY) -> Plant:
    """Nominal model ``K e^{-s T_d} / s^2`` (eq. 35), state ``[position, velocity]``.

    Examples
    --------
    >>> from multirate import hdd
    >>> p = hdd.nominal_plant()
    >>> round(hdd.GAIN / 1e8, 3), p.order, round(p.delay * 1e6, 1)
    (2.337, 2, 76.7)
    """
    return Plant.modal(GAIN, [0.0], [0.0], [1.0], delay=delay)


def actual_plant(
    *,
    resonance_hz: float = 2700.0,
    zeta: float = 0.05,
    kappa: float = -0.3,
    gain_error: float = 0.0,
    delay: float = TOTAL_DELAY,
) -> Plant:
    """Simulation plant with the first resonance.

    ``K (1 + gain_error) e^{-s T_d} [1/s^2 + kappa / (s^2 + 2 zeta w_r s + w_r^2)]``,
    ``w_r = 2 pi resonance_hz``.

    State ``[position, velocity, q_r, q_r']`` (rigid body, then the resonance).
    """
    return Plant.modal(
        GAIN * (1.0 + gain_error), [0.0, resonance_hz], [0.0, zeta], [1.0, kappa], delay=delay
    )


def timing(*, inputs: int = INPUT_MULTIPLICITY, states: int | None = None) -> FrameTiming:
    """Uniform frame timing at ``T_s`` with ``N`` inputs and ``M = N / 2`` states by default."""
    return FrameTiming.uniform(
        SAMPLING_PERIOD,
        inputs=inputs,
        states=states if states is not None else max(inputs // 2, 1),
    )
