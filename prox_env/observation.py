"""The observation of the proximity-operations env: what a model-free controller may know.

Built from the tracking error eta_tilde = [Theta_tilde; beta_tilde] (Eq. 22), the
relative twist xi_tilde = [omega_tilde; nu_tilde] (Eq. 24) and the time left. Both
6-vectors keep the paper's ordering, rotation first (SPEC §1).

A policy must resolve a 500 m initial offset *and* a centimetre-level final error,
five decades apart, so each physical component x is passed through the signed
logarithmic compression (an odd, strictly increasing map)::

    y = sign(x) * log1p(min(|x|, c) / s)         (compress)
    x = sign(y) * s * expm1(|y|)                 (expand, its inverse for |x| <= c)

with a resolution scale ``s`` (|x| << s is linear, y ~ x / s; every decade above s
adds ~2.3 to |y|) and a physical clip ``c`` beyond which y saturates, which keeps the
observation box finite. The observation is float32; :func:`decode` inverts
:func:`encode` to float32 precision (relative error ~1e-7 * max(1, |y|)).

=====  =============================  ==========  =====================  ==========  ===========
index  component                      unit        scale s                clip c      bound |y|
=====  =============================  ==========  =====================  ==========  ===========
0-2    Theta_tilde (rotation error)   rad         1e-3 (1 mrad)          pi          8.05
3-5    beta_tilde (position error,    m           1e-2 (1 cm)            1e5         16.12
       exponential coordinates)
6-8    omega_tilde (rate error)       rad/s       1e-5                   10          13.82
9-11   nu_tilde (velocity error,      m/s         1e-3 (1 mm/s)          1e3         13.82
       follower body axes)
12     time left (t_f - t) / t_f      -           (not compressed)       -           [0, 1]
=====  =============================  ==========  =====================  ==========  ===========

The scales and clips are part of the observation's definition (a change means a new
env version): :data:`OBS_SCALES`, :data:`OBS_CLIPS`, summarised per entry in
:data:`OBSERVATION_LAYOUT`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# --- layout ----------------------------------------------------------------
OBS_SIZE = 13
OBS_THETA = slice(0, 3)  # Theta_tilde, rad
OBS_BETA = slice(3, 6)  # beta_tilde, m
OBS_OMEGA = slice(6, 9)  # omega_tilde, rad/s
OBS_NU = slice(9, 12)  # nu_tilde, m/s
OBS_TIME_LEFT = 12  # (t_f - t) / t_f

# --- compression parameters (per physical group) ---------------------------
ATTITUDE_SCALE_RAD = 1e-3
POSITION_SCALE_M = 1e-2
ANGULAR_VELOCITY_SCALE_RADPS = 1e-5
VELOCITY_SCALE_MPS = 1e-3

ATTITUDE_CLIP_RAD = math.pi  # |Theta_tilde_i| <= ||Theta_tilde|| <= pi: never clipped
POSITION_CLIP_M = 1e5  # 20 x the default max_range
ANGULAR_VELOCITY_CLIP_RADPS = 10.0
VELOCITY_CLIP_MPS = 1e3

#: Scale s of each of the 12 compressed components, in observation order.
OBS_SCALES = np.array([ATTITUDE_SCALE_RAD] * 3 + [POSITION_SCALE_M] * 3
                      + [ANGULAR_VELOCITY_SCALE_RADPS] * 3 + [VELOCITY_SCALE_MPS] * 3)
#: Clip c of each of the 12 compressed components, in observation order.
OBS_CLIPS = np.array([ATTITUDE_CLIP_RAD] * 3 + [POSITION_CLIP_M] * 3
                     + [ANGULAR_VELOCITY_CLIP_RADPS] * 3 + [VELOCITY_CLIP_MPS] * 3)
OBS_SCALES.setflags(write=False)
OBS_CLIPS.setflags(write=False)

_NAMES = ("Theta_tilde", "beta_tilde", "omega_tilde", "nu_tilde")
_UNITS = ("rad", "m", "rad/s", "m/s")
#: One string per observation entry: name, unit, and the compression's s and c. A
#: trained model records it; a model trained on another layout can then be refused.
OBSERVATION_LAYOUT = tuple(
    f"{_NAMES[i // 3]}[{i % 3}] ({_UNITS[i // 3]}) signed_log1p s={OBS_SCALES[i]:g} "
    f"c={OBS_CLIPS[i]:g}" for i in range(12)) + ("time_left (t_f - t)/t_f",)


@njit(cache=True)
def compress(x, s, c):
    """y = sign(x) log1p(min(|x|, c) / s): signed log compression of x at scale s, clip c."""
    return math.copysign(math.log1p(min(abs(x), c) / s), x)


@njit(cache=True)
def expand(y, s):
    """x = sign(y) s expm1(|y|): the inverse of :func:`compress` (for |x| <= c)."""
    return math.copysign(s * math.expm1(abs(y)), y)


@njit(cache=True)
def encode_into(eta_tilde, xi_rel, time_left, out):
    """Write the observation of (eta_tilde, xi_rel, time_left) into ``out`` (13,), any
    float dtype (the env's is float32; the cast rounds to nearest)."""
    for i in range(6):
        out[i] = compress(eta_tilde[i], OBS_SCALES[i], OBS_CLIPS[i])
        out[6 + i] = compress(xi_rel[i], OBS_SCALES[6 + i], OBS_CLIPS[6 + i])
    out[OBS_TIME_LEFT] = time_left


@njit(cache=True)
def encode(eta_tilde, xi_rel, time_left):
    """The float32 observation (13,) of eta_tilde (6,), xi_rel (6,) and the time left
    fraction (t_f - t) / t_f."""
    out = np.empty(OBS_SIZE, dtype=np.float32)
    encode_into(eta_tilde, xi_rel, time_left, out)
    return out


@njit(cache=True)
def decode(obs):
    """(eta_tilde (6,), xi_rel (6,), time_left) in SI units from an observation (13,)."""
    eta_tilde = np.empty(6)
    xi_rel = np.empty(6)
    for i in range(6):
        eta_tilde[i] = expand(np.float64(obs[i]), OBS_SCALES[i])
        xi_rel[i] = expand(np.float64(obs[6 + i]), OBS_SCALES[6 + i])
    return eta_tilde, xi_rel, np.float64(obs[OBS_TIME_LEFT])


def observation_bounds() -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 arrays of the observation box: +-log1p(c / s) per compressed
    component (rounded to float32, so every encoded value lies inside), [0, 1] for the
    time left."""
    high = np.empty(OBS_SIZE, dtype=np.float32)
    for i in range(12):  # the very function encode uses, so the rounding is the same
        high[i] = compress(OBS_CLIPS[i], OBS_SCALES[i], OBS_CLIPS[i])
    high[OBS_TIME_LEFT] = 1.0
    low = -high
    low[OBS_TIME_LEFT] = 0.0
    return low, high
