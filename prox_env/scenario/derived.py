"""From a :class:`~prox_env.scenario.config.Scenario` to the arrays the kernels integrate:
the parameter vector and the initial two-body state (docs/model.md §6, Tables 1-2).

Each derived quantity is computed here once: Q(0) (:func:`relative_attitude`), the
leader's automatic initial rate Ω⁰(0) [D8] (:func:`leader_initial_rate`), the leader's
initial orbit state. :func:`prox_env.task.episode.episode_arrays` is the one path from an
episode's conditions to these arrays (the paper run, the envs and the bench use it).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..physics import lie
from .config import Scenario
from ..physics.layout import PARAM_LAYOUT, STATE_LAYOUT
from ..physics.orbit import elements_to_rv


def pack_params(scenario: Scenario, *, follower_inertia, follower_mass,
                disturbance_phase, navigation_key: int | None = None) -> np.ndarray:
    """Parameter vector (:data:`~prox_env.physics.layout.PARAM_LAYOUT`) for ``scenario``:
    constants, switches and the leader from the scenario; the follower's TRUE inertia
    (3, 3) and mass (the plant, [D3]) and the disturbance phase (s) as given (an episode's conditions,
    :func:`prox_env.task.episode.episode_arrays`); ``navigation_key`` (None: the scenario's
    ``navigation.seed``) keys the navigation errors (:mod:`prox_env.task.navigation`)."""
    c = scenario.constants
    J0 = np.asarray(scenario.leader.inertia, dtype=float)
    J1 = np.asarray(follower_inertia, dtype=float)
    dist = scenario.disturbance
    return PARAM_LAYOUT.pack(
        mu=c.mu, j2=c.j2, re=c.r_earth,
        j2_on=float(scenario.perturbations.j2),
        gg_on=float(scenario.perturbations.gravity_gradient),
        dist_scale=dist.scale if dist.enabled else 0.0,
        dist_phase=disturbance_phase,
        dist_torque_scale=dist.torque_scale,
        dist_force_scale=dist.force_scale,
        dist_period_fast=dist.period_fast_s, dist_period_slow=dist.period_slow_s,
        leader_m=scenario.leader.mass, leader_j=J0, leader_jinv=_inverse(scenario.leader.inertia),
        follower_m=float(follower_mass), follower_j=J1, follower_jinv=np.linalg.inv(J1),
        nav_key=float(scenario.navigation.seed if navigation_key is None else navigation_key))


@functools.lru_cache(maxsize=64)
def _inverse(matrix) -> np.ndarray:
    """The inverse of a 3x3 matrix given as nested tuples, raveled (read-only; computed
    once per matrix: the leader's inertia is the same at every reset)."""
    inv = np.linalg.inv(np.asarray(matrix, dtype=float)).ravel()
    inv.setflags(write=False)
    return inv


def leader_initial_state(scenario: Scenario):
    """(R0, b0, v0_eci) of the leader at t = 0 from the Table 1 elements [D8] (new
    arrays; computed once per orbit, attitude and mu: an env resets often)."""
    o = scenario.leader.orbit
    R0, r, v = _leader_initial_state((o.a, o.e, o.i_deg, o.raan_deg, o.argp_deg, o.nu_deg),
                                     tuple(scenario.leader.attitude_rotvec),
                                     scenario.constants.mu)
    return R0.copy(), r.copy(), v.copy()


@functools.lru_cache(maxsize=64)
def _leader_initial_state(elements, rotvec, mu):
    a, e, i_deg, raan_deg, argp_deg, nu_deg = elements
    r, v = elements_to_rv(a, e, math.radians(i_deg), math.radians(raan_deg),
                          math.radians(argp_deg), math.radians(nu_deg), mu)
    R0 = lie.exp_so3(np.asarray(rotvec, dtype=float))
    return R0, r, v


def cross3(a, b) -> np.ndarray:
    """a x b of two 3-vectors: ``np.cross``'s arithmetic (a1 b2 - a2 b1, ...) without its
    general-shape machinery (ten times its cost on a 3-vector)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def unit_axis(axis) -> np.ndarray:
    """``axis`` (3,) scaled to unit length robustly: divided by its largest |entry| first,
    so that a norm that would underflow (1e-200) or overflow (1e200) does not turn into
    0, inf or NaN. A zero or non-finite axis raises ValueError."""
    a = np.asarray(axis, dtype=float)
    m = float(np.max(np.abs(a)))
    if not (m > 0.0 and math.isfinite(m)):
        raise ValueError(f"a rotation axis must be a nonzero finite vector, got {a.tolist()}")
    a = a / m
    return a / np.linalg.norm(a)


def relative_attitude(angle_deg: float, axis) -> np.ndarray:
    """Q(0) (3, 3): the rotation by the principal angle ``angle_deg`` about ``axis``
    (leader axes, any nonzero length; :func:`unit_axis`) [D10]."""
    return lie.exp_so3(math.radians(angle_deg) * unit_axis(axis))


def leader_initial_rate(scenario: Scenario, omega_L) -> np.ndarray:
    """Ω⁰(0) (rad/s, leader axes) [D8]: the configured ``leader.angular_velocity``, or
    with ``auto`` −Q(0)ω̃(0) = −``omega_L`` (the initial relative rate in leader axes),
    so that the follower starts non-rotating, Ω(0) = 0."""
    if scenario.leader.angular_velocity is None:
        return -np.asarray(omega_L, dtype=float)
    return np.asarray(scenario.leader.angular_velocity, dtype=float)


def lvlh_frame(b0, v0):
    """(C, omega_o) of the LVLH frame of an orbit at ECI position ``b0`` (m) and velocity
    ``v0`` (m/s): C (3, 3) has the LVLH axes as columns in ECI, x radial (b0/|b0|), z the
    orbit normal (b0 x v0), y = z x x (along-track); omega_o (3,) is the frame's angular
    velocity in ECI, (b0 x v0)/|b0|^2 (rad/s)."""
    b0 = np.asarray(b0, dtype=float)
    h = np.cross(b0, np.asarray(v0, dtype=float))
    x = b0 / np.linalg.norm(b0)
    z = h / np.linalg.norm(h)
    C = np.column_stack([x, np.cross(z, x), z])
    return C, h / float(b0 @ b0)


def table2_velocities(scenario: Scenario, position, velocity, angular_velocity, R0, b0, v0):
    """(Ẋ(0), Q ω̃(0)) in leader axes from the Table 2 velocities as given, read in the
    frame ``initial_relative.frame`` [D10]: "leader" returns them unchanged; "lvlh" takes
    ``velocity`` as the relative velocity seen in the LVLH frame of the leader's orbit at
    t = 0 (LVLH components, :func:`lvlh_frame`) and ``angular_velocity`` as the relative
    rate in LVLH components. The inertial relative velocity is then
    C v + omega_o x (R0 X), and Ẋ = R0ᵀ (that) − Ω⁰ × X (Eq. 24 with b = b⁰ + R⁰ X)."""
    X_dot = np.asarray(velocity, dtype=float)
    omega_L = np.asarray(angular_velocity, dtype=float)
    if scenario.initial_relative.frame == "leader":
        return X_dot, omega_L
    X = np.asarray(position, dtype=float)
    C, omega_o = lvlh_frame(b0, v0)
    omega_L = R0.T @ (C @ omega_L)
    Omega0 = leader_initial_rate(scenario, omega_L)
    v_rel = C @ X_dot + np.cross(omega_o, R0 @ X)
    return R0.T @ v_rel - np.cross(Omega0, X), omega_L


def initial_state(scenario: Scenario, *, position, velocity, attitude,
                  angular_velocity) -> np.ndarray:
    """Two-body state at t = 0 from the Table 2 relative state
    (:data:`~prox_env.physics.layout.STATE_LAYOUT`: ECI velocities).

    ``position`` X(0) and ``velocity`` dX/dt(0) = Q nu_tilde(0) are in leader axes,
    ``angular_velocity`` is Q omega_tilde(0) in leader axes, ``attitude`` is Q(0)
    (:func:`relative_attitude`); with ``initial_relative.frame: lvlh`` both velocities
    are first converted from LVLH (:func:`table2_velocities`). The leader starts from its
    Table 1 orbit with the rate of :func:`leader_initial_rate`.
    """
    X = np.asarray(position, dtype=float)
    Q = np.asarray(attitude, dtype=float)
    R0, b0, v0 = leader_initial_state(scenario)
    X_dot, omega_L = table2_velocities(scenario, X, velocity, angular_velocity, R0, b0, v0)
    Omega0 = leader_initial_rate(scenario, omega_L)
    nu0 = R0.T @ v0
    omega_tilde = Q.T @ omega_L
    # follower: nu = nu_tilde + Q^T (nu0 + Omega0 x X) (Eq. 24), stored as v = R nu,
    # which is R0 (X_dot + nu0 + Omega0 x X): the derivative of b = b0 + R0 X
    v = R0 @ (X_dot + nu0 + cross3(Omega0, X))
    return STATE_LAYOUT.pack(
        leader=dict(R=R0, b=b0, Omega=Omega0, v=v0),
        follower=dict(R=R0 @ Q, b=b0 + R0 @ X, Omega=omega_tilde + Q.T @ Omega0, v=v))
