"""Adaptive variable-structure finite-time control, AVFTC (Eq. 53-55, 64).

Model-free: reads eta_tilde and xi_rel only, never the inertia, the mass or the
leader's state (Remark 3).

    s     = xi_rel + Gamma sig(eta_tilde)^r                              (Eq. 35)
    u_c   = -P s - L sig(s)^r - u_s,   u_s = [u_s_tau; u_s_phi]          (Eq. 53)
    psi_tau = [Gamma_1 Theta; omega_tilde],  psi_phi = [Gamma_2 beta; nu_tilde]  (Assumption 6)
    gamma_tau = rho c1 k1 ||psi_tau||,  gamma_phi = rho c2 k2 ||psi_phi||
    u_s_j = gamma_j s_j / ||s_j||      if gamma_j ||s_j|| > eps            (Eq. 64) [D5]
          = gamma_j^2 s_j / eps         otherwise   (Corless-Leitmann, continuous)
    dk1/dt = rho1 ||s_tau|| ||omega_tilde||,  dk2/dt = rho2 ||s_phi|| ||nu_tilde||  (Eq. 55a-b) [D6]
    dc1/dt = rho c1^3 k1 ||s_tau|| ||psi_tau||, dc2/dt = rho c2^3 k2 ||s_phi|| ||psi_phi||  (Eq. 55c-d)

The estimates (k1, k2, c1, c2) are integrated by forward Euler at the control
period [D7]. dc/dt ~ c^3 has a finite escape time: an estimate that becomes
non-finite or exceeds ``estimate_limit`` raises :class:`ControllerDiverged`.
"""

from __future__ import annotations

import dataclasses
import numpy as np
from numba import njit

from prox_env import lie
from prox_env.config import AVFTCGains, Scenario
from prox_env.control import ControllerDiverged
from prox_env.relative import ControlSnapshot

from .sliding import sliding_variable

BOUNDARY_CORLESS_LEITMANN = 0  # switch on gamma ||s|| vs eps, inner branch gamma^2 s / eps
BOUNDARY_LITERAL = 1  # switch on ||s|| vs eps as printed, inner branch gamma s / eps
REGRESSOR_XI = 0  # Eq. 55a-b as printed: ||xi_tilde_j||
REGRESSOR_PSI = 1  # the proof's (Eq. 58) ||psi_j||
BOUNDARY_CODES = {"corless_leitmann": BOUNDARY_CORLESS_LEITMANN, "literal": BOUNDARY_LITERAL}
REGRESSOR_CODES = {"xi": REGRESSOR_XI, "psi": REGRESSOR_PSI}


@njit(cache=True)
def robust_term(s_j, gamma_j, epsilon, boundary):
    """u_s for one half (rotational or translational) of the sliding variable (Eq. 64)."""
    n = lie.norm(s_j)
    if boundary == BOUNDARY_CORLESS_LEITMANN:
        if gamma_j * n > epsilon:
            return gamma_j * s_j / n
        return gamma_j * gamma_j * s_j / epsilon
    if n > epsilon:
        return gamma_j * s_j / n
    return gamma_j * s_j / epsilon


@njit(cache=True)
def avftc_law(eta, xi_rel, est, gamma, p, l, r, rho, rho1, rho2, epsilon, boundary, regressor):
    """Eq. 53-55. ``est = [k1, k2, c1, c2]``. Returns (u_c, est_dot, s)."""
    s = sliding_variable(eta, xi_rel, gamma, r)
    k1, k2, c1, c2 = est[0], est[1], est[2], est[3]
    psi_tau = np.concatenate((gamma[:3] * eta[:3], xi_rel[:3]))
    psi_phi = np.concatenate((gamma[3:] * eta[3:], xi_rel[3:]))
    n_psi_tau, n_psi_phi = lie.norm(psi_tau), lie.norm(psi_phi)
    s_tau, s_phi = s[:3], s[3:]
    u_s = np.concatenate((robust_term(s_tau, rho * c1 * k1 * n_psi_tau, epsilon, boundary),
                          robust_term(s_phi, rho * c2 * k2 * n_psi_phi, epsilon, boundary)))
    u = -p * s - l * lie.sig(s, r) - u_s
    n_s_tau, n_s_phi = lie.norm(s_tau), lie.norm(s_phi)
    if regressor == REGRESSOR_XI:
        reg_tau, reg_phi = lie.norm(xi_rel[:3]), lie.norm(xi_rel[3:])
    else:
        reg_tau, reg_phi = n_psi_tau, n_psi_phi
    est_dot = np.array([rho1 * n_s_tau * reg_tau, rho2 * n_s_phi * reg_phi,
                        rho * c1 ** 3 * k1 * n_s_tau * n_psi_tau,
                        rho * c2 ** 3 * k2 * n_s_phi * n_psi_phi])
    return u, est_dot, s


class AVFTC:
    """Adaptive variable-structure finite-time controller (Eq. 53-55, 64).

    ``AVFTC(gains, control_period=0.1)``; the gains and the initial estimates default
    to the paper's (:class:`prox_env.config.AVFTCGains`), any of them may be given
    as a keyword (``AVFTC(rho=20, boundary_layer="literal")``). :meth:`from_scenario`
    applies the scenario's gains, [D11] Gamma schedule and control period.

    After each call, :attr:`estimates` holds (k1, k2, c1, c2) for the NEXT step;
    :meth:`diagnostics` returns the estimates used for the current command.
    """

    name = "avftc"
    ESTIMATE_NAMES = ("k1_hat", "k2_hat", "c1_hat", "c2_hat")

    def __init__(self, gains: AVFTCGains | None = None, *, control_period: float = 0.1,
                 **gain_overrides):
        self.gains = g = dataclasses.replace(gains or AVFTCGains(), **gain_overrides)
        if not control_period > 0:
            raise ValueError(f"control_period must be > 0, got {control_period}")
        self.control_period = float(control_period)
        self._gamma = np.asarray(g.gamma, dtype=float)
        self._p = np.asarray(g.p, dtype=float)
        self._l = np.asarray(g.l, dtype=float)
        self._boundary = BOUNDARY_CODES[g.boundary_layer]
        self._regressor = REGRESSOR_CODES[g.adaptation_regressor]
        self.reset()

    @classmethod
    def from_scenario(cls, scenario: Scenario, **gain_overrides) -> "AVFTC":
        gains = dataclasses.replace(scenario.controllers.avftc,
                                    gamma=tuple(scenario.scaled_gamma("avftc")))
        return cls(gains, control_period=scenario.integration.control_period, **gain_overrides)

    def reset(self) -> None:
        g = self.gains
        self.estimates = np.array([g.k1_0, g.k2_0, g.c1_0, g.c2_0])
        self._used = self.estimates.copy()
        self._s = np.zeros(6)

    def __call__(self, snap: ControlSnapshot) -> np.ndarray:
        return self.command(snap.eta_tilde, snap.xi_rel, snap.t)

    def command(self, eta_tilde, xi_rel, t: float = float("nan")) -> np.ndarray:
        """u_c from eta_tilde and xi_rel alone; advances the estimates one period."""
        g = self.gains
        u, est_dot, self._s = avftc_law(eta_tilde, xi_rel, self.estimates, self._gamma,
                                        self._p, self._l, g.r, g.rho, g.rho1, g.rho2,
                                        g.epsilon, self._boundary, self._regressor)
        self._used = self.estimates
        new = self.estimates + self.control_period * est_dot  # forward Euler [D7]
        bad = ~np.isfinite(new) | (np.abs(new) > g.estimate_limit)
        if bad.any():
            i = int(np.argmax(bad))
            raise ControllerDiverged(
                f"AVFTC adaptive estimate {self.ESTIMATE_NAMES[i]} escaped at t = {t:g} s: "
                f"{new[i]:.6g} (limit {g.estimate_limit:g}); dc/dt ~ c^3 has a finite escape "
                f"time (SPEC §5 [D6])")
        self.estimates = new
        return u

    def diagnostics(self) -> dict:
        """Estimates used for the current command and the sliding-variable norms."""
        d = dict(zip(self.ESTIMATE_NAMES, map(float, self._used)))
        d["s_tau_norm"] = float(np.linalg.norm(self._s[:3]))
        d["s_phi_norm"] = float(np.linalg.norm(self._s[3:]))
        return d
