"""Actuators: the saturation (Eq. 44), the only clamp in the physics, and the on-off
thrusters of ``actuators.mode: on_off`` (docs/model.md §14): the saturated force realised
by pulse-width modulation within each control period, integrated exactly over the pulse
segments (:func:`pulsed_interval`)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .dynamics import MAX_ROTATION_PER_STEP, WORK_ROWS, truth_step


def wrench_limits(torque_max: float, force_max: float) -> np.ndarray:
    """Per-axis limits [tau_max x3; phi_max x3] (N m, N) as one (6,) array."""
    return np.array([torque_max] * 3 + [force_max] * 3, dtype=float)


@njit(cache=True)
def saturate_into(u, limits, out):
    """Component-wise sat(u_c) into ``out`` (6,): each u_i clipped to [-limit_i, limit_i]
    (Eq. 44)."""
    for i in range(6):
        out[i] = min(max(u[i], -limits[i]), limits[i])


@njit(cache=True)
def saturate(u, limits):
    """Component-wise sat(u_c): each u_i clipped to [-limit_i, limit_i]  (Eq. 44)."""
    out = np.empty(6)
    saturate_into(u, limits, out)
    return out


# --- on-off thrusters (scenario actuators.mode: on_off; docs/model.md §14) -------------
#: ``actuators.mode`` values: today's continuous actuators, or on-off thruster pairs.
ACTUATOR_MODES = ("continuous", "on_off")
ACTUATOR_CONTINUOUS, ACTUATOR_ON_OFF = 0, 1


@njit(cache=True)
def pulse_widths_into(u, limits, period, min_impulse_bit, quantum, w):
    """On-times (s) of the three translational thruster pairs into ``w`` (3,), realising
    the saturated force ``u[3:6]`` by pulse-width modulation over one control period:
    w_i = |phi_i| / phi_max,i * period, rounded to the nearest multiple of ``quantum``
    (s; 0: exact), then dropped to 0 when the impulse bit phi_max,i w_i is below
    ``min_impulse_bit`` (N s). The pulse of axis i fires at the period's start with
    thrust sign(phi_i) phi_max,i (one thruster of the pair) for w_i <= period."""
    for i in range(3):
        f_max = limits[3 + i]
        width = min(abs(u[3 + i]) / f_max, 1.0) * period
        if quantum > 0.0:
            width = min(math.floor(width / quantum + 0.5) * quantum, period)
        if f_max * width < min_impulse_bit:
            width = 0.0
        w[i] = width


@njit(cache=True)
def pulse_widths(u, limits, period, min_impulse_bit, quantum):
    """:func:`pulse_widths_into` into a new (3,) array."""
    w = np.zeros(3)
    pulse_widths_into(u, limits, period, min_impulse_bit, quantum, w)
    return w


@njit(cache=True)
def pulse_wrench(u, limits, widths, s, out):
    """The wrench the actuators deliver at time ``s`` (s) after the period's start into
    ``out`` (6,): the torque ``u[0:3]`` (reaction wheels, continuous) and on axis i the
    thrust sign(u_i) phi_max,i while s < w_i, else 0."""
    for i in range(3):
        out[i] = u[i]
        out[3 + i] = math.copysign(limits[3 + i], u[3 + i]) if s < widths[i] else 0.0


@njit(cache=True)
def pulse_effort(u, limits, widths, duration, mass):
    """(delta-v m/s, torque impulse N m s, mean delivered force (3,) N) of the pulse train
    over the first ``duration`` s of the period: the integral of ||phi(s)|| / m over its
    constant segments (split at the pulse edges), of ||tau||, and the force impulse
    divided by the duration."""
    edges = np.sort(widths)
    dv = 0.0
    start = 0.0
    wrench = np.empty(6)
    for e in range(4):
        stop = duration if e == 3 else min(edges[e], duration)
        if stop > start:
            pulse_wrench(u, limits, widths, start, wrench)
            dv += math.sqrt(wrench[3] ** 2 + wrench[4] ** 2 + wrench[5] ** 2) / mass * (
                stop - start)
            start = stop
    mean = np.empty(3)
    for i in range(3):
        on = min(widths[i], duration)
        mean[i] = math.copysign(limits[3 + i], u[3 + i]) * on / duration if duration > 0.0 \
            and on > 0.0 else 0.0
    torque = math.sqrt(u[0] ** 2 + u[1] ** 2 + u[2] ** 2) * duration
    return dv, torque, mean


@njit(cache=True)
def pulsed_interval(x, t0, a, duration, u, limits, widths, p, work, wrench,
                    max_rotation=MAX_ROTATION_PER_STEP):
    """Advance ``x`` in place over [t0 + a, t0 + a + duration) of a period that starts at
    t0, under the pulse train of ``widths`` (:func:`pulse_widths`): split at every pulse
    edge inside the interval, so each piece holds a constant wrench and the train is
    integrated exactly (to RK4's accuracy on each piece). Without an edge inside it is
    one :func:`prox_env.physics.dynamics.truth_step` of ``duration`` from t0 + a, as the
    continuous actuators' step. ``wrench``: (6,) scratch."""
    b = a + duration
    inside = False
    for i in range(3):
        if a < widths[i] < b:
            inside = True
    if not inside:
        pulse_wrench(u, limits, widths, a, wrench)
        truth_step(x, t0 + a, duration, wrench, p, work, max_rotation)
        return
    for e in range(4):
        stop = b if e == 3 else _nth_smallest(widths, e)
        if stop <= a:
            continue
        if stop > b:
            stop = b
        pulse_wrench(u, limits, widths, a, wrench)
        truth_step(x, t0 + a, stop - a, wrench, p, work, max_rotation)
        a = stop
        if a >= b:
            break


@njit(cache=True)
def _nth_smallest(w, n):
    """The n-th smallest (0-based) of the three entries of ``w`` (np.sort without the
    allocation)."""
    lo = min(w[0], min(w[1], w[2]))
    hi = max(w[0], max(w[1], w[2]))
    if n == 0:
        return lo
    if n == 2:
        return hi
    return max(min(w[0], w[1]), min(max(w[0], w[1]), w[2]))  # the median, exactly


@njit(cache=True)
def pulsed_step(x, t0, j, h, u, limits, widths, p, work, max_rotation=MAX_ROTATION_PER_STEP):
    """Advance ``x`` in place over RK4 step j, [t0 + j h, t0 + (j + 1) h), of a period
    that starts at t0, under the pulse train of ``widths``: :func:`pulsed_interval` of
    that step."""
    pulsed_interval(x, t0, j * h, h, u, limits, widths, p, work, np.empty(6), max_rotation)


@njit(cache=True)
def propagate_pulsed(x, t0, h, n_steps, u, limits, widths, p,
                     max_rotation=MAX_ROTATION_PER_STEP):
    """:func:`prox_env.physics.dynamics.propagate` of one control period under the pulse
    train of ``widths``: ``n_steps`` RK4 steps of h from t0, each split at the pulse
    edges inside it (:func:`pulsed_step`), sub-stepped above ``max_rotation`` per step."""
    work = np.empty((WORK_ROWS, x.shape[0]))
    for j in range(n_steps):
        pulsed_step(x, t0, j, h, u, limits, widths, p, work, max_rotation)
