"""Plain-numpy reference implementation of the truth model and RK4.

A second, deliberately literal implementation of docs/model.md §3 written with 3x3
matrices and ``np.cross`` straight from the equations, sharing nothing with the
compiled kernels of :mod:`prox_env.dynamics` except the array layouts. It is the
oracle the fast path is tested against (agreement to 1e-9 over a 600 s run)
and the baseline ``prox-env bench`` times. It is slow (~1 ms per RK4 step);
never use it in a loop that matters.
"""

from __future__ import annotations

import numpy as np

from .layout import (FOLLOWER, LEADER, P_DIST_PHASE, P_DIST_SCALE, P_FOLLOWER_J,
                     P_FOLLOWER_M, P_GG_ON, P_J2, P_J2_ON, P_LEADER_J, P_LEADER_M,
                     P_MU, P_RE, S_B, S_NU, S_OMEGA, S_R)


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


def disturbance_ref(t):
    """Eq. 68-69, [tau_d; phi_d] (N m, N)."""
    w1, w2 = np.pi * t / 125.0, np.pi * t / 200.0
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


def state_derivative_ref(x, t, u, params):
    """d/dt of the flat two-body state (layout of :mod:`prox_env.layout`)."""
    J0 = params[P_LEADER_J:P_LEADER_J + 9].reshape(3, 3)
    J1 = params[P_FOLLOWER_J:P_FOLLOWER_J + 9].reshape(3, 3)
    d = params[P_DIST_SCALE] * disturbance_ref(t + params[P_DIST_PHASE])
    return np.concatenate([
        _body_derivative(x[LEADER:LEADER + 18], J0, params[P_LEADER_M], params, np.zeros(6)),
        _body_derivative(x[FOLLOWER:FOLLOWER + 18], J1, params[P_FOLLOWER_M], params, u + d),
    ])


def _project_so3(x):
    for off in (LEADER, FOLLOWER):
        R = x[off + S_R:off + S_R + 9].reshape(3, 3)
        x[off + S_R:off + S_R + 9] = (R @ (3.0 * np.eye(3) - R.T @ R) / 2.0).ravel()
    return x


def rk4_step_ref(x, t, h, u, params):
    """One classical RK4 step (returns a new state), then R re-projected onto SO(3)."""
    k1 = state_derivative_ref(x, t, u, params)
    k2 = state_derivative_ref(x + 0.5 * h * k1, t + 0.5 * h, u, params)
    k3 = state_derivative_ref(x + 0.5 * h * k2, t + 0.5 * h, u, params)
    k4 = state_derivative_ref(x + h * k3, t + h, u, params)
    return _project_so3(x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))


def propagate_ref(x, t0, h, n_steps, u, params):
    """``n_steps`` RK4 steps from t0 with ``u`` held; returns the new state."""
    for k in range(n_steps):
        x = rk4_step_ref(x, t0 + k * h, h, u, params)
    return x
