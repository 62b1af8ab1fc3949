"""What both sliding-mode controllers share: the ranges of their gains, and the
sliding variable (Eq. 35) and terminal gain (Eq. 37) of :mod:`prox_env.task.laws`."""

from __future__ import annotations

from prox_env.task.laws import sliding_variable, terminal_gain  # noqa: F401  (re-exported)
from prox_env.scenario.validation import Bound

#: 0 < r < 1: the range of the sliding-surface exponent of both controllers (Eq. 35).
R_RANGE: tuple[Bound, Bound] = ((">", 0.0), ("<", 1.0))
Vec6 = tuple[float, float, float, float, float, float]
#: Largest value of any gain, boundary-layer width or initial estimate (beyond it the
#: laws' products overflow float64 within a step).
MAX_GAIN = 1e9


