"""The terminal sliding variable shared by both controllers (Eq. 35)."""

from __future__ import annotations

import numpy as np
from numba import njit

from prox_env import lie
from prox_env.validation import Bound

#: 0 < r < 1: the range of the sliding-surface exponent of both controllers (Eq. 35).
R_RANGE: tuple[Bound, Bound] = ((">", 0.0), ("<", 1.0))
Vec6 = tuple[float, float, float, float, float, float]
#: Largest value of any gain, boundary-layer width or initial estimate (beyond it the
#: laws' products overflow float64 within a step).
MAX_GAIN = 1e9


@njit(cache=True)
def sliding_variable(eta_tilde, xi_rel, gamma, r):
    """s = xi_rel + Gamma sig(eta_tilde)^r,  Gamma = diag(gamma), 0 < r < 1  (Eq. 35)."""
    return xi_rel + gamma * lie.sig(eta_tilde, r)


@njit(cache=True)
def terminal_gain(eta_tilde, gamma, r, delta):
    """K = diag(gamma_i r |eta_i|^(r-1)), the Jacobian of Gamma sig(eta)^r (Eq. 37).

    |eta_i|^(r-1) is singular at eta_i = 0; it is evaluated at max(|eta_i|, delta) [D4].
    """
    k = np.empty(6)
    for i in range(6):
        k[i] = gamma[i] * r * max(abs(eta_tilde[i]), delta) ** (r - 1.0)
    return k
