"""Truth-model dynamics of leader and follower, and the fixed-step integrator.

Compiled (numba) fast path. Each rigid body obeys (docs/model.md §3, Eq. 1-4, 16-19),
written with the ECI velocity ``v = R nu`` as the translational state::

    dR/dt = R [Omega]x,          db/dt = v
    J dOmega/dt = (J Omega) x Omega + M_g + tau
    m dv/dt     = R (F_g + phi) + m a_J2(b)

with the second-order gravity wrench of Eq. 5-6 (computed from ``p = R^T b`` in
body axes; its point-mass part ``-m mu b / r^3`` directly in ECI) and the J2
acceleration of Eq. 7. This is the paper's ``m dnu/dt = m nu x Omega + F_g +
m R^T a_J2 + phi`` with ``nu = R^T v`` (differentiate ``v = R nu``): the same
physics, but the ~km/s velocity no longer rotates with the body in the state, so
the rotation enters the translation only through the direction of the (small)
body-axes force. The body twist ``xi = [Omega; nu]`` is ``[Omega; R^T v]``. The
leader has no control and no disturbance; the follower receives the control
wrench ``u = [tau; phi]`` (held over a control period) plus the Eq. 68-69
disturbance evaluated at every stage time.

Integrator: RKMK4, the Runge-Kutta-Munthe-Kaas method built on classical RK4
(fixed step h) on SO(3) x R^9 per body. The attitude of a stage is ``R exp([theta]x)``
with ``theta`` integrated in the Lie algebra through ``dexp^-1`` (truncated after
the second commutator, enough for order 4); b, Omega, v use the RK4 tableau
unchanged. Each step ends with ``R <- R exp([theta]x)`` (exact Rodrigues formula) and
one Newton step of the polar decomposition against round-off drift. A constant
body rate is integrated exactly whatever ||Omega|| h; the error comes only from
the variation of Omega over a step (precession, torques) and grows like
||Omega||^5 h^4: :func:`truth_step` (what :func:`propagate` and the env call)
splits a step into equal RKMK4 sub-steps when a body would turn by more than
``MAX_ROTATION_PER_STEP`` (0.2 rad) in it, which the actuator limits never reach in
a 600 s episode at h = 0.1 s. :func:`state_health` is a cheap validity check.

Accuracy (tools/integrator_accuracy.py, 600 s from the paper state, h = 0.1 s,
control held 1 s, against DOP853 at rtol 1e-12): follower within 4e-6 m and
2.4e-9 rad under full torque and force (the former RK4 on the body velocity: 1.1 m
and 5e-5 rad); fourth order in h.

All kernels work on the flat state / parameter vectors of :mod:`prox_env.physics.layout`
and allocate nothing in the inner loop (gravity and disturbance return tuples),
so one step of the two-body system costs about a microsecond.
:mod:`prox_env.physics.reference` is the plain-numpy oracle these kernels are tested
against.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .layout import (BODY_SIZE, FOLLOWER, LEADER, P_DIST_FORCE_SCALE, P_DIST_PERIOD_FAST,
                     P_DIST_PERIOD_SLOW, P_DIST_PHASE,
                     P_DIST_SCALE, P_DIST_TORQUE_SCALE, P_FOLLOWER_J, P_FOLLOWER_JINV, P_FOLLOWER_M, P_GG_ON, P_J2,
                     P_J2_ON, P_LEADER_J, P_LEADER_JINV, P_LEADER_M, P_MU, P_RE,
                     S_B, S_OMEGA, S_R, S_V, STATE_SIZE)

# Eq. 68-69 disturbance: amplitudes and periods as read from the extraction [D2]. The
# periods are scenario fields (``disturbance.period_fast_s`` / ``period_slow_s``, in the
# parameter vector); these are their defaults.
DISTURBANCE_TORQUE_SCALE = 1e-5  # N m
DISTURBANCE_FORCE_SCALE = 1e-4  # N
DISTURBANCE_PERIOD_FAST = 125.0  # s, argument pi t / 125
DISTURBANCE_PERIOD_SLOW = 200.0  # s, argument pi t / 200

#: scratch rows rkmk4_step needs: k1..k4, the stage state, and one row for the
#: Lie-algebra increments theta (entries 18:24) and the re-orthonormalisation (0:18)
WORK_ROWS = 6
_THETA = 18  # offset of the two bodies' theta (3 each) in the last work row

#: rad, largest rotation of a body in one RKMK4 step before truth_step sub-steps, and
#: the rate (rad/s) above which the allowed rotation per sub-step shrinks like
#: rate^(-1/4) (see substeps). At (2 rad/s, 0.2 rad) a 600 s run of the paper follower
#: stays within 6e-7 rad of the converged attitude (tools/integrator_accuracy.py
#: rates); the actuator limits allow <= 1.7 rad/s in 600 s from rest, so at h = 0.1 s
#: an episode never sub-steps.
MAX_ROTATION_PER_STEP = 0.2
SUBSTEP_REFERENCE_RATE = 2.0

#: The accuracy-budgeted stepping (scenario ``integration.stepping: budgeted``): the
#: error budget it is chosen for, over t_f against DOP853 at rtol 1e-12 (each body's
#: position, m, and attitude, rad; tools/integrator_accuracy.py budget) ...
BUDGET_POSITION_M = 1e-3
BUDGET_ATTITUDE_RAD = 1e-6
#: ... its longest step (s): the integrator takes the longest step of at most this that
#: is a whole number of ``integration.dt`` and divides the control period (one step per
#: 1 s period) ...
BUDGETED_STEP_S = 1.0
#: ... and its rotation cap (rad per sub-step, in place of MAX_ROTATION_PER_STEP): under
#: full force the body-axes thrust turns with the body, and the translation's error
#: grows like (rotation per step)^4 over the run (at 0.2 rad the full-authority spin-up
#: ends 1.35 mm off; tools/integrator_accuracy.py).
BUDGETED_MAX_ROTATION = 0.1

#: below this ||theta||^2 the Rodrigues coefficients use their Taylor series
EXP_SERIES_THETA_SQ = 1.0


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
def disturbance(t, period_fast=DISTURBANCE_PERIOD_FAST, period_slow=DISTURBANCE_PERIOD_SLOW):
    """Unscaled follower disturbance ``(tau_d, phi_d)`` at time t (s), Eq. 68-69 [D2], with
    the periods (s) of its two harmonics (sin(pi t / T1), sin(pi t / T2), ...).

    Returns ``(tx, ty, tz, fx, fy, fz)`` in N m and N.
    """
    s1 = math.sin(math.pi * t / period_fast)
    c1 = math.cos(math.pi * t / period_fast)
    s2 = math.sin(math.pi * t / period_slow)
    c2 = math.cos(math.pi * t / period_slow)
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
def body_rates(x, off, p, m_idx, j_idx, jinv_idx, tx, ty, tz, fx, fy, fz, k):
    """Rates of the Euclidean part of one body block ``x[off:off+18]``: writes
    ``db/dt = v``, ``dOmega/dt`` and ``dv/dt`` into ``k`` at the same offsets
    (``k[off + S_R:off + S_R + 9]`` is left alone: the attitude is advanced on SO(3)).

    ``(tx, ty, tz, fx, fy, fz)`` is the external wrench in body axes besides gravity
    (control + disturbance; zero for the leader). ``m_idx, j_idx, jinv_idx`` locate
    this body's mass, inertia and inverse inertia in the parameter vector ``p``.
    Same formulas as :func:`gravity_wrench` and :func:`j2_acceleration`, fused so that
    r, 1/r^2 are computed once.
    """
    r_ = off + S_R
    bx, by, bz = x[off + S_B], x[off + S_B + 1], x[off + S_B + 2]
    wx, wy, wz = x[off + S_OMEGA], x[off + S_OMEGA + 1], x[off + S_OMEGA + 2]
    mu = p[P_MU]
    r2 = bx * bx + by * by + bz * bz
    inv_r2 = 1.0 / r2
    r = math.sqrt(r2)
    mu_r3 = mu * inv_r2 / r
    ax = -mu_r3 * bx  # point-mass gravity, in ECI
    ay = -mu_r3 * by
    az = -mu_r3 * bz
    mgx = mgy = mgz = 0.0
    if p[P_GG_ON] != 0.0:  # Eq. 5-6 beyond the point mass, from p = R^T b in body axes
        px = x[r_] * bx + x[r_ + 3] * by + x[r_ + 6] * bz
        py = x[r_ + 1] * bx + x[r_ + 4] * by + x[r_ + 7] * bz
        pz = x[r_ + 2] * bx + x[r_ + 5] * by + x[r_ + 8] * bz
        jpx = p[j_idx] * px + p[j_idx + 1] * py + p[j_idx + 2] * pz
        jpy = p[j_idx + 3] * px + p[j_idx + 4] * py + p[j_idx + 5] * pz
        jpz = p[j_idx + 6] * px + p[j_idx + 7] * py + p[j_idx + 8] * pz
        k5 = 3.0 * mu_r3 * inv_r2  # 3 mu / r^5
        mgx = k5 * (py * jpz - pz * jpy)  # M_g = (3 mu / r^5) p x (J p)
        mgy = k5 * (pz * jpx - px * jpz)
        mgz = k5 * (px * jpy - py * jpx)
        half_tr = 0.5 * (p[j_idx] + p[j_idx + 4] + p[j_idx + 8])
        c7 = 2.5 * k5 * (px * jpx + py * jpy + pz * jpz) * inv_r2  # (15 mu/2) p^T J p / r^7
        fx += -k5 * (half_tr * px + jpx) + c7 * px
        fy += -k5 * (half_tr * py + jpy) + c7 * py
        fz += -k5 * (half_tr * pz + jpz) + c7 * pz
    if p[P_J2_ON] != 0.0:  # Eq. 7, in ECI
        re = p[P_RE]
        f = -1.5 * p[P_J2] * re * re * mu_r3 * inv_r2
        q = 5.0 * bz * bz * inv_r2
        ax += f * bx * (1.0 - q)
        ay += f * by * (1.0 - q)
        az += f * bz * (3.0 - q)
    inv_m = 1.0 / p[m_idx]  # body-axes force (gradient part + control + disturbance) to ECI
    k[off + S_V] = ax + (x[r_] * fx + x[r_ + 1] * fy + x[r_ + 2] * fz) * inv_m
    k[off + S_V + 1] = ay + (x[r_ + 3] * fx + x[r_ + 4] * fy + x[r_ + 5] * fz) * inv_m
    k[off + S_V + 2] = az + (x[r_ + 6] * fx + x[r_ + 7] * fy + x[r_ + 8] * fz) * inv_m
    k[off + S_B] = x[off + S_V]
    k[off + S_B + 1] = x[off + S_V + 1]
    k[off + S_B + 2] = x[off + S_V + 2]
    # J dOmega/dt = (J Omega) x Omega + M_g + tau
    hx = p[j_idx] * wx + p[j_idx + 1] * wy + p[j_idx + 2] * wz
    hy = p[j_idx + 3] * wx + p[j_idx + 4] * wy + p[j_idx + 5] * wz
    hz = p[j_idx + 6] * wx + p[j_idx + 7] * wy + p[j_idx + 8] * wz
    qx = hy * wz - hz * wy + mgx + tx
    qy = hz * wx - hx * wz + mgy + ty
    qz = hx * wy - hy * wx + mgz + tz
    k[off + S_OMEGA] = p[jinv_idx] * qx + p[jinv_idx + 1] * qy + p[jinv_idx + 2] * qz
    k[off + S_OMEGA + 1] = p[jinv_idx + 3] * qx + p[jinv_idx + 4] * qy + p[jinv_idx + 5] * qz
    k[off + S_OMEGA + 2] = p[jinv_idx + 6] * qx + p[jinv_idx + 7] * qy + p[jinv_idx + 8] * qz


@njit(cache=True)
def follower_wrench(t, u, p):
    """Control plus scaled disturbance on the follower at time t: a 6-tuple (N m, N)."""
    k = p[P_DIST_SCALE]
    if k == 0.0:
        return u[0], u[1], u[2], u[3], u[4], u[5]
    d0, d1, d2, d3, d4, d5 = disturbance(t + p[P_DIST_PHASE], p[P_DIST_PERIOD_FAST],
                                         p[P_DIST_PERIOD_SLOW])
    kt = k * p[P_DIST_TORQUE_SCALE]  # exact k when the per-part scales are 1 (the default)
    kf = k * p[P_DIST_FORCE_SCALE]
    return (u[0] + kt * d0, u[1] + kt * d1, u[2] + kt * d2,
            u[3] + kf * d3, u[4] + kf * d4, u[5] + kf * d5)


@njit(cache=True)
def _sin_cos(x):
    """(sin x, cos x); Taylor series for |x| < 0.1 (error < 1e-18)."""
    if abs(x) < 0.1:
        x2 = x * x
        return (x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0) * (1.0 - x2 * (1.0 / 72.0))))),
                1.0 - x2 * (1.0 / 2.0) * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0) * (1.0 - x2 * (1.0 / 56.0)))))
    return math.sin(x), math.cos(x)


@njit(cache=True)
def _shifted(s, c, sd, cd):
    """(sin(a + d), cos(a + d)) from (sin a, cos a) and (sin d, cos d)."""
    return s * cd + c * sd, c * cd - s * sd


@njit(cache=True)
def _disturbance_from(s1, c1, s2, c2, k, u):
    """``k = (k_torque, k_force)``: the scale of Eq. 68 and of Eq. 69."""
    kt = k[0] * DISTURBANCE_TORQUE_SCALE
    kf = k[1] * DISTURBANCE_FORCE_SCALE
    return (u[0] + kt * (3.0 + s1 + 4.0 * s2), u[1] + kt * (5.0 - s1 - 5.0 * s2),
            u[2] + kt * (7.0 + c1 + 5.0 * c2), u[3] + kf * (8.0 + s1 + 2.0 * s2),
            u[4] + kf * (5.0 - s1 - 3.0 * c2), u[5] + kf * (6.0 + s1 + 5.0 * c2))


@njit(cache=True)
def follower_wrench_stages(t, h, u, p):
    """:func:`follower_wrench` at t, t + h/2 and t + h (three 6-tuples) with one sin
    and one cos per disturbance frequency: the later times by the angle-addition
    formulas (round-off level from the direct evaluation)."""
    k = p[P_DIST_SCALE]
    if k == 0.0:
        w = (u[0], u[1], u[2], u[3], u[4], u[5])
        return w, w, w
    ts = t + p[P_DIST_PHASE]
    f1 = math.pi / p[P_DIST_PERIOD_FAST]
    f2 = math.pi / p[P_DIST_PERIOD_SLOW]
    s1 = math.sin(f1 * ts)
    c1 = math.cos(f1 * ts)
    s2 = math.sin(f2 * ts)
    c2 = math.cos(f2 * ts)
    sd1, cd1 = _sin_cos(0.5 * h * f1)
    sd2, cd2 = _sin_cos(0.5 * h * f2)
    s1m, c1m = _shifted(s1, c1, sd1, cd1)
    s2m, c2m = _shifted(s2, c2, sd2, cd2)
    s1e, c1e = _shifted(s1m, c1m, sd1, cd1)
    s2e, c2e = _shifted(s2m, c2m, sd2, cd2)
    k = (k * p[P_DIST_TORQUE_SCALE], k * p[P_DIST_FORCE_SCALE])
    return (_disturbance_from(s1, c1, s2, c2, k, u), _disturbance_from(s1m, c1m, s2m, c2m, k, u),
            _disturbance_from(s1e, c1e, s2e, c2e, k, u))


@njit(cache=True)
def _rates(x, p, w0, w1, w2, w3, w4, w5, k):
    """Euclidean rates of both bodies, follower wrench ``w`` (body axes)."""
    body_rates(x, LEADER, p, P_LEADER_M, P_LEADER_J, P_LEADER_JINV,
               0.0, 0.0, 0.0, 0.0, 0.0, 0.0, k)
    body_rates(x, FOLLOWER, p, P_FOLLOWER_M, P_FOLLOWER_J, P_FOLLOWER_JINV,
               w0, w1, w2, w3, w4, w5, k)


@njit(cache=True)
def state_derivative(x, t, u, p, dx):
    """d/dt of the two-body state ``x`` at time t under follower control ``u`` (6,):
    ``dR/dt = R [Omega]x`` (row-major), ``db/dt = v``, ``dOmega/dt``, ``dv/dt``."""
    w0, w1, w2, w3, w4, w5 = follower_wrench(t, u, p)
    _rates(x, p, w0, w1, w2, w3, w4, w5, dx)
    for off in (LEADER, FOLLOWER):
        wx, wy, wz = x[off + S_OMEGA], x[off + S_OMEGA + 1], x[off + S_OMEGA + 2]
        for i in range(3):
            r0, r1, r2 = x[off + S_R + 3 * i], x[off + S_R + 3 * i + 1], x[off + S_R + 3 * i + 2]
            dx[off + S_R + 3 * i] = r1 * wz - r2 * wy
            dx[off + S_R + 3 * i + 1] = r2 * wx - r0 * wz
            dx[off + S_R + 3 * i + 2] = r0 * wy - r1 * wx


@njit(cache=True)
def rodrigues_coeffs(t2):
    """``(sin(t)/t, (1 - cos t)/t^2)`` from ``t2 = t^2``: their Taylor series below
    ``EXP_SERIES_THETA_SQ`` (terms to t^16, truncation < 1e-17: exact in double
    precision, no sqrt, no trig), else from sin and cos of t/2 (no cancellation)."""
    if t2 < EXP_SERIES_THETA_SQ:
        # a = sum (-t2)^n / (2n+1)!, b = sum (-t2)^n / (2n+2)!, n = 0..8 (Horner)
        a = 1.0 - t2 * (1.0 / 6.0) * (1.0 - t2 * (1.0 / 20.0) * (1.0 - t2 * (1.0 / 42.0) * (1.0 - t2 * (1.0 / 72.0) * (
            1.0 - t2 * (1.0 / 110.0) * (1.0 - t2 * (1.0 / 156.0) * (1.0 - t2 * (1.0 / 210.0) * (1.0 - t2 * (1.0 / 272.0))))))))
        b = 0.5 - t2 * (1.0 / 24.0) * (1.0 - t2 * (1.0 / 30.0) * (1.0 - t2 * (1.0 / 56.0) * (1.0 - t2 * (1.0 / 90.0) * (
            1.0 - t2 * (1.0 / 132.0) * (1.0 - t2 * (1.0 / 182.0) * (1.0 - t2 * (1.0 / 240.0) * (1.0 - t2 * (1.0 / 306.0))))))))
        return a, b
    t = math.sqrt(t2)
    s = math.sin(0.5 * t)
    c = math.cos(0.5 * t)
    return 2.0 * s * c / t, 2.0 * s * s / t2


@njit(cache=True)
def rotate_exp(R, ro, wx, wy, wz, out, oo):
    """``out[oo:oo+9] = R[ro:ro+9] exp([w]x)`` (row-major; exact Rodrigues formula).

    Row i of ``R [w]x`` is ``r_i x w`` (r_i: row i of R), of ``R [w]x^2`` it is
    ``(r_i x w) x w``. ``out`` must not overlap ``R[ro:ro+9]``.
    """
    a, b = rodrigues_coeffs(wx * wx + wy * wy + wz * wz)
    for i in range(3):
        r0, r1, r2 = R[ro + 3 * i], R[ro + 3 * i + 1], R[ro + 3 * i + 2]
        c0 = r1 * wz - r2 * wy
        c1 = r2 * wx - r0 * wz
        c2 = r0 * wy - r1 * wx
        out[oo + 3 * i] = r0 + a * c0 + b * (c1 * wz - c2 * wy)
        out[oo + 3 * i + 1] = r1 + a * c1 + b * (c2 * wx - c0 * wz)
        out[oo + 3 * i + 2] = r2 + a * c2 + b * (c0 * wy - c1 * wx)


@njit(cache=True)
def dexpinv_rate(x, off, th, to, k):
    """``k[off + S_R:+3] = dexp^-1_{-theta}(Omega)`` for the stage body rate Omega in
    ``x`` and its Lie-algebra increment ``theta = th[to:to+3]``:
    ``Omega + theta x Omega / 2 + theta x (theta x Omega) / 12`` (series truncated
    after the second commutator: exact to the order RKMK4 needs)."""
    wx, wy, wz = x[off + S_OMEGA], x[off + S_OMEGA + 1], x[off + S_OMEGA + 2]
    ax, ay, az = th[to], th[to + 1], th[to + 2]
    cx = ay * wz - az * wy
    cy = az * wx - ax * wz
    cz = ax * wy - ay * wx
    k[off + S_R] = wx + 0.5 * cx + (ay * cz - az * cy) * (1.0 / 12.0)
    k[off + S_R + 1] = wy + 0.5 * cy + (az * cx - ax * cz) * (1.0 / 12.0)
    k[off + S_R + 2] = wz + 0.5 * cz + (ax * cy - ay * cx) * (1.0 / 12.0)


@njit(cache=True)
def _stage(x, kprev, c, xt, th):
    """Stage state ``xt``: for each body theta = c * kprev_theta, R_stage = R exp(theta),
    and the Euclidean part ``x + c * kprev``."""
    for bi in range(2):
        off = bi * BODY_SIZE
        to = _THETA + 3 * bi
        th[to] = c * kprev[off + S_R]
        th[to + 1] = c * kprev[off + S_R + 1]
        th[to + 2] = c * kprev[off + S_R + 2]
        rotate_exp(x, off + S_R, th[to], th[to + 1], th[to + 2], xt, off + S_R)
        for i in range(S_B, BODY_SIZE):
            xt[off + i] = x[off + i] + c * kprev[off + i]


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
def rkmk4_step(x, t, h, u, p, work):
    """Advance ``x`` in place by one RKMK4 step of size h with ``u`` held.

    Per body: k_i = (dexp^-1_{-theta_i} Omega_i, v_i, dOmega_i/dt, dv_i/dt) at the
    stage state (R exp(theta_i), b + a_i h k_{i-1}, ...), theta_1 = 0,
    theta_2 = h k1/2, theta_3 = h k2/2, theta_4 = h k3 (for the attitude slot of k);
    then theta = h (k1 + 2 k2 + 2 k3 + k4)/6 and R <- R exp(theta), the rest by the RK4
    weights. ``work`` is a scratch array of shape (WORK_ROWS, STATE_SIZE).
    """
    k1, k2, k3, k4, xt, th = work[0], work[1], work[2], work[3], work[4], work[5]
    # follower wrench at t, t + h/2 (stages 2 and 3 share it) and t + h
    wa, wb, wc = follower_wrench_stages(t, h, u, p)
    a0, a1, a2, a3, a4, a5 = wa
    b0, b1, b2, b3, b4, b5 = wb
    c0, c1, c2, c3, c4, c5 = wc
    _rates(x, p, a0, a1, a2, a3, a4, a5, k1)
    for off in (LEADER, FOLLOWER):
        for i in range(3):
            k1[off + S_R + i] = x[off + S_OMEGA + i]
    _stage(x, k1, 0.5 * h, xt, th)
    _rates(xt, p, b0, b1, b2, b3, b4, b5, k2)
    dexpinv_rate(xt, LEADER, th, _THETA, k2)
    dexpinv_rate(xt, FOLLOWER, th, _THETA + 3, k2)
    _stage(x, k2, 0.5 * h, xt, th)
    _rates(xt, p, b0, b1, b2, b3, b4, b5, k3)
    dexpinv_rate(xt, LEADER, th, _THETA, k3)
    dexpinv_rate(xt, FOLLOWER, th, _THETA + 3, k3)
    _stage(x, k3, h, xt, th)
    _rates(xt, p, c0, c1, c2, c3, c4, c5, k4)
    dexpinv_rate(xt, LEADER, th, _THETA, k4)
    dexpinv_rate(xt, FOLLOWER, th, _THETA + 3, k4)
    h6 = h / 6.0
    for off in (LEADER, FOLLOWER):
        tx = h6 * (k1[off + S_R] + 2.0 * (k2[off + S_R] + k3[off + S_R]) + k4[off + S_R])
        ty = h6 * (k1[off + S_R + 1] + 2.0 * (k2[off + S_R + 1] + k3[off + S_R + 1])
                   + k4[off + S_R + 1])
        tz = h6 * (k1[off + S_R + 2] + 2.0 * (k2[off + S_R + 2] + k3[off + S_R + 2])
                   + k4[off + S_R + 2])
        rotate_exp(x, off + S_R, tx, ty, tz, xt, off + S_R)
        for i in range(9):
            x[off + S_R + i] = xt[off + S_R + i]
        for i in range(S_B, BODY_SIZE):
            x[off + i] += h6 * (k1[off + i] + 2.0 * (k2[off + i] + k3[off + i]) + k4[off + i])
    reorthonormalize(x, LEADER, th)
    reorthonormalize(x, FOLLOWER, th)


@njit(cache=True)
def substeps(x, h, max_rotation=MAX_ROTATION_PER_STEP):
    """Number of RKMK4 sub-steps :func:`truth_step` splits a step of h into, from the
    faster body's rate w = ||Omega|| at the start of the step: 1 while w |h| <=
    ``max_rotation`` (default ``MAX_ROTATION_PER_STEP``; and w <= ``SUBSTEP_REFERENCE_RATE``),
    else enough that each sub-step turns by at most max_rotation (REFERENCE_RATE / w)^(1/4):
    RKMK4's attitude error over a run of fixed length grows like w^5 h^4, so this keeps
    it at its level at (REFERENCE_RATE, max_rotation) for any rate. The budgeted stepping
    passes its own, smaller cap (:data:`BUDGETED_MAX_ROTATION`)."""
    w2 = 0.0
    for off in (LEADER, FOLLOWER):
        s = (x[off + S_OMEGA] * x[off + S_OMEGA] + x[off + S_OMEGA + 1] * x[off + S_OMEGA + 1]
             + x[off + S_OMEGA + 2] * x[off + S_OMEGA + 2])
        w2 = max(w2, s)
    turn2 = w2 * h * h
    if turn2 <= max_rotation * max_rotation:
        return 1
    if not turn2 < 1e12:  # NaN or absurd rates: do not loop forever, let the state show it
        return 1
    w = math.sqrt(w2)
    allowed = max_rotation * min(1.0, (SUBSTEP_REFERENCE_RATE / w) ** 0.25)
    return int(math.ceil(w * abs(h) / allowed))


@njit(cache=True)
def truth_step(x, t, h, u, p, work, max_rotation=MAX_ROTATION_PER_STEP):
    """Advance ``x`` in place by h: one :func:`rkmk4_step`, or :func:`substeps` equal
    sub-steps when a body turns by more than ``max_rotation`` (default
    ``MAX_ROTATION_PER_STEP``) in h (the attitude error of RKMK4 grows like
    ||Omega||^5 h^4; see the module docstring). Costs nothing extra at the rates an
    episode reaches under the actuator limits."""
    n = substeps(x, h, max_rotation)
    if n == 1:
        rkmk4_step(x, t, h, u, p, work)
        return
    hs = h / n
    for j in range(n):
        rkmk4_step(x, t + j * hs, hs, u, p, work)


@njit(cache=True)
def propagate(x, t0, h, n_steps, u, p, max_rotation=MAX_ROTATION_PER_STEP):
    """Advance ``x`` in place by ``n_steps`` steps of h (:func:`truth_step`, sub-stepped
    above ``max_rotation`` per step) from time t0 with ``u`` held.

    Step k starts at ``t0 + k h`` (time is not accumulated, so no round-off drift).
    Returns the final time.
    """
    work = np.empty((WORK_ROWS, STATE_SIZE))
    for k in range(n_steps):
        truth_step(x, t0 + k * h, h, u, p, work, max_rotation)
    return t0 + n_steps * h


@njit(cache=True, parallel=True)
def propagate_batch(xs, t0s, h, n_steps, us, ps):
    """Batched :func:`propagate`: row i of ``xs`` (N, 36) advances from ``t0s[i]``
    with wrench ``us[i]`` and parameters ``ps[i]``. In place; rows run in parallel."""
    for i in prange(xs.shape[0]):
        work = np.empty((WORK_ROWS, STATE_SIZE))
        for k in range(n_steps):
            truth_step(xs[i], t0s[i] + k * h, h, us[i], ps[i], work)


@njit(cache=True)
def follower_acceleration(x, t, u, p):
    """Body-twist derivatives ``(xi0_dot, xi_dot)`` of leader and follower (each (6,),
    ``[dOmega/dt; dnu/dt]`` with ``nu = R^T v``, so ``dnu/dt = R^T dv/dt + nu x Omega``)
    from the truth model at state x, time t, follower control u."""
    dx = np.empty(STATE_SIZE)
    state_derivative(x, t, u, p, dx)
    out = np.empty((2, 6))
    for bi in range(2):
        off = bi * BODY_SIZE
        R = x[off + S_R:off + S_R + 9]
        wx, wy, wz = x[off + S_OMEGA], x[off + S_OMEGA + 1], x[off + S_OMEGA + 2]
        v = x[off + S_V:off + S_V + 3]
        a = dx[off + S_V:off + S_V + 3]
        nx = R[0] * v[0] + R[3] * v[1] + R[6] * v[2]
        ny = R[1] * v[0] + R[4] * v[1] + R[7] * v[2]
        nz = R[2] * v[0] + R[5] * v[1] + R[8] * v[2]
        for i in range(3):
            out[bi, i] = dx[off + S_OMEGA + i]
        out[bi, 3] = R[0] * a[0] + R[3] * a[1] + R[6] * a[2] + ny * wz - nz * wy
        out[bi, 4] = R[1] * a[0] + R[4] * a[1] + R[7] * a[2] + nz * wx - nx * wz
        out[bi, 5] = R[2] * a[0] + R[5] * a[1] + R[8] * a[2] + nx * wy - ny * wx
    return out[0].copy(), out[1].copy()


#: rad/s: body rate up to which the integrator's accuracy is measured (sub-steps
#: included: attitude within ~5e-7 rad of the converged solution over 600 s for the
#: paper bodies, tools/integrator_accuracy.py rates); beyond it the state is suspect
MAX_VALIDATED_RATE = 20.0
#: largest |(R^T R - I)_ij| of a healthy state (round-off keeps it ~1e-16)
ORTHONORMALITY_TOL = 1e-9
HEALTH_OK = 0
HEALTH_NOT_ORTHONORMAL = 1  # R left SO(3): the state is corrupt
HEALTH_UNBOUND_ORBIT = 2  # v^2/2 - mu/r >= 0: a body is escaping Earth (or NaN)
HEALTH_RATE = 3  # ||Omega|| > MAX_VALIDATED_RATE


@njit(cache=True)
def state_health(x, p):
    """Cheap validity check of a two-body state (``HEALTH_*`` code, 0 = healthy):
    each R orthonormal to ``ORTHONORMALITY_TOL``, each body on a bound orbit
    (specific point-mass energy v^2/2 - mu/r < 0), each body rate within
    ``MAX_VALIDATED_RATE``. NaN entries fail the first test that reads them. About
    50 flops: meant once per control period (e.g. to end an episode with a status)."""
    mu = p[P_MU]
    for off in (LEADER, FOLLOWER):
        worst = 0.0
        for i in range(3):
            for j in range(i, 3):
                s = (x[off + S_R + i] * x[off + S_R + j] + x[off + S_R + 3 + i] * x[off + S_R + 3 + j]
                     + x[off + S_R + 6 + i] * x[off + S_R + 6 + j])
                if i == j:
                    s -= 1.0
                worst = max(worst, abs(s))
        if not worst <= ORTHONORMALITY_TOL:
            return HEALTH_NOT_ORTHONORMAL
        r2 = v2 = w2 = 0.0
        for i in range(3):
            r2 += x[off + S_B + i] * x[off + S_B + i]
            v2 += x[off + S_V + i] * x[off + S_V + i]
            w2 += x[off + S_OMEGA + i] * x[off + S_OMEGA + i]
        if mu > 0.0 and not 0.5 * v2 - mu / math.sqrt(r2) < 0.0:
            return HEALTH_UNBOUND_ORBIT
        if not w2 <= MAX_VALIDATED_RATE * MAX_VALIDATED_RATE:
            return HEALTH_RATE
    return HEALTH_OK
