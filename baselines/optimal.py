"""The fuel yardstick: minimum-fuel translational plans as second-order cone programs
(docs/model.md §10).

For an episode's initial conditions (:class:`~prox_env.task.episode.EpisodeConditions`,
the true mass of that episode), :func:`plan_min_fuel` finds the plan of least
Δv = ∫‖φ‖/m dt (the metric's own definition, docs/model.md §7 [D12]) that takes the
follower from its initial relative state to the hold point at t_f:

* the relative translational motion r = b − b⁰ (ECI) linearised along the leader's
  actual orbit (propagated with the truth model): r̈ = G(t) r + φ/m, with G the
  gravity-gradient matrix of the point mass and J2 at b⁰(t) (:func:`gravity_jacobian`);
* discretised exactly for a force held over each node interval (the variational
  equations of [Φ | Γ] by RK4 at a sub-step of at most ``PlanSettings.variational_step_s``,
  :func:`discretise`);
* the target point p_f fixed in the tumbling leader's axes: r(t_f) = R⁰(t_f) p_f and
  ṙ(t_f) = R⁰(t_f)(Ω⁰(t_f) × p_f);
* ``delta_v_star_mps``: the force bounded by the ball ‖φ‖ ≤ φ_max, contained in the body
  box of half-width φ_max per axis whatever the attitude, so the plan is feasible in any
  attitude: a feasible plan's Δv, an upper bound of the optimum;
* ``delta_v_lower_mps``: a relaxation, valid for any control history in continuous time
  and any attitude: the union of the body box over all attitudes is the ball of radius
  √3 φ_max, each interval's thrust is represented by its impulse and first moment
  (:func:`_lower_bound`), and the keep-out sphere is dropped;
* the keep-out sphere ‖r‖ ≥ ρ by half-spaces n̂ᵀ r ≥ ρ, re-linearised about the previous
  solution until the active set settles (successive convexification), imposed at the
  nodes and at every variational sub-step where the trajectory comes near (so the
  continuous-time path is checked, and held outside, at that resolution).

The cone programs are built here as sparse matrices and solved by Clarabel (an
interior-point conic solver, the default of cvxpy); tests/test_optimal.py restates the
same program in cvxpy as an independent formulation. :func:`episode_yardstick` is the
per-episode API (cached in memory by a digest of the scenario, the conditions and the
settings) and :func:`env_episode_conditions` gives the conditions of
``env.reset(seed=s)`` without touching the env.

Needs the ``[control]`` extra (clarabel, scipy); imported inside the functions.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numba import njit

from prox_env.extras import require
from prox_env.physics.dynamics import WORK_ROWS, truth_step
from prox_env.physics.layout import (FOLLOWER, LEADER, P_DIST_SCALE, P_FOLLOWER_M, P_J2,
                                     P_J2_ON, P_MU, P_RE, S_B, S_OMEGA, S_R, S_V, STATE_SIZE)
from prox_env.scenario.config import Scenario
from prox_env.scenario.validation import Section, integer, real
from prox_env.task.episode import EpisodeConditions, episode_arrays, paper_conditions

def _env_keep_out_default() -> float:
    """The env's default keep-out radius (m): the field default of ``EnvOptions``."""
    from prox_env.envs.env_setup import EnvOptions
    return next(f.default for f in dataclasses.fields(EnvOptions) if f.name == "keep_out_radius")


#: The env's default keep-out radius (m), read from ``EnvOptions`` (one source).
DEFAULT_KEEP_OUT_RADIUS = _env_keep_out_default()

#: Relative shrink of the force ball of the feasible plan, so that the returned plan is
#: strictly inside ‖φ‖ ≤ φ_max despite the interior-point solver's tolerance.
BALL_SHRINK = 1e-6
#: √3: the union of the body box of half-width φ_max over all attitudes is the ball of
#: radius √3 φ_max (the relaxation's bound).
BOX_BALL_RATIO = math.sqrt(3.0)

#: Plan statuses: a plan was found (``optimal``); the force bound cannot reach the
#: target in t_f (``infeasible``); successive convexification did not settle within
#: ``max_keep_out_iterations`` (``keep_out_unconverged``: Δv* is then not reported);
#: the solver stopped short (``solver_failed``).
STATUSES = ("optimal", "infeasible", "keep_out_unconverged", "solver_failed")


@dataclass(frozen=True)
class PlanSettings(Section):
    """Settings of the minimum-fuel plan (docs/model.md §10); every field bounded."""

    _PATH: ClassVar[str] = "plan"

    #: Spacing (s) of the plan's nodes: the force is held over each interval; the last
    #: interval ends at t_f (shorter if t_f is not a multiple). In [0.1, 600].
    node_spacing_s: float = 5.0
    #: Largest RK4 step (s) of the variational equations over an interval (each interval
    #: takes ceil(interval / this) equal sub-steps); also the resolution at which the
    #: continuous-time path is checked against the keep-out sphere. In [0.01, 60].
    variational_step_s: float = 1.0
    #: Spacing (s) of the leader ephemeris (truth model, at most the scenario's dt per
    #: step) from which G(t) is interpolated linearly. In [0.01, 60].
    ephemeris_step_s: float = 0.5
    #: Node spacing (s) of the relaxation that gives Δv_lower (any value gives a valid
    #: bound, a smaller one a tighter one). In [0.1, 600].
    lower_node_spacing_s: float = 5.0
    #: Half-spaces n̂ᵀr ≥ ρ + margin are imposed where the path comes within
    #: ``keep_out_activation_m`` of the sphere; the margin (m) keeps the path between
    #: the checked sub-steps outside too. In [0, 100].
    keep_out_margin_m: float = 0.05
    #: Distance (m) from the keep-out sphere within which a node or sub-step of the
    #: previous solution gets a half-space. In [0, 1e4].
    keep_out_activation_m: float = 2.0
    #: Successive-convexification solves at most (the first one has no keep-out). In [1, 50].
    max_keep_out_iterations: int = 12
    #: Cost (m/s per m) of violating a linearised keep-out half-space: the half-spaces are
    #: elastic, so a poor linearisation never makes the program infeasible; only a path
    #: that clears the sphere is accepted. In (0, 1e6].
    keep_out_penalty: float = 100.0
    #: Clarabel's relative duality-gap tolerance. In [1e-12, 1e-3].
    solver_tolerance: float = 1e-8

    def __post_init__(self) -> None:
        self._norm("node_spacing_s", real, (">=", 0.1), ("<=", 600.0))
        self._norm("variational_step_s", real, (">=", 0.01), ("<=", 60.0))
        self._norm("ephemeris_step_s", real, (">=", 0.01), ("<=", 60.0))
        self._norm("lower_node_spacing_s", real, (">=", 0.1), ("<=", 600.0))
        self._norm("keep_out_margin_m", real, (">=", 0.0), ("<=", 100.0))
        self._norm("keep_out_activation_m", real, (">=", 0.0), ("<=", 1e4))
        self._norm("max_keep_out_iterations", integer, 1, 50)
        self._norm("keep_out_penalty", real, (">", 0.0), ("<=", 1e6))
        self._norm("solver_tolerance", real, (">=", 1e-12), ("<=", 1e-3))


# --------------------------------------------------------------------------------------
# The leader's orbit and attitude (truth model) and the linearised relative motion
# --------------------------------------------------------------------------------------

@njit(cache=True)
def _track(x, t0, h, n, sub, p, out):
    """Propagate the two-body state ``x`` (no control) n steps of h from t0 (each in
    ``sub`` truth steps) and write the leader's [R (9), b, Omega, v] at each of the n+1
    points into ``out`` (n+1, 18)."""
    work = np.empty((WORK_ROWS, STATE_SIZE))
    u = np.zeros(6)
    out[0] = x[LEADER:LEADER + 18]
    hs = h / sub
    for i in range(n):
        for j in range(sub):
            truth_step(x, t0 + i * h + j * hs, hs, u, p, work)
        out[i + 1] = x[LEADER:LEADER + 18]


@dataclass(frozen=True)
class LeaderEphemeris:
    """The leader's truth-model motion on a uniform grid: ``t`` (n,), ``b`` and ``v``
    (n, 3) ECI position and velocity, ``R`` (n, 3, 3) attitude (body -> ECI), ``omega``
    (n, 3) body rate (leader axes)."""

    t: np.ndarray
    b: np.ndarray
    v: np.ndarray
    R: np.ndarray
    omega: np.ndarray

    def target(self, p_f, k: int = -1) -> np.ndarray:
        """[r; ṙ] (6,) of the hold point p_f (leader axes) relative to the leader, in ECI,
        at the ephemeris' time ``k`` (default: the last): R⁰ p_f and R⁰ (Ω⁰ × p_f)."""
        p_f = np.asarray(p_f, dtype=float)
        R, w = self.R[k], self.omega[k]
        return np.concatenate((R @ p_f, R @ np.cross(w, p_f)))


def leader_ephemeris(x0: np.ndarray, params: np.ndarray, t0: float, tf: float, *,
                     step: float, max_dt: float) -> LeaderEphemeris:
    """The leader of the two-body state ``x0`` at t0 propagated to tf by the truth model,
    recorded every ``step`` (rounded so that tf is a grid point), each record interval in
    truth steps of at most ``max_dt``."""
    n = max(1, int(math.ceil((tf - t0) / step - 1e-9)))
    h = (tf - t0) / n
    sub = max(1, int(math.ceil(h / max_dt - 1e-9)))
    out = np.empty((n + 1, 18))
    _track(np.array(x0, dtype=float), float(t0), h, n, sub, np.asarray(params, float), out)
    return LeaderEphemeris(t=t0 + h * np.arange(n + 1), b=out[:, S_B:S_B + 3].copy(),
                           v=out[:, S_V:S_V + 3].copy(),
                           R=out[:, S_R:S_R + 9].reshape(-1, 3, 3).copy(),
                           omega=out[:, S_OMEGA:S_OMEGA + 3].copy())


def gravity_jacobian(b: np.ndarray, mu: float, j2: float, r_earth: float,
                     j2_on: bool) -> np.ndarray:
    """G = ∂g/∂b (…, 3, 3) of the gravity acceleration g(b) = −μ b/r³ + a_J2(b) (Eq. 7)
    at ECI positions ``b`` (…, 3): the gravity-gradient matrix of the relative motion
    r̈ ≈ G(b⁰) r (1/s²). Point mass: μ/r³ (3 b̂ b̂ᵀ − I); J2 (k = −3μJ2R⊕²/2, c = (1, 1, 3)):
    ∂a_i/∂b_j = k [c_i (δ_ij/r⁵ − 5 b_i b_j/r⁷) − 5 ((2 z δ_jz b_i + z² δ_ij)/r⁷
    − 7 z² b_i b_j/r⁹)]."""
    b = np.asarray(b, dtype=float)
    r2 = np.einsum("...i,...i->...", b, b)[..., None, None]
    r = np.sqrt(r2)
    bb = b[..., :, None] * b[..., None, :]
    eye = np.eye(3)
    G = mu / (r2 * r) * (3.0 * bb / r2 - eye)
    if j2_on:
        k = -1.5 * mu * j2 * r_earth ** 2
        z = b[..., 2][..., None, None]
        c = np.array([1.0, 1.0, 3.0])[:, None]
        r5, r7, r9 = r2 * r2 * r, r2 ** 3 * r, r2 ** 4 * r
        dz = np.zeros(b.shape + (3,))
        dz[..., :, 2] = b  # 2 z δ_jz b_i / (2 z): the column j = z holds b_i
        G = G + k * (c * (eye / r5 - 5.0 * bb / r7)
                     - 5.0 * ((2.0 * z * dz + z * z * eye) / r7 - 7.0 * z * z * bb / r9))
    return G


def _interp(t_grid: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``values`` (n, …) on the uniform grid ``t_grid`` at ``t``."""
    h = t_grid[1] - t_grid[0] if t_grid.size > 1 else 1.0
    s = np.clip((np.asarray(t) - t_grid[0]) / h, 0.0, t_grid.size - 1)
    i = np.minimum(np.floor(s).astype(int), max(t_grid.size - 2, 0))
    w = (s - i)[(...,) + (None,) * (values.ndim - 1)]
    if t_grid.size == 1:
        return np.broadcast_to(values[0], np.shape(t) + values.shape[1:]).copy()
    return (1.0 - w) * values[i] + w * values[i + 1]


@dataclass(frozen=True)
class Discretisation:
    """The exact zero-order-hold discretisation of ż = A(t) z + B u, z = [r; ṙ] (ECI),
    u = φ/m (m/s²), A = [[0, I], [G(t), 0]], B = [0; I], over the intervals of
    ``node_times`` (K+1,): z_{k+1} = Φ_k z_k + Γ_k u_k. ``sub_M`` (K, m, 6, 9) holds
    [Φ(τ) | Γ(τ)] at the m RK4 sub-step ends of each interval (the last one is
    [Φ_k | Γ_k]), from which the path between nodes is evaluated."""

    node_times: np.ndarray
    Phi: np.ndarray
    Gam: np.ndarray
    sub_M: np.ndarray

    @property
    def dts(self) -> np.ndarray:
        """Interval lengths (K,) (s)."""
        return np.diff(self.node_times)

    def propagate(self, z0: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Node states (K+1, 6) from z0 under the held ``u`` (K, 3)."""
        return _propagate(self.Phi, self.Gam, np.asarray(z0, dtype=float),
                          np.ascontiguousarray(u, dtype=float))

    def join(self, other: "Discretisation") -> "Discretisation":
        """This discretisation followed by ``other`` (which starts where this one ends and
        has as many sub-steps per interval)."""
        return Discretisation(node_times=np.concatenate((self.node_times, other.node_times[1:])),
                              Phi=np.concatenate((self.Phi, other.Phi)),
                              Gam=np.concatenate((self.Gam, other.Gam)),
                              sub_M=np.concatenate((self.sub_M, other.sub_M)))

    def tail(self, k: int) -> "Discretisation":
        """The intervals k, k+1, … of this discretisation."""
        return Discretisation(node_times=self.node_times[k:], Phi=self.Phi[k:],
                              Gam=self.Gam[k:], sub_M=self.sub_M[k:])

    def path(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        """States (K, m, 6) at every sub-step end, from node states ``z`` and ``u``."""
        zu = np.concatenate((z[:-1], u), axis=1)  # (K, 9)
        return np.einsum("kmij,kj->kmi", self.sub_M, zu)


def discretise(eph: LeaderEphemeris, node_times: np.ndarray, *, max_step: float,
               mu: float, j2: float, r_earth: float, j2_on: bool,
               substeps: int | None = None, G_eph: np.ndarray | None = None) -> Discretisation:
    """Integrate the variational equations d[Φ | Γ]/dt = A(t) [Φ | Γ] + [0 | B] over each
    interval of ``node_times`` by classical RK4 in m equal sub-steps each (m =
    ``substeps``, or enough that the longest interval's are at most ``max_step``), with
    G(t) (:func:`gravity_jacobian`, or ``G_eph`` precomputed at the ephemeris times)
    interpolated linearly from the leader ephemeris (all intervals at once)."""
    node_times = np.asarray(node_times, dtype=float)
    t0, dts = node_times[:-1], np.diff(node_times)
    K = dts.size
    m = substeps or max(1, int(math.ceil(float(dts.max()) / max_step - 1e-9)))
    h = dts / m
    if G_eph is None:
        G_eph = gravity_jacobian(eph.b, mu, j2, r_earth, j2_on)
    sub = np.empty((K, m, 6, 9))
    step = float(eph.t[1] - eph.t[0]) if eph.t.size > 1 else 1.0
    _variational_rk4(t0, h, m, np.ascontiguousarray(G_eph), float(eph.t[0]), step, sub)
    return Discretisation(node_times=node_times, Phi=sub[:, -1, :, :6].copy(),
                          Gam=sub[:, -1, :, 6:].copy(), sub_M=sub)


@njit(cache=True)
def _g_at(G_eph, t_first, step, t, out):
    """``out`` (3, 3) = G at time t, interpolated linearly on the uniform ephemeris grid
    (clamped at its ends)."""
    n = G_eph.shape[0]
    s = (t - t_first) / step
    if s <= 0.0 or n == 1:
        out[:, :] = G_eph[0]
        return
    if s >= n - 1:
        out[:, :] = G_eph[n - 1]
        return
    i = int(s)
    w = s - i
    for a in range(3):
        for b in range(3):
            out[a, b] = (1.0 - w) * G_eph[i, a, b] + w * G_eph[i + 1, a, b]


@njit(cache=True)
def _rates(M, G, d):
    """d = A M + [0 | B] for M = [Φ | Γ] (6, 9), A = [[0, I], [G, 0]], B = [0; I]."""
    for c in range(9):
        for a in range(3):
            d[a, c] = M[3 + a, c]
            d[3 + a, c] = G[a, 0] * M[0, c] + G[a, 1] * M[1, c] + G[a, 2] * M[2, c]
    for a in range(3):
        d[3 + a, 6 + a] += 1.0


@njit(cache=True)
def _variational_rk4(t0, h, m, G_eph, t_first, step, sub):
    """RK4 of the variational equations from [I | 0] at t0[k], m steps of h[k] per
    interval; ``sub[k, j]`` = [Φ | Γ] after step j."""
    M = np.empty((6, 9))
    Mt = np.empty((6, 9))
    k1 = np.empty((6, 9))
    k2 = np.empty((6, 9))
    k3 = np.empty((6, 9))
    k4 = np.empty((6, 9))
    Ga = np.empty((3, 3))
    Gm = np.empty((3, 3))
    Gb = np.empty((3, 3))
    for k in range(t0.size):
        M[:, :] = 0.0
        for a in range(6):
            M[a, a] = 1.0
        hk = h[k]
        for j in range(m):
            ts = t0[k] + j * hk
            _g_at(G_eph, t_first, step, ts, Ga)
            _g_at(G_eph, t_first, step, ts + 0.5 * hk, Gm)
            _g_at(G_eph, t_first, step, ts + hk, Gb)
            _rates(M, Ga, k1)
            Mt[:, :] = M + 0.5 * hk * k1
            _rates(Mt, Gm, k2)
            Mt[:, :] = M + 0.5 * hk * k2
            _rates(Mt, Gm, k3)
            Mt[:, :] = M + hk * k3
            _rates(Mt, Gb, k4)
            M[:, :] = M + (hk / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            sub[k, j] = M


@njit(cache=True)
def _propagate(Phi, Gam, z0, u):
    """Node states (K+1, 6): z_{k+1} = Φ_k z_k + Γ_k u_k from z0."""
    K = Phi.shape[0]
    z = np.empty((K + 1, 6))
    z[0] = z0
    for k in range(K):
        z[k + 1] = Phi[k] @ z[k] + Gam[k] @ u[k]
    return z


@njit(cache=True)
def _terminal_maps(Phi, Gam, W0):
    """For L = ``W0`` (n, 6) applied to the last node: (L Φ(t_K, t_{k+1}) Γ_k for each k
    (K, n, 3), L Φ(t_K, t_0) (n, 6)), by the recursion W_K = L, W_k = W_{k+1} Φ_k."""
    K = Phi.shape[0]
    Psi = np.empty((K, W0.shape[0], 3))
    W = W0.copy()
    for k in range(K - 1, -1, -1):
        Psi[k] = W @ Gam[k]
        W = W @ Phi[k]
    return Psi, W


def node_grid(t0: float, tf: float, spacing: float) -> np.ndarray:
    """Node times t0, t0 + spacing, …, tf (the last interval shorter when tf − t0 is not
    a multiple; a remainder below 1e-9 s is merged)."""
    n = int(math.floor((tf - t0) / spacing + 1e-9))
    t = t0 + spacing * np.arange(n + 1)
    if tf - t[-1] > 1e-9:
        t = np.append(t, tf)
    t[-1] = tf
    return t


# --------------------------------------------------------------------------------------
# The cone program (Clarabel's standard form, built as sparse matrices)
# --------------------------------------------------------------------------------------

@dataclass
class ConeSolution:
    """A solved min-fuel program: node states ``z`` (K+1, 6), held accelerations ``u``
    (K, 3) (m/s²), Clarabel's ``status`` string, primal and dual objective values and the
    solve time (s)."""

    z: np.ndarray
    u: np.ndarray
    status: str
    objective: float
    dual_objective: float
    solve_s: float
    iterations: int

    @property
    def solved(self) -> bool:
        """Whether Clarabel reports a solution (``Solved`` or ``AlmostSolved``)."""
        return self.status in ("Solved", "AlmostSolved")


class _Rows:
    """A block of constraint rows in COO form (values, rows, columns, right side)."""

    def __init__(self):
        self.v, self.r, self.c, self.b = [], [], [], []
        self.n = 0

    def add(self, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, rhs: np.ndarray):
        """Append ``len(rhs)`` rows: A[rows, cols] = vals (rows counted from this block's
        current end)."""
        self.r.append(np.asarray(rows) + self.n)
        self.c.append(np.asarray(cols))
        self.v.append(np.asarray(vals, dtype=float))
        self.b.append(np.asarray(rhs, dtype=float))
        self.n += len(rhs)


def solve_min_fuel(disc: Discretisation, z0: np.ndarray, z_target: np.ndarray, a_max: float, *,
                   halfspaces: tuple = (), terminal_weights: tuple[float, float] | None = None,
                   halfspace_weight: float | None = None, smoothing: float = 0.0,
                   tolerance: float = 1e-8) -> ConeSolution:
    """min Σ_k Δ_k ‖u_k‖ over the held accelerations u_k, subject to z_{k+1} = Φ_k z_k +
    Γ_k u_k, z_0 = ``z0``, ‖u_k‖ ≤ ``a_max`` (a number, or (K,) one per interval) and the
    half-spaces ``(k, c, d, rho)``:
    cᵀ z_k + dᵀ u_k ≥ rho; the terminal state z_K = ``z_target`` (hard), or with
    ``terminal_weights = (w_r, w_v)`` the elastic terminal cost w_r‖r_K − r_f‖ +
    w_v‖ṙ_K − ṙ_f‖ instead (an exact penalty when the weights exceed the constraint's
    multipliers). With ``halfspace_weight`` w the half-spaces are elastic too: cᵀ z_k +
    dᵀ u_k + σ ≥ rho, σ ≥ 0 at the cost w σ (so the program stays feasible while the
    linearisation is poor; σ = 0 whenever the half-spaces can be met and w exceeds their
    multipliers). ``smoothing`` ≥ 0 adds smoothing/2 · Σ_{k≥1} Δ_k ‖u_k − u_{k−1}‖²
    (a quadratic term; 0 for the yardstick).

    Condensed: the states are eliminated (z_K = W_0 z0 + Σ_k Ψ_k u_k, Ψ_k = Φ(t_K, t_{k+1})
    Γ_k), the variables are x = [u (3K), s (K), t_r, t_v] with s_k ≥ ‖u_k‖, in Clarabel's
    form min ½xᵀPx + qᵀx s.t. b − Ax ∈ (zero cone) × (nonnegative cone) × SOC(4)…"""
    clarabel = require("clarabel", "the minimum-fuel planner")
    sparse = require("scipy.sparse", "the minimum-fuel planner")
    Phi, Gam, dts = disc.Phi, disc.Gam, disc.dts
    K = len(dts)
    z0 = np.asarray(z0, dtype=float)
    z_target = np.asarray(z_target, dtype=float)
    nu = 3 * K
    is_ = nu
    soft = terminal_weights is not None
    it = is_ + K
    isig = it + (2 if soft else 0)
    elastic = halfspace_weight is not None and len(halfspaces) > 0
    nx = isig + (len(halfspaces) if elastic else 0)
    # to the terminal state: Psi_k = W_{k+1} Gam_k, W_k = W_{k+1} Phi_k, W_K = I
    Psi, W = _terminal_maps(Phi, Gam, np.eye(6))
    free = W @ z0  # z_K with u = 0
    Psi_rows = Psi.transpose(1, 0, 2).reshape(6, nu)  # z_K - free = Psi_rows @ u
    rows, cols, vals, rhs = [], [], [], []
    n = 0

    def put(r, c, v, b):
        nonlocal n
        r, c, v = np.broadcast_arrays(np.asarray(r), np.asarray(c), np.asarray(v, float))
        rows.append(r.ravel() + n)
        cols.append(c.ravel())
        vals.append(v.ravel())
        rhs.append(np.asarray(b, float).ravel())
        n += rhs[-1].size

    ucols = np.arange(nu)
    if not soft:  # zero cone: Psi u = z_target - free
        put(np.repeat(np.arange(6), nu), np.tile(ucols, 6), Psi_rows.ravel(), z_target - free)
    n_eq = n
    # nonnegative cone: c^T z_k + d^T u_k - rho >= 0, z_k in terms of u (backwards from k)
    for h, (kk, c, d, rho) in enumerate(halfspaces):
        # c^T z_k = c^T (W z0 + Σ_{i<k} Φ(t_k, t_{i+1}) Γ_i u_i): backwards from k
        P_k, w = _terminal_maps(Phi[:kk], Gam[:kk], np.asarray(c, dtype=float)[None, :])
        coef = np.empty(3 * (kk + 1))
        coef[:3 * kk] = P_k.reshape(-1)
        coef[3 * kk:] = d
        w = w[0]
        r_ = np.zeros(3 * (kk + 1) + elastic, int)
        c_ = np.concatenate((ucols[:3 * (kk + 1)], [isig + h] if elastic else []))
        put(r_, c_.astype(int), -np.concatenate((coef, [1.0] if elastic else [])),
            [w @ z0 - rho])
    if elastic:  # sigma >= 0
        m_ = len(halfspaces)
        put(np.arange(m_), isig + np.arange(m_), -1.0, np.zeros(m_))
    n_nonneg = n - n_eq
    # SOC(4) x 2 per interval, 8 rows: (s_k, u_k) in rows 0-3, (a_max, u_k) in rows 4-7
    kk = np.arange(K)[:, None]
    uk = 3 * kk + np.arange(3)
    cone_rhs = np.zeros((K, 8))
    cone_rhs[:, 4] = a_max  # a number, or one bound per interval
    put(8 * kk + np.array([0, 1, 2, 3, 5, 6, 7]), np.concatenate((is_ + kk, uk, uk), axis=1),
        -1.0, cone_rhs)
    n_soc = 2 * K
    if soft:  # (t_r, r_K - r_f) and (t_v, v_K - v_f) in SOC(4)
        for j in range(2):
            part = slice(3 * j, 3 * j + 3)
            put(np.concatenate(([0], np.repeat(np.arange(1, 4), nu))),
                np.concatenate(([it + j], np.tile(ucols, 3))),
                np.concatenate(([-1.0], -Psi_rows[part].ravel())),
                np.concatenate(([0.0], (free - z_target)[part])))
        n_soc += 2
    A = sparse.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(n, nx))
    q = np.zeros(nx)
    q[is_:is_ + K] = dts
    if soft:
        q[it], q[it + 1] = terminal_weights
    if elastic:
        q[isig:] = halfspace_weight
    if smoothing > 0.0 and K > 1:
        # smoothing/2 Σ_{k>=1} Δ_k ||u_k - u_{k-1}||^2: P = smoothing Dᵀ W D on the u block
        D = sparse.diags([np.ones(3 * (K - 1)), -np.ones(3 * (K - 1))], [3, 0],
                         shape=(3 * (K - 1), nu))
        Puu = smoothing * (D.T @ sparse.diags(np.repeat(dts[1:], 3)) @ D)
        P = sparse.block_diag((Puu, sparse.csc_matrix((nx - nu, nx - nu))), format="csc")
        P = sparse.triu(P, format="csc")
    else:
        P = sparse.csc_matrix((nx, nx))
    cones = [clarabel.ZeroConeT(n_eq)] if n_eq else []
    if n_nonneg:
        cones.append(clarabel.NonnegativeConeT(n_nonneg))
    cones += [clarabel.SecondOrderConeT(4)] * n_soc
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_rel = tolerance
    settings.tol_gap_abs = tolerance
    settings.tol_feas = max(tolerance, 1e-10)
    t_start = time.perf_counter()
    sol = clarabel.DefaultSolver(P, q, A, np.concatenate(rhs), cones, settings).solve()
    solve_s = time.perf_counter() - t_start
    x = np.asarray(sol.x)
    u = x[:nu].reshape(K, 3)
    return ConeSolution(z=disc.propagate(z0, u), u=u, status=str(sol.status),
                        objective=float(sol.obj_val), dual_objective=float(sol.obj_val_dual),
                        solve_s=solve_s, iterations=int(sol.iterations))


def keep_out_halfspaces(disc: Discretisation, z: np.ndarray, u: np.ndarray, radius: float,
                        margin: float, activation: float) -> list:
    """Half-spaces n̂ᵀ r ≥ radius + margin at every point of the given solution's path (each
    node but the first, the given initial state, and every variational sub-step) within
    ``activation`` of the sphere. Any unit n̂ makes the half-space a convex subset of
    ‖r‖ ≥ radius (n̂ᵀr ≤ ‖r‖); n̂ = r/‖r‖ (tangent to the sphere's inflation) where the
    path is outside the sphere, and the direction of r's component across the path's
    velocity where it is inside (so that a path through the sphere is pushed to one side
    as a whole rather than split between the near and the far half-spaces). Each as
    ``(k, c, d, rho, point)``: cᵀ z_k + dᵀ u_k ≥ rho on the variables of interval k, with
    ``point`` = (k, sub-step) naming the sample."""
    out = []
    limit = radius + margin + activation
    path = disc.path(z, u)  # (K, m, 6): sub-step j of interval k; j = m - 1 is node k + 1
    pn = np.linalg.norm(path[:, :, :3], axis=2)
    for k, j in zip(*np.nonzero(pn < limit)):
        r, v = path[k, j, :3], path[k, j, 3:]
        if pn[k, j] >= radius:
            n = r / pn[k, j]
        else:
            speed = float(np.linalg.norm(v))
            across = r - (r @ v) * v / speed ** 2 if speed > 0.0 else r
            if np.linalg.norm(across) < 1e-9:  # straight through the centre: any side
                across = np.cross(v if speed > 0.0 else np.array([1.0, 0, 0]), [0.0, 0.0, 1.0])
                if np.linalg.norm(across) < 1e-9:
                    across = np.cross(v, [1.0, 0.0, 0.0])
            n = across / np.linalg.norm(across)
        M = disc.sub_M[k, j]
        out.append((int(k), n @ M[:3, :6], n @ M[:3, 6:], radius + margin, (int(k), int(j))))
    return out


def min_separation(disc: Discretisation, z: np.ndarray, u: np.ndarray) -> float:
    """Smallest ‖r‖ (m) at the nodes and every variational sub-step of a plan."""
    path = disc.path(z, u)
    return float(min(np.linalg.norm(z[:, :3], axis=1).min(),
                     np.linalg.norm(path[:, :, :3], axis=2).min()))


#: Successive convexification stops when the Δv of two consecutive clear solutions
#: differs by less than this fraction.
KEEP_OUT_RELATIVE_TOLERANCE = 1e-6


def solve_with_keep_out(disc: Discretisation, z0, z_target, a_max, radius: float,
                        settings: PlanSettings, **kwargs) -> tuple[ConeSolution, str, int]:
    """Successive convexification of the keep-out sphere (module docstring): the
    program without it; if that path enters the sphere, again with the half-spaces of
    :func:`keep_out_halfspaces` about the latest solution, until a solution clears the
    sphere at every node and sub-step, had a half-space at every point of its path within
    the activation distance, and its Δv has settled (:data:`KEEP_OUT_RELATIVE_TOLERANCE`).
    Returns (the best clear solution, status, solves); the solution's ``solve_s`` is the
    solver time of all the solves."""
    spent = []

    def solve(hs=()):
        out = solve_min_fuel(disc, z0, z_target, a_max, halfspaces=tuple(h[:4] for h in hs),
                             halfspace_weight=settings.keep_out_penalty,
                             tolerance=settings.solver_tolerance, **kwargs)
        spent.append(out.solve_s)
        return out

    sol, solves = solve(), 1
    if not sol.solved:
        return sol, ("infeasible" if "Infeasible" in sol.status else "solver_failed"), solves
    if radius <= 0.0 or min_separation(disc, sol.z, sol.u) >= radius:
        return sol, "optimal", solves  # the unconstrained optimum clears the sphere
    total = lambda s: dataclasses.replace(s, solve_s=float(sum(spent)))  # noqa: E731
    best, used = None, set()
    while solves < settings.max_keep_out_iterations:
        hs = keep_out_halfspaces(disc, sol.z, sol.u, radius, settings.keep_out_margin_m,
                                 settings.keep_out_activation_m)
        used = {h[4] for h in hs}
        sol, solves = solve(hs), solves + 1
        if not sol.solved:
            break
        clear = min_separation(disc, sol.z, sol.u) >= radius
        needed = {h[4] for h in keep_out_halfspaces(disc, sol.z, sol.u, radius,
                                                    settings.keep_out_margin_m,
                                                    settings.keep_out_activation_m)}
        if clear and needed <= used:
            settled = best is not None and abs(best.objective - sol.objective) <= (
                KEEP_OUT_RELATIVE_TOLERANCE * max(abs(sol.objective), 1e-12))
            if best is None or sol.objective < best.objective:
                best = sol
            if settled:
                return total(best), "optimal", solves
    if best is not None:
        return total(best), "optimal", solves
    return total(sol), "keep_out_unconverged", solves


# --------------------------------------------------------------------------------------
# The lower bound: a relaxation valid in continuous time, whatever the attitude
# --------------------------------------------------------------------------------------

def _lower_bound(eph: LeaderEphemeris, t0: float, tf: float, z0, z_target, a_box_ball: float,
                 settings: PlanSettings, *, mu, j2, r_earth, j2_on) -> tuple[float, str, float]:
    """A lower bound of ∫‖u‖ dt over every control history u(t) (measurable, continuous
    time) with ‖u(t)‖ ≤ ``a_box_ball`` that takes z0 to ``z_target`` in the linearised
    dynamics. On each interval k (midpoint c_k, half-length δ_k) any u gives the terminal
    state Σ_k [Ψ(c_k) w_k + Ψ'(c_k) μ_k + e_k] + Φ(t_f, t0) z0 with Ψ(s) = Φ(t_f, s) B,
    Ψ' = −Φ(t_f, s)[I; 0], the impulse w_k = ∫u, the first moment μ_k = ∫(s − c_k) u and
    f_k = ∫‖u‖, which obey ‖w_k‖ ≤ f_k, f_k ≤ 2aδ_k and ‖μ_k‖ ≤ ∫|s − c_k| ‖u‖ ds ≤
    δ_k f_k − f_k²/(4a) (the fuel f placed where |s − c_k| is largest: a for f/(2a) at
    each end; a convex, rotated-cone constraint); the remainder e_k
    of the first-order Taylor expansion has ‖e_k‖ ≤ ½ max‖Ψ''‖ δ_k² f_k with
    Ψ'' = Φ(t_f, s)[0; G(s)]. So min Σ f_k subject to these (a convex relaxation: the
    remainder as a ball of radius ε F, F = Σ f_k) is below the fuel of any feasible control.
    Returns (bound, Clarabel status, solve time); the bound is the smaller of the primal
    and dual objectives (weak duality)."""
    clarabel = require("clarabel", "the minimum-fuel planner")
    sparse = require("scipy.sparse", "the minimum-fuel planner")
    nodes = node_grid(t0, tf, settings.lower_node_spacing_s)
    K = nodes.size - 1
    # each interval in halves: node, midpoint, node
    fine = np.empty(2 * K + 1)
    fine[0::2] = nodes
    fine[1::2] = 0.5 * (nodes[:-1] + nodes[1:])
    disc = discretise(eph, fine, max_step=settings.variational_step_s, mu=mu, j2=j2,
                      r_earth=r_earth, j2_on=j2_on)
    # Φ(t_f, fine_i) for every fine node, backwards
    back = np.empty((fine.size, 6, 6))
    back[-1] = np.eye(6)
    for i in range(fine.size - 2, -1, -1):
        back[i] = back[i + 1] @ disc.Phi[i]
    mid = back[1::2]  # Φ(t_f, c_k), (K, 6, 6)
    Psi = mid[:, :, 3:]  # (K, 6, 3)
    dPsi = -mid[:, :, :3]
    delta = 0.5 * np.diff(nodes)
    # max ||Φ(t_f, s)[0; G(s)]|| over the fine nodes and sub-steps (G interpolated), with a
    # factor 2 for the variation between the sampled points
    G_eph = gravity_jacobian(eph.b, mu, j2, r_earth, j2_on)
    Gs = _interp(eph.t, G_eph, fine)
    M2 = float(np.linalg.norm(back[:, :, 3:] @ Gs, 2, axis=(1, 2)).max())
    eps = 2.0 * 0.5 * M2 * float(delta.max()) ** 2
    rhs = np.asarray(z_target, float) - back[0] @ np.asarray(z0, float)
    # variables: w (3K), mu (3K), f (K), y (K)
    iw, im, if_, iy = 0, 3 * K, 6 * K, 7 * K
    nx = 8 * K
    a = a_box_ball
    soc = _Rows()
    # terminal: (eps F, rhs - Σ Psi w - Σ dPsi mu) in SOC(7)
    r_ = [np.zeros(K, int)]
    c_ = [if_ + np.arange(K)]
    v_ = [-eps * np.ones(K)]
    for i in range(6):
        r_ += [np.full(3 * K, 1 + i), np.full(3 * K, 1 + i)]
        c_ += [iw + np.arange(3 * K), im + np.arange(3 * K)]
        v_ += [Psi[:, i, :].ravel(), dPsi[:, i, :].ravel()]
    soc.add(np.concatenate(r_), np.concatenate(c_), np.concatenate(v_),
            np.concatenate(([0.0], rhs)))
    for k in range(K):
        w3, m3 = iw + 3 * k + np.arange(3), im + 3 * k + np.arange(3)
        fk, yk, dk = if_ + k, iy + k, delta[k]
        soc.add(np.arange(4), np.concatenate(([fk], w3)), -np.ones(4), np.zeros(4))
        soc.add(np.arange(4), np.concatenate(([yk], m3)), -np.ones(4), np.zeros(4))
        # y + f²/(4a) <= δ f  as  (4a + δf − y, 2f, 4a − δf + y) in SOC(3)
        soc.add(np.array([0, 0, 1, 2, 2]), np.array([fk, yk, fk, fk, yk]),
                np.array([-dk, 1.0, -2.0, dk, -1.0]), np.array([4 * a, 0.0, 4 * a]))
    lin = _Rows()  # f_k <= 2 delta_k a
    lin.add(np.arange(K), if_ + np.arange(K), np.ones(K), 2.0 * delta * a_box_ball)
    A = sparse.vstack([sparse.csc_matrix((np.concatenate(lin.v), (np.concatenate(lin.r),
                                                                  np.concatenate(lin.c))),
                                         shape=(lin.n, nx)),
                       sparse.csc_matrix((np.concatenate(soc.v), (np.concatenate(soc.r),
                                                                  np.concatenate(soc.c))),
                                         shape=(soc.n, nx))], format="csc")
    b = np.concatenate((np.concatenate(lin.b), np.concatenate(soc.b)))
    q = np.zeros(nx)
    q[if_:if_ + K] = 1.0
    cones = [clarabel.NonnegativeConeT(lin.n), clarabel.SecondOrderConeT(7)]
    cones += [clarabel.SecondOrderConeT(4), clarabel.SecondOrderConeT(4),
              clarabel.SecondOrderConeT(3)] * K
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_rel = s.tol_gap_abs = settings.solver_tolerance
    t_start = time.perf_counter()
    sol = clarabel.DefaultSolver(sparse.csc_matrix((nx, nx)), q, A, b, cones, s).solve()
    solve_s = time.perf_counter() - t_start
    status = str(sol.status)
    if status not in ("Solved", "AlmostSolved"):
        return float("nan"), status, solve_s
    dual = float(getattr(sol, "obj_val_dual", sol.obj_val))
    return max(0.0, min(float(sol.obj_val), dual)), status, solve_s


# --------------------------------------------------------------------------------------
# The plan of an episode, and the per-episode yardstick
# --------------------------------------------------------------------------------------

@dataclass
class MinFuelPlan:
    """A minimum-fuel plan (module docstring). Arrays: ``t`` (K+1,) node times (s),
    ``accel_eci`` (K, 3) the held acceleration φ/m (m/s², ECI) of each interval,
    ``force_eci`` (K, 3) the force (N, true mass), ``states`` (K+1, 6) the predicted
    [r; ṙ] relative to the leader (ECI, m, m/s), ``target`` (6,) the hold point's [r; ṙ]
    at t_f. Scalars: ``delta_v_star_mps`` (NaN unless ``status`` is ``optimal``),
    ``delta_v_lower_mps``, ``solve_s`` (wall time of everything), ``solver_s`` (the
    solver alone), ``keep_out_solves``, ``min_separation_m`` (nodes and sub-steps),
    ``force_max_n`` (the ball's radius φ_max), ``mass_kg``."""

    t: np.ndarray
    accel_eci: np.ndarray
    force_eci: np.ndarray
    states: np.ndarray
    target: np.ndarray
    delta_v_star_mps: float
    delta_v_lower_mps: float
    status: str
    lower_status: str
    solve_s: float
    solver_s: float
    keep_out_solves: int
    min_separation_m: float
    keep_out_radius_m: float
    force_max_n: float
    mass_kg: float
    settings: PlanSettings

    def summary(self) -> dict[str, Any]:
        """The scalars as a JSON-ready dict (what ``prox-env optimal --json`` prints)."""
        from prox_env.scenario.validation import to_plain
        return {"delta_v_star_mps": self.delta_v_star_mps,
                "delta_v_lower_mps": self.delta_v_lower_mps, "status": self.status,
                "lower_status": self.lower_status, "solve_s": self.solve_s,
                "solver_s": self.solver_s, "keep_out_solves": self.keep_out_solves,
                "min_separation_m": self.min_separation_m,
                "keep_out_radius_m": self.keep_out_radius_m, "nodes": int(self.t.size),
                "tf_s": float(self.t[-1]), "force_max_n": self.force_max_n,
                "mass_kg": self.mass_kg, "settings": to_plain(self.settings)}

    def save(self, folder, extra: dict[str, Any] | None = None) -> dict[str, Path]:
        """Write ``plan.npz`` (the arrays) and ``plan.json`` (:meth:`summary`, with the
        keys of ``extra`` in front) into ``folder`` (which must exist); returns their paths."""
        from prox_env import files
        from prox_env.baselines.report import write_json
        folder = Path(folder)
        paths = {"npz": folder / "plan.npz", "json": folder / "plan.json"}
        with files.atomic_write(paths["npz"]) as fh:  # never a half-written plan.npz
            np.savez_compressed(fh, t=self.t, accel_eci=self.accel_eci,
                                force_eci=self.force_eci, states=self.states,
                                target=self.target)
        write_json(paths["json"], {**(extra or {}), **self.summary()})
        return paths


def _episode_problem(scenario: Scenario, conditions: EpisodeConditions | None,
                     settings: PlanSettings):
    """(x0, params, z0, ephemeris, target, mass) of an episode."""
    x0, p = episode_arrays(scenario, conditions)
    z0 = np.concatenate((x0[FOLLOWER + S_B:FOLLOWER + S_B + 3] - x0[LEADER + S_B:LEADER + S_B + 3],
                         x0[FOLLOWER + S_V:FOLLOWER + S_V + 3] - x0[LEADER + S_V:LEADER + S_V + 3]))
    integ = scenario.integration
    eph = leader_ephemeris(x0, p, 0.0, integ.tf, step=settings.ephemeris_step_s,
                           max_dt=integ.dt)
    target = eph.target(scenario.target.position)
    return x0, p, z0, eph, target, float(p[P_FOLLOWER_M])


def _gravity_kwargs(p: np.ndarray) -> dict:
    return dict(mu=float(p[P_MU]), j2=float(p[P_J2]), r_earth=float(p[P_RE]),
                j2_on=bool(p[P_J2_ON]))


def plan_min_fuel(scenario: Scenario, conditions: EpisodeConditions | None = None, *,
                  keep_out_radius: float = DEFAULT_KEEP_OUT_RADIUS,
                  settings: PlanSettings | None = None, lower_bound: bool = True) -> MinFuelPlan:
    """The minimum-fuel plan of ``scenario`` from ``conditions`` (default: the scenario's
    own, :func:`~prox_env.task.episode.paper_conditions`) with the episode's true mass, to the
    hold point at t_f, outside the keep-out sphere of ``keep_out_radius`` (m); and, with
    ``lower_bound``, the relaxation's Δv_lower (module docstring, docs/model.md §10)."""
    settings = settings or PlanSettings()
    t_start = time.perf_counter()
    radius = float(keep_out_radius)
    if not (math.isfinite(radius) and radius >= 0.0):
        raise ValueError(f"keep_out_radius must be a finite number >= 0 m, got {keep_out_radius!r}")
    _, p, z0, eph, target, mass = _episode_problem(scenario, conditions, settings)
    grav = _gravity_kwargs(p)
    tf = scenario.integration.tf
    phi_max = float(scenario.actuators.force_max)
    disc = discretise(eph, node_grid(0.0, tf, settings.node_spacing_s),
                      max_step=settings.variational_step_s, **grav)
    a_max = phi_max / mass * (1.0 - BALL_SHRINK)
    sol, status, solves = solve_with_keep_out(disc, z0, target, a_max, radius, settings)
    solver_s = sol.solve_s
    u = sol.u if sol.solved else np.full((len(disc.dts), 3), np.nan)
    dv = float(np.sum(np.linalg.norm(u, axis=1) * disc.dts))
    states = disc.propagate(z0, u) if sol.solved else np.full((len(disc.dts) + 1, 6), np.nan)
    lower, lower_status = float("nan"), "not_computed"
    if lower_bound:
        lower, lower_status, lower_s = _lower_bound(
            eph, 0.0, tf, z0, target, BOX_BALL_RATIO * phi_max / mass, settings, **grav)
        solver_s += lower_s
    return MinFuelPlan(
        t=disc.node_times, accel_eci=u, force_eci=u * mass, states=states, target=target,
        delta_v_star_mps=dv if status == "optimal" else float("nan"),
        delta_v_lower_mps=lower, status=status, lower_status=lower_status,
        solve_s=time.perf_counter() - t_start, solver_s=solver_s, keep_out_solves=solves,
        min_separation_m=min_separation(disc, states, u) if sol.solved else float("nan"),
        keep_out_radius_m=radius, force_max_n=phi_max, mass_kg=mass, settings=settings)


@dataclass(frozen=True)
class Yardstick:
    """The fuel yardstick of one episode: ``delta_v_star_mps`` (a feasible plan's Δv, an
    upper bound of the optimum; NaN when ``status`` is not ``optimal``),
    ``delta_v_lower_mps`` (the relaxation's bound), the plan's ``status`` and the
    ``solve_s`` (s) the plan took when it was computed (a cached answer repeats it)."""

    delta_v_star_mps: float
    delta_v_lower_mps: float
    status: str
    solve_s: float


_CACHE: dict[str, Yardstick] = {}
#: Entries kept by the in-memory cache of :func:`episode_yardstick` (oldest dropped first).
CACHE_SIZE = 100_000


def yardstick_digest(scenario: Scenario, conditions: EpisodeConditions | None,
                     keep_out_radius: float, settings: PlanSettings) -> str:
    """SHA-256 of what a yardstick depends on: the scenario (its name and controller
    settings excluded), the episode's conditions, the keep-out radius and the settings."""
    from prox_env.scenario.validation import to_plain
    scen = scenario.to_dict()
    scen.pop("name", None)
    scen.pop("controllers", None)
    cond = dataclasses.asdict(conditions if conditions is not None
                              else paper_conditions(scenario))
    blob = json.dumps({"scenario": scen, "conditions": cond,
                       "keep_out_radius": float(keep_out_radius),
                       "settings": to_plain(settings)}, sort_keys=True, default=list)
    return hashlib.sha256(blob.encode()).hexdigest()


def episode_yardstick(scenario: Scenario, conditions: EpisodeConditions | None = None, *,
                      keep_out_radius: float = DEFAULT_KEEP_OUT_RADIUS,
                      settings: PlanSettings | None = None) -> Yardstick:
    """Δv* and Δv_lower of one episode (:func:`plan_min_fuel`), deterministic and cached
    in memory by :func:`yardstick_digest`."""
    settings = settings or PlanSettings()
    key = yardstick_digest(scenario, conditions, keep_out_radius, settings)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    plan = plan_min_fuel(scenario, conditions, keep_out_radius=keep_out_radius,
                         settings=settings)
    result = Yardstick(plan.delta_v_star_mps, plan.delta_v_lower_mps, plan.status, plan.solve_s)
    if len(_CACHE) >= CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = result
    return result


def env_episode_conditions(env, seed: int) -> EpisodeConditions:
    """The :class:`~prox_env.task.episode.EpisodeConditions` that ``env.reset(seed=seed)`` draws
    (the env is not touched: the same generator, Gymnasium's ``np_random(seed)``, and the
    same :func:`~prox_env.task.episode.sample_episode`)."""
    from gymnasium.utils import seeding

    from prox_env.task.episode import sample_episode
    base = env.unwrapped
    rng, _ = seeding.np_random(int(seed))
    return sample_episode(rng, base.scenario, base.setup.randomization)


def env_yardstick(env, seed: int, settings: PlanSettings | None = None) -> Yardstick:
    """:func:`episode_yardstick` of the episode ``env.reset(seed=seed)`` would start, with
    the env's scenario and keep-out radius."""
    base = env.unwrapped
    return episode_yardstick(base.scenario, env_episode_conditions(env, seed),
                             keep_out_radius=base.setup.keep_out_radius, settings=settings)


# --------------------------------------------------------------------------------------
# Independent check: the truth model flying a plan open loop
# --------------------------------------------------------------------------------------

def fly_open_loop(scenario: Scenario, conditions: EpisodeConditions | None, plan: MinFuelPlan, *,
                  disturbance: bool = True) -> dict[str, float]:
    """Fly ``plan`` through the truth model (the episode's true inertia and mass) open loop:
    at each control step the body force is Rᵀ φ_ECI of the current interval (feasible in any
    attitude: ‖Rᵀφ‖∞ ≤ ‖φ‖ ≤ φ_max), no torque; ``disturbance`` False switches Eq. 68-69
    off. Returns the final ``pos_err_m`` ‖r − R⁰p_f‖ (= ‖X − p_f‖), ``vel_err_mps``
    ‖ṙ − ṙ_f‖ (ECI), the ``delta_v_mps`` flown, ``max_prediction_gap_m``, the largest
    distance between the predicted and the flown positions at the nodes, and
    ``min_separation_m``, the smallest ‖r‖ at the control steps."""
    from prox_env.physics.dynamics import propagate
    x, p = episode_arrays(scenario, conditions)
    if not disturbance:
        p[P_DIST_SCALE] = 0.0
    integ = scenario.integration
    period, n_sub = integ.control_period, integ.steps_per_control
    steps = integ.n_control_steps
    k_of = np.minimum(np.searchsorted(plan.t, np.arange(steps) * period + 1e-9, "right") - 1,
                      len(plan.t) - 2)
    gap = 0.0
    u = np.zeros(6)
    node = 0
    dv = 0.0
    closest = math.inf
    for i in range(steps):
        t = i * period
        r = x[FOLLOWER + S_B:FOLLOWER + S_B + 3] - x[LEADER + S_B:LEADER + S_B + 3]
        closest = min(closest, float(np.linalg.norm(r)))
        if node < len(plan.t) and abs(t - plan.t[node]) < 1e-9:
            gap = max(gap, float(np.linalg.norm(r - plan.states[node, :3])))
            node += 1
        R = x[FOLLOWER + S_R:FOLLOWER + S_R + 9].reshape(3, 3)
        u[3:] = R.T @ plan.force_eci[k_of[i]]
        dv += float(np.linalg.norm(u[3:])) * period / plan.mass_kg
        propagate(x, t, integ.dt, n_sub, u, p)
    r = x[FOLLOWER + S_B:FOLLOWER + S_B + 3] - x[LEADER + S_B:LEADER + S_B + 3]
    v = x[FOLLOWER + S_V:FOLLOWER + S_V + 3] - x[LEADER + S_V:LEADER + S_V + 3]
    gap = max(gap, float(np.linalg.norm(r - plan.states[-1, :3])))
    return {"pos_err_m": float(np.linalg.norm(r - plan.target[:3])),
            "vel_err_mps": float(np.linalg.norm(v - plan.target[3:])),
            "delta_v_mps": dv, "max_prediction_gap_m": gap,
            "min_separation_m": min(closest, float(np.linalg.norm(r)))}
