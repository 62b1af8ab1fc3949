"""Plain-numpy reference implementation of the truth model and its integrators.

A second, deliberately literal implementation of docs/model.md §3 written with 3x3
matrices and ``np.cross`` straight from the equations, sharing nothing with the
compiled kernels of :mod:`prox_env.physics.dynamics` except the array layouts.

* :func:`state_derivative_ref` is the paper's formulation, on the **paper form**
  of the state: the layout of :mod:`prox_env.physics.layout` with the BODY-frame velocity
  ``nu`` in the velocity slot (``S_NU``) instead of the ECI velocity ``v = R nu``
  (:func:`to_paper_form`, :func:`from_paper_form` convert).
* :func:`solve_ref` integrates it with scipy's DOP853 at tight tolerances: the
  converged truth the fast integrator's accuracy is tested against (its error, not
  just its implementation).
* :func:`rkmk4_step_ref` / :func:`propagate_ref` are the fast path's scheme
  (RKMK4 on the layout form, rates from the paper-form derivative through
  ``v = R nu``) written out literally: the oracle of the implementation (agreement
  to 1e-9 over a 600 s run) and the baseline ``prox-env bench`` times. Slow
  (~1 ms per step); never use them in a loop that matters.
"""

from __future__ import annotations

import numpy as np

from .dynamics import MAX_ROTATION_PER_STEP, SUBSTEP_REFERENCE_RATE
from .layout import (FOLLOWER, LEADER, P_DIST_FORCE_SCALE, P_DIST_PERIOD_FAST,
                     P_DIST_PERIOD_SLOW, P_DIST_PHASE, P_DIST_SCALE,
                     P_DIST_TORQUE_SCALE, P_FOLLOWER_J,
                     P_FOLLOWER_M, P_GG_ON, P_J2, P_J2_ON, P_LEADER_J, P_LEADER_M,
                     P_MU, P_RE, S_B, S_OMEGA, S_R, S_V)

#: velocity slot of the paper form: the body-frame velocity nu = R^T v
S_NU = S_V
BODIES = (LEADER, FOLLOWER)


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def gravity_wrench_ref(R, b, J, m, mu, gg_on=True):
    """[M_g; F_g] in body axes, Eq. 5-6, from p = R^T b."""
    p = R.T @ b
    r = np.linalg.norm(p)
    force = -m * mu / r**3 * p
    if not gg_on:
        return np.concatenate([np.zeros(3), force])
    moment = 3.0 * mu / r**5 * np.cross(p, J @ p)
    J_bar = 0.5 * np.trace(J) * np.eye(3) + J
    force = force - 3.0 * mu / r**5 * (J_bar @ p) + 7.5 * mu * (p @ J @ p) / r**7 * p
    return np.concatenate([moment, force])


def j2_acceleration_ref(b, mu, j2, r_earth):
    """J2 acceleration in ECI, Eq. 7."""
    x, y, z = b
    r = np.linalg.norm(b)
    k = 5.0 * z**2 / r**2
    return -1.5 * mu * j2 * r_earth**2 / r**5 * np.array([x * (1 - k), y * (1 - k), z * (3 - k)])


def disturbance_ref(t, period_fast=125.0, period_slow=200.0):
    """Eq. 68-69, [tau_d; phi_d] (N m, N); the periods (s) of its two harmonics as read
    from the extraction [D2] unless given."""
    w1, w2 = np.pi * t / period_fast, np.pi * t / period_slow
    tau = 1e-5 * np.array([3 + np.sin(w1) + 4 * np.sin(w2),
                           5 - np.sin(w1) - 5 * np.sin(w2),
                           7 + np.cos(w1) + 5 * np.cos(w2)])
    phi = 1e-4 * np.array([8 + np.sin(w1) + 2 * np.sin(w2),
                           5 - np.sin(w1) - 3 * np.cos(w2),
                           6 + np.sin(w1) + 5 * np.cos(w2)])
    return np.concatenate([tau, phi])


def _body_derivative(block, J, m, params, wrench):
    R = block[S_R:S_R + 9].reshape(3, 3)
    b, omega, nu = block[S_B:S_B + 3], block[S_OMEGA:S_OMEGA + 3], block[S_NU:S_NU + 3]
    mu = params[P_MU]
    u_g = gravity_wrench_ref(R, b, J, m, mu, params[P_GG_ON] != 0.0)
    if params[P_J2_ON] != 0.0:
        u_g[3:] += m * R.T @ j2_acceleration_ref(b, mu, params[P_J2], params[P_RE])
    omega_dot = np.linalg.solve(J, np.cross(J @ omega, omega) + u_g[:3] + wrench[:3])
    nu_dot = np.cross(nu, omega) + (u_g[3:] + wrench[3:]) / m
    return np.concatenate([(R @ _skew(omega)).ravel(), R @ nu, omega_dot, nu_dot])


def to_paper_form(x):
    """The paper form of a state: nu = R^T v in the velocity slot."""
    y = np.array(x, dtype=float)
    for off in BODIES:
        R = y[off + S_R:off + S_R + 9].reshape(3, 3)
        y[off + S_NU:off + S_NU + 3] = R.T @ x[off + S_V:off + S_V + 3]
    return y


def from_paper_form(y):
    """Inverse of :func:`to_paper_form`: v = R nu in the velocity slot."""
    x = np.array(y, dtype=float)
    for off in BODIES:
        R = x[off + S_R:off + S_R + 9].reshape(3, 3)
        x[off + S_V:off + S_V + 3] = R @ y[off + S_NU:off + S_NU + 3]
    return x


def state_derivative_ref(x, t, u, params):
    """d/dt of the flat two-body state in the PAPER form (body velocity nu), Eq. 1-4."""
    J0 = params[P_LEADER_J:P_LEADER_J + 9].reshape(3, 3)
    J1 = params[P_FOLLOWER_J:P_FOLLOWER_J + 9].reshape(3, 3)
    d = params[P_DIST_SCALE] * disturbance_ref(t + params[P_DIST_PHASE],
                                               params[P_DIST_PERIOD_FAST],
                                               params[P_DIST_PERIOD_SLOW])
    d[:3] *= params[P_DIST_TORQUE_SCALE]
    d[3:] *= params[P_DIST_FORCE_SCALE]
    return np.concatenate([
        _body_derivative(x[LEADER:LEADER + 18], J0, params[P_LEADER_M], params, np.zeros(6)),
        _body_derivative(x[FOLLOWER:FOLLOWER + 18], J1, params[P_FOLLOWER_M], params, u + d),
    ])


def state_derivative_eci_ref(x, t, u, params):
    """d/dt of the layout-form state (ECI velocity v = R nu): the paper-form
    derivative with dv/dt = d(R nu)/dt = R [Omega]x nu + R dnu/dt."""
    y = to_paper_form(x)
    d = state_derivative_ref(y, t, u, params)
    for off in BODIES:
        R = x[off + S_R:off + S_R + 9].reshape(3, 3)
        omega, nu = y[off + S_OMEGA:off + S_OMEGA + 3], y[off + S_NU:off + S_NU + 3]
        d[off + S_V:off + S_V + 3] = R @ (np.cross(omega, nu) + d[off + S_NU:off + S_NU + 3])
    return d


def solve_ref(x, t0, t1, u, params, rtol=1e-12):
    """Layout-form state at t1 from ``x`` at t0 with ``u`` held: scipy DOP853 on the
    paper-form :func:`state_derivative_ref` (R integrated as 9 free entries, not
    projected). Needs scipy."""
    from scipy.integrate import solve_ivp

    y0 = to_paper_form(x)
    atol = np.empty(y0.shape[0])
    for off in BODIES:
        atol[off + S_R:off + S_R + 9] = 1e-14
        atol[off + S_B:off + S_B + 3] = 1e-6
        atol[off + S_OMEGA:off + S_OMEGA + 3] = 1e-14
        atol[off + S_NU:off + S_NU + 3] = 1e-9
    sol = solve_ivp(lambda t, y: state_derivative_ref(y, t, u, params), (t0, t1), y0,
                    method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(sol.message)
    return from_paper_form(sol.y[:, -1])


def exp_so3_ref(w):
    """exp([w]x) = I + sin(t)/t [w]x + (1 - cos t)/t^2 [w]x^2, t = ||w||."""
    t = np.linalg.norm(w)
    W = _skew(w)
    if t < 1e-8:
        return np.eye(3) + W + 0.5 * W @ W
    return np.eye(3) + np.sin(t) / t * W + (1.0 - np.cos(t)) / t**2 * W @ W


def dexpinv_ref(theta, omega):
    """Right-trivialised dexp^-1: theta' for R = R0 exp([theta]x), R' = R [omega]x,
    series to the second commutator: omega + theta x omega / 2 + theta x (theta x omega) / 12."""
    return omega + 0.5 * np.cross(theta, omega) + np.cross(theta, np.cross(theta, omega)) / 12.0


def _project_so3(x):
    for off in BODIES:
        R = x[off + S_R:off + S_R + 9].reshape(3, 3)
        x[off + S_R:off + S_R + 9] = (R @ (3.0 * np.eye(3) - R.T @ R) / 2.0).ravel()
    return x


def _lie_rates(y, t, u, params, thetas):
    """Derivative of the layout-form stage state ``y``, with the attitude slots
    (first 3) holding dexp^-1_{-theta}(Omega) for the stage's Lie-algebra increment."""
    k = state_derivative_eci_ref(y, t, u, params)
    for off, theta in zip(BODIES, thetas):
        k[off + S_R:off + S_R + 3] = dexpinv_ref(theta, y[off + S_OMEGA:off + S_OMEGA + 3])
        k[off + S_R + 3:off + S_R + 9] = 0.0
    return k


def _lie_stage(x, k, c):
    """Stage state R exp(c k_theta), (b, Omega, v) + c k; and the thetas."""
    y = x + c * k
    thetas = []
    for off in BODIES:
        theta = c * k[off + S_R:off + S_R + 3]
        R = x[off + S_R:off + S_R + 9].reshape(3, 3)
        y[off + S_R:off + S_R + 9] = (R @ exp_so3_ref(theta)).ravel()
        thetas.append(theta)
    return y, thetas


def rkmk4_step_ref(x, t, h, u, params):
    """One RKMK4 step of the layout-form state (returns a new state): classical RK4
    on (b, Omega, v) and in the Lie algebra for R, R <- R exp(theta), then R
    re-projected onto SO(3)."""
    zero = [np.zeros(3), np.zeros(3)]
    k1 = _lie_rates(x, t, u, params, zero)
    y, th = _lie_stage(x, k1, 0.5 * h)
    k2 = _lie_rates(y, t + 0.5 * h, u, params, th)
    y, th = _lie_stage(x, k2, 0.5 * h)
    k3 = _lie_rates(y, t + 0.5 * h, u, params, th)
    y, th = _lie_stage(x, k3, h)
    k4 = _lie_rates(y, t + h, u, params, th)
    x_new, _ = _lie_stage(x, (k1 + 2 * k2 + 2 * k3 + k4) / 6.0, h)
    return _project_so3(x_new)


def substeps_ref(x, h):
    """Sub-steps of one step of h: the rule of :func:`prox_env.physics.dynamics.substeps`
    (the scheme's two constants are shared, the arithmetic is not)."""
    w = max(np.linalg.norm(x[off + S_OMEGA:off + S_OMEGA + 3]) for off in BODIES)
    turn = w * abs(h)
    if turn <= MAX_ROTATION_PER_STEP or not np.isfinite(turn) or turn >= 1e6:
        return 1
    allowed = MAX_ROTATION_PER_STEP * min(1.0, (SUBSTEP_REFERENCE_RATE / w) ** 0.25)
    return int(np.ceil(turn / allowed))


def propagate_ref(x, t0, h, n_steps, u, params):
    """``n_steps`` steps of h from t0 with ``u`` held, each one RKMK4 step or
    :func:`substeps_ref` equal ones; returns the new state."""
    for k in range(n_steps):
        n = substeps_ref(x, h)
        for j in range(n):
            x = rkmk4_step_ref(x, t0 + k * h + j * (h / n), h / n, u, params)
    return x
