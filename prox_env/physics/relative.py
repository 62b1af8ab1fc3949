"""Relative state of the follower with respect to the leader (docs/model.md §4, Eq. 21-28).

With h = (g0)^-1 g = [[Q, X], [0, 1]] (Q = R0^T R, X = R0^T (b - b0): the
follower's position in leader axes) and the desired relative configuration
h_f = [[I, p_f], [0, 1]]:

* tracking error in exponential coordinates  eta_tilde = log(h_f^-1 h)  (Eq. 22-23),
  rotation first: eta_tilde = [Theta_tilde; beta_tilde];
* relative twist  xi_rel = xi - Ad_{h^-1} xi0 = [omega_tilde; nu_tilde]  (Eq. 24/26);
* relative acceleration  d xi_rel/dt = xi_dot + ad_xi Ad_{h^-1} xi0 - Ad_{h^-1} xi0_dot  (Eq. 27),
  with xi_dot, xi0_dot from the truth model this is Eq. 28.

Everything here is compiled; :func:`control_snapshot` packages the lot for
controllers.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from . import lie
from .dynamics import follower_acceleration
from .layout import FOLLOWER, LEADER, S_B, S_OMEGA, S_R, S_V


@njit(cache=True)
def body_twist(x, off):
    """Body twist xi = [Omega; nu] (6,) of the body block at ``off``; the state holds
    the ECI velocity v, and nu = R^T v."""
    xi = np.empty(6)
    for i in range(3):
        xi[i] = x[off + S_OMEGA + i]
        xi[3 + i] = (x[off + S_R + i] * x[off + S_V] + x[off + S_R + 3 + i] * x[off + S_V + 1]
                     + x[off + S_R + 6 + i] * x[off + S_V + 2])
    return xi


@njit(cache=True)
def body_pose(x, off):
    """(R (3,3), b (3,), xi (6,)) of the body block at ``off``."""
    R = x[off + S_R:off + S_R + 9].copy().reshape(3, 3)
    b = x[off + S_B:off + S_B + 3].copy()
    return R, b, body_twist(x, off)


@njit(cache=True)
def relative_pose(x):
    """Q = R0^T R and X = R0^T (b - b0) (Eq. 21)."""
    R0, b0, _ = body_pose(x, LEADER)
    R, b, _ = body_pose(x, FOLLOWER)
    return lie.mat_mul(R0.T, R), lie.mat_vec(R0.T, b - b0)


@njit(cache=True)
def relative_twist(Q, X, xi, xi0):
    """xi_rel = xi - Ad_{h^-1} xi0, i.e. omega_tilde = Omega - Q^T Omega0 and
    nu_tilde = nu - Q^T (nu0 + Omega0 x X)  (Eq. 24)."""
    w0 = xi0[:3]
    out = np.empty(6)
    out[:3] = xi[:3] - lie.mat_vec(Q.T, w0)
    out[3:] = xi[3:] - lie.mat_vec(Q.T, xi0[3:] + np.cross(w0, X))
    return out


@njit(cache=True)
def tracking_error(Q, X, p_f):
    """eta_tilde = log(h_f^-1 h), h_f^-1 h = [[Q, X - p_f], [0, 1]]  (Eq. 22)."""
    return lie.log_se3(lie.se3(Q, X - p_f))


@njit(cache=True)
def relative_state(x, p_f):
    """(eta_tilde (6,), xi_rel (6,)) of the two-body state ``x``."""
    Q, X = relative_pose(x)
    xi0 = body_twist(x, LEADER)
    xi = body_twist(x, FOLLOWER)
    return tracking_error(Q, X, p_f), relative_twist(Q, X, xi, xi0)


#: Floats of scratch :func:`relative_state_into` needs.
RELATIVE_WORK_SIZE = 64


@njit(cache=True)
def relative_state_into(x, p_f, eta, xi_rel, w):
    """:func:`relative_state` without allocating: eta_tilde into ``eta`` (6,) and xi_rel
    into ``xi_rel`` (6,), ``w`` RELATIVE_WORK_SIZE floats of scratch. The same arithmetic,
    operation for operation (bit-identical, tests/test_relative.py)."""
    R0 = x[LEADER + S_R:LEADER + S_R + 9].reshape(3, 3)
    R = x[FOLLOWER + S_R:FOLLOWER + S_R + 9].reshape(3, 3)
    Q = w[0:9].reshape(3, 3)
    W = w[9:18].reshape(3, 3)
    WW = w[18:27].reshape(3, 3)
    M = w[27:36].reshape(3, 3)
    d, X, xi0, xi = w[36:39], w[39:42], w[42:48], w[48:54]
    q, v = w[54:58], w[58:61]
    lie.mat_mul_into(R0.T, R, Q)  # Q = R0^T R, X = R0^T (b - b0)  (Eq. 21)
    for i in range(3):
        d[i] = x[FOLLOWER + S_B + i] - x[LEADER + S_B + i]
    lie.mat_vec_into(R0.T, d, X)
    for off, tw in ((LEADER, xi0), (FOLLOWER, xi)):  # as body_twist
        for i in range(3):
            tw[i] = x[off + S_OMEGA + i]
            tw[3 + i] = (x[off + S_R + i] * x[off + S_V] + x[off + S_R + 3 + i] * x[off + S_V + 1]
                         + x[off + S_R + 6 + i] * x[off + S_V + 2])
    # eta_tilde = log(h_f^-1 h) (Eq. 22), as log_se3(se3(Q, X - p_f))
    th = eta[0:3]
    lie.log_so3_into(Q, th, q)
    c, _ = lie._jacobian_inv_coeffs(np.sqrt(th[0] * th[0] + th[1] * th[1] + th[2] * th[2]))
    lie.so3_poly_into(th, -0.5, c, M, W, WW)
    for i in range(3):
        d[i] = X[i] - p_f[i]
    lie.mat_vec_into(M, d, v)
    for i in range(3):
        eta[3 + i] = v[i]
    # xi_rel = xi - Ad_{h^-1} xi0 (Eq. 24), as relative_twist
    lie.mat_vec_into(Q.T, xi0[0:3], v)
    for i in range(3):
        xi_rel[i] = xi[i] - v[i]
    w0x, w0y, w0z = xi0[0], xi0[1], xi0[2]
    d[0] = xi0[3] + (w0y * X[2] - w0z * X[1])  # xi0_nu + Omega0 x X
    d[1] = xi0[4] + (w0z * X[0] - w0x * X[2])
    d[2] = xi0[5] + (w0x * X[1] - w0y * X[0])
    lie.mat_vec_into(Q.T, d, v)
    for i in range(3):
        xi_rel[3 + i] = xi[3 + i] - v[i]


@njit(cache=True)
def inverse_relative_adjoint(Q, X):
    """Ad_{h^-1} for h = [[Q, X], [0, 1]]."""
    Qt = Q.T
    return lie.Ad(lie.se3(Qt, -lie.mat_vec(Qt, X)))


@njit(cache=True)
def relative_acceleration(x, t, u, p):
    """d xi_rel / dt from the truth model (Eq. 27-28) under follower control ``u``."""
    Q, X = relative_pose(x)
    xi0 = body_twist(x, LEADER)
    xi = body_twist(x, FOLLOWER)
    xi0_dot, xi_dot = follower_acceleration(x, t, u, p)
    Ad_inv = inverse_relative_adjoint(Q, X)
    return (xi_dot + lie.mat_vec(lie.ad(xi), lie.mat_vec(Ad_inv, xi0))
            - lie.mat_vec(Ad_inv, xi0_dot))


class ControlSnapshot(NamedTuple):
    """Everything a controller may read at one control step (SI units, twists
    angular-first). A model-free controller (AVFTC) reads ``eta_tilde`` and
    ``xi_rel`` only; a model-based one (TSMC) may also read the follower pose, the
    leader's twist and its acceleration.
    """

    t: float  # time since the start of the run (s)
    eta_tilde: np.ndarray  # (6,) tracking error [Theta_tilde; beta_tilde] (Eq. 22)
    xi_rel: np.ndarray  # (6,) relative twist [omega_tilde; nu_tilde] (Eq. 24)
    Q: np.ndarray  # (3,3) relative attitude R0^T R
    X: np.ndarray  # (3,) follower position in leader axes (m)
    R: np.ndarray  # (3,3) follower attitude, body -> ECI
    b: np.ndarray  # (3,) follower ECI position (m)
    xi: np.ndarray  # (6,) follower twist in its body axes
    xi0: np.ndarray  # (6,) leader twist in its body axes
    xi0_dot: np.ndarray  # (6,) leader twist derivative from its (known) dynamics


@njit(cache=True)
def _snapshot_arrays(x, t, p, p_f):
    Q, X = relative_pose(x)
    R, b, xi = body_pose(x, FOLLOWER)
    _, _, xi0 = body_pose(x, LEADER)
    xi0_dot, _ = follower_acceleration(x, t, np.zeros(6), p)
    return (tracking_error(Q, X, p_f), relative_twist(Q, X, xi, xi0), Q, X, R, b, xi, xi0,
            xi0_dot)


def control_snapshot(x, t, params, p_f) -> ControlSnapshot:
    """The :class:`ControlSnapshot` of state ``x`` at time t."""
    return ControlSnapshot(float(t), *_snapshot_arrays(x, float(t), params, p_f))
