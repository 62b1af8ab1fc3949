"""The one place where tracking errors, control effort and the Table 3 indices
are computed (SPEC §7). The simulation, the environment, the baselines harness
and the agents' evaluation all call these functions.

Indices at t_f (keys as printed by ``prox-env simulate --json``):

=====================  ========================================  =======
key                    definition                                unit
=====================  ========================================  =======
``att_err_deg``        ||Theta_tilde(t_f)||, principal angle      deg
``pos_err_m``          ||a(t_f)|| = ||X - p_f||                    m
``vel_err_mps``        ||t(t_f)|| = ||nu_tilde||                   m/s
``angvel_err_radps``   ||omega(t_f)|| = ||omega_tilde||            rad/s
``delta_v_mps``        int_0^t_f ||phi_c|| / m dt (applied, true m) m/s   [D12]
``torque_impulse_Nms`` int_0^t_f ||tau_c|| dt (applied)            N m s
=====================  ========================================  =======

With the control held over each control period, the integrals are exact sums.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import lie

METRIC_KEYS = ("att_err_deg", "pos_err_m", "vel_err_mps", "angvel_err_radps",
               "delta_v_mps", "torque_impulse_Nms")


@njit(cache=True)
def tracking_errors(eta_tilde, xi_rel):
    """(attitude error deg, position error m, velocity error m/s, rate error rad/s).

    The position error is the translation of exp(eta_tilde), S(Theta) beta = X - p_f.
    """
    theta = eta_tilde[:3]
    pos = lie.mat_vec(lie.left_jacobian_so3(theta), eta_tilde[3:])
    return (math.degrees(lie.norm(theta)), lie.norm(pos), lie.norm(xi_rel[3:]),
            lie.norm(xi_rel[:3]))


@njit(cache=True)
def effort_increment(u_applied, mass, duration):
    """(delta-v m/s, torque impulse N m s) of wrench ``u_applied`` held for ``duration`` s."""
    tau, phi = u_applied[:3], u_applied[3:]
    return lie.norm(phi) / mass * duration, lie.norm(tau) * duration


def table3_metrics(eta_final, xi_rel_final, u_applied, mass, control_period) -> dict:
    """The SPEC §7 indices from the final relative state and the applied wrench
    history ``u_applied`` (n, 6), row k held over [t_k, t_k + control_period)."""
    att, pos, vel, rate = tracking_errors(np.asarray(eta_final, float),
                                          np.asarray(xi_rel_final, float))
    dv = imp = 0.0
    for u in np.asarray(u_applied, dtype=float):
        d, i = effort_increment(u, mass, control_period)
        dv += d
        imp += i
    return dict(zip(METRIC_KEYS, (att, pos, vel, rate, dv, imp)))
