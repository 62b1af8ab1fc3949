"""The one place where tracking errors, control effort, the Table 3 indices and the
per-step reward are computed (docs/model.md §7). The simulation, the environment, the vector
environment, the baselines harness and the agents' evaluation all call these
functions. The reward (:class:`RewardWeights`, :func:`reward_terms`) is documented
in its section below.

Indices at t_f (keys as printed by ``prox-env simulate --json``):

=====================  ========================================  =======
key                    definition                                unit
=====================  ========================================  =======
``att_err_deg``        ||Theta_tilde(t_f)||, principal angle      deg
``pos_err_m``          ||a(t_f)|| = ||X - p_f||                    m
``vel_err_mps``        ||t(t_f)|| = ||nu_tilde||                   m/s
``angvel_err_radps``   ||omega(t_f)|| = ||omega_tilde||            rad/s
``delta_v_mps``        int_0^t_f ||phi_c|| / m dt (applied, true m) m/s   [D12]
``torque_impulse_Nms`` int_0^t_f ||tau_c|| dt (applied)            N m s
=====================  ========================================  =======

With the control held over each control period, the integrals are exact sums.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from ..physics import lie
from ..physics.layout import Layout
from ..scenario.validation import Section, real

METRIC_KEYS = ("att_err_deg", "pos_err_m", "vel_err_mps", "angvel_err_radps",
               "delta_v_mps", "torque_impulse_Nms")
#: key -> (ASCII label, Unicode label, unit) of each index, in the paper's row order.
METRIC_LABELS = {
    "att_err_deg": ("||Theta~(tf)||", "‖Θ̃(t_f)‖", "deg"),
    "pos_err_m": ("||a(tf)||", "‖a(t_f)‖", "m"),
    "vel_err_mps": ("||t(tf)||", "‖t(t_f)‖", "m/s"),
    "angvel_err_radps": ("||omega(tf)||", "‖ω(t_f)‖", "rad/s"),
    "delta_v_mps": ("delta-v", "Δv", "m/s"),
    "torque_impulse_Nms": ("int ||tau_c|| dt", "∫‖τ_c‖dt", "N·m·s"),
}


@njit(cache=True)
def tracking_errors(eta_tilde, xi_rel):
    """(attitude error deg, position error m, velocity error m/s, rate error rad/s).

    The position error is the translation of exp(eta_tilde), S(Theta) beta = X - p_f.
    """
    theta = eta_tilde[:3]
    pos = lie.mat_vec(lie.left_jacobian_so3(theta), eta_tilde[3:])
    return (math.degrees(lie.norm(theta)), lie.norm(pos), lie.norm(xi_rel[3:]),
            lie.norm(xi_rel[:3]))


@njit(cache=True)
def tracking_errors_into(eta_tilde, xi_rel, w):
    """:func:`tracking_errors` without allocating (``w``: >= 30 floats of scratch), the
    same arithmetic operation for operation (bit-identical)."""
    theta = eta_tilde[0:3]
    _, a2, a3 = lie._rodrigues_coeffs(np.sqrt(theta[0] * theta[0] + theta[1] * theta[1]
                                              + theta[2] * theta[2]))
    M, W, WW = w[0:9].reshape(3, 3), w[9:18].reshape(3, 3), w[18:27].reshape(3, 3)
    pos = w[27:30]
    lie.so3_poly_into(theta, a2, a3, M, W, WW)  # S(Theta), as left_jacobian_so3
    lie.mat_vec_into(M, eta_tilde[3:6], pos)
    return (math.degrees(lie.norm(theta)), lie.norm(pos), lie.norm(xi_rel[3:]),
            lie.norm(xi_rel[:3]))


@njit(cache=True)
def effort_increment(u_applied, mass, duration):
    """(delta-v m/s, torque impulse N m s) of wrench ``u_applied`` held for ``duration`` s."""
    tau, phi = u_applied[:3], u_applied[3:]
    return lie.norm(phi) / mass * duration, lie.norm(tau) * duration


def table3_metrics(eta_final, xi_rel_final, u_applied, mass, control_period) -> dict:
    """The docs/model.md §7 indices from the final relative state and the applied wrench
    history ``u_applied`` (n, 6), row k held over [t_k, t_k + control_period)."""
    att, pos, vel, rate = tracking_errors(np.asarray(eta_final, float),
                                          np.asarray(xi_rel_final, float))
    dv = imp = 0.0
    for u in np.asarray(u_applied, dtype=float):
        d, i = effort_increment(u, mass, control_period)
        dv += d
        imp += i
    return dict(zip(METRIC_KEYS, (att, pos, vel, rate, dv, imp)))


# ======================================================================================
# Reward: the one per-step reward of the env, the vector env and any evaluation.
# ======================================================================================
#
# Per control step of duration dt (s), with the physical errors e_i at the END of the
# step (i = position ||a|| m, attitude ||Theta_tilde|| rad, velocity ||nu_tilde|| m/s,
# angular velocity ||omega_tilde|| rad/s) and the applied wrench u held over it:
#
#     c_i = min(1, log1p(e_i / s_i) / log1p(E_i / s_i))            in [0, 1]
#     c_u = ||u_applied / limits||^2 / 6                            in [0, 1]
#     r   = -(dt / T) * (sum_i w_i c_i + w_u c_u) + (g_p Phi(s_k+1) - Phi(s_k))  [+ r_terminal]
#     Phi = -w_p [c_Theta(||Theta + T_p omega||) + g_p c_a(||beta + T_p nu||)]
#
# s_i is the error's resolution scale, E_i the error at which its cost saturates, T a
# time scale. Each term lies in [-w dt / T, 0], so the reward is dense, bounded, and a
# return is -(1/T) * the time integral of the costs: invariant to the control period.
# The log cost keeps a gradient from kilometres down to the scale s_i, like the
# Table 3 indices that span five decades. The progress term is potential-based
# shaping (Ng et al., 1999): with g_p = 1 (``progress_discount``) it telescopes to
# Phi(s_end) - Phi(s_0) over an episode; with g_p = the learner's discount gamma the
# discounted shaped return is the discounted return minus Phi(s_0), so in either form it
# cannot change which policy is best (for the objective it matches), but it pays at once for steering the
# "lookahead" error eta + T_p xi (a linear sliding variable, Eq. 35 with Gamma = 1/T_p
# and r = 1) towards zero: a torque or force changes xi, hence Phi, within the step,
# where the error costs only respond after the attitude or position has moved. On a
# physical termination (collision,
# out of range, non-finite state) r_terminal = -w_terminal (sum_i w_i + w_u) (t_f - t)/T
# is charged once: the worst return the remaining time could have produced, so ending
# an episode early never pays.

#: An episode is a success when, at its end, ||a|| < this (m) ...
SUCCESS_POS_ERR_M = 0.5
#: ... and ||Theta_tilde|| < this (deg).
SUCCESS_ATT_ERR_DEG = 1.0

#: info keys of the reward terms, in the order they are summed into the reward.
REWARD_TERM_KEYS = ("reward_pos", "reward_att", "reward_vel", "reward_angvel",
                    "reward_effort", "reward_rate", "reward_fuel", "reward_progress",
                    "reward_terminal")

#: Largest reward weight: with T >= 1e-3 s and episodes of <= 1e7 s the return stays
#: finite (a weight of 1e308 made the reward NaN).
MAX_REWARD_WEIGHT = 1e6


@dataclass(frozen=True)
class RewardWeights(Section):
    """Weights and normalisation of the per-step reward (formula above).

    Every field is a finite float; weights are >= 0, scales > 0, each saturation
    value above its scale. A bad value raises ``ConfigError`` (a ``ValueError``)
    naming the field (``reward_weights.<field>``, the env argument).
    """

    _PATH: ClassVar[str] = "reward_weights"

    #: w_a, weight of the position-error cost.
    position: float = 2.0
    #: w_Theta, weight of the attitude-error cost.
    attitude: float = 1.0
    #: w_nu, weight of the velocity-error cost. Kept small: measured on the paper case
    #: with w_a = 1, w_nu = w_omega = 0.5, a policy that stops and holds at 889 m scored
    #: -831 against AVFTC's -818 (the transit's velocity cost almost paid for staying
    #: away); with w_a = 2, w_nu = w_omega = 0.1 it scores -1160 against -957.
    velocity: float = 0.1
    #: w_omega, weight of the angular-velocity-error cost.
    angular_velocity: float = 0.1
    #: w_u, weight of the control-effort cost ||u/limits||^2 / 6.
    effort: float = 0.1
    #: Multiplier of the worst-case remaining return charged once on a physical
    #: termination (0 disables the terminal penalty).
    terminal: float = 1.0
    #: s_a (m): position resolution, 1 cm.
    position_scale_m: float = 1e-2
    #: s_Theta (rad): attitude resolution, 1 mrad.
    attitude_scale_rad: float = 1e-3
    #: s_nu (m/s): velocity resolution, 1 mm/s.
    velocity_scale_mps: float = 1e-3
    #: s_omega (rad/s): angular-velocity resolution.
    angular_velocity_scale_radps: float = 1e-5
    #: E_a (m): position error at which its cost saturates at 1. Beyond the env's
    #: default max_range (5 km), so the cost keeps a slope wherever an episode can go:
    #: with 1 km, a policy drifting out (zero control reaches 3.2 km) saw a flat reward.
    position_saturation_m: float = 1e4
    #: E_Theta (rad): attitude error at which its cost saturates (pi: never before).
    attitude_saturation_rad: float = math.pi
    #: E_nu (m/s): velocity error at which its cost saturates.
    velocity_saturation_mps: float = 100.0
    #: E_omega (rad/s): angular-velocity error at which its cost saturates.
    angular_velocity_saturation_radps: float = 1.0
    #: T (s): time scale; at a control period equal to T each step's reward is in
    #: [-(sum of weights), 0].
    time_scale_s: float = 1.0
    #: w_p, weight of the potential-based progress term (0 disables it).
    progress: float = 0.0
    #: T_p (s): lookahead horizon of the progress potential, sigma = eta + T_p xi.
    progress_horizon_s: float = 50.0
    #: g_p, gain of the translational part of the progress potential. The log cost is
    #: flat far out (at 1 km a full-thrust step moves c_a ~15x less than a full-torque
    #: step moves c_Theta), so position is learnt long after attitude unless g_p > 1.
    progress_translation_gain: float = 1.0
    #: w_r, weight of the action-rate cost min(1, sum_i |f_i - f_prev_i| / 12) on the
    #: policy's filtered action f (an L1 rate penalty: smoothness while training; 0 in
    #: the benchmark reward).
    action_rate: float = 0.0
    #: w_f, weight of the fuel cost min(1, ||phi|| / ||phi_max||) of the applied force
    #: (Δv per second while training; 0 in the benchmark reward).
    fuel: float = 0.0
    #: γ_p in [0, 1], the discount of the progress shaping r_progress = γ_p Φ(s') − Φ(s)
    #: (Ng et al. 1999): set it to the learning algorithm's γ (``prox-env train`` does when
    #: the config leaves it out), so that the shaping leaves the discounted objective's
    #: optimal policy unchanged. 1: the undiscounted form Φ(s') − Φ(s) (the benchmark reward
    #: and every registered id; with γ < 1 it adds (1 − γ)|Φ| per step).
    progress_discount: float = 1.0

    def __post_init__(self) -> None:
        # ranges keep every term and the whole-episode return finite in float64
        for f in dataclasses.fields(self):
            self._norm(f.name, real)
        for name in ("position", "attitude", "velocity", "angular_velocity", "effort", "terminal",
                     "progress", "progress_translation_gain", "action_rate", "fuel"):
            self._norm(name, real, (">=", 0.0), ("<=", MAX_REWARD_WEIGHT))
        for err, unit in (("position", "m"), ("attitude", "rad"), ("velocity", "mps"),
                          ("angular_velocity", "radps")):
            scale = f"{err}_scale_{unit}"
            self._norm(scale, real, (">", 0.0), ("<=", 1e9))
            self._norm(f"{err}_saturation_{unit}", real, (">", getattr(self, scale)), ("<=", 1e12))
        self._norm("time_scale_s", real, (">=", 1e-3), ("<=", 1e6))
        self._norm("progress_horizon_s", real, (">", 0.0), ("<=", 1e6))
        self._norm("progress_discount", real, (">=", 0.0), ("<=", 1.0))

    @property
    def total_weight(self) -> float:
        """sum_i w_i + w_u + w_r + w_f: minus the worst per-step reward at dt = T."""
        return (self.position + self.attitude + self.velocity + self.angular_velocity
                + self.effort + self.action_rate + self.fuel)

    def to_array(self) -> np.ndarray:
        """The flat float64 vector (:data:`RW_LAYOUT`, ``RW_*`` offsets) the compiled
        reward reads."""
        return RW_LAYOUT.pack(**{f.name: getattr(self, f.name) for f in dataclasses.fields(self)})


#: The reward weights as the compiled reward reads them: one entry per field of
#: :class:`RewardWeights`, in its order (a new weight is a new field there).
RW_LAYOUT = Layout("reward weights", "RW_", "RewardWeights.to_array(), read by the compiled "
                   "reward", [(f.name, 1, f"`RewardWeights.{f.name}`")
                              for f in dataclasses.fields(RewardWeights)])
RW_POSITION = RW_LAYOUT.offset("position")
RW_ATTITUDE = RW_LAYOUT.offset("attitude")
RW_VELOCITY = RW_LAYOUT.offset("velocity")
RW_ANGULAR_VELOCITY = RW_LAYOUT.offset("angular_velocity")
RW_EFFORT = RW_LAYOUT.offset("effort")
RW_TERMINAL = RW_LAYOUT.offset("terminal")
RW_POSITION_SCALE_M = RW_LAYOUT.offset("position_scale_m")
RW_ATTITUDE_SCALE_RAD = RW_LAYOUT.offset("attitude_scale_rad")
RW_VELOCITY_SCALE_MPS = RW_LAYOUT.offset("velocity_scale_mps")
RW_ANGULAR_VELOCITY_SCALE_RADPS = RW_LAYOUT.offset("angular_velocity_scale_radps")
RW_POSITION_SATURATION_M = RW_LAYOUT.offset("position_saturation_m")
RW_ATTITUDE_SATURATION_RAD = RW_LAYOUT.offset("attitude_saturation_rad")
RW_VELOCITY_SATURATION_MPS = RW_LAYOUT.offset("velocity_saturation_mps")
RW_ANGULAR_VELOCITY_SATURATION_RADPS = RW_LAYOUT.offset("angular_velocity_saturation_radps")
RW_TIME_SCALE_S = RW_LAYOUT.offset("time_scale_s")
RW_PROGRESS = RW_LAYOUT.offset("progress")
RW_PROGRESS_HORIZON_S = RW_LAYOUT.offset("progress_horizon_s")
RW_PROGRESS_TRANSLATION_GAIN = RW_LAYOUT.offset("progress_translation_gain")
RW_ACTION_RATE = RW_LAYOUT.offset("action_rate")
RW_FUEL = RW_LAYOUT.offset("fuel")
RW_PROGRESS_DISCOUNT = RW_LAYOUT.offset("progress_discount")
RW_SIZE = RW_LAYOUT.close(globals())


def reward_weights_table() -> str:
    """The markdown table of the :class:`RewardWeights` fields (default, meaning),
    generated from the dataclass: the one source of the env manual's table."""
    from ..scenario.validation import field_docs

    docs = field_docs(RewardWeights)
    rows = ["| Field | Default | Meaning |", "|---|---|---|"]
    for f in dataclasses.fields(RewardWeights):
        rows.append(f"| `{f.name}` | {f.default:g} | {docs[f.name]} |")
    return "\n".join(rows)


@njit(cache=True)
def error_cost(e, s, e_sat):
    """c = min(1, log1p(e / s) / log1p(E / s)) in [0, 1]; a non-finite error costs 1."""
    if not math.isfinite(e):
        return 1.0
    return min(1.0, math.log1p(e / s) / math.log1p(e_sat / s))


@njit(cache=True)
def reward_terms(pos_err_m, att_err_rad, vel_err_mps, angvel_err_radps, u_applied, limits,
                 duration, rw):
    """The reward of one control step and its terms (formula above).

    Errors at the end of the step, ``u_applied`` (6,) the wrench held over it (N m, N),
    ``limits`` (6,) the actuator limits, ``duration`` the step length (s), ``rw`` the
    :meth:`RewardWeights.to_array` vector. Returns ``(reward, r_pos, r_att, r_vel,
    r_angvel, r_effort)``, reward = r_pos + r_att + r_vel + r_angvel + r_effort in this
    order (the terminal term, if any, is added after them: :func:`terminal_penalty`).
    """
    k = -duration / rw[RW_TIME_SCALE_S]
    r_pos = k * rw[RW_POSITION] * error_cost(pos_err_m, rw[RW_POSITION_SCALE_M],
                                             rw[RW_POSITION_SATURATION_M])
    r_att = k * rw[RW_ATTITUDE] * error_cost(att_err_rad, rw[RW_ATTITUDE_SCALE_RAD],
                                             rw[RW_ATTITUDE_SATURATION_RAD])
    r_vel = k * rw[RW_VELOCITY] * error_cost(vel_err_mps, rw[RW_VELOCITY_SCALE_MPS],
                                             rw[RW_VELOCITY_SATURATION_MPS])
    r_angvel = k * rw[RW_ANGULAR_VELOCITY] * error_cost(
        angvel_err_radps, rw[RW_ANGULAR_VELOCITY_SCALE_RADPS],
        rw[RW_ANGULAR_VELOCITY_SATURATION_RADPS])
    q = 0.0
    for i in range(6):
        f = u_applied[i] / limits[i]
        q += f * f
    r_effort = k * rw[RW_EFFORT] * min(1.0, q / 6.0)
    return r_pos + r_att + r_vel + r_angvel + r_effort, r_pos, r_att, r_vel, r_angvel, r_effort


@njit(cache=True)
def policy_terms(f, f_prev, u_applied, limits, duration, rw):
    """The training-time terms of one step: (r_rate, r_fuel), the action-rate cost of the
    policy's filtered action ``f`` against ``f_prev`` and the fuel cost of the applied
    force, each in [-w duration / T, 0] (zero with the benchmark's zero weights)."""
    k = -duration / rw[RW_TIME_SCALE_S]
    dsum = 0.0
    fsq = 0.0
    lsq = 0.0
    for i in range(6):
        dsum += abs(f[i] - f_prev[i])
    for i in range(3, 6):
        fsq += u_applied[i] * u_applied[i]
        lsq += limits[i] * limits[i]
    r_rate = k * rw[RW_ACTION_RATE] * min(1.0, dsum / 12.0)
    r_fuel = k * rw[RW_FUEL] * min(1.0, math.sqrt(fsq / lsq))
    return r_rate, r_fuel


@njit(cache=True)
def progress_potential(eta, xi_rel, rw):
    """Phi = -w_p [c_Theta(||Theta + T_p omega||) + g_p c_a(||beta + T_p nu||)] in
    [-w_p (1 + g_p), 0]: the potential of the progress term (formula above); a
    non-finite state has the lowest potential."""
    if rw[RW_PROGRESS] == 0.0:
        return 0.0
    horizon = rw[RW_PROGRESS_HORIZON_S]
    rot = 0.0
    trans = 0.0
    for i in range(3):
        a = eta[i] + horizon * xi_rel[i]
        b = eta[3 + i] + horizon * xi_rel[3 + i]
        rot += a * a
        trans += b * b
    return -rw[RW_PROGRESS] * (
        error_cost(math.sqrt(rot), rw[RW_ATTITUDE_SCALE_RAD], rw[RW_ATTITUDE_SATURATION_RAD])
        + rw[RW_PROGRESS_TRANSLATION_GAIN] * error_cost(
            math.sqrt(trans), rw[RW_POSITION_SCALE_M], rw[RW_POSITION_SATURATION_M]))


@njit(cache=True)
def terminal_penalty(rw, time_remaining):
    """-w_terminal (sum_i w_i + w_u) (t_f - t) / T: charged once on a physical
    termination with ``time_remaining`` = t_f - t (s) left.

    The sum holds the benchmark weights only, not the training-time rate and fuel
    weights: a crashed follower neither moves its action nor burns fuel for the rest of
    the episode, so charging those would only scale the penalty with the training
    shaping (with fuel 10 one collision cost ~-8,000, drowning every other signal)."""
    total = (rw[RW_POSITION] + rw[RW_ATTITUDE] + rw[RW_VELOCITY] + rw[RW_ANGULAR_VELOCITY]
             + rw[RW_EFFORT])
    return -rw[RW_TERMINAL] * total * max(time_remaining, 0.0) / rw[RW_TIME_SCALE_S]


def is_success(pos_err_m, att_err_deg):
    """Final ||a|| < SUCCESS_POS_ERR_M and ||Theta_tilde|| < SUCCESS_ATT_ERR_DEG: a
    ``bool`` for scalars, a bool array element-wise for arrays (NaN is no success)."""
    ok = np.logical_and(np.less(pos_err_m, SUCCESS_POS_ERR_M),
                        np.less(att_err_deg, SUCCESS_ATT_ERR_DEG))
    return bool(ok) if ok.ndim == 0 else ok


def episode_return(eta, xi_rel, u_applied, limits, control_period,
                   weights: RewardWeights | None = None) -> float:
    """The env's return of a recorded run (e.g. :class:`~prox_env.task.sim.Trajectory`
    ``eta``, ``xi_rel``, ``u_applied``, n rows at the control steps, n - 1 applied):
    step k earns the reward of the errors at t_{k+1} and ``u_applied[k]``, plus the
    progress term g_p Phi(s_{k+1}) - Phi(s_k). No terminal term (a recorded run reaches t_f).
    The training-time rate term needs the policy's action, which a recorded run does not
    have: weights with ``action_rate`` > 0 are refused."""
    weights = weights or RewardWeights()
    if weights.action_rate != 0.0:
        raise ValueError("episode_return: reward_weights.action_rate needs the policy's "
                         "actions, which a recorded run does not hold; use 0")
    rw = weights.to_array()
    limits = np.asarray(limits, dtype=float)
    eta, xi_rel, u_applied = (np.asarray(a, dtype=float) for a in (eta, xi_rel, u_applied))
    total = 0.0
    for k in range(len(u_applied) - 1):
        att_deg, pos, vel, rate = tracking_errors(eta[k + 1], xi_rel[k + 1])
        total += reward_terms(pos, math.radians(att_deg), vel, rate, u_applied[k], limits,
                              float(control_period), rw)[0]
        total += policy_terms(np.zeros(6), np.zeros(6), u_applied[k], limits,
                              float(control_period), rw)[1]
        total += rw[RW_PROGRESS_DISCOUNT] * progress_potential(
            eta[k + 1], xi_rel[k + 1], rw) - progress_potential(eta[k], xi_rel[k], rw)
    return total


# ======================================================================================
# Smoothness and safety of a policy's applied wrench (scored, not rewarded)
# ======================================================================================

#: A channel's sign change counts as a flip only while both values are above this
#: fraction of its limit (0.1 %): a wrench fading to zero through noise does not flip.
SIGN_FLIP_DEADBAND = 1e-3
#: The window (s) at the end of an episode over which the sign-flip rate is measured:
#: the hold phase, where a smooth controller's command fades and a chattering one keeps
#: switching.
SIGN_FLIP_WINDOW_S = 100.0
#: The per-episode smoothness / safety indices, beside METRIC_KEYS.
SMOOTHNESS_KEYS = ("sign_flip_rate", "mean_abs_delta_u", "min_separation_m")


class SmoothnessTracker:
    """Streaming smoothness indices of the applied wrench of ``n`` episodes at once
    (one row each), fed one control step at a time:

    * ``sign_flip_rate``: the fraction of the control steps of the last
      :data:`SIGN_FLIP_WINDOW_S` seconds at which any channel of the applied wrench
      changes sign while above :data:`SIGN_FLIP_DEADBAND` of its limit (before and after);
    * ``mean_abs_delta_u``: the mean of |u_k − u_{k−1}| / limit over the episode's steps
      and the six channels.

    The window is the steps whose start time is within ``window_s`` of t_f; an episode
    that ends earlier (a collision) is measured over its own last ``window_s``.
    """

    def __init__(self, n: int, limits, control_period: float, tf: float, *,
                 deadband: float = SIGN_FLIP_DEADBAND, window_s: float = SIGN_FLIP_WINDOW_S):
        self.limits = np.asarray(limits, dtype=float)
        self.deadband = float(deadband)
        self.window = max(1, int(round(window_s / float(control_period))))
        self.n = n
        self.reset(np.ones(n, dtype=bool))

    def reset(self, rows: np.ndarray) -> None:
        """Start new episodes on ``rows`` (bool mask or indices)."""
        if not hasattr(self, "_prev"):
            self._prev = np.zeros((self.n, 6))
            self._steps = np.zeros(self.n, dtype=np.int64)
            self._abs_sum = np.zeros(self.n)
            self._flips = np.zeros((self.n, self.window), dtype=bool)  # a ring per row
        idx = np.flatnonzero(rows) if np.asarray(rows).dtype == bool else np.asarray(rows)
        self._prev[idx] = 0.0
        self._steps[idx] = 0
        self._abs_sum[idx] = 0.0
        self._flips[idx] = False

    def update(self, u_applied: np.ndarray, rows: np.ndarray | None = None) -> None:
        """Add one control step's applied wrench (n, 6) for ``rows`` (default: all)."""
        u = np.asarray(u_applied, dtype=float).reshape(-1, 6)
        idx = np.arange(self.n) if rows is None else (
            np.flatnonzero(rows) if np.asarray(rows).dtype == bool else np.asarray(rows))
        frac, prev = u[idx] / self.limits, self._prev[idx] / self.limits
        steps = self._steps[idx]
        started = steps > 0
        big = (np.abs(frac) > self.deadband) & (np.abs(prev) > self.deadband)
        flip = np.any(big & (np.sign(frac) != np.sign(prev)), axis=1) & started
        self._abs_sum[idx] += np.where(started, np.abs(frac - prev).sum(axis=1), 0.0)
        self._flips[idx, steps % self.window] = flip
        self._prev[idx] = u[idx]
        self._steps[idx] += 1

    def result(self, i: int) -> dict:
        """The indices of row i's episode so far."""
        steps = int(self._steps[i])
        filled = min(steps, self.window)  # the last `window` steps (fewer if shorter)
        return {"sign_flip_rate": float(self._flips[i].sum() / filled) if filled else 0.0,
                "mean_abs_delta_u": float(self._abs_sum[i] / (6 * (steps - 1))) if steps > 1
                else 0.0}
