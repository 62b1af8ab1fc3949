"""Relative-navigation errors (docs/model.md §13): what every policy measures of the
follower's relative pose and twist.

The measured state is the true two-body state with the follower's block perturbed by a
12-channel error e = [dTheta (3, rad, follower axes); dX (3, m, leader axes);
domega (3, rad/s); dnu (3, m/s)] of the relative pose and the relative twist (Eq. 24,
follower axes)::

    R_m = R exp([dTheta]x)     (so Q_m = Q exp([dTheta]x))
    b_m = b + R0 dX            (so X_m = X + dX)
    xi_rel_m = xi_rel + [domega; dnu], the follower's twist rebuilt from it:
    Omega_m = omega_tilde_m + Q_m^T Omega0,  nu_m = nu_tilde_m + Q_m^T (nu0 + Omega0 x X_m)

and everything a policy reads is computed from it by the same functions as from the
truth (:func:`measured_state` is the ONE place that perturbs): eta_tilde and xi_rel
(Eq. 22, 24), the observation, the snapshot's Q, X, R, b, xi, so its fields stay
consistent with each other. The leader's state (ephemeris, attitude, rate) is known.

Each channel i is white noise plus a first-order Gauss-Markov bias, sampled at the
control instants k (period T, correlation time tau, phi = exp(-T/tau))::

    b_0 = sigma_b n,  b_k = phi b_{k-1} + sqrt(1 - phi^2) sigma_b n,  e_k = b_k + sigma_w n'

with the standard normals n, n' of a counter-based generator: a pure function of the
episode's navigation key and (k, channel) (:func:`counter_normal`, splitmix64 and
Box-Muller), so the errors need no state besides the bias, are the same in the single
and the vector env and on any thread, and draw nothing from the episode's own
generator (the initial conditions and their pinning are unchanged).
"""

from __future__ import annotations

import hashlib
import math

import numpy as np
from numba import njit

from ..physics import lie
from ..physics.dynamics import rotate_exp
from ..physics.relative import body_twist, relative_pose, relative_twist
from ..physics.layout import FOLLOWER, LEADER, S_B, S_OMEGA, S_R, S_V

#: Number of measured channels (attitude, position, angular velocity, velocity; 3 each).
NAV_CHANNELS = 12
#: The navigation key is an integer below this (it is stored exactly in a float64).
NAV_KEY_LIMIT = 2 ** 53

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_TWO_M53 = 1.0 / 9007199254740992.0  # 2^-53


@njit(cache=True)
def _splitmix64(z):
    """splitmix64's output function of ``z`` (uint64): a bijective 64-bit mixer."""
    z = z + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def counter_normal(key, counter):
    """A standard normal that is a pure function of ``key`` (float64 holding an integer
    < 2^53) and ``counter`` (int >= 0): Box-Muller on two splitmix64 hashes of
    (key, 2 counter) and (key, 2 counter + 1)."""
    k = _splitmix64(np.uint64(key))
    c = np.uint64(2 * counter)
    z1 = _splitmix64(k ^ _splitmix64(c))
    z2 = _splitmix64(k ^ _splitmix64(c + np.uint64(1)))
    u1 = (float(z1 >> np.uint64(11)) + 1.0) * _TWO_M53  # (0, 1]
    u2 = float(z2 >> np.uint64(11)) * _TWO_M53  # [0, 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True)
def navigation_update(key, k, white, bias_std, phi, bias, err):
    """The errors of control instant ``k`` into ``err`` (12,), advancing ``bias`` (12,) in
    place: at k = 0 the bias is drawn from its stationary law, after that it steps by
    the Gauss-Markov recursion (module docstring). ``white``, ``bias_std``: the (12,)
    standard deviations (already scaled); ``phi = exp(-T / tau)``."""
    drive = math.sqrt(max(1.0 - phi * phi, 0.0))
    for i in range(NAV_CHANNELS):
        n_bias = counter_normal(key, 2 * (NAV_CHANNELS * k + i))
        n_white = counter_normal(key, 2 * (NAV_CHANNELS * k + i) + 1)
        if k == 0:
            bias[i] = bias_std[i] * n_bias
        else:
            bias[i] = phi * bias[i] + drive * bias_std[i] * n_bias
        err[i] = bias[i] + white[i] * n_white


@njit(cache=True)
def measured_state(x, err):
    """A copy of the two-body state ``x`` with the follower's relative pose and relative
    twist perturbed by the 12 errors ``err`` (module docstring): what the policies
    measure. The follower's absolute rate and velocity are rebuilt from the perturbed
    relative twist, so the relative velocity error is ``dnu`` itself (perturbing the
    absolute ~km/s velocity would turn an attitude error into metres per second)."""
    xm = x.copy()
    f = FOLLOWER
    Q, X = relative_pose(x)
    xi0 = body_twist(x, LEADER)
    xi_rel = relative_twist(Q, X, body_twist(x, FOLLOWER), xi0)
    rotate_exp(x, f + S_R, err[0], err[1], err[2], xm, f + S_R)  # R_m = R exp([dTheta]x)
    R0 = x[LEADER + S_R:LEADER + S_R + 9].copy().reshape(3, 3)
    Rm = xm[f + S_R:f + S_R + 9].copy().reshape(3, 3)
    Qm = lie.mat_mul(R0.T, Rm)
    Xm = X + err[3:6]
    b_shift = lie.mat_vec(R0, err[3:6])  # b_m = b + R0 dX
    w0 = xi0[:3]
    omega_m = xi_rel[:3] + err[6:9] + lie.mat_vec(Qm.T, w0)  # Eq. 24 solved for the twist
    nu_m = xi_rel[3:] + err[9:12] + lie.mat_vec(Qm.T, xi0[3:] + np.cross(w0, Xm))
    v_m = lie.mat_vec(Rm, nu_m)
    for i in range(3):
        xm[f + S_B + i] = x[f + S_B + i] + b_shift[i]
        xm[f + S_OMEGA + i] = omega_m[i]
        xm[f + S_V + i] = v_m[i]
    return xm


def navigation_key(rng: np.random.Generator) -> int:
    """The navigation key of the episode about to be drawn with ``rng``: a hash of the
    generator's state, read without drawing from it (so the episode's initial
    conditions, and every later episode's, are those of a run without navigation
    errors); < :data:`NAV_KEY_LIMIT`."""
    digest = hashlib.blake2b(repr(rng.bit_generator.state).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little") % NAV_KEY_LIMIT


def navigation_settings(scenario) -> dict:
    """The kernel configuration of ``scenario.navigation``: ``nav_on`` (1 when any
    scaled standard deviation is > 0), ``nav_white`` and ``nav_bias`` (12 each, SI),
    ``nav_phi`` = exp(-control_period / correlation_time_s). The one translation of
    the section, used by the envs (:func:`prox_env.envs.env_setup.make_setup`) and
    :func:`prox_env.task.sim.simulate`."""
    nav = scenario.navigation
    white, bias = nav.white_std(), nav.bias_std()
    on = bool(np.any(white > 0.0) or np.any(bias > 0.0))
    return dict(nav_on=1.0 if on else 0.0, nav_white=white, nav_bias=bias,
                nav_phi=math.exp(-scenario.integration.control_period / nav.correlation_time_s))
