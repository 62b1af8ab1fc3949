"""Closed-loop simulation of one scenario with one controller.

    traj = simulate(load_scenario("paper_tf600"), controller)
    traj.metrics        # docs/model.md §7 indices
    traj.save("run.npz")

The loop: at each control step k (t_k = k * control_period) the controller reads
the :class:`~prox_env.physics.relative.ControlSnapshot` (of the measured state when the
scenario's ``navigation`` errors are on, keyed by ``navigation.seed``; the recorded
histories and the metrics are the truth's), its command is saturated
(Eq. 44), and the applied wrench is held while RK4 advances the truth model
``control_period / dt`` steps. With ``safety_filter`` the saturated force passes the
run-time-assurance filter first (:mod:`prox_env.task.safety`, the one the env's
compiled step runs).
"""

from __future__ import annotations

import os

from dataclasses import dataclass, field

import numpy as np

from ..physics.actuators import (propagate_pulsed, pulse_effort, pulse_widths, saturate,
                                 wrench_limits)
from ..scenario.config import Scenario
from .control import Controller, ZeroController, check_wrench
from ..physics.dynamics import propagate
from .episode import episode_arrays
from ..physics.dynamics import state_health
from .kernel import STATUS_NAMES, STATUS_NON_FINITE, STATUS_TIME_LIMIT
from ..physics.layout import FOLLOWER, LEADER, P_FOLLOWER_M, P_NAV_KEY
from .navigation import NAV_CHANNELS, measured_state, navigation_settings, navigation_update
from .safety import (DEFAULT_KEEP_OUT_RADIUS_M, FILTER_CHANGED, FS_SIZE, SafetyFilter,
                     filter_force, filter_params, safety_summary)
from ..physics.relative import body_pose, control_snapshot
from .scoring import table3_metrics
from ..scenario.validation import real


@dataclass
class Trajectory:
    """Time histories at every control step, n = t_f / control_period + 1 rows.

    ========================  ===========  ================================================
    field (npz key)           shape        meaning
    ========================  ===========  ================================================
    ``t``                     (n,)         time (s)
    ``leader_R``              (n, 3, 3)    leader attitude, body -> ECI
    ``leader_b``              (n, 3)       leader ECI position (m)
    ``leader_xi``             (n, 6)       leader twist [Omega0; nu0], body axes (rad/s, m/s)
    ``follower_R/_b/_xi``     as above     the same for the follower
    ``eta``                   (n, 6)       eta_tilde = [Theta_tilde (rad); beta_tilde (m)] (Eq. 22)
    ``xi_rel``                (n, 6)       xi_tilde = [omega_tilde; nu_tilde] (Eq. 24)
    ``u_cmd``                 (n, 6)       commanded wrench [tau; phi] (N m, N)
    ``u_applied``             (n, 6)       saturated wrench actually applied (Eq. 44)
    ========================  ===========  ================================================

    Row k of ``u_cmd``/``u_applied`` is held over [t_k, t_{k+1}); the last row is
    what the controller commands at t_f and is not applied. ``diagnostics`` holds
    each controller diagnostic (e.g. adaptive estimates) as an (n,) array, and
    ``saturated`` (1 where any channel of the command exceeded its limit); under the
    safety filter also ``safety_changed`` (1 where the filter changed the force) and
    ``safety_delta_u`` (||Δφ / φ_max|| it added, at each step).

    ``status`` says how the run ended: ``"time_limit"`` (it reached t_f),
    ``"non_finite"`` (the state stopped being finite; the histories end at the last
    finite state, whose errors the metrics are, and the remaining time is not run), or
    one of the statuses of a state outside the truth model's validity range
    (``"not_orthonormal"``, ``"unbound_orbit"``, ``"rate_beyond_validated"``:
    :func:`prox_env.physics.dynamics.state_health`), checked at every control step.
    ``saturation`` summarises the actuator saturation: the fraction of applied control
    steps at which any channel saturated, and ``saturated_to_end_s``, how long the
    command stayed saturated without a break up to the end of the run. ``safety``
    (empty without the filter) summarises the filter over the applied steps
    (:func:`prox_env.task.safety.safety_summary`: ``safety_interventions``,
    ``safety_delta_u``, ``safety_relaxed``, ``safety_uncertified``).
    """

    t: np.ndarray
    leader_R: np.ndarray
    leader_b: np.ndarray
    leader_xi: np.ndarray
    follower_R: np.ndarray
    follower_b: np.ndarray
    follower_xi: np.ndarray
    eta: np.ndarray
    xi_rel: np.ndarray
    u_cmd: np.ndarray
    u_applied: np.ndarray
    metrics: dict
    scenario_name: str = ""
    controller_name: str = ""
    diagnostics: dict = field(default_factory=dict)
    status: str = "time_limit"
    saturation: dict = field(default_factory=dict)
    safety: dict = field(default_factory=dict)

    ARRAY_KEYS = ("t", "leader_R", "leader_b", "leader_xi", "follower_R", "follower_b",
                  "follower_xi", "eta", "xi_rel", "u_cmd", "u_applied")

    def save(self, path) -> None:
        """Write every array (and the diagnostics, under their own names) to ``.npz``
        (``.npz`` appended to a name without it, as numpy does), atomically: a failed write
        (disk full) leaves no file under that name (:func:`prox_env.files.atomic_write`)."""
        from ..files import atomic_write
        arrays = {k: getattr(self, k) for k in self.ARRAY_KEYS}
        for k, v in self.diagnostics.items():
            arrays[f"diag_{k}"] = v
        path = os.fspath(path)
        if not path.endswith(".npz"):
            path += ".npz"
        with atomic_write(path) as fh:
            np.savez_compressed(fh, **arrays)


def _record_body(x, off):
    return body_pose(x, off)


def simulate(scenario: Scenario, controller: Controller | None = None, *,
             progress=None, safety_filter=None,
             keep_out_radius: float = DEFAULT_KEEP_OUT_RADIUS_M) -> Trajectory:
    """Run ``scenario`` from t = 0 to t_f under ``controller`` (default: zero control).

    ``progress``, if given, is called as ``progress(k, n)`` after each control step.
    ``safety_filter`` (None/False: off; True: the defaults; a
    :class:`~prox_env.task.safety.SafetyFilter` or a mapping of its fields) flies the
    controller under the run-time-assurance filter keeping ``keep_out_radius`` (m)
    around the leader; the scenario's own conditions are the filter's fixed case.
    """
    settings = SafetyFilter.from_option(safety_filter)
    if settings is not None:  # the same bounds as the env's keep_out_radius
        keep_out_radius = real("keep_out_radius", keep_out_radius, (">=", 0.0), ("<=", 1e6))
    controller = ZeroController() if controller is None else controller
    integ = scenario.integration
    n_ctrl, n_sub = integ.n_control_steps, integ.integrator_steps_per_control
    period = integ.control_period
    x, p = episode_arrays(scenario)  # the scenario's own conditions (the paper case)
    p_f = np.asarray(scenario.target.position, dtype=float)
    limits = wrench_limits(scenario.actuators.torque_max, scenario.actuators.force_max)
    name = getattr(controller, "name", type(controller).__name__)
    nav = navigation_settings(scenario)  # the envs' translation of the section
    nav_on = nav["nav_on"] != 0.0
    nav_bias, nav_err = np.zeros(NAV_CHANNELS), np.zeros(NAV_CHANNELS)
    act = scenario.actuators
    on_off = act.mode == "on_off"
    pulsed_effort = [0.0, 0.0]  # on_off: delta-v and torque impulse over the pulse segments
    if settings is not None:
        fp = filter_params(settings, scenario, None, keep_out_radius)
        fstate = np.zeros(FS_SIZE)
        phi = np.empty(3)
        codes = np.zeros(n_ctrl + 1, dtype=np.int64)
        delta = np.zeros(n_ctrl + 1)

    n = n_ctrl + 1
    rec = {k: np.empty(s) for k, s in (
        ("leader_R", (n, 3, 3)), ("leader_b", (n, 3)), ("leader_xi", (n, 6)),
        ("follower_R", (n, 3, 3)), ("follower_b", (n, 3)), ("follower_xi", (n, 6)),
        ("eta", (n, 6)), ("xi_rel", (n, 6)), ("u_cmd", (n, 6)), ("u_applied", (n, 6)))}
    diagnostics: dict[str, np.ndarray] = {}
    times = np.arange(n) * period
    saturated = np.zeros(n)
    status, last = STATUS_TIME_LIMIT, n - 1
    controller.reset()
    for k in range(n):
        t = times[k]
        if not np.all(np.isfinite(x)):  # the plant, not the controller, left the numbers
            status, last = STATUS_NON_FINITE, k - 1
            break
        snap = control_snapshot(x, t, p, p_f)  # the truth: recorded and scored
        if nav_on:  # the controller reads the measured state (docs/model.md §13)
            navigation_update(p[P_NAV_KEY], k, nav["nav_white"], nav["nav_bias"],
                              nav["nav_phi"], nav_bias, nav_err)
            measured = control_snapshot(measured_state(x, nav_err), t, p, p_f)
        else:
            measured = snap
        for prefix, off in (("leader", LEADER), ("follower", FOLLOWER)):
            R, b, xi = _record_body(x, off)
            rec[f"{prefix}_R"][k], rec[f"{prefix}_b"][k], rec[f"{prefix}_xi"][k] = R, b, xi
        rec["eta"][k], rec["xi_rel"][k] = snap.eta_tilde, snap.xi_rel
        health = state_health(x, p)
        if health != 0:  # finite, but outside the truth model's validity range: stop here
            status, last = STATUS_NON_FINITE + health, k
            rec["u_cmd"][k] = rec["u_applied"][k] = 0.0
            break
        u_cmd = check_wrench(controller(measured), name)
        u_app = saturate(u_cmd, limits)
        if settings is not None and k < n_ctrl:
            # the filter reads what the controller reads: the measured state (model.md §12.7)
            codes[k] = filter_force(measured_state(x, nav_err) if nav_on else x,
                                    u_app[3:].copy(), period, fp, limits[3:], fstate, phi)
            if codes[k] & FILTER_CHANGED:
                delta[k] = float(np.linalg.norm((phi - u_app[3:]) / limits[3:]))
                u_app[3:] = phi
        rec["u_cmd"][k], rec["u_applied"][k] = u_cmd, u_app
        saturated[k] = float(np.any(np.abs(u_cmd) > limits))
        if hasattr(controller, "diagnostics"):
            for key, value in controller.diagnostics().items():
                diagnostics.setdefault(key, np.full(n, np.nan))[k] = value
        if k < n_ctrl and on_off:  # the pulse train; the record holds what it delivered
            widths = pulse_widths(u_app, limits, period, act.min_impulse_bit_Ns,
                                  act.pulse_quantum_s)
            propagate_pulsed(x, t, integ.step, n_sub, u_app, limits, widths, p,
                             integ.max_rotation)
            dv, imp, mean_force = pulse_effort(u_app, limits, widths, period, p[P_FOLLOWER_M])
            rec["u_applied"][k, 3:] = mean_force
            pulsed_effort[0] += dv
            pulsed_effort[1] += imp
        elif k < n_ctrl:
            propagate(x, t, integ.step, n_sub, u_app, p, integ.max_rotation)
        if progress is not None:
            progress(k + 1, n)
    rows = last + 1
    rec = {key: value[:rows] for key, value in rec.items()}
    diagnostics = {key: value[:rows] for key, value in diagnostics.items()}
    diagnostics["saturated"] = saturated[:rows]
    # the last row's wrench was not applied, except when applying it led to a NaN state
    applied = rows if status == STATUS_NON_FINITE else rows - 1
    safety = {}
    if settings is not None:
        diagnostics["safety_changed"] = (codes[:rows] & FILTER_CHANGED != 0).astype(float)
        diagnostics["safety_delta_u"] = delta[:rows]
        safety = safety_summary(codes[:applied], delta[:applied])
    metrics = table3_metrics(rec["eta"][-1], rec["xi_rel"][-1], rec["u_applied"][:applied],
                             p[P_FOLLOWER_M], period)
    if on_off:  # the pulses' delta-v (the norm of the mean force would understate it)
        metrics["delta_v_mps"], metrics["torque_impulse_Nms"] = pulsed_effort
    return Trajectory(t=times[:rows], metrics=metrics, scenario_name=scenario.name,
                      controller_name=name, diagnostics=diagnostics,
                      status=STATUS_NAMES[status],
                      saturation=saturation_summary(saturated[:max(applied, 1)], period),
                      safety=safety, **rec)


def saturation_summary(saturated: np.ndarray, period: float) -> dict:
    """``fraction`` of control steps with a saturated channel, and
    ``saturated_to_end_s``: the length (s) of the unbroken saturated stretch that ends
    the run (0 if the last step was not saturated)."""
    sat = np.asarray(saturated, dtype=bool)
    tail = int(np.argmin(sat[::-1])) if not sat.all() else sat.size
    return {"fraction": float(sat.mean()) if sat.size else 0.0,
            "saturated_to_end_s": tail * period}
