"""``prox_env/ProxOps-v0`` and ``prox_env/ProxOpsPaper-v0``: the Gymnasium environment.

The env orchestrates compiled kernels; it holds no physics of its own. One control
step is ONE compiled call, :func:`transition`, that does what
:func:`prox_env.sim.simulate` does between two snapshots (saturate, RK4 with the
wrench held) and then the relative state, the tracking errors, the effort, the
reward terms and the observation, writing a small flat float64 record (``O_*``
offsets) that the Python side unpacks into ``info``. The vector env
(:mod:`prox_env.vector_env`) calls the very same :func:`transition` on every row.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces, utils
from numba import njit

from .actuators import saturate, wrench_limits
from .config import ConfigError, Scenario, apply_overrides, load_scenario
from .dynamics import WORK_ROWS, rk4_step
from .episode import (EpisodeConditions, RandomizationRanges, episode_arrays,
                      sample_episode)
from .layout import FOLLOWER, LEADER, P_FOLLOWER_M, S_B, STATE_SIZE
from .observation import OBS_SIZE, encode_into, observation_bounds
from .relative import control_snapshot, relative_pose, relative_state
from .scoring import (METRIC_KEYS, REWARD_TERM_KEYS, RW_SIZE, RewardWeights, effort_increment,
                      is_success, progress_potential, reward_terms, terminal_penalty,
                      tracking_errors)

# --- episode status --------------------------------------------------------------
STATUS_RUNNING = 0
STATUS_TIME_LIMIT = 1  # truncated: t reached t_f
STATUS_COLLISION = 2  # terminated: follower inside the keep-out sphere
STATUS_OUT_OF_RANGE = 3  # terminated: follower beyond max_range
STATUS_NON_FINITE = 4  # terminated: the state is no longer finite
BAD_ACTION = -1  # transition refused a non-finite action (nothing changed)
#: ``info["status"]`` strings, indexed by status code.
STATUS_NAMES = ("running", "time_limit", "collision", "out_of_range", "non_finite")

# --- kernel configuration vector (one per env; shared by all rows of a vector env) -----
C_DT = 0  # RK4 step h (s)
C_N_SUB = 1  # RK4 steps per control period
C_PERIOD = 2  # control period (s)
C_TF = 3  # t_f (s)
C_N_CTRL = 4  # control steps per episode
C_KEEP_OUT = 5  # keep-out radius (m)
C_MAX_RANGE = 6  # maximum range (m)
C_LIMITS = 7  # 6 actuator limits [tau_max x3; phi_max x3]
C_P_F = 13  # 3, desired relative position p_f (m, leader axes)
C_RW = 16  # RewardWeights.to_array()
CFG_SIZE = C_RW + RW_SIZE

# --- transition record (float64) -----------------------------------------------------
O_U_CMD = 0  # 6, commanded wrench action * limits (N m, N)
O_U_APPLIED = 6  # 6, saturated wrench actually applied (Eq. 44)
O_ATT_ERR = 12  # ||Theta_tilde|| (deg)    -- the tracking_errors order
O_POS_ERR = 13  # ||a|| (m)
O_VEL_ERR = 14  # ||nu_tilde|| (m/s)
O_ANGVEL_ERR = 15  # ||omega_tilde|| (rad/s)
O_REWARD = 16  # the reward: sum of the six terms below, in order
O_TERMS = 17  # 7, REWARD_TERM_KEYS order
O_T = 24  # time at the end of the step (s)
O_DELTA_V = 25  # running delta-v (m/s)
O_TORQUE_IMPULSE = 26  # running torque impulse (N m s)
OUT_SIZE = 27

# --- per-episode accumulator (float64) ---------------------------------------------
A_DELTA_V = 0  # running delta-v (m/s)
A_TORQUE_IMPULSE = 1  # running torque impulse (N m s)
A_POTENTIAL = 2  # progress potential Phi of the current state (scoring.progress_potential)
ACC_SIZE = 3

#: (info key, record column) of what every step and reset info holds, besides "status".
INFO_COLUMNS = (("t", O_T), ("pos_err_m", O_POS_ERR), ("att_err_deg", O_ATT_ERR),
                ("vel_err_mps", O_VEL_ERR), ("angvel_err_radps", O_ANGVEL_ERR),
                ("delta_v_mps", O_DELTA_V), ("torque_impulse_Nms", O_TORQUE_IMPULSE))
#: (info key, record column) of the reward terms, in summation order.
REWARD_COLUMNS = tuple(zip(REWARD_TERM_KEYS, range(O_TERMS, O_TERMS + len(REWARD_TERM_KEYS))))
#: (Table 3 key, record column) of info["metrics"], in METRIC_KEYS order.
METRIC_COLUMNS = tuple(zip(METRIC_KEYS, (O_ATT_ERR, O_POS_ERR, O_VEL_ERR, O_ANGVEL_ERR,
                                         O_DELTA_V, O_TORQUE_IMPULSE)))


@njit(cache=True)
def _separation_sq(x):
    """||b - b0||^2 = ||X||^2 (m^2): the follower's squared distance from the leader."""
    s = 0.0
    for i in range(3):
        d = x[FOLLOWER + S_B + i] - x[LEADER + S_B + i]
        s += d * d
    return s


@njit(cache=True)
def _all_finite(x):
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@njit(cache=True)
def _write_errors(eta, xi_rel, out):
    att, pos, vel, rate = tracking_errors(eta, xi_rel)
    out[O_ATT_ERR] = att
    out[O_POS_ERR] = pos
    out[O_VEL_ERR] = vel
    out[O_ANGVEL_ERR] = rate


@njit(cache=True)
def observe(x, t, cfg, obs, out):
    """Observation and tracking errors of state ``x`` at time t (reset): writes ``obs``
    (13,) and ``out[O_ATT_ERR:O_ANGVEL_ERR + 1]``; returns the progress potential."""
    eta, xi_rel = relative_state(x, cfg[C_P_F:C_P_F + 3])
    _write_errors(eta, xi_rel, out)
    tf = cfg[C_TF]
    encode_into(eta, xi_rel, (tf - t) / tf, obs)
    return progress_potential(eta, xi_rel, cfg[C_RW:C_RW + RW_SIZE])


@njit(cache=True)
def transition(x, k, action, p, cfg, acc, obs, out):
    """Advance the episode by control step k -> k + 1 under ``action`` (6,), in place.

    The arithmetic of :func:`prox_env.sim.simulate`: u_cmd = action * limits,
    u = sat(u_cmd) (Eq. 44), then RK4 steps of h from t_k = k * period with u held,
    step j starting at t_k + j h (as :func:`prox_env.dynamics.propagate`). After every
    RK4 step the separation ||X|| is checked: inside ``keep_out`` (collision), beyond
    ``max_range``, or NaN ends the episode there (the step is cut short). Then the
    relative state (Eq. 22, 24), the tracking errors, the effort increments (added
    to ``acc`` (``A_*`` offsets)), the reward terms and the observation
    (into ``obs``; left untouched if the state is not finite).

    Returns the status code (``STATUS_*``), or ``BAD_ACTION`` without touching
    anything if an action entry is not finite.
    """
    for i in range(6):
        if not math.isfinite(action[i]):
            return BAD_ACTION
    limits = cfg[C_LIMITS:C_LIMITS + 6]
    u_cmd = np.empty(6)
    for i in range(6):
        u_cmd[i] = action[i] * limits[i]
    u = saturate(u_cmd, limits)
    h = cfg[C_DT]
    n_sub = int(cfg[C_N_SUB])
    period = cfg[C_PERIOD]
    tf = cfg[C_TF]
    keep_out_sq = cfg[C_KEEP_OUT] * cfg[C_KEEP_OUT]
    max_range_sq = cfg[C_MAX_RANGE] * cfg[C_MAX_RANGE]
    t0 = k * period
    status = STATUS_RUNNING
    n_done = n_sub
    work = np.empty((WORK_ROWS, STATE_SIZE))
    for j in range(n_sub):
        rk4_step(x, t0 + j * h, h, u, p, work)
        d2 = _separation_sq(x)
        if not d2 >= keep_out_sq:  # also NaN
            status = STATUS_NON_FINITE if d2 != d2 else STATUS_COLLISION
            n_done = j + 1
            break
        if d2 > max_range_sq:
            status = STATUS_OUT_OF_RANGE
            n_done = j + 1
            break
    if n_done == n_sub:  # the full period: on the control grid, as simulate's times[k + 1]
        t1 = (k + 1) * period
        duration = period
    else:
        t1 = t0 + n_done * h
        duration = n_done * h
    if status == STATUS_RUNNING and not _all_finite(x):
        status = STATUS_NON_FINITE
    rw = cfg[C_RW:C_RW + RW_SIZE]
    if status == STATUS_NON_FINITE:
        for i in range(4):
            out[O_ATT_ERR + i] = np.nan
        potential = progress_potential(np.full(6, np.inf), np.zeros(6), rw)
    else:
        eta, xi_rel = relative_state(x, cfg[C_P_F:C_P_F + 3])
        _write_errors(eta, xi_rel, out)
        encode_into(eta, xi_rel, max(tf - t1, 0.0) / tf, obs)
        potential = progress_potential(eta, xi_rel, rw)
    r_progress = potential - acc[A_POTENTIAL]  # potential-based shaping, telescopes
    acc[A_POTENTIAL] = potential
    d_dv, d_imp = effort_increment(u, p[P_FOLLOWER_M], duration)
    acc[A_DELTA_V] += d_dv
    acc[A_TORQUE_IMPULSE] += d_imp
    reward, r_pos, r_att, r_vel, r_angvel, r_effort = reward_terms(
        out[O_POS_ERR], math.radians(out[O_ATT_ERR]), out[O_VEL_ERR], out[O_ANGVEL_ERR],
        u, limits, duration, rw)
    if status == STATUS_RUNNING and k + 1 >= int(cfg[C_N_CTRL]):
        status = STATUS_TIME_LIMIT
    r_term = terminal_penalty(rw, tf - t1) if status >= STATUS_COLLISION else 0.0
    for i in range(6):
        out[O_U_CMD + i] = u_cmd[i]
        out[O_U_APPLIED + i] = u[i]
    out[O_REWARD] = reward + r_progress + r_term
    out[O_TERMS] = r_pos
    out[O_TERMS + 1] = r_att
    out[O_TERMS + 2] = r_vel
    out[O_TERMS + 3] = r_angvel
    out[O_TERMS + 4] = r_effort
    out[O_TERMS + 5] = r_progress
    out[O_TERMS + 6] = r_term
    out[O_T] = t1
    out[O_DELTA_V] = acc[A_DELTA_V]
    out[O_TORQUE_IMPULSE] = acc[A_TORQUE_IMPULSE]
    return status


# --------------------------------------------------------------------------------------
# Constructor arguments -> validated setup (shared with the vector env)
# --------------------------------------------------------------------------------------


def _real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class EnvSetup:
    """The validated constructor arguments of an env, and the kernel vector they give."""

    scenario: Scenario  # with integration.{dt, control_period, tf} as the env runs them
    randomization: RandomizationRanges | None
    reward_weights: RewardWeights
    keep_out_radius: float
    max_range: float
    limits: np.ndarray  # (6,) [tau_max x3; phi_max x3]
    p_f: np.ndarray  # (3,)
    cfg: np.ndarray  # (CFG_SIZE,) the kernel configuration vector

    @property
    def n_control_steps(self) -> int:
        return self.scenario.integration.n_control_steps


def make_setup(*, scenario, scenario_overrides=None, control_period=1.0, tf=None, dt=None,
               reward_weights=None, randomization=None, keep_out_radius=1.0,
               max_range=5000.0) -> EnvSetup:
    """Validate the env's constructor arguments (see :class:`ProxOpsEnv`); every bad
    value raises ``ValueError`` naming the argument."""
    if isinstance(scenario, Scenario):
        base = apply_overrides(scenario, scenario_overrides) if scenario_overrides else scenario
    elif isinstance(scenario, (str, os.PathLike)):
        base = load_scenario(scenario, scenario_overrides)
    else:
        raise ValueError(f"scenario must be a Scenario, a scenario name or a YAML path, "
                         f"got {type(scenario).__name__}")
    integ = {"integration.control_period": _real("control_period", control_period)}
    if tf is not None:
        integ["integration.tf"] = _real("tf", tf)
    if dt is not None:
        integ["integration.dt"] = _real("dt", dt)
    try:
        scen = apply_overrides(base, integ)
    except ConfigError as exc:
        raise ValueError(f"control_period={control_period!r}, tf={tf!r}, dt={dt!r}: {exc}") from None

    if reward_weights is None:
        reward_weights = RewardWeights()
    elif isinstance(reward_weights, Mapping):
        reward_weights = RewardWeights(**reward_weights)
    elif not isinstance(reward_weights, RewardWeights):
        raise ValueError(f"reward_weights must be a RewardWeights or a dict, "
                         f"got {type(reward_weights).__name__}")
    if isinstance(randomization, Mapping):
        randomization = RandomizationRanges(**randomization)
    elif randomization is not None and not isinstance(randomization, RandomizationRanges):
        raise ValueError(f"randomization must be a RandomizationRanges, a dict or None, "
                         f"got {type(randomization).__name__}")

    keep_out = _real("keep_out_radius", keep_out_radius)
    if keep_out < 0.0:
        raise ValueError(f"keep_out_radius must be >= 0 (m), got {keep_out!r}")
    rmax = _real("max_range", max_range)
    if rmax <= keep_out:
        raise ValueError(f"max_range must be > keep_out_radius = {keep_out:g} m, got {rmax!r}")
    p_f = np.asarray(scen.target.position, dtype=float)
    if np.linalg.norm(p_f) <= keep_out:
        raise ValueError(f"keep_out_radius = {keep_out:g} m must be smaller than the distance "
                         f"of the target point p_f = {p_f.tolist()} from the leader")
    # Every episode must start strictly between the keep-out sphere and max_range.
    if randomization is None:
        lo = hi = np.asarray(scen.initial_relative.position, dtype=float)
    else:
        lo, hi = randomization.position_box(scen)
    nearest = np.linalg.norm(np.clip(0.0, lo, hi))
    farthest = np.linalg.norm(np.maximum(np.abs(lo), np.abs(hi)))
    if nearest <= keep_out:
        raise ValueError(f"keep_out_radius = {keep_out:g} m: initial positions can start inside "
                         f"it (nearest possible X(0) at {nearest:g} m)")
    if farthest >= rmax:
        raise ValueError(f"max_range = {rmax:g} m: initial positions can start beyond it "
                         f"(farthest possible X(0) at {farthest:g} m)")

    integ_s = scen.integration
    limits = wrench_limits(scen.actuators.torque_max, scen.actuators.force_max)
    cfg = np.empty(CFG_SIZE)
    cfg[C_DT] = integ_s.dt
    cfg[C_N_SUB] = integ_s.steps_per_control
    cfg[C_PERIOD] = integ_s.control_period
    cfg[C_TF] = integ_s.tf
    cfg[C_N_CTRL] = integ_s.n_control_steps
    cfg[C_KEEP_OUT] = keep_out
    cfg[C_MAX_RANGE] = rmax
    cfg[C_LIMITS:C_LIMITS + 6] = limits
    cfg[C_P_F:C_P_F + 3] = p_f
    cfg[C_RW:C_RW + RW_SIZE] = reward_weights.to_array()
    cfg.setflags(write=False)
    return EnvSetup(scenario=scen, randomization=randomization, reward_weights=reward_weights,
                    keep_out_radius=keep_out, max_range=rmax, limits=limits, p_f=p_f, cfg=cfg)


def check_reset_position(setup: EnvSetup, conditions: EpisodeConditions) -> None:
    """A pinned X(0) must start strictly between the keep-out sphere and max_range."""
    d = float(np.linalg.norm(conditions.position))
    if not setup.keep_out_radius < d < setup.max_range:
        raise ValueError(f"options['position'] = {list(conditions.position)} is {d:g} m from the "
                         f"leader: must be in ({setup.keep_out_radius:g}, {setup.max_range:g}) m")


_ACTION_DTYPES = frozenset({np.dtype(np.float32), np.dtype(np.float64)})


def as_action(action, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as a C-contiguous float32/float64 array of ``shape`` (float64 kept as
    is, never cast to float32), or a ValueError naming the problem."""
    if type(action) is not np.ndarray or action.dtype not in _ACTION_DTYPES \
            or not action.flags.c_contiguous:
        try:
            arr = np.asarray(action)
            if arr.dtype not in _ACTION_DTYPES:
                arr = arr.astype(np.float64)
            action = np.ascontiguousarray(arr)
        except (TypeError, ValueError):
            raise ValueError(f"action must be a numeric array of shape {shape}, "
                             f"got {action!r}") from None
    if action.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {action.shape}")
    return action


def step_info(o: list, status: int) -> dict:
    """The ``info`` of a step from the transition record ``o`` (as a list)."""
    info = {"status": STATUS_NAMES[status]}
    for key, col in INFO_COLUMNS:
        info[key] = o[col]
    for key, col in REWARD_COLUMNS:
        info[key] = o[col]
    info["u_cmd"] = np.array(o[O_U_CMD:O_U_CMD + 6])
    info["u_applied"] = np.array(o[O_U_APPLIED:O_U_APPLIED + 6])
    if status != STATUS_RUNNING:
        info["metrics"] = {key: o[col] for key, col in METRIC_COLUMNS}
        info["is_success"] = is_success(o[O_POS_ERR], o[O_ATT_ERR])
    return info


def reset_info(out: np.ndarray) -> dict:
    """The ``info`` of a reset from the record ``out`` that :func:`start_record` wrote."""
    info = {"status": STATUS_NAMES[STATUS_RUNNING]}
    for key, col in INFO_COLUMNS:
        info[key] = float(out[col])
    return info


def start_record(x, cfg, obs, out, acc) -> None:
    """Observation, record and accumulator of an episode's initial state (t = 0, no
    effort yet, the progress potential of the initial state)."""
    acc[:] = 0.0
    acc[A_POTENTIAL] = observe(x, 0.0, cfg, obs, out)
    out[O_T] = out[O_DELTA_V] = out[O_TORQUE_IMPULSE] = 0.0


def make_spaces() -> tuple[spaces.Box, spaces.Box]:
    """(observation_space, action_space) of one env."""
    low, high = observation_bounds()
    obs_space = spaces.Box(low=low, high=high, dtype=np.float32)
    act_space = spaces.Box(low=-1.0, high=1.0, shape=(6,), dtype=np.float32)
    return obs_space, act_space


class ProxOpsEnv(gym.Env, utils.EzPickle):
    r"""
    ## Description
    Spacecraft proximity operations on SE(3), after D. Lee, G. Vukovich, H. Gui,
    *Adaptive variable-structure finite-time mode control for spacecraft proximity
    operations with actuator saturation*, Adv. Space Res. 2017. A follower spacecraft
    must reach the point p_f = [0, 5, 0] m in the body frame of a tumbling leader on a
    Molniya orbit, with its attitude synchronised to the leader's and zero relative
    velocity, by t_f, under saturated actuators, a periodic disturbance (Eq. 68-69)
    and an uncertain inertia and mass. The truth model integrates both bodies in
    ECI with two-body gravity, J2 and the gravity-gradient wrench (SPEC §3), by RK4.
    Sliding-mode controllers (TSMC, AVFTC) fly the same physics through
    :class:`prox_env.policy_adapter.ControllerPolicy`.

    Two registered ids share this class:

    * `prox_env/ProxOps-v0`: each reset draws the initial state, the inertia and mass
      uncertainty and the disturbance phase from the ranges of `randomization`.
    * `prox_env/ProxOpsPaper-v0`: the paper's fixed case (`randomization=None`):
      `load_scenario("paper_tf600")`, SPEC §6 initial state and parameters.

    ## Action Space
    `Box(-1, 1, (6,), float32)`: the commanded wrench u_cmd = action * [τ_max; φ_max]
    as a fraction of the scenario's per-axis limits, torque first (SPEC §1). The
    actuator saturation sat(u_cmd) (Eq. 44) is the only clip, so |action| > 1 is
    accepted and saturates. float64 actions are used as given (never rounded to
    float32). A non-finite action or a wrong shape raises `ValueError`.

    | Num | Action                              | Min | Max | Type (Unit)        |
    |-----|-------------------------------------|-----|-----|--------------------|
    | 0-2 | torque τ_c / τ_max, follower axes   | -1  | 1   | torque (N·m)       |
    | 3-5 | force φ_c / φ_max, follower axes    | -1  | 1   | force (N)          |

    With the paper scenario τ_max = 0.01 N·m and φ_max = 5.67 N [D9].

    ## Observation Space
    `Box(float32, (13,))`: what a model-free controller may know, the tracking error
    η̃ (Eq. 22), the relative twist ξ̃ (Eq. 24) and the time left. Each physical
    component x is compressed as y = sign(x)·log1p(min(|x|, c)/s) (see
    :mod:`prox_env.observation`, whose `decode` inverts it), so the 500 m start and a
    centimetre-level final error are both resolved.

    | Num  | Observation                                   | Scale s | Clip c | Type (Unit)             |
    |------|-----------------------------------------------|---------|--------|-------------------------|
    | 0-2  | Θ̃, rotation of h_f⁻¹h (exp. coordinates)      | 1e-3    | π      | angle (rad)             |
    | 3-5  | β̃, translation part of η̃                      | 1e-2    | 1e5    | position (m)            |
    | 6-8  | ω̃, relative angular velocity, follower axes   | 1e-5    | 10     | angular velocity (rad/s)|
    | 9-11 | ν̃, relative velocity, follower axes           | 1e-3    | 1e3    | velocity (m/s)          |
    | 12   | time left (t_f − t)/t_f, in [0, 1]            | -       | -      | dimensionless           |

    ## Rewards
    Per control step of duration Δt (:mod:`prox_env.scoring`, the one reward):

    r = −(Δt/T)·[w_a c(‖a‖) + w_Θ c(‖Θ̃‖) + w_ν c(‖ν̃‖) + w_ω c(‖ω̃‖) + w_u ‖u/limits‖²/6]
        + [Φ(s_{k+1}) − Φ(s_k)] + r_terminal,

    c(e) = min(1, log1p(e/s)/log1p(E/s)), with the errors at the end of the step,
    resolution scales s = 1 cm, 1 mrad, 1 mm/s, 1e-5 rad/s, saturations
    E = 10 km, π rad, 100 m/s, 1 rad/s, weights w = 2, 1, 0.1, 0.1 and w_u = 0.1,
    T = 1 s (all fields of `RewardWeights`). Every term lies in [−wΔt/T, 0]: dense,
    bounded, and the return does not depend on the control period. The optional
    progress term (off by default, `RewardWeights.progress` = w_p) is potential-based
    shaping with Φ = −w_p[c_Θ(‖Θ̃ + T_p ω̃‖) + g_p c_a(‖β̃ + T_p ν̃‖)], T_p = 50 s:
    it telescopes to Φ(s_end) − Φ(s_0) over an episode; the shipped agents train with
    w_p = 100, g_p = 10. On a physical termination
    r_terminal = −w_terminal·(Σw + w_u)·(t_f − t)/T (the worst return the remaining
    time could give; w_terminal = 1) is charged once, so crashing never pays. `info` carries each term (`reward_pos`, `reward_att`,
    `reward_vel`, `reward_angvel`, `reward_effort`, `reward_progress`,
    `reward_terminal`); they sum, in this order, exactly to the reward.

    ## Starting State
    `ProxOpsPaper-v0`: Table 2, X(0) = [500, 500, 300] m, Ẋ(0) = [3.17, 1.39, 1.89] m/s,
    Q(0) a 120° rotation about [1, 1, 1]/√3, Qω̃(0) = [3.105, 1.397, 1.891]e-3 rad/s,
    J_true = 1.3 J_nom, m_true = 1.1 m_nom, disturbance phase 0 [D3, D10].
    `ProxOps-v0` draws from `RandomizationRanges` with `self.np_random` (defaults):
    X(0) + U[−200, 200] m per axis, Ẋ(0) + U[−1, 1] m/s per axis, principal angle
    U[60°, 150°] about a uniformly random axis, Qω̃(0) + U[−2e-3, 2e-3] rad/s per axis,
    principal moments of J_nom × U[0.7, 1.3] each (rejection keeps the triangle
    inequality), m_nom × U[0.9, 1.1], disturbance phase U[0, 2000) s
    (:mod:`prox_env.episode`). `reset(options=...)` pins any of `position`,
    `velocity`, `attitude_angle_deg`, `attitude_axis`, `angular_velocity`,
    `inertia_factor`, `mass_factor`, `disturbance_phase`; an unknown key raises.

    ## Episode End
    ### Termination
    Physical events only, checked after every RK4 step (the control step is cut
    short there): `info["status"]` is `"collision"` (‖X‖ < `keep_out_radius`),
    `"out_of_range"` (‖X‖ > `max_range`) or `"non_finite"` (a state entry is not
    finite; the observation then repeats the last finite one).
    ### Truncation
    At t = t_f (`info["status"] == "time_limit"`): t_f / control_period steps, 600 by
    default. While running, `info["status"] == "running"`. At the end of an episode
    (either way) `info["metrics"]` holds the Table 3 indices (`METRIC_KEYS`) and
    `info["is_success"]` is final ‖a‖ < 0.5 m and ‖Θ̃‖ < 1°
    (`scoring.SUCCESS_POS_ERR_M`, `SUCCESS_ATT_ERR_DEG`). Stepping an ended episode
    raises `RuntimeError`.

    ## Info
    Every step: `t` (s, end of the step), `status`, the physical errors `pos_err_m`,
    `att_err_deg`, `vel_err_mps`, `angvel_err_radps` (`scoring.tracking_errors`), the
    reward terms, `u_cmd` and `u_applied` (N·m, N), the running `delta_v_mps` and
    `torque_impulse_Nms` (`scoring.effort_increment`). `reset` returns `t`, `status`,
    the errors and the (zero) effort totals.

    ## Arguments
    | Parameter            | Type                            | Default                 | Description |
    |----------------------|---------------------------------|-------------------------|-------------|
    | `scenario`           | **str, PathLike or Scenario**   | `"paper_tf600"`         | Packaged scenario name, YAML path, or a `Scenario` |
    | `scenario_overrides` | **dict or list[str]**           | `None`                  | Dotted-path overrides of the scenario (`config.apply_overrides`) |
    | `control_period`     | **float**                       | `1.0`                   | Zero-order-hold period of the action (s); a whole multiple of `dt` (0.1 s is the paper's) |
    | `tf`                 | **float or None**               | `None`                  | Final time t_f (s), a whole multiple of `control_period`; None: the scenario's (600 s) |
    | `dt`                 | **float or None**               | `None`                  | RK4 step (s); None: the scenario's (0.1 s) |
    | `reward_weights`     | **RewardWeights or dict**       | `RewardWeights()`       | Reward weights and normalisation (see Rewards) |
    | `randomization`      | **RandomizationRanges, dict or None** | `RandomizationRanges()` | Episode ranges; None: the scenario's fixed case |
    | `keep_out_radius`    | **float**                       | `1.0`                   | Radius (m) of the keep-out sphere around the leader (collision); >= 0 |
    | `max_range`          | **float**                       | `5000.0`                | Separation (m) beyond which the episode terminates |
    | `render_mode`        | **str or None**                 | `None`                  | `"rgb_array"`: an (H, W, 3) uint8 image of the relative pose |

    A bad value raises `ValueError` naming the argument; an unknown one `TypeError`.

    ## Version History
    * v0: Initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        *,
        scenario: str | os.PathLike | Scenario = "paper_tf600",
        scenario_overrides: Mapping[str, Any] | Sequence[str] | None = None,
        control_period: float = 1.0,
        tf: float | None = None,
        dt: float | None = None,
        reward_weights: RewardWeights | Mapping[str, float] | None = None,
        randomization: RandomizationRanges | Mapping[str, Any] | None = RandomizationRanges(),
        keep_out_radius: float = 1.0,
        max_range: float = 5000.0,
        render_mode: str | None = None,
    ):
        utils.EzPickle.__init__(
            self, scenario=scenario, scenario_overrides=scenario_overrides,
            control_period=control_period, tf=tf, dt=dt, reward_weights=reward_weights,
            randomization=randomization, keep_out_radius=keep_out_radius,
            max_range=max_range, render_mode=render_mode)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        self.setup = make_setup(
            scenario=scenario, scenario_overrides=scenario_overrides,
            control_period=control_period, tf=tf, dt=dt, reward_weights=reward_weights,
            randomization=randomization, keep_out_radius=keep_out_radius, max_range=max_range)
        self.render_mode = render_mode
        self.observation_space, self.action_space = make_spaces()
        self._cfg = self.setup.cfg
        self._n_ctrl = self.setup.n_control_steps
        self._x = np.zeros(STATE_SIZE)
        self._p = np.zeros(0)
        self._acc = np.zeros(ACC_SIZE)
        self._obs = np.zeros(OBS_SIZE, dtype=np.float32)
        self._out = np.zeros(OUT_SIZE)
        self._k = 0
        self._t = 0.0
        self._status = None  # None until the first reset
        self.conditions: EpisodeConditions | None = None
        self._trail: list[np.ndarray] = []
        self._renderer = None

    # ---------------------------------------------------------------- properties
    @property
    def scenario(self) -> Scenario:
        """The scenario as this env runs it (integration set to dt / control_period / t_f)."""
        return self.setup.scenario

    @property
    def control_period(self) -> float:
        return self.setup.scenario.integration.control_period

    @property
    def limits(self) -> np.ndarray:
        """Per-axis actuator limits [τ_max ×3; φ_max ×3] (N·m, N): action = u / limits."""
        return self.setup.limits.copy()

    @property
    def control_step(self) -> int:
        """Index k of the current control step (t = k * control_period), 0 after reset."""
        return self._k

    @property
    def t(self) -> float:
        """Current time (s)."""
        return self._t

    @property
    def status(self) -> str | None:
        """The episode status string, None before the first reset."""
        return None if self._status is None else STATUS_NAMES[self._status]

    def control_snapshot(self):
        """The :class:`~prox_env.relative.ControlSnapshot` of the current state: the
        privileged state a controller (TSMC, AVFTC) reads, from the env's own state."""
        if self._status is None:
            raise RuntimeError("control_snapshot() before reset()")
        return control_snapshot(self._x, self._t, self._p, self.setup.p_f)

    # ---------------------------------------------------------------- Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        cond = sample_episode(self.np_random, self.setup.scenario, self.setup.randomization,
                              options)
        if options and "position" in options:
            check_reset_position(self.setup, cond)
        self._x, self._p = episode_arrays(self.setup.scenario, cond)
        self.conditions = cond
        self._k = 0
        self._t = 0.0
        self._status = STATUS_RUNNING
        start_record(self._x, self._cfg, self._obs, self._out, self._acc)
        if self.render_mode is not None:
            self._trail = [relative_pose(self._x)[1]]
        return self._obs.copy(), reset_info(self._out)

    def step(self, action):
        action = as_action(action, (6,))
        if self._status != STATUS_RUNNING:
            raise RuntimeError(
                "step() before reset()" if self._status is None else
                f"step() after the episode ended (status {STATUS_NAMES[self._status]!r}); "
                "call reset()")
        status = transition(self._x, self._k, action, self._p, self._cfg, self._acc,
                            self._obs, self._out)
        if status < 0:
            raise ValueError(f"action must be finite, got {action.tolist()}")
        o = self._out.tolist()
        self._k += 1
        self._t = o[O_T]
        self._status = status
        if self.render_mode is not None:
            self._trail.append(relative_pose(self._x)[1])
        return (self._obs.copy(), o[O_REWARD], status >= STATUS_COLLISION,
                status == STATUS_TIME_LIMIT, step_info(o, status))

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self._status is None:
            raise RuntimeError("render() before reset()")
        if self._renderer is None:
            from .render import PoseRenderer
            self._renderer = PoseRenderer()
        Q, X = relative_pose(self._x)
        return self._renderer.render(np.array(self._trail), Q, self.setup.p_f, t=self._t,
                                     pos_err_m=float(self._out[O_POS_ERR]),
                                     att_err_deg=float(self._out[O_ATT_ERR]))

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
