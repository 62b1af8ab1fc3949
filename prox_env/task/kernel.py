"""The compiled transition of one control step, its record layouts and status codes.

One control step is ONE compiled call, :func:`transition`, that does what
:func:`prox_env.task.sim.simulate` does between two snapshots (saturate, RK4 with the
wrench held) and then the relative state, the tracking errors, the effort, the reward
terms and the observation, writing a small flat float64 record (``O_*`` offsets) that
the envs unpack into ``info``. The single env calls :func:`transition` on its state;
the vector env calls :func:`transition_batch_parallel` / :func:`transition_batch_serial`,
which run the very same :func:`transition` on every row. The kernel reads its settings
from one configuration vector (``C_*`` offsets, built by
:func:`prox_env.envs.env_setup.make_setup`) and keeps per-episode sums in an accumulator
(``A_*``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..physics.actuators import (ACTUATOR_ON_OFF, _nth_smallest, pulse_effort,
                                 pulse_widths_into, pulse_wrench, pulsed_interval,
                                 saturate_into)
from ..physics.dynamics import (HEALTH_NOT_ORTHONORMAL, HEALTH_RATE, HEALTH_UNBOUND_ORBIT,
                                WORK_ROWS, state_health, truth_step)
from ..physics.layout import (BODY_LAYOUT, FOLLOWER, LEADER, P_FOLLOWER_M, P_NAV_KEY,
                              PARAM_LAYOUT, PARAM_SIZE, S_B, S_OMEGA, S_V, STATE_LAYOUT,
                              STATE_SIZE, Layout)
from .laws import (AVFTC_LAYOUT, AVFTC_STATE_LAYOUT, LAW_DIVERGED, LAW_LAYOUT, LAW_PARAMS_SIZE,
                   LAW_STATE0, LAW_STATE_SIZE, TSMC_LAYOUT, law_command)
from .observation import (OBS_ACTION_CLIP, OBS_LEADER_RATE_SCALE_RADPS, OBS_SIZE,
                          OBS_TIME_SCALE_S, encode_into)
from ..physics.relative import RELATIVE_WORK_SIZE, control_snapshot, relative_state_into
from .navigation import NAV_CHANNELS, measured_state, navigation_update
from .safety import (FILTER_CHANGED, FILTER_RELAXED, FILTER_UNCERTIFIED, FS_LAYOUT, FS_SIZE,
                     SF_LAYOUT, SF_SIZE, filter_force)
from .scoring import (METRIC_KEYS, REWARD_TERM_KEYS, RW_LAYOUT, RW_PROGRESS_DISCOUNT, RW_SIZE,
                      effort_increment, policy_terms, progress_potential, reward_terms,
                      terminal_penalty, tracking_errors_into)

# --- episode status --------------------------------------------------------------
STATUS_RUNNING = 0
STATUS_TIME_LIMIT = 1  # truncated: t reached t_f
STATUS_COLLISION = 2  # terminated: follower inside the keep-out sphere
STATUS_OUT_OF_RANGE = 3  # terminated: follower beyond max_range
STATUS_NON_FINITE = 4  # terminated: the state is no longer finite
# terminated: the state left the range where the truth model is valid
# (:func:`prox_env.physics.dynamics.state_health`), code 4 + the health code:
STATUS_NOT_ORTHONORMAL = 4 + HEALTH_NOT_ORTHONORMAL  # an attitude matrix left SO(3)
STATUS_UNBOUND_ORBIT = 4 + HEALTH_UNBOUND_ORBIT  # a body's orbital energy is >= 0 (escaping)
STATUS_RATE_BEYOND_VALIDATED = 4 + HEALTH_RATE  # a body spins faster than validated
STATUS_CONTROLLER_DIVERGED = 8  # terminated: the base law's adaptive estimates escaped
BAD_ACTION = -1  # transition refused a non-finite action (nothing changed)
#: ``info["status"]`` strings, indexed by status code.
STATUS_NAMES = ("running", "time_limit", "collision", "out_of_range", "non_finite",
                "not_orthonormal", "unbound_orbit", "rate_beyond_validated",
                "controller_diverged")

# --- kernel configuration vector (one per env; shared by all rows of a vector env) -----
CFG_LAYOUT = Layout("kernel configuration", "C_", "one per env (shared by the rows of a vector "
                    "env), packed by prox_env.envs.env_setup.make_setup")
C_DT = CFG_LAYOUT.add("dt", 1, "integrator (RKMK4) step h (s)")
C_N_SUB = CFG_LAYOUT.add("n_sub", 1, "integrator steps per control period")
C_PERIOD = CFG_LAYOUT.add("period", 1, "control period (s)")
C_TF = CFG_LAYOUT.add("tf", 1, "t_f (s)")
C_N_CTRL = CFG_LAYOUT.add("n_ctrl", 1, "control steps per episode")
C_KEEP_OUT = CFG_LAYOUT.add("keep_out", 1, "keep-out radius (m)")
C_MAX_RANGE = CFG_LAYOUT.add("max_range", 1, "maximum range (m)")
C_LIMITS = CFG_LAYOUT.add("limits", 6, "actuator limits [tau_max x3; phi_max x3] (N m, N)")
C_P_F = CFG_LAYOUT.add("p_f", 3, "desired relative position p_f (m, leader axes)")
C_ACTION_SCALE = CFG_LAYOUT.add("action_scale", 1, "fraction of the limits one unit of action "
                                "commands (1: v0)")
C_FILTER_ALPHA = CFG_LAYOUT.add("filter_alpha", 1, "low-pass coefficient of the action path, "
                                "f = a f + (1 - a) action (0: none)")
C_OBS_EXTRA = CFG_LAYOUT.add("obs_extra", 1, "observation beyond the 13 of v0 (OBS_EXTRA_*): 0 "
                             "none, 1 the filter state, 2 + the law's command")
C_LAW = CFG_LAYOUT.add("law", 1, "base law code (laws.LAW_*): its command is added to the "
                       "policy's")
C_LAW_CLIP = CFG_LAYOUT.add("law_clip", 1, "1: the base law's command is clipped to the limits "
                            "before the residual is added")
C_RW = CFG_LAYOUT.add("rw", RW_LAYOUT, "the reward weights")
C_LAW_PARAMS = CFG_LAYOUT.add("law_params", LAW_LAYOUT, "the base law's parameters")
# guidance action path (env option ``guidance``, prox_env.baselines.guidance): during the
# approach the policy's filtered action IS the force command (full authority) and the
# torque is the base law's plus a residual; from capture on (sticky, A_PHASE) the command
# is the residual law's, u = sat(u_law) + action_scale f limits
C_GUIDANCE = CFG_LAYOUT.add("guidance", 1, "1: the guidance action path (a base law), 0: off")
C_CAPTURE_RADIUS = CFG_LAYOUT.add("capture_radius", 1, "capture once ||a|| < this (m) ...")
C_CAPTURE_SPEED = CFG_LAYOUT.add("capture_speed", 1, "... and ||nu_tilde|| < this (m/s), ...")
C_CAPTURE_LEAD = CFG_LAYOUT.add("capture_lead", 1, "... or at the latest once t >= t_f - this "
                                "(s)")
C_APPROACH_TORQUE_SCALE = CFG_LAYOUT.add("approach_torque_scale", 1, "torque residual's "
                                         "authority during the approach")
C_CAPTURE_BRAKE = CFG_LAYOUT.add("capture_brake", 1, "... or once ||nu_tilde||^2 >= this x "
                                 "||a|| (2 x the braking deceleration, m/s^2; 0: off)")
# relative-navigation errors (scenario section ``navigation``, prox_env.task.navigation)
C_NAV_ON = CFG_LAYOUT.add("nav_on", 1, "1: the policies read the measured state "
                          "(navigation errors), 0: the truth")
C_NAV_WHITE = CFG_LAYOUT.add("nav_white", 12, "white-noise std of each measured channel "
                             "[Theta; X; omega; nu] (rad, m, rad/s, m/s), scaled")
C_NAV_BIAS = CFG_LAYOUT.add("nav_bias", 12, "stationary std of each channel's Gauss-Markov "
                            "bias, scaled")
C_NAV_PHI = CFG_LAYOUT.add("nav_phi", 1, "exp(-control period / correlation time) of the "
                           "biases")
# on-off thrusters (scenario actuators.mode, prox_env.physics.actuators)
C_ACTUATOR_MODE = CFG_LAYOUT.add("actuator_mode", 1, "actuators.ACTUATOR_CONTINUOUS (0) or "
                                 "ACTUATOR_ON_OFF (1): pulse-width modulated thrusters")
C_MIN_IMPULSE_BIT = CFG_LAYOUT.add("min_impulse_bit", 1, "on_off: smallest pulse fired (N s)")
C_PULSE_QUANTUM = CFG_LAYOUT.add("pulse_quantum", 1, "on_off: on-time resolution (s; 0 exact)")
C_N_CHECK = CFG_LAYOUT.add("n_check", 1, "separation checks per step of C_DT (1: after each; "
                           "more: on the grid of the step's Hermite interpolant)")
C_MAX_ROTATION = CFG_LAYOUT.add("max_rotation", 1, "rad, rotation per RKMK4 sub-step before "
                                "sub-stepping")
# run-time assurance (env option ``safety_filter``, prox_env.task.safety): the saturated
# force passes the filter before it is applied
C_SAFETY_ON = CFG_LAYOUT.add("safety_on", 1, "1: the safety filter acts on the force, 0: off")
C_SAFETY = CFG_LAYOUT.add("safety", SF_LAYOUT, "the filter's parameters (0 when off)")
CFG_SIZE = CFG_LAYOUT.close(globals())
#: C_OBS_EXTRA codes and the observation entries each adds
OBS_EXTRA_NONE, OBS_EXTRA_FILTER, OBS_EXTRA_FILTER_LAW, OBS_EXTRA_GUIDANCE = 0, 1, 2, 3
OBS_EXTRA_SIZES = (0, 6, 12, 18)

# --- transition record (float64) -----------------------------------------------------
# Tags: "every", in the info of every step and reset; "step", in a step's info only.
RECORD_LAYOUT = Layout("transition record", "O_", "what transition() reports of one step "
                       "(start_record: of a reset); the envs' infos are read from it")
O_U_CMD = RECORD_LAYOUT.add("u_cmd", 6, "commanded wrench, u_law + action * scale * limits "
                            "(N m, N)", key="u_cmd", tag="step")
O_U_APPLIED = RECORD_LAYOUT.add("u_applied", 6, "saturated wrench actually applied (Eq. 44; "
                                "on_off: the thrusters' mean force over the step)",
                                key="u_applied", tag="step")
O_T = RECORD_LAYOUT.add("t", 1, "time at the end of the step (s)", key="t", tag="every")
O_POS_ERR = RECORD_LAYOUT.add("pos_err", 1, "||a|| (m)", key="pos_err_m", tag="every")
O_ATT_ERR = RECORD_LAYOUT.add("att_err", 1, "||Theta_tilde|| (deg)", key="att_err_deg",
                              tag="every")
O_VEL_ERR = RECORD_LAYOUT.add("vel_err", 1, "||nu_tilde|| (m/s)", key="vel_err_mps",
                              tag="every")
O_ANGVEL_ERR = RECORD_LAYOUT.add("angvel_err", 1, "||omega_tilde|| (rad/s)",
                                 key="angvel_err_radps", tag="every")
O_DELTA_V = RECORD_LAYOUT.add("delta_v", 1, "running delta-v (m/s)", key="delta_v_mps",
                              tag="every")
O_TORQUE_IMPULSE = RECORD_LAYOUT.add("torque_impulse", 1, "running torque impulse (N m s)",
                                     key="torque_impulse_Nms", tag="every")
O_MIN_SEPARATION = RECORD_LAYOUT.add("min_separation", 1, "running minimum of ||X|| over "
                                     "every RK4 step (m)", key="min_separation_m", tag="every")
O_REWARD = RECORD_LAYOUT.add("reward", 1, "the reward: the sum of the terms, in order")
O_TERMS = RECORD_LAYOUT.add("terms", len(REWARD_TERM_KEYS), "the reward terms, in summation "
                            "order", key=REWARD_TERM_KEYS, tag="step")
O_U_LAW = RECORD_LAYOUT.add("u_law", 6, "the base law's command for the NEXT step (N m, N; 0 "
                            "without a law)", key="u_law", tag="step")
O_SAFETY_CODE = RECORD_LAYOUT.add("safety_code", 1, "the safety filter's FILTER_* bits of this "
                                  "step (1 changed, 2 relaxed, 4 uncertified; 0 without it)",
                                  key="safety_code", tag="every")
O_SAFETY_INTERVENTIONS = RECORD_LAYOUT.add(
    "safety_interventions", 1, "fraction of the control steps so far where the filter "
    "changed the force", key="safety_interventions", tag="every")
O_SAFETY_DELTA_U = RECORD_LAYOUT.add(
    "safety_delta_u", 1, "mean over the control steps so far of ||dphi / phi_max|| it added",
    key="safety_delta_u", tag="every")
O_SAFETY_RELAXED = RECORD_LAYOUT.add(
    "safety_relaxed", 1, "fraction of the control steps so far where the speed limit yielded",
    key="safety_relaxed", tag="every")
O_SAFETY_UNCERTIFIED = RECORD_LAYOUT.add(
    "safety_uncertified", 1, "control steps so far outside the certified set",
    key="safety_uncertified", tag="every")
OUT_SIZE = RECORD_LAYOUT.close(globals())

# --- per-episode accumulator (float64) ---------------------------------------------
ACC_LAYOUT = Layout("episode accumulator", "A_", "what one episode carries from step to step")
A_DELTA_V = ACC_LAYOUT.add("delta_v", 1, "running delta-v (m/s)")
A_TORQUE_IMPULSE = ACC_LAYOUT.add("torque_impulse", 1, "running torque impulse (N m s)")
A_POTENTIAL = ACC_LAYOUT.add("potential", 1, "progress potential Phi of the current state "
                             "(scoring.progress_potential)")
A_MIN_SEPARATION = ACC_LAYOUT.add("min_separation", 1, "minimum ||X|| so far (m)")
A_FILTER = ACC_LAYOUT.add("filter", 6, "the filtered action f of the last step (0 at reset)")
A_ETA = ACC_LAYOUT.add("eta", 6, "eta_tilde of the current state (the next step's base law "
                       "reads it)")
A_XI = ACC_LAYOUT.add("xi", 6, "xi_rel of the current state")
A_U_LAW = ACC_LAYOUT.add("u_law", 6, "the base law's command for the next step")
A_LAW_FAILED = ACC_LAYOUT.add("law_failed", 1, "1 when the base law diverged computing the "
                              "next command")
A_LAW_STATE = ACC_LAYOUT.add("law_state", LAW_STATE_SIZE, "the base law's state (AVFTC's "
                             "estimates)")
A_PHASE = ACC_LAYOUT.add("phase", 1, "guidance phase of the current state: 0 approach, "
                         "1 capture")
A_NAV_BIAS = ACC_LAYOUT.add("nav_bias", 12, "the navigation biases of the current state")
A_NAV_ERROR = ACC_LAYOUT.add("nav_error", 12, "the navigation error of the current state "
                             "(measured - true, navigation.measured_state's channels)")
A_SAFETY = ACC_LAYOUT.add("safety", FS_LAYOUT, "the safety filter's state")
A_SAFETY_CHANGED = ACC_LAYOUT.add("safety_changed", 1, "control steps where the filter changed "
                                  "the force")
A_SAFETY_DELTA = ACC_LAYOUT.add("safety_delta", 1, "sum of ||dphi / phi_max|| it added")
A_SAFETY_RELAXED = ACC_LAYOUT.add("safety_relaxed", 1, "control steps where the speed limit "
                                  "yielded")
A_SAFETY_UNCERTIFIED = ACC_LAYOUT.add("safety_uncertified", 1, "control steps outside the "
                                      "certified set")
ACC_SIZE = ACC_LAYOUT.close(globals())

#: Every flat array layout of the env library, in the order the docs table them.
LAYOUTS = (STATE_LAYOUT, BODY_LAYOUT, PARAM_LAYOUT, CFG_LAYOUT, RW_LAYOUT, LAW_LAYOUT,
           AVFTC_LAYOUT, AVFTC_STATE_LAYOUT, TSMC_LAYOUT, SF_LAYOUT, RECORD_LAYOUT, ACC_LAYOUT,
           FS_LAYOUT)

#: (info key, record column) of what every step and reset info holds, besides "status".
INFO_COLUMNS = RECORD_LAYOUT.columns("every")
#: (info key, record column) of the reward terms, in summation order.
REWARD_COLUMNS = RECORD_LAYOUT.columns("step")
#: (info key, record slice) of the wrenches of a step's info.
STEP_VECTORS = RECORD_LAYOUT.vectors("step")
#: (Table 3 key, record column) of info["metrics"], in METRIC_KEYS order.
METRIC_COLUMNS = tuple((key, dict(INFO_COLUMNS)[key]) for key in METRIC_KEYS)

def policy_snapshot(x, t, p, p_f, cfg, acc, truth: bool = False):
    """The :class:`~prox_env.physics.relative.ControlSnapshot` a policy reads of the
    episode state ``x`` at time t: of the measured state (the current navigation error
    ``acc[A_NAV_ERROR]``, :func:`prox_env.task.navigation.measured_state`) when the
    configuration ``cfg`` has navigation errors on and ``truth`` is false, else of the
    true state. The same measured state as the observation and the base laws."""
    if cfg[C_NAV_ON] != 0.0 and not truth:
        x = measured_state(x, acc[A_NAV_ERROR:A_NAV_ERROR + NAV_CHANNELS])
    return control_snapshot(x, t, p, p_f)


@njit(cache=True)
def _end_of_step_status(d2, keep_out_sq, max_range_sq):
    """The status of a step that ends at squared separation ``d2``: a collision (non-finite
    when d2 is NaN) inside the keep-out sphere, out of range beyond ``max_range``, else
    running."""
    if not d2 >= keep_out_sq:  # also NaN
        return STATUS_NON_FINITE if d2 != d2 else STATUS_COLLISION
    if d2 > max_range_sq:
        return STATUS_OUT_OF_RANGE
    return STATUS_RUNNING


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
def _write_errors(eta, xi_rel, out, w):
    att, pos, vel, rate = tracking_errors_into(eta, xi_rel, w)
    out[O_ATT_ERR] = att
    out[O_POS_ERR] = pos
    out[O_VEL_ERR] = vel
    out[O_ANGVEL_ERR] = rate


@njit(cache=True)
def _observe_state(x, t1, k1, p, cfg, acc, obs, out, w):
    """At the end of a step (or at reset, t1 = 0, k1 = 0) with a finite state: the
    relative state, the tracking errors and the progress potential (of the TRUE state:
    what the reward and the scores judge), then what the policy reads, of the MEASURED
    state (:func:`prox_env.task.navigation.measured_state` at control instant k1; the
    truth when ``C_NAV_ON`` is 0): the relative state (into the accumulator), the
    observation and the base law's command for the next step (AVFTC's estimates advance
    there); ``w``: >= RELATIVE_WORK_SIZE floats of scratch. Returns (potential, law
    status)."""
    p_f = cfg[C_P_F:C_P_F + 3]
    eta = acc[A_ETA:A_ETA + 6]
    xi_rel = acc[A_XI:A_XI + 6]
    relative_state_into(x, p_f, eta, xi_rel, w)
    _write_errors(eta, xi_rel, out, w)
    potential = progress_potential(eta, xi_rel, cfg[C_RW:C_RW + RW_SIZE])
    pos_m, vel_m = out[O_POS_ERR], out[O_VEL_ERR]
    xm = x
    if cfg[C_NAV_ON] != 0.0:  # the policy's view: the measured state (docs/model.md §13)
        navigation_update(p[P_NAV_KEY], k1, cfg[C_NAV_WHITE:C_NAV_WHITE + NAV_CHANNELS],
                          cfg[C_NAV_BIAS:C_NAV_BIAS + NAV_CHANNELS], cfg[C_NAV_PHI],
                          acc[A_NAV_BIAS:A_NAV_BIAS + NAV_CHANNELS],
                          acc[A_NAV_ERROR:A_NAV_ERROR + NAV_CHANNELS])
        xm = measured_state(x, acc[A_NAV_ERROR:A_NAV_ERROR + NAV_CHANNELS])
        relative_state_into(xm, p_f, eta, xi_rel, w)
        _, pos_m, vel_m, _ = tracking_errors_into(eta, xi_rel, w)
    tf = cfg[C_TF]
    if cfg[C_GUIDANCE] != 0.0 and acc[A_PHASE] == 0.0 and (
            (pos_m < cfg[C_CAPTURE_RADIUS] and vel_m < cfg[C_CAPTURE_SPEED])
            or t1 >= tf - cfg[C_CAPTURE_LEAD]
            # the brake hand-over: the stopping distance at the braking deceleration
            # (GuidanceOptions.capture_brake_fraction of the nominal thrust) reaches ||a||
            or (cfg[C_CAPTURE_BRAKE] > 0.0 and vel_m * vel_m >= cfg[C_CAPTURE_BRAKE] * pos_m)):
        acc[A_PHASE] = 1.0  # capture: the base law flies from the next step on, for good
    encode_into(eta, xi_rel, max(tf - t1, 0.0) / tf, obs)
    law_status = law_command(int(cfg[C_LAW]), xm, t1, eta, xi_rel,
                             cfg[C_LAW_PARAMS:C_LAW_PARAMS + LAW_PARAMS_SIZE],
                             acc[A_LAW_STATE:A_LAW_STATE + LAW_STATE_SIZE], p,
                             acc[A_U_LAW:A_U_LAW + 6])
    extra = int(cfg[C_OBS_EXTRA])
    if extra >= OBS_EXTRA_FILTER:
        for i in range(6):
            obs[OBS_SIZE + i] = min(max(acc[A_FILTER + i], -OBS_ACTION_CLIP), OBS_ACTION_CLIP)
    if extra >= OBS_EXTRA_FILTER_LAW:
        limits = cfg[C_LIMITS:C_LIMITS + 6]
        for i in range(6):
            obs[OBS_SIZE + 6 + i] = min(max(acc[A_U_LAW + i] / limits[i], -OBS_ACTION_CLIP),
                                        OBS_ACTION_CLIP)
    if extra >= OBS_EXTRA_GUIDANCE:  # phase, time left (s), t_f (s), the leader's body rate
        g = OBS_SIZE + 12
        obs[g] = acc[A_PHASE]
        obs[g + 1] = min(max(tf - t1, 0.0) / OBS_TIME_SCALE_S, OBS_ACTION_CLIP)
        obs[g + 2] = min(tf / OBS_TIME_SCALE_S, OBS_ACTION_CLIP)
        for i in range(3):
            obs[g + 3 + i] = min(max(x[LEADER + S_OMEGA + i] / OBS_LEADER_RATE_SCALE_RADPS,
                                     -OBS_ACTION_CLIP), OBS_ACTION_CLIP)
    for i in range(6):
        out[O_U_LAW + i] = acc[A_U_LAW + i]
    return potential, law_status


@njit(cache=True)
def _hermite_separation_sq(x0, x1, s, h):
    """||X||^2 at the fraction s of a step of h from state x0 to x1: the cubic Hermite
    interpolant of the separation b - b0 from its values and rates (the ECI velocities)
    at both ends. Its error is h^4/384 times the separation's fourth derivative (~1e-5 m
    at h = 1 s under full thrust turning at 0.2 rad/s)."""
    s2 = s * s
    s3 = s2 * s
    c0 = 2.0 * s3 - 3.0 * s2 + 1.0
    c1 = (s3 - 2.0 * s2 + s) * h
    c2 = 3.0 * s2 - 2.0 * s3
    c3 = (s3 - s2) * h
    d2 = 0.0
    for i in range(3):
        d0 = x0[FOLLOWER + S_B + i] - x0[LEADER + S_B + i]
        w0 = x0[FOLLOWER + S_V + i] - x0[LEADER + S_V + i]
        d1 = x1[FOLLOWER + S_B + i] - x1[LEADER + S_B + i]
        w1 = x1[FOLLOWER + S_V + i] - x1[LEADER + S_V + i]
        d = c0 * d0 + c1 * w0 + c2 * d1 + c3 * w1
        d2 += d * d
    return d2


@njit(cache=True)
def hold_segment(x, t0, h, n_steps, u, p, cfg, min_sq, work):
    """Integrate ``x`` in place over ``n_steps`` integrator steps of h from t0 with the
    wrench ``u`` held (one constant-wrench segment), checking the separation ||X||
    on the grid of h / ``cfg[C_N_CHECK]``: after every step (``C_N_CHECK`` = 1, fixed
    stepping) or also at the points in between, on the cubic Hermite interpolant of
    the step (:func:`_hermite_separation_sq`; budgeted stepping). Inside
    ``C_KEEP_OUT`` (collision), beyond ``C_MAX_RANGE`` or NaN ends the segment at that
    grid point (an interior point: the step is integrated again from its start to
    there). Each step is :func:`~prox_env.physics.dynamics.truth_step`, sub-stepped above
    ``cfg[C_MAX_ROTATION]`` per sub-step. ``min_sq``: the running minimum of ||X||^2;
    ``work``: (>= WORK_ROWS + 1, STATE_SIZE) scratch (row WORK_ROWS: the saved state).

    Returns ``(status, n_done, min_sq)``: STATUS_RUNNING or the status that ended the
    segment, the grid intervals of h / C_N_CHECK done, the updated minimum.
    """
    keep_out_sq = cfg[C_KEEP_OUT] * cfg[C_KEEP_OUT]
    max_range_sq = cfg[C_MAX_RANGE] * cfg[C_MAX_RANGE]
    n_checks = int(cfg[C_N_CHECK])
    max_rotation = cfg[C_MAX_ROTATION]
    save = work[WORK_ROWS]
    for j in range(n_steps):
        ts = t0 + j * h
        if n_checks > 1:
            save[:] = x
        truth_step(x, ts, h, u, p, work, max_rotation)
        d2 = _separation_sq(x)
        if n_checks > 1 and d2 == d2:
            for i in range(1, n_checks):
                di = _hermite_separation_sq(save, x, i / n_checks, h)
                if di < min_sq:
                    min_sq = di
                if di < keep_out_sq or di > max_range_sq:  # cut short at this grid point
                    x[:] = save
                    truth_step(x, ts, i * (h / n_checks), u, p, work, max_rotation)
                    status = STATUS_COLLISION if di < keep_out_sq else STATUS_OUT_OF_RANGE
                    return status, j * n_checks + i, min_sq
        if d2 < min_sq:
            min_sq = d2
        status = _end_of_step_status(d2, keep_out_sq, max_range_sq)
        if status != STATUS_RUNNING:
            return status, (j + 1) * n_checks, min_sq
    return STATUS_RUNNING, n_steps * n_checks, min_sq


@njit(cache=True)
def hold_pulsed_segment(x, t0, h, n_steps, u, limits, widths, p, cfg, min_sq, work):
    """:func:`hold_segment` of one control period under the on-off thrusters' pulse
    train (``widths``: the on-times of :func:`prox_env.physics.actuators.pulse_widths`;
    torque ``u[0:3]`` held, thrust sign(u_i) phi_max,i on axis i while the pulse is on):
    the same steps of h from t0, each split at the pulse edges inside it into pieces of
    constant wrench (:func:`prox_env.physics.actuators.pulsed_interval`), every piece
    integrated by :func:`~prox_env.physics.dynamics.truth_step` (sub-stepped above
    ``cfg[C_MAX_ROTATION]``). The separation is checked as by :func:`hold_segment`: at
    the end of every step and, with ``C_N_CHECK`` > 1, at the grid points in between on
    the cubic Hermite interpolant of the piece that holds them (the wrench is constant
    on a piece, so the interpolant keeps its h^4 accuracy across an edge); a violation
    at an interior grid point re-integrates that piece from its start to there.
    ``work``: (>= WORK_ROWS + 2, STATE_SIZE) scratch (row WORK_ROWS: the saved state;
    row WORK_ROWS + 1, entries 30:36: the piece's wrench). Returns what
    :func:`hold_segment` returns."""
    keep_out_sq = cfg[C_KEEP_OUT] * cfg[C_KEEP_OUT]
    max_range_sq = cfg[C_MAX_RANGE] * cfg[C_MAX_RANGE]
    n_checks = int(cfg[C_N_CHECK])
    max_rotation = cfg[C_MAX_ROTATION]
    save = work[WORK_ROWS]
    wrench = work[WORK_ROWS + 1, 30:36]
    hc = h / n_checks
    for j in range(n_steps):
        a = j * h
        b = a + h
        if n_checks == 1:  # fixed stepping: the check after the step only
            pulsed_interval(x, t0, a, h, u, limits, widths, p, work, wrench, max_rotation)
        else:
            n_cut = 0  # pieces: [a, e_1), [e_1, e_2), ..., [e_m, b) at the edges inside
            pa = a
            for e in range(4):
                stop = b if e == 3 else _nth_smallest(widths, e)
                if stop <= pa:
                    continue
                if stop > b:
                    stop = b
                save[:] = x
                pulse_wrench(u, limits, widths, pa, wrench)
                if pa == a and stop == b:
                    truth_step(x, t0 + a, h, wrench, p, work, max_rotation)
                else:
                    truth_step(x, t0 + pa, stop - pa, wrench, p, work, max_rotation)
                if _separation_sq(x) == _separation_sq(x):  # finite: check the grid points
                    for i in range(n_cut + 1, n_checks):
                        g = i * hc  # from the step's start
                        if a + g > stop:
                            break
                        n_cut = i
                        di = _hermite_separation_sq(save, x, (a + g - pa) / (stop - pa),
                                                    stop - pa)
                        if di < min_sq:
                            min_sq = di
                        if di < keep_out_sq or di > max_range_sq:  # cut short there
                            x[:] = save
                            truth_step(x, t0 + pa, a + g - pa, wrench, p, work,
                                       max_rotation)
                            status = STATUS_COLLISION if di < keep_out_sq \
                                else STATUS_OUT_OF_RANGE
                            return status, j * n_checks + i, min_sq
                pa = stop
                if pa >= b:
                    break
        d2 = _separation_sq(x)
        if d2 < min_sq:
            min_sq = d2
        status = _end_of_step_status(d2, keep_out_sq, max_range_sq)
        if status != STATUS_RUNNING:
            return status, (j + 1) * n_checks, min_sq
    return STATUS_RUNNING, n_steps * n_checks, min_sq


@njit(cache=True)
def transition(x, k, action, p, cfg, acc, obs, out):
    """Advance the episode by control step k -> k + 1 under ``action`` (6,), in place.

    The policy's action passes the action path: the low-pass filter
    f = alpha f_prev + (1 - alpha) action (alpha = ``C_FILTER_ALPHA``; 0: f = action),
    scaled by ``C_ACTION_SCALE`` of the limits and added to the base law's command
    (``C_LAW``; none: zero): u_cmd = u_law + scale f limits. On the guidance path
    (``C_GUIDANCE``) before capture (``A_PHASE`` 0) the force is f limits alone and the
    torque u_law + ``C_APPROACH_TORQUE_SCALE`` f limits. Then the arithmetic of
    :func:`prox_env.task.sim.simulate`: u = sat(u_cmd) (Eq. 44), its force through the
    safety filter where ``C_SAFETY_ON`` (:func:`prox_env.task.safety.filter_force`,
    its state and counts in ``acc``; it reads the measured state where ``C_NAV_ON``, as
    the policy does), then one constant-wrench segment
    (:func:`hold_segment`): steps of h from t_k = k * period with u held, step
    j starting at t_k + j h (as :func:`prox_env.physics.dynamics.propagate`), the separation
    ||X|| checked on the grid of h / ``C_N_CHECK`` (on-off thrusters, ``C_ACTUATOR_MODE``:
    the pulse train of :func:`prox_env.physics.actuators.pulse_widths`,
    :func:`hold_pulsed_segment`): inside ``keep_out`` (collision),
    beyond ``max_range``, or NaN ends the episode there (the step is cut short); at the
    end of the period the state's
    validity (:func:`prox_env.physics.dynamics.state_health`). Then the relative state
    (Eq. 22, 24), the tracking errors, the effort increments (added to ``acc``
    (``A_*`` offsets)), the reward terms, the observation (into ``obs``; left untouched
    if the state is not finite) and the base law's next command.

    Returns the status code (``STATUS_*``), or ``BAD_ACTION`` without touching
    anything if an action entry, or the command it gives, is not finite.
    """
    limits = cfg[C_LIMITS:C_LIMITS + 6]
    alpha = cfg[C_FILTER_ALPHA]
    scale = cfg[C_ACTION_SCALE]
    clip_law = cfg[C_LAW_CLIP] != 0.0
    approach = cfg[C_GUIDANCE] != 0.0 and acc[A_PHASE] == 0.0
    if acc[A_LAW_FAILED] != 0.0:  # the base law has no command for this step: end here
        for i in range(6):
            out[O_U_CMD + i] = out[O_U_APPLIED + i] = 0.0
        for i in range(len(REWARD_TERM_KEYS)):
            out[O_TERMS + i] = 0.0
        tf = cfg[C_TF]
        t0 = k * cfg[C_PERIOD]
        r_term = terminal_penalty(cfg[C_RW:C_RW + RW_SIZE], tf - t0)
        out[O_TERMS + len(REWARD_TERM_KEYS) - 1] = r_term
        out[O_REWARD] = r_term
        out[O_T] = t0
        return STATUS_CONTROLLER_DIVERGED
    # one scratch for the period: the integrator's rows, the segment's saved state, then
    # the action path (f, u_cmd, u, f_prev; on_off: the pulse widths, the piece's wrench)
    # in the last row
    work = np.empty((WORK_ROWS + 2, STATE_SIZE))
    path = work[WORK_ROWS + 1]
    f, u_cmd, u, f_prev = path[0:6], path[6:12], path[12:18], path[18:24]
    for i in range(6):
        if not math.isfinite(action[i]):
            return BAD_ACTION
        f[i] = alpha * acc[A_FILTER + i] + (1.0 - alpha) * action[i] if alpha != 0.0 \
            else action[i]
        u_law = acc[A_U_LAW + i]
        if clip_law:  # the residual corrects what the actuators would apply
            u_law = min(max(u_law, -limits[i]), limits[i])
        if approach:  # guidance: the policy's force alone, the law's torque + a residual
            u_cmd[i] = f[i] * limits[i] if i >= 3 \
                else u_law + f[i] * cfg[C_APPROACH_TORQUE_SCALE] * limits[i]
        else:
            u_cmd[i] = u_law + f[i] * scale * limits[i] if scale != 1.0 \
                else u_law + f[i] * limits[i]
        if not math.isfinite(u_cmd[i]):  # |action| so large that the command overflows
            return BAD_ACTION
    saturate_into(u_cmd, limits, u)
    if cfg[C_SAFETY_ON] != 0.0:  # run-time assurance: the nearest safe force in the box
        phi = np.empty(3)
        # the filter reads what the policy reads: the measured state (docs/model.md §12.7)
        xf = measured_state(x, acc[A_NAV_ERROR:A_NAV_ERROR + NAV_CHANNELS]) \
            if cfg[C_NAV_ON] != 0.0 else x
        code = filter_force(xf, u[3:6], cfg[C_PERIOD], cfg[C_SAFETY:C_SAFETY + SF_SIZE],
                            limits[3:6], acc[A_SAFETY:A_SAFETY + FS_SIZE], phi)
        if code & FILTER_CHANGED:
            dsq = 0.0
            for i in range(3):
                dsq += ((phi[i] - u[3 + i]) / limits[3 + i]) ** 2
                u[3 + i] = phi[i]
            acc[A_SAFETY_CHANGED] += 1.0
            acc[A_SAFETY_DELTA] += math.sqrt(dsq)
        if code & FILTER_RELAXED:
            acc[A_SAFETY_RELAXED] += 1.0
        if code & FILTER_UNCERTIFIED:
            acc[A_SAFETY_UNCERTIFIED] += 1.0
        out[O_SAFETY_CODE] = code
    h = cfg[C_DT]
    n_sub = int(cfg[C_N_SUB])
    period = cfg[C_PERIOD]
    tf = cfg[C_TF]
    t0 = k * period
    min_sq = acc[A_MIN_SEPARATION] * acc[A_MIN_SEPARATION]
    on_off = cfg[C_ACTUATOR_MODE] == ACTUATOR_ON_OFF
    widths = path[24:27]  # on_off: the thrusters' on-times
    if on_off:  # the pulse train: the period split at its edges (hold_pulsed_segment)
        pulse_widths_into(u, limits, period, cfg[C_MIN_IMPULSE_BIT], cfg[C_PULSE_QUANTUM],
                          widths)
        status, n_done, min_sq = hold_pulsed_segment(x, t0, h, n_sub, u, limits, widths, p,
                                                     cfg, min_sq, work)
    else:
        status, n_done, min_sq = hold_segment(x, t0, h, n_sub, u, p, cfg, min_sq, work)
    acc[A_MIN_SEPARATION] = math.sqrt(min_sq)
    n_grid = n_sub * int(cfg[C_N_CHECK])
    if n_done == n_grid:  # the full period: on the control grid, as simulate's times[k + 1]
        t1 = (k + 1) * period
        duration = period
    else:
        dt_grid = h / cfg[C_N_CHECK]
        t1 = t0 + n_done * dt_grid
        duration = n_done * dt_grid
    if status == STATUS_RUNNING and not _all_finite(x):
        status = STATUS_NON_FINITE
    if status == STATUS_RUNNING:
        health = state_health(x, p)
        if health != 0:
            status = STATUS_NON_FINITE + health
    rw = cfg[C_RW:C_RW + RW_SIZE]
    for i in range(6):
        f_prev[i] = acc[A_FILTER + i]
        acc[A_FILTER + i] = f[i]
    if status == STATUS_NON_FINITE:
        out[O_ATT_ERR] = out[O_POS_ERR] = out[O_VEL_ERR] = out[O_ANGVEL_ERR] = np.nan
        for i in range(6):
            out[O_U_LAW + i] = 0.0
        potential = progress_potential(np.full(6, np.inf), np.zeros(6), rw)
    else:
        potential, law_status = _observe_state(x, t1, k + 1, p, cfg, acc, obs, out,
                                               work.reshape(-1))
        if law_status == LAW_DIVERGED:  # the next step has no command: the episode ends
            acc[A_LAW_FAILED] = 1.0
            if status == STATUS_RUNNING and k + 1 < int(cfg[C_N_CTRL]):
                status = STATUS_CONTROLLER_DIVERGED
    # potential-based shaping g_p Phi(s') - Phi(s) (g_p = 1: telescopes; scoring.py)
    r_progress = rw[RW_PROGRESS_DISCOUNT] * potential - acc[A_POTENTIAL]
    acc[A_POTENTIAL] = potential
    if on_off:  # what the thrusters delivered: delta-v over the pulse segments, mean force
        d_dv, d_imp, mean_force = pulse_effort(u, limits, widths, duration, p[P_FOLLOWER_M])
        for i in range(3):
            u[3 + i] = mean_force[i]
    else:
        d_dv, d_imp = effort_increment(u, p[P_FOLLOWER_M], duration)
    acc[A_DELTA_V] += d_dv
    acc[A_TORQUE_IMPULSE] += d_imp
    reward, r_pos, r_att, r_vel, r_angvel, r_effort = reward_terms(
        out[O_POS_ERR], math.radians(out[O_ATT_ERR]), out[O_VEL_ERR], out[O_ANGVEL_ERR],
        u, limits, duration, rw)
    r_rate, r_fuel = policy_terms(f, f_prev, u, limits, duration, rw)
    if status == STATUS_RUNNING and k + 1 >= int(cfg[C_N_CTRL]):
        status = STATUS_TIME_LIMIT
    r_term = terminal_penalty(rw, tf - t1) if status >= STATUS_COLLISION else 0.0
    for i in range(6):
        out[O_U_CMD + i] = u_cmd[i]
        out[O_U_APPLIED + i] = u[i]
    out[O_REWARD] = reward + r_rate + r_fuel + r_progress + r_term
    out[O_TERMS] = r_pos
    out[O_TERMS + 1] = r_att
    out[O_TERMS + 2] = r_vel
    out[O_TERMS + 3] = r_angvel
    out[O_TERMS + 4] = r_effort
    out[O_TERMS + 5] = r_rate
    out[O_TERMS + 6] = r_fuel
    out[O_TERMS + 7] = r_progress
    out[O_TERMS + 8] = r_term
    out[O_T] = t1
    out[O_DELTA_V] = acc[A_DELTA_V]
    out[O_TORQUE_IMPULSE] = acc[A_TORQUE_IMPULSE]
    out[O_MIN_SEPARATION] = acc[A_MIN_SEPARATION]
    steps = k + 1.0
    out[O_SAFETY_INTERVENTIONS] = acc[A_SAFETY_CHANGED] / steps
    out[O_SAFETY_DELTA_U] = acc[A_SAFETY_DELTA] / steps
    out[O_SAFETY_RELAXED] = acc[A_SAFETY_RELAXED] / steps
    out[O_SAFETY_UNCERTIFIED] = acc[A_SAFETY_UNCERTIFIED]
    return status


# --- the single env's episode buffer ------------------------------------------------
# Every per-episode array of a single env in ONE float64 vector, so that a step is one
# compiled call of three arguments (numba's dispatch costs per argument): the state,
# the parameters, the configuration (a copy), the accumulator, the record and the
# observation (float32, in the buffer's last slots viewed as float32).
B_X = 0  # STATE_SIZE, the two-body state
B_P = B_X + STATE_SIZE  # PARAM_SIZE, the episode's parameter vector
B_CFG = B_P + PARAM_SIZE  # CFG_SIZE, the kernel configuration
B_ACC = B_CFG + CFG_SIZE  # ACC_SIZE, the accumulator
B_OUT = B_ACC + ACC_SIZE  # OUT_SIZE, the transition record
B_OBS = B_OUT + OUT_SIZE  # the float32 observation, viewed in place: 2 per float64,
#: room for the largest (OBS_SIZE + OBS_EXTRA_SIZES[-1] entries)
OBS_SLOTS = (OBS_SIZE + OBS_EXTRA_SIZES[-1] + 1) // 2
BUF_SIZE = B_OBS + OBS_SLOTS


@njit(cache=True)
def transition_buffer(buf, k, action):
    """:func:`transition` of control step k on the episode buffer ``buf`` (``B_*``)."""
    return transition(buf[B_X:B_P], k, action, buf[B_P:B_CFG], buf[B_CFG:B_ACC],
                      buf[B_ACC:B_OUT], buf[B_OBS:BUF_SIZE].view(np.float32),
                      buf[B_OUT:B_OBS])


@njit(cache=True)
def step_buffer(buf, k, action):
    """:func:`transition_buffer`, returning ``(status, t, reward)`` of the record: what the
    single env's ``step`` reads after the kernel, in the same compiled call (two
    ``ndarray.item`` reads less per step in Python)."""
    status = transition_buffer(buf, k, action)
    return status, buf[B_OUT + O_T], buf[B_OUT + O_REWARD]


@njit(cache=True)
def start_record_buffer(buf) -> int:
    """:func:`start_record` on the episode buffer ``buf`` (``B_*``)."""
    return start_record(buf[B_X:B_P], buf[B_P:B_CFG], buf[B_CFG:B_ACC],
                        buf[B_OBS:BUF_SIZE].view(np.float32), buf[B_OUT:B_OBS],
                        buf[B_ACC:B_OUT])


@njit(cache=True)
def start_record(x, p, cfg, obs, out, acc) -> int:
    """Observation, record and accumulator of an episode's initial state (t = 0, no
    effort yet, the filter at rest, the base law's initial state and its first command,
    the progress potential of the initial state). Returns the law status (LAW_*)."""
    acc[:] = 0.0
    acc[A_MIN_SEPARATION] = math.sqrt(_separation_sq(x))
    state0 = cfg[C_LAW_PARAMS + LAW_STATE0:C_LAW_PARAMS + LAW_STATE0 + LAW_STATE_SIZE]
    for i in range(LAW_STATE_SIZE):
        acc[A_LAW_STATE + i] = state0[i]
    potential, law_status = _observe_state(x, 0.0, 0, p, cfg, acc, obs, out,
                                           np.empty(RELATIVE_WORK_SIZE))
    acc[A_POTENTIAL] = potential
    if law_status == LAW_DIVERGED:  # the first step will end the episode at once
        acc[A_LAW_FAILED] = 1.0
    out[O_T] = out[O_DELTA_V] = out[O_TORQUE_IMPULSE] = 0.0
    out[O_MIN_SEPARATION] = acc[A_MIN_SEPARATION]
    out[O_SAFETY_CODE] = out[O_SAFETY_INTERVENTIONS] = out[O_SAFETY_DELTA_U] = 0.0
    out[O_SAFETY_RELAXED] = out[O_SAFETY_UNCERTIFIED] = 0.0
    return law_status


def _start_record_rows(rows, xs, ps, cfg, obs, outs, accs):
    """:func:`start_record` of each row in ``rows`` (the vector env's reset rows)."""
    for j in prange(rows.shape[0]):
        i = rows[j]
        start_record(xs[i], ps[i], cfg, obs[i], outs[i], accs[i])


#: :func:`_start_record_rows` on numba threads / as a plain loop (the vector env's
#: ``parallel`` option, as its steps).
start_record_rows_parallel = njit(cache=True, parallel=True)(_start_record_rows)
start_record_rows_serial = njit(cache=True)(_start_record_rows)


@njit(cache=True)
def first_bad_action(actions, active, cfg):
    """Index of the first active row whose action (or action * limits) has a non-finite
    entry, or -1: what :func:`transition` would refuse, checked before any row moves."""
    for i in range(actions.shape[0]):
        if active[i]:
            for j in range(actions.shape[1]):
                if not np.isfinite(actions[i, j] * cfg[C_LIMITS + j]):
                    return i
    return -1


@njit(cache=True, parallel=True)
def transition_batch_parallel(xs, ks, actions, ps, cfg, accs, obs, outs, active, status):
    """:func:`transition` on every active row (prange threads); k += 1.

    numba's default static split (one block of rows per thread) is kept: dynamic
    chunks (``numba.set_parallel_chunksize(8)``) measured ~25 % slower on an idle
    2-core machine and no faster with one core busy."""
    for i in prange(xs.shape[0]):
        if active[i]:
            status[i] = transition(xs[i], ks[i], actions[i], ps[i], cfg, accs[i], obs[i],
                                   outs[i])
            ks[i] += 1


@njit(cache=True)
def transition_batch_serial(xs, ks, actions, ps, cfg, accs, obs, outs, active, status):
    """:func:`transition` on every active row (one thread); k += 1."""
    for i in range(xs.shape[0]):
        if active[i]:
            status[i] = transition(xs[i], ks[i], actions[i], ps[i], cfg, accs[i], obs[i],
                                   outs[i])
            ks[i] += 1
