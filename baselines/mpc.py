"""Model-predictive control: the minimum-fuel cone program of :mod:`.optimal`, re-planned
from the measured state with the nominal model (docs/model.md §10.6).

At every re-plan (each ``replan_period_s``, at least the control period) the controller
reads the :class:`~prox_env.physics.relative.ControlSnapshot` and solves, over a shrinking horizon
[t, t_f], the program of :func:`.optimal.solve_min_fuel`:

* the state z = [r; ṙ] of the follower relative to the leader (ECI) from the snapshot:
  R⁰ = R Qᵀ, r = R⁰ X, ṙ = R ν − R⁰ ν⁰;
* the dynamics linearised along the leader's orbit, which the controller predicts once per
  episode from the first snapshot with the leader's known dynamics (the truth model of an
  uncontrolled, undisturbed rigid body: what TSMC knows, Assumption 2), discretised for a
  force held over each interval: the first interval is the re-plan period (the command
  actually flown), the rest a fixed grid of ``node_spacing_s`` ending at t_f;
* the NOMINAL mass (the true one is unknown) and a force ball of ``force_fraction`` φ_max
  (the margin absorbs the ±10 % mass error and keeps the body box unsaturated whatever the
  attitude);
* the terminal state at t_f, the hold point p_f in the tumbling leader's axes, as an
  elastic (exact-penalty) terminal cost, so that the program stays feasible when the
  remaining time is too short to arrive exactly; the keep-out sphere by half-spaces
  linearised about the previous plan (successive convexification carried across
  re-plans: the previous solution is the next linearisation point).

The force of the first interval is held in ECI (body force Rᵀ φ at each control step) until
the next re-plan. The torque is AVFTC's rotational law (Eq. 53-55 for the τ half), fed the
rotational error only: its translational estimates k̂₂, ĉ₂ adapt on s_φ, which the MPC does
not drive to AVFTC's surface, so they are kept still by giving the law β̃ = ν̃ = 0 (the τ
half of Eq. 53-55 reads Θ̃, ω̃, k̂₁, ĉ₁ only, so the torque is unchanged).

Not batched in the vector env (each row would need its own cone program): ``campaign``
runs it through single envs.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from prox_env.extras import require
from prox_env.physics.layout import (FOLLOWER, LEADER, P_DIST_SCALE, S_B, S_OMEGA, S_R, S_V,
                                     STATE_SIZE)
from prox_env.physics.relative import ControlSnapshot
from prox_env.scenario.config import Scenario
from prox_env.scenario.derived import pack_params
from prox_env.scenario.validation import Section, integer, real

from .avftc import AVFTC
from .optimal import (DEFAULT_KEEP_OUT_RADIUS, ConeSolution, Discretisation,
                      discretise, gravity_jacobian, keep_out_halfspaces, leader_ephemeris,
                      min_separation, node_grid, solve_min_fuel)


@dataclass(frozen=True)
class MPCSettings(Section):
    """The ``mpc`` controller (``controllers.mpc``), docs/model.md §10.6."""

    _PATH: ClassVar[str] = "controllers.mpc"

    #: Re-plan period (s): the cone program is solved this often and its first force held
    #: in between (rounded up to a whole number of control periods, at least one). In [0.01, 600].
    replan_period_s: float = 1.0
    #: Spacing (s) of the plan's grid after its first interval (the grid is fixed in time
    #: and ends at t_f: the horizon shrinks). In [0.1, 600].
    node_spacing_s: float = 10.0
    #: Arrival lead (s): the plans end at t_f − this (the "t_f" of this docstring and of
    #: docs/model.md §10.6 is then that arrival time) and the force is zero after it; 0:
    #: arrive at the episode's t_f. A teacher of the guidance env's approach sets it to the
    #: env's ``guidance.capture_lead_s``, so that its plan arrives before the base law's
    #: forced hand-over. In [0, 1e6], less than the episode's t_f.
    arrival_lead_s: float = 0.0
    #: Minimum horizon H (s) of a re-plan: when less than H is left to the planned arrival
    #: (t_f − ``arrival_lead_s``), the plan instead arrives at t + H (at the first leader
    #: ephemeris point at or after it, at most the episode's t_f), so that a state that is
    #: late or slow is still flown to the hold point after the nominal arrival instead of
    #: coasting (a receding horizon: the arrival moves on with t). A teacher for clones
    #: that arrive late (the guidance env's approach). 0: off (the plans end at the
    #: nominal arrival and the force is zero after it). In [0, 1e6].
    min_horizon_s: float = 0.0
    #: Overrun horizon (s): at the first re-plan at or after the planned arrival (the
    #: nominal one, t_f − ``arrival_lead_s``, or a later one set by this), the arrival
    #: moves to t + this (an ephemeris point, at most the episode's t_f) and stays there:
    #: a state that has not arrived gets one more window of this length to fly to the hold
    #: point, while the plans of a state that is on time are those of the plain MPC. 0: off.
    #: In [0, 1e6].
    overrun_horizon_s: float = 0.0
    #: The plan's force bound as a fraction κ of φ_max: ‖φ‖ ≤ κ φ_max (a ball, so feasible in
    #: any attitude); 1 − κ is the authority kept for the unknown true mass. In (0, 1].
    force_fraction: float = 0.85
    #: The bound of the first interval (the command flown now) as a fraction of φ_max:
    #: at least ``force_fraction``, so that the reserve of the later intervals can be spent
    #: when the plant lags the nominal model. In (0, 1].
    first_force_fraction: float = 1.0
    #: Weight w_r (m/s per m) of the elastic terminal position cost w_r ‖r(t_f) − r_f‖.
    #: In (0, 1e6].
    terminal_position_weight: float = 20.0
    #: Weight w_v (m/s per m/s) of the elastic terminal velocity cost w_v ‖ṙ(t_f) − ṙ_f‖.
    #: In (0, 1e6].
    terminal_velocity_weight: float = 20.0
    #: Radius (m) of the keep-out sphere the plans avoid: the env's default
    #: ``keep_out_radius``. A controller reads the scenario, not the env's options, so an
    #: env with another radius needs this set to match. In [0, 1e4].
    keep_out_radius_m: float = DEFAULT_KEEP_OUT_RADIUS
    #: Margin (m) added to the sphere in the half-spaces. In [0, 100].
    keep_out_margin_m: float = 0.25
    #: Distance (m) from the sphere within which a predicted point gets a half-space. In [0, 1e4].
    keep_out_activation_m: float = 3.0
    #: Cost (m/s per m) of violating a linearised keep-out half-space (elastic: the
    #: program stays feasible whatever the linearisation). In (0, 1e6].
    keep_out_penalty: float = 100.0
    #: Extra solves of one re-plan when its plan still enters the sphere. In [0, 20].
    max_keep_out_iterations: int = 3
    #: The same for the episode's first plan, which starts with no half-space (the later
    #: ones start from the previous plan's). In [0, 50].
    first_keep_out_iterations: int = 6
    #: Weight (s²/m) of the smoothing term ½ Σ Δ_k ‖u_k − u_{k−1}‖² added to the fuel
    #: (u in m/s²); 0: fuel alone. In [0, 1e9].
    smoothing: float = 0.0
    #: Largest RK4 sub-step (s) of the variational equations. In [0.01, 60].
    variational_step_s: float = 1.0
    #: Spacing (s) of the leader ephemeris predicted at the first snapshot. In [0.01, 60].
    ephemeris_step_s: float = 0.5
    #: Clarabel's relative duality-gap tolerance. In [1e-12, 1e-2].
    solver_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        self._norm("replan_period_s", real, (">=", 0.01), ("<=", 600.0))
        self._norm("node_spacing_s", real, (">=", 0.1), ("<=", 600.0))
        self._norm("arrival_lead_s", real, (">=", 0.0), ("<=", 1e6))
        self._norm("min_horizon_s", real, (">=", 0.0), ("<=", 1e6))
        self._norm("overrun_horizon_s", real, (">=", 0.0), ("<=", 1e6))
        self._norm("force_fraction", real, (">", 0.0), ("<=", 1.0))
        self._norm("first_force_fraction", real, (">=", self.force_fraction), ("<=", 1.0))
        for name in ("terminal_position_weight", "terminal_velocity_weight"):
            self._norm(name, real, (">", 0.0), ("<=", 1e6))
        self._norm("keep_out_radius_m", real, (">=", 0.0), ("<=", 1e4))
        self._norm("keep_out_margin_m", real, (">=", 0.0), ("<=", 100.0))
        self._norm("keep_out_activation_m", real, (">=", 0.0), ("<=", 1e4))
        self._norm("keep_out_penalty", real, (">", 0.0), ("<=", 1e6))
        self._norm("max_keep_out_iterations", integer, 0, 20)
        self._norm("first_keep_out_iterations", integer, 0, 50)
        self._norm("smoothing", real, (">=", 0.0), ("<=", 1e9))
        self._norm("variational_step_s", real, (">=", 0.01), ("<=", 60.0))
        self._norm("ephemeris_step_s", real, (">=", 0.01), ("<=", 60.0))
        self._norm("solver_tolerance", real, (">=", 1e-12), ("<=", 1e-2))


class MPC:
    """Shrinking-horizon minimum-fuel MPC (module docstring).

    ``MPC(settings, scenario=...)``; :meth:`from_scenario` reads ``controllers.mpc``. After
    each episode, :attr:`solve_s` lists the solver time of every re-plan and
    :attr:`replan_s` the whole re-plan (discretisation, program, solve).
    """

    name = "mpc"

    def __init__(self, settings: MPCSettings | None = None, *, scenario: Scenario,
                 **overrides):
        require("clarabel", "the mpc controller")
        require("scipy.sparse", "the mpc controller")
        self.settings = s = dataclasses.replace(settings or MPCSettings(), **overrides)
        integ = scenario.integration
        if s.arrival_lead_s >= float(integ.tf):
            from prox_env.scenario.validation import ConfigError
            raise ConfigError(f"controllers.mpc.arrival_lead_s must be less than t_f "
                              f"({float(integ.tf):g} s), got {s.arrival_lead_s:g}")
        self.tf = float(integ.tf) - s.arrival_lead_s  # the plans' (nominal) arrival time
        self.tf_episode = float(integ.tf)
        self.control_period = float(integ.control_period)
        self.dt_max = float(integ.dt)
        n = max(1, math.ceil(s.replan_period_s / self.control_period - 1e-9))
        self.replan_period = n * self.control_period
        self.mass = float(scenario.follower.mass_nominal)
        self.force_max = float(scenario.actuators.force_max)
        self.a_max = s.force_fraction * self.force_max / self.mass
        self.a_first = s.first_force_fraction * self.force_max / self.mass
        self.p_f = np.asarray(scenario.target.position, dtype=float)
        c = scenario.constants
        self._grav = dict(mu=c.mu, j2=c.j2, r_earth=c.r_earth, j2_on=scenario.perturbations.j2)
        # the leader's known dynamics: the truth model's parameters (the follower's are the
        # nominal ones, unused: only the leader block of the prediction is read)
        self._params = pack_params(scenario, follower_inertia=scenario.follower.inertia_nominal,
                                   follower_mass=self.mass, disturbance_phase=0.0)
        self._params[P_DIST_SCALE] = 0.0  # the leader feels no disturbance anyway
        self.attitude = AVFTC.from_scenario(scenario)
        self.reset()

    @property
    def _moves_arrival(self) -> bool:
        """Whether a re-plan may arrive after the nominal arrival (min_horizon_s or
        overrun_horizon_s set)."""
        return self.settings.min_horizon_s > 0.0 or self.settings.overrun_horizon_s > 0.0

    @classmethod
    def from_scenario(cls, scenario: Scenario, **overrides) -> "MPC":
        """The MPC of ``scenario``: ``controllers.mpc`` settings, the nominal mass, the
        limits, t_f and the control period; the attitude law is the scenario's AVFTC."""
        from .settings import controller_section
        settings = controller_section(scenario, "mpc", MPCSettings)
        return cls(settings, scenario=scenario, **overrides)

    def reset(self) -> None:
        """Start a new episode: the leader prediction, the plan and the logs are cleared."""
        self.attitude.reset()
        self._eph = None
        self._grid: Discretisation | None = None
        self._target = None
        self._plan: tuple[np.ndarray, np.ndarray] | None = None  # (node times, u)
        self._force_eci = np.zeros(3)
        self._next_replan = -math.inf
        self._planned_arrival = self.tf  # moved by overrun_horizon_s
        self.solve_s: list[float] = []
        self.replan_s: list[float] = []
        self.failures = 0
        self._last = {"plan_delta_v_mps": math.nan, "plan_terminal_miss_m": math.nan}

    # ------------------------------------------------------------------ the episode
    def _start(self, snap: ControlSnapshot) -> None:
        """Predict the leader from the first snapshot to t_f and discretise the grid."""
        x = np.zeros(STATE_SIZE)
        R0 = snap.R @ snap.Q.T
        for off, R, b, xi in ((LEADER, R0, snap.b - R0 @ snap.X, snap.xi0),
                              (FOLLOWER, snap.R, snap.b, snap.xi)):
            x[off + S_R:off + S_R + 9] = R.ravel()
            x[off + S_B:off + S_B + 3] = b
            x[off + S_OMEGA:off + S_OMEGA + 3] = xi[:3]
            x[off + S_V:off + S_V + 3] = R @ xi[3:]
        s = self.settings
        # when the arrival may move, the plans may end after the nominal one: predict the
        # leader to the episode's t_f (the arrivals are then ephemeris points)
        end = self.tf_episode if self._moves_arrival else self.tf
        self._eph = leader_ephemeris(x, self._params, snap.t, max(end, snap.t + 1e-6),
                                     step=s.ephemeris_step_s, max_dt=self.dt_max)
        self._G = gravity_jacobian(self._eph.b, **self._grav)
        self._target = self._eph.target(self.p_f)
        grid = node_grid(0.0, self.tf, s.node_spacing_s)
        self._m = max(1, int(math.ceil(s.node_spacing_s / s.variational_step_s - 1e-9)))
        self._grid_times = grid
        self._grid = discretise(self._eph, grid, max_step=s.variational_step_s,
                                substeps=self._m, G_eph=self._G, **self._grav)

    def _horizon(self, t: float) -> Discretisation:
        """The plan's intervals from t: the re-plan period, then up to the next grid node,
        then the grid to t_f."""
        first = min(t + self.replan_period, self.tf)
        j = int(np.searchsorted(self._grid_times, first + 1e-6, "left"))
        times = [t, first]
        if j < self._grid_times.size and self._grid_times[j] - first > 1e-6:
            times.append(float(self._grid_times[j]))
        head = discretise(self._eph, np.asarray(times), max_step=self.settings.variational_step_s,
                          substeps=self._m, G_eph=self._G, **self._grav)
        return head.join(self._grid.tail(j)) if j < self._grid_times.size - 1 else head

    def _arrival(self, t: float) -> tuple[float, np.ndarray]:
        """(arrival time, target [r; ṙ] there) of a re-plan at t when the arrival may move
        (``min_horizon_s``, ``overrun_horizon_s``): the nominal arrival (the target at its
        nearest ephemeris point, the same time when t_f, the lead and the ephemeris step
        are whole multiples), or the later of the overrun's arrival and t + H, moved to
        the first ephemeris point at or after it (at most the episode's t_f)."""
        eph, s = self._eph, self.settings
        end = float(eph.t[-1])

        def point(time):  # the first ephemeris point at or after time
            return min(int(np.searchsorted(eph.t, time - 1e-6, "left")), eph.t.size - 1)

        if s.overrun_horizon_s > 0.0 and t >= self._planned_arrival - 1e-9 \
                and self._planned_arrival < end:
            self._planned_arrival = float(eph.t[point(min(t + s.overrun_horizon_s, end))])
        want = min(max(self._planned_arrival, t + s.min_horizon_s), end)
        if want <= self.tf:  # the nominal arrival (at its nearest ephemeris point's pose)
            k = int(np.argmin(np.abs(eph.t - self.tf)))
            return self.tf, eph.target(self.p_f, k)
        k = point(want)
        return float(eph.t[k]), eph.target(self.p_f, k)

    def _horizon_to(self, t: float, arrival: float) -> Discretisation:
        """The plan's intervals from t to a moved ``arrival``: the re-plan
        period, then a grid of ``node_spacing_s`` from there to the arrival."""
        first = min(t + self.replan_period, arrival)
        times = np.concatenate(([t], node_grid(first, arrival, self.settings.node_spacing_s)))
        if times.size > 2 and times[1] - times[0] <= 1e-9:
            times = times[1:]
        return discretise(self._eph, times, max_step=self.settings.variational_step_s,
                          substeps=self._m, G_eph=self._G, **self._grav)

    def _guess(self, disc: Discretisation, z0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The previous plan's accelerations at the new intervals, and the path they give."""
        times, u_prev = self._plan
        idx = np.clip(np.searchsorted(times, disc.node_times[:-1] + 1e-9, "right") - 1, 0,
                      len(u_prev) - 1)
        u = u_prev[idx]
        return disc.propagate(z0, u), u

    def _solve(self, disc, z0, halfspaces) -> ConeSolution:
        s = self.settings
        bound = np.full(len(disc.dts), self.a_max)
        bound[0] = self.a_first
        sol = solve_min_fuel(disc, z0, self._target, bound,
                             halfspaces=tuple(h[:4] for h in halfspaces),
                             halfspace_weight=s.keep_out_penalty,
                             terminal_weights=(s.terminal_position_weight,
                                               s.terminal_velocity_weight),
                             smoothing=s.smoothing, tolerance=s.solver_tolerance)
        self.solve_s.append(sol.solve_s)
        return sol

    def _replan(self, snap: ControlSnapshot) -> None:
        start = time.perf_counter()
        s = self.settings
        R0 = snap.R @ snap.Q.T
        z0 = np.concatenate((R0 @ snap.X, snap.R @ snap.xi[3:] - R0 @ snap.xi0[3:]))
        if self._moves_arrival:
            arrival, self._target = self._arrival(snap.t)
            if arrival - snap.t <= 1e-9:
                self._force_eci = np.zeros(3)
                return
            # the fixed grid while the nominal arrival stands, a fresh one to t + H after
            disc = (self._horizon(snap.t) if arrival == self.tf
                    else self._horizon_to(snap.t, arrival))
        else:
            if self.tf - snap.t <= 1e-9:
                self._force_eci = np.zeros(3)
                return
            disc = self._horizon(snap.t)
        radius, margin, act = s.keep_out_radius_m, s.keep_out_margin_m, s.keep_out_activation_m

        def halfspaces(z, u):
            return keep_out_halfspaces(disc, z, u, radius, margin, act)

        hs = halfspaces(*self._guess(disc, z0)) if self._plan is not None else []
        sol = self._solve(disc, z0, hs)
        extra = s.max_keep_out_iterations if self._plan is not None else s.first_keep_out_iterations
        for _ in range(extra):
            if not sol.solved or min_separation(disc, sol.z, sol.u) >= radius:
                break
            hs = halfspaces(sol.z, sol.u)
            sol = self._solve(disc, z0, hs)
        if sol.solved:
            self._plan = (disc.node_times.copy(), sol.u.copy())
            self._force_eci = self.mass * sol.u[0]
            self._last = {"plan_delta_v_mps": float(np.sum(np.linalg.norm(sol.u, axis=1)
                                                           * disc.dts)),
                          "plan_terminal_miss_m": float(np.linalg.norm(
                              sol.z[-1, :3] - self._target[:3]))}
        else:  # keep flying the previous plan (or nothing) and say so in the diagnostics
            self.failures += 1
            if self._plan is not None:
                times, u_prev = self._plan
                k = int(np.clip(np.searchsorted(times, snap.t + 1e-9, "right") - 1, 0,
                                len(u_prev) - 1))
                self._force_eci = self.mass * u_prev[k]
            else:
                self._force_eci = np.zeros(3)
        self.replan_s.append(time.perf_counter() - start)

    def __call__(self, snap: ControlSnapshot) -> np.ndarray:
        if self._eph is None:
            self._start(snap)
        if snap.t >= self._next_replan - 1e-9:
            self._replan(snap)
            self._next_replan = snap.t + self.replan_period
        eta = np.concatenate((snap.eta_tilde[:3], np.zeros(3)))
        xi = np.concatenate((snap.xi_rel[:3], np.zeros(3)))
        torque = self.attitude.command(eta, xi, snap.t)[:3]
        return np.concatenate((torque, snap.R.T @ self._force_eci))

    def diagnostics(self) -> dict:
        """The attitude law's estimates, the re-plan count, failures, the last solve time
        and the last plan's remaining Δv and terminal miss."""
        d = {k: v for k, v in self.attitude.diagnostics().items() if not k.startswith("s_phi")}
        d.update(replans=float(len(self.replan_s)), failures=float(self.failures),
                 solve_ms=1e3 * self.solve_s[-1] if self.solve_s else math.nan, **self._last)
        return d
