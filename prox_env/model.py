"""From a :class:`~prox_env.config.Scenario` to the arrays the kernels integrate:
the parameter vector and the initial two-body state (SPEC §6, Tables 1-2)."""

from __future__ import annotations

import math

import numpy as np

from . import lie
from .config import Scenario
from .layout import (FOLLOWER, LEADER, P_DIST_PHASE, P_DIST_SCALE, P_FOLLOWER_J,
                     P_FOLLOWER_JINV, P_FOLLOWER_M, P_GG_ON, P_J2, P_J2_ON, P_LEADER_J,
                     P_LEADER_JINV, P_LEADER_M, P_MU, P_RE, PARAM_SIZE, S_B, S_NU,
                     S_OMEGA, S_R, STATE_SIZE)
from .orbit import elements_to_rv


def pack_params(scenario: Scenario, *, follower_inertia=None, follower_mass=None,
                disturbance_phase=None) -> np.ndarray:
    """Parameter vector of :mod:`prox_env.layout` for ``scenario``.

    The follower's TRUE inertia and mass go in (the plant); by default they are the
    scenario's nominal values times its uncertainty factors [D3]. The keyword
    arguments override them (randomised episodes).
    """
    c = scenario.constants
    J0 = np.asarray(scenario.leader.inertia, dtype=float)
    J1 = np.asarray(scenario.follower.inertia_true if follower_inertia is None
                    else follower_inertia, dtype=float)
    m1 = float(scenario.follower.mass_true if follower_mass is None else follower_mass)
    dist = scenario.disturbance
    p = np.zeros(PARAM_SIZE)
    p[P_MU], p[P_J2], p[P_RE] = c.mu, c.j2, c.r_earth
    p[P_J2_ON] = float(scenario.perturbations.j2)
    p[P_GG_ON] = float(scenario.perturbations.gravity_gradient)
    p[P_DIST_SCALE] = dist.scale if dist.enabled else 0.0
    p[P_DIST_PHASE] = dist.phase if disturbance_phase is None else disturbance_phase
    p[P_LEADER_M] = scenario.leader.mass
    p[P_LEADER_J:P_LEADER_J + 9] = J0.ravel()
    p[P_LEADER_JINV:P_LEADER_JINV + 9] = np.linalg.inv(J0).ravel()
    p[P_FOLLOWER_M] = m1
    p[P_FOLLOWER_J:P_FOLLOWER_J + 9] = J1.ravel()
    p[P_FOLLOWER_JINV:P_FOLLOWER_JINV + 9] = np.linalg.inv(J1).ravel()
    return p


def leader_initial_state(scenario: Scenario):
    """(R0, b0, v0_eci) of the leader at t = 0 from the Table 1 elements [D8]."""
    o = scenario.leader.orbit
    r, v = elements_to_rv(o.a, o.e, math.radians(o.i_deg), math.radians(o.raan_deg),
                          math.radians(o.argp_deg), math.radians(o.nu_deg),
                          scenario.constants.mu)
    R0 = lie.exp_so3(np.asarray(scenario.leader.attitude_rotvec, dtype=float))
    return R0, r, v


def initial_relative_attitude(scenario: Scenario) -> np.ndarray:
    """Q(0): rotation by the Table 2 principal angle about the configured axis [D10]."""
    rel = scenario.initial_relative
    axis = np.asarray(rel.attitude_axis, dtype=float)
    return lie.exp_so3(math.radians(rel.attitude_angle_deg) * axis / np.linalg.norm(axis))


def initial_state(scenario: Scenario, *, position=None, velocity=None, attitude=None,
                  angular_velocity=None) -> np.ndarray:
    """Two-body state at t = 0 from the Table 2 relative state.

    ``position`` X(0) and ``velocity`` dX/dt(0) = Q nu_tilde(0) are in leader axes,
    ``angular_velocity`` is Q omega_tilde(0) in leader axes, ``attitude`` is Q(0);
    each defaults to the scenario's value. The leader's body rate is the
    configured one, or with ``auto`` -Q omega_tilde(0), so that the follower starts
    non-rotating [D8].
    """
    rel = scenario.initial_relative
    X = np.asarray(rel.position if position is None else position, dtype=float)
    X_dot = np.asarray(rel.velocity if velocity is None else velocity, dtype=float)
    omega_L = np.asarray(rel.angular_velocity if angular_velocity is None
                         else angular_velocity, dtype=float)
    Q = initial_relative_attitude(scenario) if attitude is None else np.asarray(attitude, float)
    R0, b0, v0 = leader_initial_state(scenario)
    Omega0 = (-omega_L if scenario.leader.angular_velocity is None
              else np.asarray(scenario.leader.angular_velocity, dtype=float))
    nu0 = R0.T @ v0
    omega_tilde = Q.T @ omega_L
    nu_tilde = Q.T @ X_dot
    x = np.zeros(STATE_SIZE)
    for off, R, b, Omega, nu in (
        (LEADER, R0, b0, Omega0, nu0),
        (FOLLOWER, R0 @ Q, b0 + R0 @ X, omega_tilde + Q.T @ Omega0,
         nu_tilde + Q.T @ (nu0 + np.cross(Omega0, X))),
    ):
        x[off + S_R:off + S_R + 9] = R.ravel()
        x[off + S_B:off + S_B + 3] = b
        x[off + S_OMEGA:off + S_OMEGA + 3] = Omega
        x[off + S_NU:off + S_NU + 3] = nu
    return x
