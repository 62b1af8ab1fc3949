"""Physical lower bounds on the control effort of the paper case (docs/reproduction.md §3).

No controller can spend less than these, whatever its gains: they follow from the
momentum balances of the truth model (docs/model.md §3) and the disturbance of Eq. 68-69,
evaluated along the leader's free motion, which is the follower's desired motion once it
holds the target (h = h_f). They need one zero-control simulation of the scenario (the leader
does not depend on the follower), sampled every ``BoundSettings.sample_period_s``.

**Torque: holding attitude.** In ECI the follower's angular momentum H = R J Ω obeys
dH/dt = R (M_g + τ_c + τ_d) (Eq. 17), so over any window [t₁, t_f]

    ∫‖τ_c‖ dt ≥ ‖∫ R τ_c dt‖ = ‖H(t_f) − H(t₁) − ∫ R (M_g + τ_d) dt‖.

A follower that *holds* the target over the window has R = R⁰, Ω = Ω⁰ and b = b⁰ + R⁰ p_f
(Q = I, ω̃ = 0), all known from the leader alone. With those the right side is the **hold
bound** B_τ(t₁) (:meth:`EffortBounds.hold_bound`).

Before t₁ the attitude is unknown, but the follower must still get from rest, H(0), to the
held H_d(t₁) and turn through the angle φ(t₁) between R(0) and R⁰(t₁), against at most
e(t₁) = ∫_0^{t₁}(‖τ_d‖ + M̄_g) dt of external torque impulse (M̄_g = 3μ(λ_max − λ_min)/(2r³)
bounds the gravity-gradient torque at any attitude). Turning through φ in t₁ needs a rate,
hence a momentum, of at least φ/t₁ · λ_min somewhere in between (∫‖Ω‖ dt ≥ φ and
‖Ω‖ ≤ ‖H‖/λ_min), which must be gained from H(0) and then brought to H_d(t₁). The **slew
bound** is

    B_s(t₁) = max(0, ‖H_d(t₁) − H(0)‖ − e,  2 λ_min φ/t₁ − ‖H_d(t₁)‖ − ‖H(0)‖ − e)

(:meth:`EffortBounds.slew_bound`), and a run that holds the target from t₁ on spends at least
T(t₁) = B_s(t₁) + B_τ(t₁) in all (:meth:`EffortBounds.total_bound`). A real controller holds
only to within ‖Θ̃‖ ≤ θ̄, ‖ω̃‖ ≤ w̄; each method takes θ̄ and w̄ and lowers its bound by what
that allows: ‖H − H_d‖ ≤ ‖J‖(w̄ + 2θ̄ max‖Ω⁰‖) at each end, ‖R − R⁰‖ ≤ θ̄ inside the integral
(θ̄ ∫‖M_g + τ_d‖ dt), and φ − θ̄ for the angle.

The exact torque of perfect holding, τ_req = J Ω̇⁰ − (J Ω⁰) × Ω⁰ − M_g − τ_d (body axes, with
J⁰ Ω̇⁰ = (J⁰ Ω⁰) × Ω⁰ + M_g⁰ for the leader), gives the **hold cost** C_τ(t₁) = ∫‖τ_req‖ dt ≥
B_τ(t₁): what an ideal controller that tracked exactly from t₁ would spend.

**Force: Δv.** In ECI the relative velocity w = v − v⁰ obeys
dw/dt = g(b) − g(b⁰) + R (φ_c + φ_d) / m (point mass and J2; the second-order gravity
force terms are below 1e-12 m/s² here and neglected), so over the whole flight

    Δv = ∫‖φ_c‖/m dt ≥ ‖w(t_f) − w(0)‖ − ∫‖φ_d‖/m dt − X_max ∫ G(t) dt,

with w(0) = R⁰(Ẋ + Ω⁰ × X) from Table 2, w(t_f) = R⁰ (Ω⁰ × p_f) at the target, G(t) a bound
of the gravity gradient ‖∂g/∂b‖ at the leader (2μ/r³ plus the J2 part, numerically) and
X_max the largest separation flown (``BoundSettings.range_factor`` · ‖X(0)‖; :func:`run_check`
checks that a run stays inside it). This is :attr:`EffortBounds.delta_v_bound`. A run's
end-state errors loosen it by ‖ν̃(t_f)‖ + max‖Ω⁰‖ ‖a(t_f)‖ (:meth:`EffortBounds.end_slack`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from prox_env.scenario.config import Scenario, apply_overrides
from prox_env.physics import lie
from prox_env.physics.dynamics import disturbance, gravity_wrench, j2_acceleration
from prox_env.scenario.derived import leader_initial_rate, leader_initial_state, table2_velocities
from prox_env.task.sim import simulate
from prox_env.scenario.validation import Section, real, vector

__all__ = ["BoundSettings", "EffortBounds", "effort_bounds", "run_check"]


@dataclass(frozen=True)
class BoundSettings(Section):
    """How the effort bounds are evaluated (docs/reproduction.md §3)."""

    _PATH: ClassVar[str] = "bounds"

    #: Sampling period (s) of the leader's free motion and of the time integrals
    #: (trapezoidal rule); a whole multiple of ``integration.dt``, in [1e-3, 10].
    sample_period_s: float = 1.0
    #: X_max = range_factor · max(‖X(0)‖, ‖p_f‖): the largest separation (m) a controller
    #: is assumed to fly, in the Δv bound's gravity term, in [1, 1000]. The paper runs
    #: first drift out to about 1.06 ‖X(0)‖; 2 leaves room (the term is ~0.05 m/s).
    range_factor: float = 2.0
    #: A run "holds" the target from the first control time after which its attitude error
    #: ‖Θ̃‖ stays at or below this (deg) to t_f (:func:`run_check`), in (0, 180].
    hold_tolerance_deg: float = 1.0
    #: Hold starts t₁ (s) at which the hold bound, slew bound and hold cost are tabulated
    #: (those at or beyond t_f are skipped), each in [0, 1e7].
    hold_starts_s: tuple[float, ...] = (0.0, 150.0, 300.0, 450.0, 600.0, 900.0, 1200.0,
                                        1500.0)

    def __post_init__(self) -> None:
        self._norm("sample_period_s", real, (">=", 1e-3), ("<=", 10.0))
        self._norm("range_factor", real, (">=", 1.0), ("<=", 1e3))
        self._norm("hold_tolerance_deg", real, (">", 0.0), ("<=", 180.0))
        self._norm("hold_starts_s", vector, len(self.hold_starts_s), (">=", 0.0), ("<=", 1e7))


def _cumulative(t, y):
    """∫_0^t y dt (trapezoidal) at every sample; first row 0."""
    dt = np.diff(t).reshape((-1,) + (1,) * (y.ndim - 1))
    inc = 0.5 * (y[1:] + y[:-1]) * dt
    return np.concatenate([np.zeros_like(y[:1]), np.cumsum(inc, axis=0)])


def _gravity_gradient_norm(b, c) -> float:
    """A bound of ‖∂g/∂b‖₂ (1/s²) at ECI position ``b``: 2μ/r³ (point mass, exact) plus the
    spectral norm of the J2 acceleration's Jacobian (central differences, 10 m)."""
    r = float(np.linalg.norm(b))
    h = 10.0
    jac = np.empty((3, 3))
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        ap = np.array(j2_acceleration(*(b + e), c.mu, c.j2, c.r_earth))
        am = np.array(j2_acceleration(*(b - e), c.mu, c.j2, c.r_earth))
        jac[:, i] = (ap - am) / (2 * h)
    return 2.0 * c.mu / r ** 3 + float(np.linalg.norm(jac, 2))


class EffortBounds:
    """The effort bounds of one scenario over [0, t_f] (module docstring); build with
    :func:`effort_bounds`. Times t₁ are rounded up to the next sample (a shorter window,
    so the bounds stay valid)."""

    def __init__(self, scenario: Scenario, settings: BoundSettings | None = None):
        self.settings = settings = settings or BoundSettings()
        c = scenario.constants
        s = apply_overrides(scenario, {"integration.control_period": settings.sample_period_s})
        traj = simulate(s)  # zero control: the leader is the same whatever the follower does
        t, R0, b0, W0 = traj.t, traj.leader_R, traj.leader_b, traj.leader_xi[:, :3]
        self.t, self.tf = t, float(scenario.integration.tf)
        n = t.size
        J = np.asarray(scenario.follower.inertia_true, dtype=float)
        J0 = np.asarray(scenario.leader.inertia, dtype=float)
        m, m0 = float(scenario.follower.mass_true), float(scenario.leader.mass)
        p_f = np.asarray(scenario.target.position, dtype=float)
        dist = scenario.disturbance
        k = dist.scale if dist.enabled else 0.0
        k_tau, k_phi = k * dist.torque_scale, k * dist.force_scale
        gg = scenario.perturbations.gravity_gradient

        tau_d, phi_d = np.empty((n, 3)), np.empty((n, 3))
        M_g, tau_req = np.empty((n, 3)), np.empty((n, 3))
        for i in range(n):
            d = disturbance(t[i] + dist.phase, dist.period_fast_s, dist.period_slow_s)
            tau_d[i] = k_tau * np.asarray(d[:3])
            phi_d[i] = k_phi * np.asarray(d[3:])
            px, py, pz = R0[i].T @ (b0[i] + R0[i] @ p_f)  # the held follower (Eq. 5)
            M_g[i] = gravity_wrench(px, py, pz, J.ravel(), m, c.mu, gg)[:3]
            qx, qy, qz = R0[i].T @ b0[i]
            M_g0 = np.asarray(gravity_wrench(qx, qy, qz, J0.ravel(), m0, c.mu, gg)[:3])
            w = W0[i]
            w_dot = np.linalg.solve(J0, np.cross(J0 @ w, w) + M_g0)  # the leader's Euler eq.
            tau_req[i] = J @ w_dot - np.cross(J @ w, w) - M_g[i] - tau_d[i]

        self._H_d = np.einsum("nij,jk,nk->ni", R0, J, W0)  # ECI, the held follower
        self._ext = _cumulative(t, np.einsum("nij,nj->ni", R0, M_g + tau_d))
        self._cost = _cumulative(t, np.linalg.norm(tau_req, axis=1))
        lam = np.linalg.eigvalsh(0.5 * (J + J.T))
        r = np.linalg.norm(b0, axis=1)
        mg_bar = 1.5 * c.mu * (lam[-1] - lam[0]) / r ** 3 if gg else np.zeros(n)
        self._slew_ext = _cumulative(t, np.linalg.norm(tau_d, axis=1) + mg_bar)
        self.external_torque_integral = float(
            _cumulative(t, np.linalg.norm(M_g + tau_d, axis=1))[-1])
        R_f0, W_f0 = traj.follower_R[0], traj.follower_xi[0, :3]
        self._H0 = R_f0 @ J @ W_f0
        self._phi = np.array([np.linalg.norm(lie.log_so3(R_f0.T @ R)) for R in R0])
        self.min_inertia = float(lam[0])
        self.disturbance_torque_impulse = float(np.linalg.norm(_cumulative(t, tau_d)[-1]))
        self.disturbance_torque_integral = float(
            _cumulative(t, np.linalg.norm(tau_d, axis=1))[-1])
        self.final_angular_momentum = float(np.linalg.norm(self._H_d[-1]))
        self.max_leader_rate = float(np.linalg.norm(W0, axis=1).max())
        self.inertia_norm = float(np.linalg.norm(J, 2))

        # Δv: relative velocity change less what the disturbance and gravity can provide
        Rs, bs, vs = leader_initial_state(scenario)
        rel = scenario.initial_relative
        X = np.asarray(rel.position, dtype=float)
        X_dot, omega_L = table2_velocities(scenario, X, rel.velocity, rel.angular_velocity,
                                           Rs, bs, vs)
        w_start = Rs @ (X_dot + np.cross(leader_initial_rate(scenario, omega_L), X))
        w_end = R0[-1] @ np.cross(W0[-1], p_f)
        self.relative_velocity_change = float(np.linalg.norm(w_end - w_start))
        self.disturbance_delta_v = float(_cumulative(t, np.linalg.norm(phi_d, axis=1))[-1] / m)
        self.x_max = settings.range_factor * max(float(np.linalg.norm(X)),
                                                 float(np.linalg.norm(p_f)))
        grad = np.array([_gravity_gradient_norm(b, c) for b in b0])
        self.gravity_delta_v = float(_cumulative(t, grad)[-1] * self.x_max)
        self.delta_v_bound = max(0.0, self.relative_velocity_change - self.disturbance_delta_v
                                 - self.gravity_delta_v)

    # --- torque -------------------------------------------------------------------------

    def _index(self, t1: float) -> int:
        i = int(np.searchsorted(self.t, float(t1) - 1e-9))
        return min(i, self.t.size - 1)

    def _end_slack(self, theta: float, omega: float) -> float:
        """‖J‖(w̄ + 2θ̄ max‖Ω⁰‖): how far H can be from H_d at one end of a hold."""
        return self.inertia_norm * (omega + 2.0 * theta * self.max_leader_rate)

    def hold_bound(self, t1: float, theta_max_rad: float = 0.0,
                   omega_max_radps: float = 0.0) -> float:
        """B_τ(t₁) (N·m·s): the torque impulse holding the target over [t₁, t_f] needs,
        lowered for a hold to within θ̄ = ``theta_max_rad``, w̄ = ``omega_max_radps``."""
        i = self._index(t1)
        b = float(np.linalg.norm(self._H_d[-1] - self._H_d[i] - (self._ext[-1] - self._ext[i])))
        return b - 2.0 * self._end_slack(theta_max_rad, omega_max_radps) \
            - theta_max_rad * self.external_torque_integral

    def hold_cost(self, t1: float) -> float:
        """C_τ(t₁) (N·m·s): ∫‖τ_req‖ dt over [t₁, t_f], the torque of perfect holding."""
        i = self._index(t1)
        return float(self._cost[-1] - self._cost[i])

    def slew_bound(self, t1: float, theta_max_rad: float = 0.0,
                   omega_max_radps: float = 0.0) -> float:
        """B_s(t₁) (N·m·s): the least torque impulse over [0, t₁] that brings the follower from
        its initial state to the held attitude and momentum at t₁ (to within θ̄, w̄),
        whatever it does meanwhile."""
        i = self._index(t1)
        e = float(self._slew_ext[i])
        dh = self._end_slack(theta_max_rad, omega_max_radps)
        h_d, h_0 = float(np.linalg.norm(self._H_d[i])), float(np.linalg.norm(self._H0))
        momentum = float(np.linalg.norm(self._H_d[i] - self._H0)) - dh - e
        t, angle = float(self.t[i]), max(0.0, float(self._phi[i]) - theta_max_rad)
        if t == 0.0:  # holding from t = 0 needs R(0) = R⁰(0): impossible unless it already is
            return math.inf if angle > 0.0 else max(0.0, momentum)
        turn = 2.0 * self.min_inertia * angle / t - h_d - dh - h_0 - e
        return max(0.0, momentum, turn)

    def total_bound(self, t1: float, theta_max_rad: float = 0.0,
                    omega_max_radps: float = 0.0) -> float:
        """T(t₁) = B_s(t₁) + B_τ(t₁) (N·m·s): the least ∫_0^{t_f}‖τ_c‖ dt of a run that holds
        the target from t₁ on (to within θ̄, w̄)."""
        return (self.slew_bound(t1, theta_max_rad, omega_max_radps)
                + self.hold_bound(t1, theta_max_rad, omega_max_radps))

    def turn_angle(self, t1: float) -> float:
        """φ(t₁) (rad): the angle between the follower's initial attitude and R⁰(t₁)."""
        return float(self._phi[self._index(t1)])

    def hold_start_for(self, effort_Nms: float, step_s: float = 10.0,
                       theta_max_rad: float = 0.0, omega_max_radps: float = 0.0):
        """The first hold start t₁ on a grid of ``step_s`` with T(t₁) ≤ ``effort_Nms`` (holding
        to within θ̄, w̄): a run that spends ``effort_Nms`` in all cannot have held the target
        from any earlier grid time. 0.0 if T(0) ≤ effort; None if no t₁ < t_f qualifies."""
        for t1 in np.arange(0.0, self.tf, step_s):
            if self.total_bound(t1, theta_max_rad, omega_max_radps) <= effort_Nms:
                return float(t1)
        return None

    # --- force --------------------------------------------------------------------------

    def end_slack(self, metrics: dict) -> float:
        """How much a run's terminal errors loosen the Δv bound (m/s): ‖ν̃(t_f)‖ +
        max‖Ω⁰‖ ‖a(t_f)‖."""
        return float(metrics["vel_err_mps"] + self.max_leader_rate * metrics["pos_err_m"])

    def to_dict(self) -> dict:
        """The figures as a JSON-ready dict (SI units; curve at ``hold_starts_s``)."""
        curve = [{"t1_s": float(t1), "hold_bound_Nms": self.hold_bound(t1),
                  "slew_bound_Nms": self.slew_bound(t1), "total_bound_Nms": self.total_bound(t1),
                  "hold_cost_Nms": self.hold_cost(t1), "turn_angle_rad": self.turn_angle(t1)}
                 for t1 in sorted(set(self.settings.hold_starts_s)) if t1 < self.tf]
        return {
            "tf_s": self.tf,
            "torque_hold_bound_Nms": self.hold_bound(0.0),
            "torque_hold_cost_Nms": self.hold_cost(0.0),
            "torque_curve": curve,
            "disturbance_torque_impulse_Nms": self.disturbance_torque_impulse,
            "disturbance_torque_integral_Nms": self.disturbance_torque_integral,
            "final_angular_momentum_Nms": self.final_angular_momentum,
            "delta_v_bound_mps": self.delta_v_bound,
            "delta_v_terms": {"relative_velocity_change_mps": self.relative_velocity_change,
                              "disturbance_mps": self.disturbance_delta_v,
                              "gravity_mps": self.gravity_delta_v, "x_max_m": self.x_max},
            "max_leader_rate_radps": self.max_leader_rate,
            "sample_period_s": float(self.settings.sample_period_s),
        }


def effort_bounds(scenario: Scenario, settings: BoundSettings | None = None) -> EffortBounds:
    """The :class:`EffortBounds` of ``scenario`` (one zero-control simulation)."""
    return EffortBounds(scenario, settings)


def run_check(bounds: EffortBounds, traj) -> dict:
    """A simulated run against the bounds (SI; JSON-ready). The run holds from ``t_hold_s``,
    the first control time from which ‖Θ̃‖ ≤ ``hold_tolerance_deg`` up to t_f (None: never),
    to within θ̄ = ``theta_max_rad`` and w̄ = ``omega_max_radps`` (maxima over the hold).

    * ``torque_hold_Nms``: its ∫‖τ_c‖ dt over [t_hold, t_f] (applied torque, exact sums),
      against ``hold_bound_Nms`` (B_τ(t_hold) for a hold to within θ̄, w̄);
    * ``torque_total_Nms`` (the Table 3 index) against ``total_bound_Nms`` (T(t_hold));
    * ``delta_v_mps`` against ``delta_v_bound_mps`` − ``end_slack_mps``, with
      ``max_range_m`` (the largest ‖X‖ flown) ≤ ``x_max_m`` the bound's assumption;
    * ``respects``: all three hold (None when the run never holds).
    """
    t = np.asarray(traj.t, dtype=float)
    period = float(t[1] - t[0])
    theta = np.linalg.norm(traj.eta[:, :3], axis=1)
    inside = theta <= np.radians(bounds.settings.hold_tolerance_deg)
    tau = np.linalg.norm(traj.u_applied[:-1, :3], axis=1) * period  # row k held over [t_k, t_k+1)
    X = np.einsum("nji,nj->ni", traj.leader_R, traj.follower_b - traj.leader_b)
    out = {"t_hold_s": None, "theta_max_rad": None, "omega_max_radps": None,
           "torque_hold_Nms": None, "hold_bound_Nms": None, "slew_bound_Nms": None,
           "total_bound_Nms": None, "torque_total_Nms": float(tau.sum()),
           "delta_v_mps": float(traj.metrics["delta_v_mps"]),
           "delta_v_bound_mps": bounds.delta_v_bound,
           "end_slack_mps": bounds.end_slack(traj.metrics),
           "max_range_m": float(np.linalg.norm(X, axis=1).max()), "x_max_m": bounds.x_max,
           "respects": None}
    dv_ok = (out["delta_v_mps"] >= bounds.delta_v_bound - out["end_slack_mps"]
             and out["max_range_m"] <= bounds.x_max)
    if not inside[-1]:
        return out
    outside = np.flatnonzero(~inside)
    k = 0 if outside.size == 0 else int(outside[-1]) + 1
    t_hold = float(t[k])
    theta_max = float(theta[k:].max())
    omega_max = float(np.linalg.norm(traj.xi_rel[k:, :3], axis=1).max())
    i = bounds._index(t_hold)  # the bound's window starts at the next sample: a sub-window
    k_b = int(np.searchsorted(t, bounds.t[i] - 1e-9))
    out.update(t_hold_s=round(t_hold, 9), theta_max_rad=theta_max, omega_max_radps=omega_max,
               torque_hold_Nms=float(tau[k_b:].sum()),
               hold_bound_Nms=bounds.hold_bound(t_hold, theta_max, omega_max),
               slew_bound_Nms=bounds.slew_bound(t_hold, theta_max, omega_max),
               total_bound_Nms=bounds.total_bound(t_hold, theta_max, omega_max))
    out["respects"] = bool(out["torque_hold_Nms"] >= out["hold_bound_Nms"]
                           and out["torque_total_Nms"] >= out["total_bound_Nms"]
                           and dv_ok)
    return out
