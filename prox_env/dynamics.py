"""Truth-model dynamics of leader and follower, and the fixed-step RK4 integrator.

Compiled (numba) fast path. Each rigid body obeys (docs/model.md §3, Eq. 1-4, 16-19)::

    dR/dt = R [Omega]x,          db/dt = R nu
    J dOmega/dt = (J Omega) x Omega + M_g + tau
    m dnu/dt    = m nu x Omega + F_g + m R^T a_J2(b) + phi

with the second-order gravity wrench of Eq. 5-6 and the J2 acceleration of
Eq. 7. The leader has no control and no disturbance; the follower receives the
control wrench ``u = [tau; phi]`` (held over a control period) plus the
Eq. 68-69 disturbance evaluated at every RK4 stage time.

The rigid-body term ``ad*_xi I xi`` is evaluated as ``[(J Omega) x Omega;
m nu x Omega]``: algebraically equal, but the literal 6x6 product leaves a
round-off torque ``-nu x (m nu)`` of ~1e-7 N m at 3 km/s (docs/model.md §3, numerical care).

All kernels work on the flat state / parameter vectors of :mod:`prox_env.layout`
and allocate nothing in the inner loop (gravity and disturbance return tuples),
so one RK4 step of the two-body system costs about a microsecond.
:mod:`prox_env.reference` is the plain-numpy oracle these kernels are tested
against.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .layout import (BODY_SIZE, FOLLOWER, LEADER, P_DIST_PHASE, P_DIST_SCALE,
                     P_FOLLOWER_J, P_FOLLOWER_JINV, P_FOLLOWER_M, P_GG_ON, P_J2,
                     P_J2_ON, P_LEADER_J, P_LEADER_JINV, P_LEADER_M, P_MU, P_RE,
                     S_B, S_NU, S_OMEGA, S_R, STATE_SIZE)

# Eq. 68-69 disturbance: amplitudes and periods as read from the extraction [D2].
DISTURBANCE_TORQUE_SCALE = 1e-5  # N m
DISTURBANCE_FORCE_SCALE = 1e-4  # N
DISTURBANCE_PERIOD_FAST = 125.0  # s, argument pi t / 125
DISTURBANCE_PERIOD_SLOW = 200.0  # s, argument pi t / 200

WORK_ROWS = 6  # scratch rows rk4_step needs: k1..k4, the stage state, R scratch


@njit(cache=True)
def gravity_wrench(px, py, pz, J, m, mu, gg_on):
    """Gravity moment and force in body axes, Eq. 5-6.

    ``p = R^T b`` is the body's ECI position expressed in its own axes (m), ``J`` the
    inertia as 9 row-major entries (kg m^2), ``m`` the mass (kg). With ``gg_on``
    false only the point-mass force ``-m mu p / r^3`` remains. Returns the tuple
    ``(Mx, My, Mz, Fx, Fy, Fz)`` in N m and N.
    """
    r2 = px * px + py * py + pz * pz
    r = math.sqrt(r2)
    mu_r3 = mu / (r2 * r)
    fx = -m * mu_r3 * px
    fy = -m * mu_r3 * py
    fz = -m * mu_r3 * pz
    if not gg_on:
        return 0.0, 0.0, 0.0, fx, fy, fz
    jpx = J[0] * px + J[1] * py + J[2] * pz
    jpy = J[3] * px + J[4] * py + J[5] * pz
    jpz = J[6] * px + J[7] * py + J[8] * pz
    k5 = 3.0 * mu_r3 / r2  # 3 mu / r^5
    # M_g = (3 mu / r^5) p x (J p)  (Eq. 5)
    mx = k5 * (py * jpz - pz * jpy)
    my = k5 * (pz * jpx - px * jpz)
    mz = k5 * (px * jpy - py * jpx)
    # F_g = -(m mu/r^3) p - (3 mu/r^5) Jbar p + (15 mu/2)(p^T J p)/r^7 p,  Jbar = tr(J)/2 I + J  (Eq. 6)
    half_tr = 0.5 * (J[0] + J[4] + J[8])
    c7 = 2.5 * k5 * (px * jpx + py * jpy + pz * jpz) / r2  # (15 mu / 2) p^T J p / r^7
    fx += -k5 * (half_tr * px + jpx) + c7 * px
    fy += -k5 * (half_tr * py + jpy) + c7 * py
    fz += -k5 * (half_tr * pz + jpz) + c7 * pz
    return mx, my, mz, fx, fy, fz


@njit(cache=True)
def j2_acceleration(x, y, z, mu, j2, r_earth):
    """J2 acceleration in ECI (m/s^2) at ECI position (x, y, z), Eq. 7."""
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    f = -1.5 * mu * j2 * r_earth * r_earth / (r2 * r2 * r)
    k = 5.0 * z * z / r2
    return f * x * (1.0 - k), f * y * (1.0 - k), f * z * (3.0 - k)


@njit(cache=True)
def disturbance(t):
    """Unscaled follower disturbance ``(tau_d, phi_d)`` at time t (s), Eq. 68-69 [D2].

    Returns ``(tx, ty, tz, fx, fy, fz)`` in N m and N.
    """
    s1 = math.sin(math.pi * t / DISTURBANCE_PERIOD_FAST)
    c1 = math.cos(math.pi * t / DISTURBANCE_PERIOD_FAST)
    s2 = math.sin(math.pi * t / DISTURBANCE_PERIOD_SLOW)
    c2 = math.cos(math.pi * t / DISTURBANCE_PERIOD_SLOW)
    kt = DISTURBANCE_TORQUE_SCALE
    kf = DISTURBANCE_FORCE_SCALE
    return (kt * (3.0 + s1 + 4.0 * s2), kt * (5.0 - s1 - 5.0 * s2), kt * (7.0 + c1 + 5.0 * c2),
            kf * (8.0 + s1 + 2.0 * s2), kf * (5.0 - s1 - 3.0 * c2), kf * (6.0 + s1 + 5.0 * c2))


@njit(cache=True)
def gravity_inputs(R, bx, by, bz, J, m, mu, j2, r_earth, gg_on, j2_on):
    """Known gravity inputs u_g = [M_g; F_g + m R^T a_J2(b)] in body axes (Eq. 19).

    ``R``: attitude as 9 row-major entries, ``(bx, by, bz)``: ECI position (m),
    ``J``: inertia, 9 row-major entries. Returns a tuple of 6 (N m, N).
    """
    px = R[0] * bx + R[3] * by + R[6] * bz  # p = R^T b
    py = R[1] * bx + R[4] * by + R[7] * bz
    pz = R[2] * bx + R[5] * by + R[8] * bz
    mx, my, mz, fx, fy, fz = gravity_wrench(px, py, pz, J, m, mu, gg_on)
    if j2_on:
        ax, ay, az = j2_acceleration(bx, by, bz, mu, j2, r_earth)
        fx += m * (R[0] * ax + R[3] * ay + R[6] * az)
        fy += m * (R[1] * ax + R[4] * ay + R[7] * az)
        fz += m * (R[2] * ax + R[5] * ay + R[8] * az)
    return mx, my, mz, fx, fy, fz


@njit(cache=True)
def body_derivative(x, off, p, m_idx, j_idx, jinv_idx, tx, ty, tz, fx, fy, fz, dx):
    """Write d/dt of one body block ``x[off:off+18]`` into ``dx[off:off+18]``.

    ``(tx, ty, tz, fx, fy, fz)`` is the external wrench in body axes besides gravity
    (control + disturbance; zero for the leader). ``m_idx, j_idx, jinv_idx`` locate
    this body's mass, inertia and inverse inertia in the parameter vector ``p``.
    """
    R = x[off + S_R:off + S_R + 9]
    bx, by, bz = x[off + S_B], x[off + S_B + 1], x[off + S_B + 2]
    wx, wy, wz = x[off + S_OMEGA], x[off + S_OMEGA + 1], x[off + S_OMEGA + 2]
    vx, vy, vz = x[off + S_NU], x[off + S_NU + 1], x[off + S_NU + 2]
    for i in range(3):  # dR/dt = R [Omega]x, db/dt = R nu
        r0, r1, r2 = R[3 * i], R[3 * i + 1], R[3 * i + 2]
        dx[off + S_R + 3 * i] = r1 * wz - r2 * wy
        dx[off + S_R + 3 * i + 1] = r2 * wx - r0 * wz
        dx[off + S_R + 3 * i + 2] = r0 * wy - r1 * wx
        dx[off + S_B + i] = r0 * vx + r1 * vy + r2 * vz
    m = p[m_idx]
    J = p[j_idx:j_idx + 9]
    Jinv = p[jinv_idx:jinv_idx + 9]
    mgx, mgy, mgz, fgx, fgy, fgz = gravity_inputs(R, bx, by, bz, J, m, p[P_MU], p[P_J2],
                                                  p[P_RE], p[P_GG_ON] != 0.0,
                                                  p[P_J2_ON] != 0.0)
    # J dOmega/dt = (J Omega) x Omega + M_g + tau
    hx = J[0] * wx + J[1] * wy + J[2] * wz
    hy = J[3] * wx + J[4] * wy + J[5] * wz
    hz = J[6] * wx + J[7] * wy + J[8] * wz
    qx = hy * wz - hz * wy + mgx + tx
    qy = hz * wx - hx * wz + mgy + ty
    qz = hx * wy - hy * wx + mgz + tz
    dx[off + S_OMEGA] = Jinv[0] * qx + Jinv[1] * qy + Jinv[2] * qz
    dx[off + S_OMEGA + 1] = Jinv[3] * qx + Jinv[4] * qy + Jinv[5] * qz
    dx[off + S_OMEGA + 2] = Jinv[6] * qx + Jinv[7] * qy + Jinv[8] * qz
    # m dnu/dt = m nu x Omega + F_g + m R^T a_J2 + phi
    dx[off + S_NU] = vy * wz - vz * wy + (fgx + fx) / m
    dx[off + S_NU + 1] = vz * wx - vx * wz + (fgy + fy) / m
    dx[off + S_NU + 2] = vx * wy - vy * wx + (fgz + fz) / m


@njit(cache=True)
def state_derivative(x, t, u, p, dx):
    """d/dt of the two-body state ``x`` at time t under follower control ``u`` (6,)."""
    body_derivative(x, LEADER, p, P_LEADER_M, P_LEADER_J, P_LEADER_JINV,
                    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, dx)
    k = p[P_DIST_SCALE]
    if k != 0.0:
        d0, d1, d2, d3, d4, d5 = disturbance(t + p[P_DIST_PHASE])
    else:
        d0 = d1 = d2 = d3 = d4 = d5 = 0.0
    body_derivative(x, FOLLOWER, p, P_FOLLOWER_M, P_FOLLOWER_J, P_FOLLOWER_JINV,
                    u[0] + k * d0, u[1] + k * d1, u[2] + k * d2,
                    u[3] + k * d3, u[4] + k * d4, u[5] + k * d5, dx)


@njit(cache=True)
def reorthonormalize(x, off, scratch):
    """One Newton step of the polar decomposition, R <- R (3 I - R^T R) / 2.

    Keeps R in SO(3) to round-off; the correction is second order in the drift, so it
    changes nothing else at the integrator's accuracy. ``scratch``: >= 18 floats.
    """
    R = x[off + S_R:off + S_R + 9]
    s = scratch[0:9]
    for i in range(3):
        for j in range(3):
            s[3 * i + j] = R[i] * R[j] + R[3 + i] * R[3 + j] + R[6 + i] * R[6 + j]
    out = scratch[9:18]
    for i in range(3):
        for j in range(3):
            acc = R[3 * i] * s[j] + R[3 * i + 1] * s[3 + j] + R[3 * i + 2] * s[6 + j]
            out[3 * i + j] = 1.5 * R[3 * i + j] - 0.5 * acc
    R[:] = out


@njit(cache=True)
def rk4_step(x, t, h, u, p, work):
    """Advance ``x`` in place by one classical RK4 step of size h with ``u`` held.

    ``work`` is a scratch array of shape (WORK_ROWS, STATE_SIZE).
    """
    k1, k2, k3, k4, xt = work[0], work[1], work[2], work[3], work[4]
    n = x.shape[0]
    state_derivative(x, t, u, p, k1)
    for i in range(n):
        xt[i] = x[i] + 0.5 * h * k1[i]
    state_derivative(xt, t + 0.5 * h, u, p, k2)
    for i in range(n):
        xt[i] = x[i] + 0.5 * h * k2[i]
    state_derivative(xt, t + 0.5 * h, u, p, k3)
    for i in range(n):
        xt[i] = x[i] + h * k3[i]
    state_derivative(xt, t + h, u, p, k4)
    for i in range(n):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    reorthonormalize(x, LEADER, work[5])
    reorthonormalize(x, FOLLOWER, work[5])


@njit(cache=True)
def propagate(x, t0, h, n_steps, u, p):
    """Advance ``x`` in place by ``n_steps`` RK4 steps from time t0 with ``u`` held.

    Step k starts at ``t0 + k h`` (time is not accumulated, so no round-off drift).
    Returns the final time.
    """
    work = np.empty((WORK_ROWS, STATE_SIZE))
    for k in range(n_steps):
        rk4_step(x, t0 + k * h, h, u, p, work)
    return t0 + n_steps * h


@njit(cache=True, parallel=True)
def propagate_batch(xs, t0s, h, n_steps, us, ps):
    """Batched :func:`propagate`: row i of ``xs`` (N, 36) advances from ``t0s[i]``
    with wrench ``us[i]`` and parameters ``ps[i]``. In place; rows run in parallel."""
    for i in prange(xs.shape[0]):
        work = np.empty((WORK_ROWS, STATE_SIZE))
        for k in range(n_steps):
            rk4_step(xs[i], t0s[i] + k * h, h, us[i], ps[i], work)


@njit(cache=True)
def follower_acceleration(x, t, u, p):
    """Twist derivatives ``(xi0_dot, xi_dot)`` of leader and follower (each (6,))
    from the truth model at state x, time t, follower control u."""
    dx = np.empty(STATE_SIZE)
    state_derivative(x, t, u, p, dx)
    xi0_dot = dx[LEADER + S_OMEGA:LEADER + BODY_SIZE].copy()
    xi_dot = dx[FOLLOWER + S_OMEGA:FOLLOWER + BODY_SIZE].copy()
    return xi0_dot, xi_dot
