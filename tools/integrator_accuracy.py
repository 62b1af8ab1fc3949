"""Accuracy of the truth-model integrator against a converged reference.

Usage (from the repository root; needs scipy)::

    python tools/integrator_accuracy.py cases [--all]    # the four 600 s action cases
                                                         # (--all: + random, max spin-up)
    python tools/integrator_accuracy.py cost             # µs per step (compiled loop)
    python tools/integrator_accuracy.py orbits [N]       # N-orbit zero-control runs (default 10):
                                                         # energies, orthonormality, h vs h/2
    python tools/integrator_accuracy.py freebody         # free rigid body invariants
    python tools/integrator_accuracy.py rates            # spin-rate sweep: max ||Omega|| h
    python tools/integrator_accuracy.py budget [NAME..]  # every case at the budgeted step
                                                         # (integration.stepping: budgeted)

The fast path (``prox_env.physics.dynamics.propagate`` at h = 0.1 s, control held for one
1 s control period = 10 steps) is compared with ``scipy.integrate.solve_ivp``
(DOP853, rtol 1e-12) on the literal paper-form derivative
``prox_env.physics.reference.state_derivative_ref`` (state [R, b, Omega, nu_body]),
integrated control period by control period so that every step of u is
resolved. Errors: follower / leader position |b_fast - b_ref| (m) and attitude
angle of R_fast^T R_ref (rad).

The script works with either state layout: slot 15 holding the body velocity nu
(``layout.S_NU``, the original scheme) or the ECI velocity v = R nu
(``layout.S_V``).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from prox_env.physics import dynamics, layout, reference
from prox_env.scenario.config import load_scenario
from prox_env.physics.layout import FOLLOWER, LEADER, S_B, S_OMEGA, S_R
from prox_env.task.episode import episode_arrays

H = 0.1  # s, integration step
PERIOD = 1.0  # s, control period (u held)
TF = 600.0  # s, episode length
TAU_MAX, FORCE_MAX = 0.01, 5.67
LIMITS = np.array([TAU_MAX] * 3 + [FORCE_MAX] * 3)
ECI_VELOCITY = hasattr(layout, "S_V")
S_VEL = layout.S_V if ECI_VELOCITY else layout.S_NU

#: case name -> control of period k (6,)
CASES = {
    "zero control": lambda k: np.zeros(6),
    "full torque spin-up": lambda k: np.array([TAU_MAX] * 3 + [0.0] * 3),
    "full torque + full force": lambda k: LIMITS.copy(),
    "period-2 bang-bang": lambda k: LIMITS * (1.0 if k % 2 == 0 else -1.0),
}


_RNG_U = np.random.default_rng(12345).uniform(-1.0, 1.0, (int(TF / PERIOD), 6))
_RNG_SIGNS = np.sign(np.random.default_rng(54321).uniform(-1.0, 1.0, (int(TF / PERIOD), 6)))

#: extra cases (``cases --all``): random actions, and a state feedback that spins the
#: follower up as fast as the limits allow (tau = tau_max sign(Omega)), recorded on the
#: fast run and replayed on the reference
EXTRA_CASES = {
    "random uniform actions": lambda k: LIMITS * _RNG_U[k],
    "random bang-bang signs": lambda k: LIMITS * _RNG_SIGNS[k],
}
FEEDBACK_CASES = {
    "max spin-up (feedback)": lambda k, x: np.concatenate([
        TAU_MAX * np.sign(x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3] + 1e-12),
        FORCE_MAX * np.ones(3)]),
}


# ------------------------------------------------------------------ state forms
def to_paper_form(x):
    """State with the BODY velocity nu in slot 15 (reference.state_derivative_ref's form)."""
    if not ECI_VELOCITY:
        return x.copy()
    y = x.copy()
    for off in (LEADER, FOLLOWER):
        R = x[off + S_R:off + S_R + 9].reshape(3, 3)
        y[off + S_VEL:off + S_VEL + 3] = R.T @ x[off + S_VEL:off + S_VEL + 3]
    return y


def eci_velocity(x, off):
    v = x[off + S_VEL:off + S_VEL + 3]
    if ECI_VELOCITY:
        return v.copy()
    return x[off + S_R:off + S_R + 9].reshape(3, 3) @ v


def rotation_angle(Ra, Rb):
    """Angle of Ra^T Rb (rad), robust for small angles."""
    D = Ra.T @ Rb
    w = 0.5 * np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    return math.atan2(np.linalg.norm(w), 0.5 * (np.trace(D) - 1.0))


# ------------------------------------------------------------------ runs
def fast_run(control, x0, p, h=H, period=PERIOD, tf=TF):
    x = x0.copy()
    n_sub = int(round(period / h))
    for k in range(int(round(tf / period))):
        dynamics.propagate(x, k * period, h, n_sub, control(k), p)
    return x


def _atol(xp):
    atol = np.empty(36)
    for off in (LEADER, FOLLOWER):
        atol[off + S_R:off + S_R + 9] = 1e-14
        atol[off + S_B:off + S_B + 3] = 1e-6
        atol[off + S_OMEGA:off + S_OMEGA + 3] = 1e-14
        atol[off + S_VEL:off + S_VEL + 3] = 1e-9
    return atol


def reference_run(control, x0, p, period=PERIOD, tf=TF, rtol=1e-12):
    """DOP853 on the paper-form literal derivative, control period by control period.
    Returns the paper-form final state."""
    y = to_paper_form(x0)
    atol = _atol(y)
    for k in range(int(round(tf / period))):
        u = control(k)
        sol = solve_ivp(lambda t, s: reference.state_derivative_ref(s, t, u, p),
                        (k * period, (k + 1) * period), y, method="DOP853", rtol=rtol,
                        atol=atol)
        y = sol.y[:, -1]
    return y


def compare(x_fast, y_ref):
    """(follower pos err, follower att err, leader pos err, leader att err)."""
    out = []
    for off in (FOLLOWER, LEADER):
        db = np.linalg.norm(x_fast[off + S_B:off + S_B + 3] - y_ref[off + S_B:off + S_B + 3])
        Rf = x_fast[off + S_R:off + S_R + 9].reshape(3, 3)
        Rr = y_ref[off + S_R:off + S_R + 9].reshape(3, 3)
        # the reference R is not projected: take its polar factor
        U, _, Vt = np.linalg.svd(Rr)
        out += [db, rotation_angle(Rf, U @ Vt)]
    return out


def fast_run_feedback(policy, x0, p, h=H, period=PERIOD, tf=TF):
    """Fast run under a state feedback; returns the final state and the control of
    each period (a replayable open-loop control)."""
    x = x0.copy()
    n_sub = int(round(period / h))
    us = []
    for k in range(int(round(tf / period))):
        us.append(policy(k, x))
        dynamics.propagate(x, k * period, h, n_sub, us[-1], p)
    return x, (lambda k: us[k])


def run_cases(extra=False):
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    x0 = episode_arrays(scenario)[0]
    cases = dict(CASES)
    if extra:
        cases.update(EXTRA_CASES)
        cases.update(FEEDBACK_CASES)
    print(f"layout: {'ECI velocity v (S_V)' if ECI_VELOCITY else 'body velocity nu (S_NU)'}")
    print(f"{'case':28s} {'fol pos m':>10s} {'fol att rad':>11s} {'lead pos m':>10s} "
          f"{'lead att':>9s} {'|Om| end':>8s} {'ref s':>6s}")
    rows = {}
    for name, control in cases.items():
        if name in FEEDBACK_CASES:
            x, control = fast_run_feedback(control, x0, p)
        else:
            x = fast_run(control, x0, p)
        t0 = time.perf_counter()
        y = reference_run(control, x0, p)
        t_ref = time.perf_counter() - t0
        errs = compare(x, y)
        w = np.linalg.norm(x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3])
        rows[name] = errs
        print(f"{name:28s} {errs[0]:10.3e} {errs[1]:11.3e} {errs[2]:10.3e} {errs[3]:9.2e} "
              f"{w:8.3f} {t_ref:6.1f}", flush=True)
    return rows


# ------------------------------------------------------------------ the budget
def _draw_corner(sign, inertia, mass, angle):
    """Episode conditions at a corner of the randomised draw (episode.RandomizationRanges
    defaults): every offset at +-its half-width (``sign``), the given inertia and mass
    factors and principal angle. The rate offset also changes the leader's rate [D8]."""
    import dataclasses
    from prox_env.task.episode import RandomizationRanges, paper_conditions
    r = RandomizationRanges()
    rel = load_scenario("paper_tf600").initial_relative
    return lambda scenario: dataclasses.replace(
        paper_conditions(scenario),
        position=tuple(np.add(rel.position, sign * r.position_offset_m)),
        velocity=tuple(np.add(rel.velocity, sign * r.velocity_offset_mps)),
        angular_velocity=tuple(np.add(rel.angular_velocity, sign * r.angular_velocity_offset_radps)),
        attitude_angle_deg=angle, inertia_factor=(inertia,) * 3, mass_factor=mass,
        disturbance_phase=1000.0)


def _avftc(scenario, x0, p):
    """AVFTC (the Python controller of the paper runs) as a state feedback."""
    from prox_env.baselines import make_controller
    from prox_env.physics.actuators import saturate, wrench_limits
    from prox_env.physics.relative import control_snapshot
    ctrl = make_controller("avftc", scenario)
    ctrl.reset()
    limits = wrench_limits(scenario.actuators.torque_max, scenario.actuators.force_max)
    p_f = np.asarray(scenario.target.position, dtype=float)
    period = scenario.integration.control_period
    return lambda k, x: saturate(ctrl(control_snapshot(x, k * period, p, p_f)), limits)


def _spin_up(scenario, x0, p):
    """tau = tau_max sign(Omega), full force: the fastest spin-up the limits allow."""
    return FEEDBACK_CASES["max spin-up (feedback)"]


class Feedback:
    """A closed-loop control of a budget case: ``factory(scenario, x0, p)`` gives the
    feedback (k, x) -> u, recorded on the budgeted run and replayed on the others."""

    def __init__(self, factory):
        self.factory = factory


#: (case, scenario, conditions (None: the scenario's), control: an open-loop function of
#: the period k, or a :class:`Feedback`). Every case of ``cases --all`` plus the
#: randomised episodes' extremes: the corners of the draw (offsets, rates, inertia and
#: mass factors), the lightest follower spun up as fast as the limits allow, the 1800 s flight.
BUDGET_CASES = [
    *((name, "paper_tf600", None, control) for name, control in {**CASES, **EXTRA_CASES}.items()),
    ("max spin-up (feedback)", "paper_tf600", None, Feedback(_spin_up)),
    ("draw corner +, J x0.7, m x0.9: full torque + force", "paper_tf600",
     _draw_corner(+1, 0.7, 0.9, 150.0), CASES["full torque + full force"]),
    ("draw corner +, J x0.7, m x0.9: max spin-up", "paper_tf600",
     _draw_corner(+1, 0.7, 0.9, 150.0), Feedback(_spin_up)),
    ("draw corner +, J x0.7, m x0.9: AVFTC", "paper_tf600",
     _draw_corner(+1, 0.7, 0.9, 150.0), Feedback(_avftc)),
    ("draw corner -, J x1.3, m x1.1: AVFTC", "paper_tf600",
     _draw_corner(-1, 1.3, 1.1, 60.0), Feedback(_avftc)),
    ("paper tf1800: AVFTC", "paper_tf1800", None, Feedback(_avftc)),
    ("tf1800: full torque + force", "paper_tf1800", None, CASES["full torque + full force"]),
]


def budget_run(control, x0, p, integ, feedback=False):
    """The run of :func:`fast_run` at the stepping of ``integ`` (a scenario's
    Integration: step, steps per period, rotation cap). ``control`` open-loop (k) or,
    with ``feedback``, (k, x); returns (final state, the open-loop control it applied)."""
    x = x0.copy()
    us = []
    for k in range(integ.n_control_steps):
        u = control(k, x) if feedback else control(k)
        us.append(np.asarray(u, dtype=float))
        dynamics.propagate(x, k * integ.control_period, integ.step,
                           integ.integrator_steps_per_control, us[-1], p, integ.max_rotation)
    return x, (lambda k: us[k])


def run_budget(names=None):
    """Each case of :data:`BUDGET_CASES` at the budgeted stepping (and, for comparison,
    the fixed 0.1 s step under the same control) against DOP853 (rtol 1e-12) over t_f:
    both bodies' position and attitude errors, and whether they meet the budget
    (dynamics.BUDGET_POSITION_M, BUDGET_ATTITUDE_RAD). Returns {case: errors}."""
    import dataclasses
    from prox_env.scenario.config import apply_overrides
    from prox_env.physics.dynamics import BUDGET_ATTITUDE_RAD, BUDGET_POSITION_M
    print(f"budget: {BUDGET_POSITION_M:g} m and {BUDGET_ATTITUDE_RAD:g} rad over t_f for each "
          f"body, against DOP853 rtol 1e-12; control period {PERIOD:g} s")
    print(f"{'case':52s} {'tf':>5s} {'step':>5s} {'fol pos m':>9s} {'fol att':>8s} "
          f"{'lead pos':>8s} {'lead att':>8s} | {'0.1 s pos':>9s} {'0.1 att':>8s} "
          f"{'|Om|max':>7s} {'|X| end':>7s} {'ok':>3s} {'ref s':>5s}")
    rows = {}
    for name, scen_name, conditions, control in BUDGET_CASES:
        if names and not any(n in name for n in names):
            continue
        base = apply_overrides(load_scenario(scen_name), {"integration.control_period": PERIOD})
        scenario = apply_overrides(base, {"integration.stepping": "budgeted"})
        cond = conditions(scenario) if conditions else None
        x0, p = episode_arrays(scenario, cond)
        integ = scenario.integration
        feedback = isinstance(control, Feedback)
        law = control.factory(scenario, x0, p) if feedback else control
        x, replay = budget_run(law, x0, p, integ, feedback)
        x_fixed, _ = budget_run(replay, x0, p, base.integration)
        w_max = max(np.linalg.norm(x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3]), 0.0)
        t0 = time.perf_counter()
        y = reference_run(replay, x0, p, period=PERIOD, tf=integ.tf)
        t_ref = time.perf_counter() - t0
        errs = compare(x, y)
        e_fix = compare(x_fixed, y)
        sep = np.linalg.norm(x[FOLLOWER + S_B:FOLLOWER + S_B + 3] - x[LEADER + S_B:LEADER + S_B + 3])
        ok = (max(errs[0], errs[2]) <= BUDGET_POSITION_M and max(errs[1], errs[3]) <= BUDGET_ATTITUDE_RAD)
        rows[name] = errs
        print(f"{name:52s} {integ.tf:5.0f} {integ.step:5.2f} {errs[0]:9.2e} {errs[1]:8.1e} "
              f"{errs[2]:8.1e} {errs[3]:8.1e} | {e_fix[0]:9.2e} {e_fix[1]:8.1e} {w_max:7.3f} "
              f"{sep:7.0f} {'yes' if ok else 'NO':>3s} {t_ref:5.0f}", flush=True)
    return rows


# ------------------------------------------------------------------ cost
def run_cost(repeats=7, steps=200_000):
    scenario = load_scenario("paper_tf600")
    x0 = episode_arrays(scenario)[0]
    p = episode_arrays(scenario)[1]
    u = np.zeros(6)
    dynamics.propagate(x0.copy(), 0.0, H, 1, u, p)
    times = []
    for _ in range(repeats):
        x = x0.copy()
        t0 = time.perf_counter()
        dynamics.propagate(x, 0.0, H, steps, u, p)
        times.append((time.perf_counter() - t0) / steps * 1e6)
    print(f"us per step: best {min(times):.3f}, all " + " ".join(f"{t:.3f}" for t in times))
    return min(times)


# ------------------------------------------------------------------ energy
def orbital_energy(x, off, p, j2=True):
    """v^2/2 - mu/r (+ the J2 potential): conserved by the point-mass (+J2) orbit."""
    b = x[off + S_B:off + S_B + 3]
    v = eci_velocity(x, off)
    r = np.linalg.norm(b)
    e = 0.5 * v @ v - p[layout.P_MU] / r
    if j2:
        e += p[layout.P_MU] * p[layout.P_J2] * p[layout.P_RE] ** 2 / (2 * r**3) * (
            3 * b[2] ** 2 / r**2 - 1)
    return e


def orthonormality(x, off):
    R = x[off + S_R:off + S_R + 9].reshape(3, 3)
    return np.linalg.norm(R.T @ R - np.eye(3))


def total_energy(x, off, p, m_idx, j_idx):
    """Translational + rotational kinetic energy + MacCullagh (point mass + gravity
    gradient) + J2 potential energy of one body (J): exactly conserved without
    control and disturbance."""
    m = p[m_idx]
    J = p[j_idx:j_idx + 9].reshape(3, 3)
    R = x[off + S_R:off + S_R + 9].reshape(3, 3)
    b = x[off + S_B:off + S_B + 3]
    w = x[off + S_OMEGA:off + S_OMEGA + 3]
    v = eci_velocity(x, off)
    mu = p[layout.P_MU]
    q = R.T @ b
    r = np.linalg.norm(b)
    u_grav = -mu * m / r - mu * (r**2 * np.trace(J) - 3 * q @ J @ q) / (2 * r**5)
    u_j2 = m * mu * p[layout.P_J2] * p[layout.P_RE] ** 2 / (2 * r**3) * (3 * b[2] ** 2 / r**2 - 1)
    return 0.5 * m * v @ v + 0.5 * w @ J @ w + u_grav + u_j2


BODY_PARAMS = ((layout.P_LEADER_M, layout.P_LEADER_J), (layout.P_FOLLOWER_M, layout.P_FOLLOWER_J))


def run_orbits(n_orbits=10.0, h=H, conservative=False, quiet=False):
    """Zero-control run of ``n_orbits`` leader orbits from the paper initial state.

    ``conservative``: disturbance off and the follower started at the rate the
    disturbance spins it up to (4.56 rad/s, generic axis), so that each body's total
    energy (:func:`total_energy`) must be conserved; its drift is the scheme's.
    Returns the final state.
    """
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    x = episode_arrays(scenario)[0]
    if conservative:
        p[layout.P_DIST_SCALE] = 0.0
        axis = np.array([0.3, -0.5, 0.81])
        x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3] = 4.56 * axis / np.linalg.norm(axis)
    a = scenario.leader.orbit.a
    period = 2 * math.pi * math.sqrt(a**3 / p[layout.P_MU])
    n_sub = int(round(PERIOD / h))
    n_ctrl = int(n_orbits * period / PERIOD)
    bodies = (("leader", LEADER), ("follower", FOLLOWER))
    e0 = [orbital_energy(x, off, p) for _, off in bodies]
    et0 = [total_energy(x, off, p, *BODY_PARAMS[i]) for i, (_, off) in enumerate(bodies)]
    if not quiet:
        print(f"orbit period {period:.1f} s, {n_orbits} orbits = {n_ctrl} control periods, "
              f"{n_ctrl * n_sub} steps of {h} s; disturbance "
              f"{'OFF, follower spun up at t = 0' if conservative else 'on'}")
    u = np.zeros(6)
    t0 = time.perf_counter()
    worst = [0.0, 0.0]
    worst_t = [0.0, 0.0]
    chunk = 1000  # control periods between energy samples
    k = 0
    while k < n_ctrl:
        n = min(chunk, n_ctrl - k)
        dynamics.propagate(x, k * PERIOD, h, n_sub * n, u, p)  # u constant (zero): one call
        k += n
        for i, (_, off) in enumerate(bodies):
            e = orbital_energy(x, off, p)
            worst[i] = max(worst[i], abs(e - e0[i]) / abs(e0[i])) if np.isfinite(e) else np.inf
            et = total_energy(x, off, p, *BODY_PARAMS[i])
            worst_t[i] = (max(worst_t[i], abs(et - et0[i]) / abs(et0[i])) if np.isfinite(et)
                          else np.inf)
    wall = time.perf_counter() - t0
    if quiet:
        return x
    for i, (name, off) in enumerate(bodies):
        e1 = orbital_energy(x, off, p)
        et1 = total_energy(x, off, p, *BODY_PARAMS[i])
        v = np.linalg.norm(eci_velocity(x, off))
        w = np.linalg.norm(x[off + S_OMEGA:off + S_OMEGA + 3])
        print(f"{name:9s} orbital energy v^2/2 - mu/r + U_J2: E0 {e0[i]:.12e} E1 {e1:.12e} "
              f"rel change {abs(e1 - e0[i]) / abs(e0[i]):.2e} (max over run {worst[i]:.2e})\n"
              f"{'':9s} total energy (incl. rotation, gradient): rel change "
              f"{abs(et1 - et0[i]) / abs(et0[i]):.2e} (max {worst_t[i]:.2e}); |v| {v:.1f} m/s; "
              f"|Omega| {w:.3f} rad/s; ||R^T R - I|| {orthonormality(x, off):.1e}")
    print(f"wall {wall:.1f} s")
    return x


def run_orbits_convergence(n_orbits=10.0, conservative=False):
    """Self-convergence: the same run at h and h/2; for a 4th-order scheme the error
    at h is about 16/15 of the difference."""
    xa = run_orbits(n_orbits, H, conservative, quiet=True)
    xb = run_orbits(n_orbits, H / 2, conservative, quiet=True)
    for name, off in (("leader", LEADER), ("follower", FOLLOWER)):
        db = np.linalg.norm(xa[off + S_B:off + S_B + 3] - xb[off + S_B:off + S_B + 3])
        att = rotation_angle(xa[off + S_R:off + S_R + 9].reshape(3, 3),
                             xb[off + S_R:off + S_R + 9].reshape(3, 3))
        print(f"{name:9s} h = {H} vs h = {H / 2} after {n_orbits} orbits: position {db:.3e} m, "
              f"attitude {att:.3e} rad")


# ------------------------------------------------------------------ free body
def _free_params(J):
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    p[layout.P_MU] = 0.0  # no gravity, no gradient, no J2
    p[layout.P_DIST_SCALE] = 0.0
    for base, inv in ((layout.P_LEADER_J, layout.P_LEADER_JINV),
                      (layout.P_FOLLOWER_J, layout.P_FOLLOWER_JINV)):
        p[base:base + 9] = J.ravel()
        p[inv:inv + 9] = np.linalg.inv(J).ravel()
    return p


def _free_state(rng, omega_norm):
    x = np.zeros(36)
    for off in (LEADER, FOLLOWER):
        Q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        Q *= np.sign(np.linalg.det(Q))
        x[off + S_R:off + S_R + 9] = Q.ravel()
        x[off + S_B:off + S_B + 3] = [7e6, 0.0, 0.0]
        w = rng.normal(size=3)
        x[off + S_OMEGA:off + S_OMEGA + 3] = omega_norm * w / np.linalg.norm(w)
        v_eci = np.array([0.0, 1.0, 0.0])
        x[off + S_VEL:off + S_VEL + 3] = v_eci if ECI_VELOCITY else Q.T @ v_eci
    return x


def run_freebody():
    """Energy and angular momentum of a torque-free body (leader-like inertia, and an
    asymmetric one with products of inertia) over 600 s at h = 0.1 s."""
    J_leader = np.diag([4.85, 5.10, 4.76])
    J_asym = np.array([[3.0, 0.2, -0.1], [0.2, 4.5, 0.3], [-0.1, 0.3, 6.0]])
    for label, J in (("leader inertia", J_leader), ("asymmetric", J_asym)):
        for w in (0.05, 0.5, 2.0, 5.0):
            p = _free_params(J)
            x = _free_state(np.random.default_rng(7), w)

            def inv(s):
                R = s[FOLLOWER + S_R:FOLLOWER + S_R + 9].reshape(3, 3)
                om = s[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3]
                return 0.5 * om @ J @ om, R @ J @ om

            E0, H0 = inv(x)
            xf = x.copy()
            dynamics.propagate(x, 0.0, H, 6000, np.zeros(6), p)
            dynamics.propagate(xf, 0.0, H / 64, 6000 * 64, np.zeros(6), p)  # converged
            E1, H1 = inv(x)
            att = rotation_angle(x[FOLLOWER + S_R:FOLLOWER + S_R + 9].reshape(3, 3),
                                 xf[FOLLOWER + S_R:FOLLOWER + S_R + 9].reshape(3, 3))
            print(f"{label:15s} |Omega| {w:4.2f}  |Omega| h {w * H:5.3f}: dE/E {abs(E1 - E0) / E0:.1e}"
                  f"  |dH|/|H| {np.linalg.norm(H1 - H0) / np.linalg.norm(H0):.1e}"
                  f"  attitude vs h/64 {att:.1e} rad")


# ------------------------------------------------------------------ spin-rate sweep
def run_rates(with_reference=(1.0, 2.0, 5.0)):
    """Paper initial state with the follower's initial rate set to w (rad/s) about a
    fixed generic body axis, zero control (disturbance on), 600 s: errors at h = 0.1 s
    as a function of ||Omega|| h, estimated by the same scheme at h/64 (finer than any
    sub-step of the h run up to 20 rad/s; a 4th-order error shrinks by > 1e4) and, for
    the rates in
    ``with_reference``, by DOP853 (slow at high rates: the reference's R rotates)."""
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    axis = np.array([0.3, -0.5, 0.81])
    axis /= np.linalg.norm(axis)
    control = CASES["zero control"]
    print(f"{'|Omega|':>8s} {'|Om|h':>6s} {'pos m (h/64)':>12s} {'att rad (h/64)':>14s} "
          f"{'pos m (DOP853)':>14s} {'att rad (DOP853)':>16s}")
    for w in (0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0):
        x0 = episode_arrays(scenario)[0]
        x0[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3] = w * axis
        x = fast_run(control, x0, p)
        xq = fast_run(control, x0, p, h=H / 64)
        e_self = compare(x, xq)
        n = dynamics.substeps(x0, H) if hasattr(dynamics, "substeps") else 1
        line = f"{w:8.2f} {w * H:6.3f} {e_self[0]:12.3e} {e_self[1]:14.3e}"
        if w in with_reference:
            e_ref = compare(x, reference_run(control, x0, p))
            line += f" {e_ref[0]:14.3e} {e_ref[1]:16.3e}"
        else:
            line += f" {'':14s} {'':16s}"
        print(line + f"  sub-steps at t=0: {n}", flush=True)


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "cases"
    if what == "cases":
        run_cases(extra="--all" in sys.argv)
    elif what == "cost":
        run_cost()
    elif what == "orbits":
        n = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
        run_orbits(n)
        run_orbits(n, conservative=True)
        if ECI_VELOCITY:  # the old scheme's follower leaves: nothing to converge
            run_orbits_convergence(n)
    elif what == "freebody":
        run_freebody()
    elif what == "rates":
        run_rates()
    elif what == "budget":
        run_budget(sys.argv[2:])
    else:
        raise SystemExit(__doc__)
