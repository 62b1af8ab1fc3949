"""Run-time assurance: a robust control-barrier-function filter on the commanded force.

Any policy (a controller through :func:`prox_env.task.sim.simulate`, an agent through
the env's compiled step) can fly under the same filter: between the command and the
actuators, the force the actuators would apply, sat(phi_cmd) (Eq. 44), is replaced by
the nearest force (least squares, follower axes) inside the per-axis force box that
keeps two barrier conditions (docs/model.md §12, where the margins, the relative degree
and the feasibility argument are derived):

1. **Keep-out** (certified): a sampled-data braking-distance barrier along a stored
   inertial direction n (the line of sight where it certifies, :func:`certificate`),

       h_n(x) = n.d - r_s - max(-n.v, 0)^2 / (2 a),   r_s = keep_out + margin,

   with d = b - b0, v its rate (ECI). The force of one control period is chosen so
   that, under the worst case of the uncertain mass, the Eq. 69 disturbance bound, the
   gravity differences over the range and the follower's rotation during the hold,
   the separation never drops below r_s within the period and h_n >= 0 again at its
   end: a half-space n1 . phi >= beta1 (:func:`keep_out_constraint`). The braking
   deceleration a = braking_fraction * phi_max / m_max is what makes the half-space
   feasible within the box at every state of the safe set.
2. **Speed limit** (best effort, dropped first; off by default, ``speed_limit``): ||v|| <= V(rho), V = v0 + k (rho - r_s)
   near the leader (the docking constraint of safe-autonomy-sims), continued by the
   braking curve sqrt(V*^2 + 2 a2 (.)) beyond V* = a2 / k so that V V' <= a2 (always
   feasible alone); an exponential CBF dh/dt >= -alpha h evaluated at the control
   instant, robust to the mass and the bounded accelerations (:func:`speed_constraint`).

The quadratic program (3 variables, <= 2 half-spaces and the 6 box faces) is solved
exactly by enumerating the active sets (:func:`project_box_halfspaces`). When the two
half-spaces and the box have no common point the speed limit is dropped (counted:
``relaxed``); when the keep-out half-space alone is out of the box's reach (the state
left the certified set, e.g. it started inside the braking curve, or the follower
turns faster than the certified rotation per period) the filter brakes as hard as the
box allows along n1 (counted: ``uncertified``).

The settings (:class:`SafetyFilter`, env option ``safety_filter`` and
``simulate(..., safety_filter=...)``) resolve, with the task's bounds, into one flat
parameter vector (``SF_*`` offsets, :func:`filter_params`) that the compiled step
reads; :func:`filter_force` is the one compiled filter both paths call.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numba import njit

from ..physics.dynamics import DISTURBANCE_FORCE_SCALE, DISTURBANCE_TORQUE_SCALE
from ..physics.layout import FOLLOWER, LEADER, S_B, S_OMEGA, S_R, S_V, Layout
from ..scenario.validation import ConfigError, Section, build_section, interval, real, type_name

#: The task's keep-out radius (m) around the leader: the envs' default ``keep_out_radius``
#: and what :func:`prox_env.task.sim.simulate`'s filter keeps by default.
DEFAULT_KEEP_OUT_RADIUS_M = 1.0

# --- bounds of the truth model's terms (docs/model.md §12.2) -------------------------
#: Peak of each component of the bracket of Eq. 69 over t (|8 + s1 + 2 s2| <= 11,
#: |5 - s1 - 3 c2| <= 9, |6 + s1 + 5 c2| <= 12): ||phi_d|| <= 1e-4 k ||(11, 9, 12)||.
DISTURBANCE_FORCE_PEAKS = (11.0, 9.0, 12.0)
#: The same of Eq. 68 (|3 + s1 + 4 s2| <= 8, |5 - s1 - 5 s2| <= 11, |7 + c1 + 5 c2| <= 13).
DISTURBANCE_TORQUE_PEAKS = (8.0, 11.0, 13.0)
#: max over the sphere of ||d a_J2 / d b|| r^5 / (mu J2 R_E^2) (at the poles): the
#: J2 acceleration of two points rho apart differs by <= 12 mu J2 R_E^2 rho / r^5.
J2_GRADIENT_FACTOR = 12.0
#: ||F_gg|| / (mu lambda_max(J) / r^4) bound of the second-order gravity force (Eq. 6):
#: 3 ||J_bar|| + 15/2 lambda_max <= (15/2 + 15/2) lambda_max.
GRAVITY_GRADIENT_FORCE_FACTOR = 15.0


def disturbance_force_bound(scale: float) -> float:
    """Bound (N) of ||phi_d(t)|| over every t for the Eq. 69 force scaled by ``scale``."""
    return scale * DISTURBANCE_FORCE_SCALE * math.hypot(*DISTURBANCE_FORCE_PEAKS)


def disturbance_torque_bound(scale: float) -> float:
    """Bound (N m) of ||tau_d(t)|| over every t for the Eq. 68 torque scaled by ``scale``."""
    return scale * DISTURBANCE_TORQUE_SCALE * math.hypot(*DISTURBANCE_TORQUE_PEAKS)


@dataclass(frozen=True)
class SafetyFilter(Section):
    """The run-time-assurance filter's settings (env option ``safety_filter``,
    ``simulate(..., safety_filter=...)``; docs/model.md §12). ``True`` means these
    defaults; a mapping sets any of the fields. The mass and inertia ranges the filter
    is robust to default to the task's: the randomisation's ranges, or on the fixed
    case the nominal value and the scenario's true one."""

    _PATH: ClassVar[str] = "safety_filter"

    #: Buffer (m) beyond the keep-out radius that the barrier keeps, r_s = keep_out_radius + margin_m: absorbs the integrator's error and rounding (the bounds are for the exact flow).
    margin_m: float = 0.05
    #: Fraction κ₁ of the guaranteed authority φ_max / m_max that the keep-out barrier's braking curve assumes (a = κ₁ φ_max / m_max); the rest, 1 − κ₁, covers the disturbance, gravity and rotation margins (docs/model.md §12.3). In (0, 1).
    braking_fraction: float = 0.7
    #: Apply the speed limit ||v|| <= V(ρ) as well (the keep-out barrier, which alone carries the guarantee, is always on). Off by default: it is a best-effort condition, not part of the certificate, and it blocks a minimum-fuel approach (the `mpc` controller: 0 of 20 held-out episodes succeed with it, 20 of 20 without; docs/model.md §12.4).
    speed_limit: bool = False
    #: Speed limit v₀ (m/s) at the barrier radius r_s (safe-autonomy-sims' docking speed 0.2 m/s).
    speed_at_keep_out_mps: float = 0.2
    #: Slope k (1/s) of the speed limit V = v₀ + k (ρ − r_s) near the leader (0.03: above the approach of the sliding-mode laws, whose sliding surface flies ‖v‖ ≈ 0.016 ρ).
    speed_slope_per_s: float = 0.03
    #: Fraction κ₂ of φ_max / m_max the speed limit may demand: V V' <= a₂ = κ₂ φ_max / m_max (V follows the braking curve beyond V* = a₂ / k). With κ₁ + κ₂ + the margins <= 1 both constraints are always jointly feasible; above, the speed limit yields where they are not (docs/model.md §12.4). In (0, 1).
    speed_braking_fraction: float = 0.9
    #: Rate α (1/s) of the speed limit's exponential barrier condition dh/dt >= −α h.
    speed_rate_per_s: float = 0.2
    #: (low, high) of the true mass as a factor of the nominal that the filter is robust to; None: the task's (the randomisation's `mass_factor` range; on the fixed case, from 1 to the scenario's `follower.mass_factor`).
    mass_factor_range: tuple[float, float] | None = None
    #: (low, high) of the true inertia's principal-moment factors that the filter is robust to (its rotation bound during a hold); None: the task's (the randomisation's `inertia_factor` range; on the fixed case, from 1 to the true inertia's).
    inertia_factor_range: tuple[float, float] | None = None
    #: Multiplier of the Eq. 68–69 disturbance bounds the filter assumes, on top of the scenario's scale (1: exactly the bound of the scenario's disturbance).
    disturbance_bound_factor: float = 1.0
    #: Standard deviations k of the navigation position error that the barrier radius adds when navigation errors are on: r_s grows by :func:`navigation_allowance` = k σ_X (σ_X the per-axis position error std, white noise and bias, times `navigation.scale`; 0 with navigation off). The filter reads the measured state, so without it the certificate does not hold for the true state (docs/model.md §12.7). 0: no allowance.
    navigation_sigmas: float = 3.0

    def __post_init__(self) -> None:
        self._norm("margin_m", real, (">=", 0.0), ("<=", 1e3))
        self._norm("braking_fraction", real, (">", 0.0), ("<", 1.0))
        if not isinstance(self.speed_limit, (bool, np.bool_)):
            raise ConfigError(f"{self._path('speed_limit')} must be true or false, got "
                              f"{type_name(self.speed_limit)} {self.speed_limit!r}")
        object.__setattr__(self, "speed_limit", bool(self.speed_limit))
        self._norm("speed_at_keep_out_mps", real, (">", 0.0), ("<=", 1e3))
        self._norm("speed_slope_per_s", real, (">", 0.0), ("<=", 1e3))
        self._norm("speed_braking_fraction", real, (">", 0.0), ("<", 1.0))
        self._norm("speed_rate_per_s", real, (">", 0.0), ("<=", 1e3))
        for name in ("mass_factor_range", "inertia_factor_range"):
            if getattr(self, name) is not None:
                self._norm(name, interval, 1e-3, 1e3)
                if getattr(self, name)[0] <= 0.0:
                    raise ConfigError(f"{self._path(name)} must be > 0")
        self._norm("navigation_sigmas", real, (">=", 0.0), ("<=", 100.0))
        self._norm("disturbance_bound_factor", real, (">=", 0.0), ("<=", 1e6))

    @classmethod
    def from_option(cls, value: Any, path: str = "safety_filter") -> "SafetyFilter | None":
        """The settings of an option value: None or False (off), True (the defaults), a
        :class:`SafetyFilter`, or a mapping of its fields; anything else is refused with
        one line naming ``path``."""
        if value is None or value is False:
            return None
        if value is True:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, Mapping):
            return build_section(cls, value, path)
        raise ConfigError(f"{path} must be true, false, null or a mapping of the filter's "
                          f"settings, got {type_name(value)} {value!r}")


def safety_filter_table() -> str:
    """The markdown table of the :class:`SafetyFilter` fields (default, meaning),
    generated from the dataclass: the one source of the env manual's table."""
    import dataclasses

    from ..scenario.validation import field_docs
    docs = field_docs(SafetyFilter)
    rows = ["| Field | Default | Meaning |", "|---|---|---|"]
    for f in dataclasses.fields(SafetyFilter):
        rows.append(f"| `{f.name}` | `{f.default!r}` | {docs[f.name]} |")
    return "\n".join(rows)


# --- the flat parameter vector of the compiled filter --------------------------------
SF_LAYOUT = Layout("safety filter parameters", "SF_", "the compiled filter's settings and the "
                   "task's bounds, resolved by filter_params (the kernel configuration's "
                   "safety block)")
SF_R_S = SF_LAYOUT.add("r_s", 1, "barrier radius r_s = keep_out + margin (m)")
SF_A1 = SF_LAYOUT.add("a1", 1, "braking deceleration a of the keep-out barrier (m/s^2)")
SF_M_LO = SF_LAYOUT.add("m_lo", 1, "lower bound of the true mass (kg)")
SF_M_HI = SF_LAYOUT.add("m_hi", 1, "upper bound of the true mass (kg)")
SF_DIST_ACC = SF_LAYOUT.add("dist_acc", 1, "bound of ||phi_d|| / m_lo (m/s^2)")
SF_MU = SF_LAYOUT.add("mu", 1, "gravitational parameter (m^3/s^2)")
SF_J2_COEF = SF_LAYOUT.add("j2_coef", 1, "J2_GRADIENT_FACTOR mu J2 R_E^2 (m^5/s^2)")
SF_GG_COEF = SF_LAYOUT.add("gg_coef", 1, "GRAVITY_GRADIENT_FORCE_FACTOR mu (lmax(J0)/m0 + "
                           "lmax_hi/m_lo) (m^6/s^2)")
SF_ALPHA0 = SF_LAYOUT.add("alpha0", 1, "(sqrt(3) tau_max + ||tau_d||_max) / lambda_lo "
                          "(rad/s^2), without gravity")
SF_MG_COEF = SF_LAYOUT.add("mg_coef", 1, "3 mu spread / (2 lambda_lo): the gravity moment's "
                           "share of dOmega/dt r^3")
SF_GYRO = SF_LAYOUT.add("gyro", 1, "spread / (2 lambda_lo): the gyroscopic share of dOmega/dt "
                        "/ ||Omega||^2")
SF_SPEED_ON = SF_LAYOUT.add("speed_on", 1, "1: the speed limit is applied")
SF_V0 = SF_LAYOUT.add("v0", 1, "speed limit at r_s (m/s)")
SF_K = SF_LAYOUT.add("k", 1, "its slope (1/s)")
SF_A2 = SF_LAYOUT.add("a2", 1, "its braking deceleration (m/s^2)")
SF_ALPHA2 = SF_LAYOUT.add("alpha2", 1, "its exponential rate (1/s)")
SF_SIZE = SF_LAYOUT.close(globals())

# --- the filter's state (per episode) and the codes it returns -----------------------
FS_LAYOUT = Layout("safety filter state", "FS_", "what the filter carries from one control "
                   "step to the next (the accumulator's safety block)")
FS_DIR = FS_LAYOUT.add("dir", 3, "the certificate direction n (ECI unit vector; 0 before the "
                       "first step)")
FS_SIZE = FS_LAYOUT.close(globals())
#: bits of the code filter_force returns
FILTER_CHANGED = 1  # the force differs from sat(phi_cmd)
FILTER_RELAXED = 2  # the speed limit was dropped (no force met both)
FILTER_UNCERTIFIED = 4  # the keep-out half-space was out of the box's reach


#: The filter's per-episode figures (info, the evaluation tables, JSON), in order:
#: the fraction of control steps where it changed the force, the mean over the control
#: steps of ||Δφ / φ_max|| it added (0 where it did not act), the fraction of steps
#: where the speed limit yielded, and the number of steps outside the certified set.
SAFETY_KEYS = ("safety_interventions", "safety_delta_u", "safety_relaxed",
               "safety_uncertified")


def safety_summary(codes: np.ndarray, delta: np.ndarray) -> dict:
    """The :data:`SAFETY_KEYS` of one run from the filter's codes (FILTER_* bits) and the
    ||Δφ / φ_max|| of each applied control step."""
    codes = np.asarray(codes, dtype=np.int64)
    n = max(codes.size, 1)
    return {"safety_interventions": float(np.count_nonzero(codes & FILTER_CHANGED)) / n,
            "safety_delta_u": float(np.sum(delta)) / n,
            "safety_relaxed": float(np.count_nonzero(codes & FILTER_RELAXED)) / n,
            "safety_uncertified": int(np.count_nonzero(codes & FILTER_UNCERTIFIED))}


def _factor_range(given, default_lo: float, default_hi: float) -> tuple[float, float]:
    if given is not None:
        return float(given[0]), float(given[1])
    return float(default_lo), float(default_hi)


def pwm_allowance(scenario, m_lo: float) -> float:
    """Extra barrier radius (m) for on-off thrusters (docs/model.md §12.7), 0 with
    continuous actuators. The filter certifies the force held over the control period T;
    pulse-width modulation delivers the same impulse front-loaded (full thrust for
    w = |phi| T / phi_max, then nothing), and the impulse bit and the on-time quantum change
    it by at most max(min_impulse_bit, quantum phi_max / 2) per axis. Within the period the
    pulse train's position then differs from the held force's by at most
    sqrt(3) (phi_max T^2 / 8 + max(min_impulse_bit, quantum phi_max / 2) T) / m_lo
    (per axis w (T - w) phi_max / (2 m) <= phi_max T^2 / (8 m)); the barrier radius grows by
    that much, so the pulses keep the separation above keep_out + margin."""
    act = scenario.actuators
    if act.mode != "on_off":
        return 0.0
    T = scenario.integration.control_period
    impulse_error = max(act.min_impulse_bit_Ns, 0.5 * act.pulse_quantum_s * act.force_max)
    return math.sqrt(3.0) * (act.force_max * T * T / 8.0 + impulse_error * T) / m_lo


def navigation_allowance(scenario, sigmas: float) -> float:
    """Extra barrier radius (m) for navigation errors (docs/model.md §12.7), 0 with
    navigation off. The filter keeps h_n(x_hat) >= 0 for the measured state; the true
    separation along the barrier's normal n differs from the measured one by n.dX, whose
    standard deviation is, per axis, sigma_X = scale sqrt(position_white_m^2 +
    position_bias_m^2) (white noise plus the stationary Gauss-Markov bias, the same on
    every axis, so the same for any unit n). The radius grows by ``sigmas`` sigma_X: with
    3 (the default) the true separation keeps r_s with about 99.9 % one-sided confidence
    per control instant. Not covered: the velocity term |n.v_hat| |n.dv| / a of the bound,
    small at the slow closing speeds the braking curve leaves near r_s."""
    nav = scenario.navigation
    if nav.scale <= 0.0:
        return 0.0
    return sigmas * nav.scale * math.hypot(nav.position_white_m, nav.position_bias_m)


def filter_params(settings: SafetyFilter, scenario, randomization=None,
                  keep_out_radius: float = 1.0) -> np.ndarray:
    """The compiled filter's parameter vector (``SF_*``) of ``settings`` on a task: the
    scenario (its limits, constants, nominal follower, leader and disturbance), the
    randomisation ranges (None: the fixed case) and the keep-out radius (m). With on-off
    thrusters the barrier radius adds :func:`pwm_allowance`, with navigation errors
    :func:`navigation_allowance`."""
    fol, act = scenario.follower, scenario.actuators
    if randomization is not None:
        m_lo, m_hi = randomization.mass_factor
        f_lo, f_hi = randomization.inertia_factor
    else:  # the fixed case: the nominal model and the scenario's true plant
        m_lo, m_hi = min(1.0, fol.mass_factor), max(1.0, fol.mass_factor)
        J_nom = np.asarray(fol.inertia_nominal, dtype=float)
        e_nom = np.linalg.eigvalsh(J_nom)
        e_true = np.linalg.eigvalsh(np.asarray(fol.inertia_true, dtype=float))
        f_lo = min(1.0, e_true[0] / e_nom[0])
        f_hi = max(1.0, e_true[2] / e_nom[2])
    m_lo, m_hi = _factor_range(settings.mass_factor_range, m_lo, m_hi)
    f_lo, f_hi = _factor_range(settings.inertia_factor_range, f_lo, f_hi)
    m_lo, m_hi = m_lo * fol.mass_nominal, m_hi * fol.mass_nominal
    eig = np.linalg.eigvalsh(np.asarray(fol.inertia_nominal, dtype=float))
    lam_lo, lam_hi = f_lo * eig[0], f_hi * eig[2]
    spread = lam_hi - lam_lo
    dist = scenario.disturbance
    k = (dist.scale if dist.enabled else 0.0) * settings.disturbance_bound_factor
    phi_d = disturbance_force_bound(k * dist.force_scale)
    tau_d = disturbance_torque_bound(k * dist.torque_scale)
    c = scenario.constants
    lead = scenario.leader
    lam0 = float(np.linalg.eigvalsh(np.asarray(lead.inertia, dtype=float))[2])
    phi_max, tau_max = act.force_max, act.torque_max
    return SF_LAYOUT.pack(
        r_s=(keep_out_radius + settings.margin_m + pwm_allowance(scenario, m_lo)
             + navigation_allowance(scenario, settings.navigation_sigmas)),
        a1=settings.braking_fraction * phi_max / m_hi,
        m_lo=m_lo, m_hi=m_hi, dist_acc=phi_d / m_lo, mu=c.mu,
        j2_coef=J2_GRADIENT_FACTOR * c.mu * c.j2 * c.r_earth ** 2,
        gg_coef=GRAVITY_GRADIENT_FORCE_FACTOR * c.mu * (lam0 / lead.mass + lam_hi / m_lo),
        alpha0=(math.sqrt(3.0) * tau_max + tau_d) / lam_lo,
        mg_coef=1.5 * c.mu * spread / lam_lo, gyro=0.5 * spread / lam_lo,
        speed_on=float(settings.speed_limit), v0=settings.speed_at_keep_out_mps,
        k=settings.speed_slope_per_s,
        a2=settings.speed_braking_fraction * phi_max / m_hi,
        alpha2=settings.speed_rate_per_s)


# --- the exact QP: nearest point of {G x >= g} ∩ box ---------------------------------
#: relative feasibility tolerance of a candidate of the active-set enumeration
QP_FEASIBILITY_TOL = 1e-10
#: |det| / (product of the row norms) below which an active set counts as dependent
QP_INDEPENDENCE_TOL = 1e-12


def _active_sets() -> np.ndarray:
    """Every candidate active set of the QP's 8 rows (2 half-spaces, then the lower and
    upper face of each axis): (size, i0, i1, i2), by size; sets holding both faces of
    one axis are left out (empty)."""
    from itertools import combinations
    rows = []
    for k in range(4):
        for sub in combinations(range(8), k):
            axes = [(i - 2) // 2 for i in sub if i >= 2]
            if len(axes) == len(set(axes)):
                rows.append((k, *sub, *([0] * (3 - k))))
    return np.array(rows, dtype=np.int64)


#: the candidate active sets of :func:`project_box_halfspaces` (72 rows)
QP_ACTIVE_SETS = _active_sets()


@njit(cache=True)
def _row(G, g, lim, i):
    """Row i of the QP's 8 constraints a . x >= b: (a0, a1, a2, b)."""
    if i < 2:
        return G[i, 0], G[i, 1], G[i, 2], g[i]
    j = (i - 2) // 2
    s = 1.0 if (i - 2) % 2 == 0 else -1.0  # x_j >= -lim_j, then -x_j >= -lim_j
    return (s if j == 0 else 0.0), (s if j == 1 else 0.0), (s if j == 2 else 0.0), -lim[j]


@njit(cache=True)
def _feasible(G, g, m, lim, x0, x1, x2, tol):
    for i in range(m):
        s = G[i, 0] * x0 + G[i, 1] * x1 + G[i, 2] * x2
        if s < g[i] - tol * (1.0 + abs(g[i])):
            return False
    for j, xj in enumerate((x0, x1, x2)):
        if abs(xj) > lim[j] * (1.0 + tol) + tol:
            return False
    return True


@njit(cache=True)
def project_box_halfspaces(t, G, g, m, lim, x):
    """x = argmin ||x - t||^2 over {G[i] . x >= g[i], i < m} ∩ {|x_j| <= lim[j]} (3
    variables, m <= 2 half-spaces with nonzero normals), exactly. Returns False (x
    untouched) if the set is empty.

    Active-set enumeration: the minimiser is the projection of t onto the affine set of
    a linearly independent subset S of the active constraints, at most 3, whose KKT
    multipliers are >= 0 (the gradient t - x lies in the cone of the active normals and
    Carathéodory picks an independent subset). The candidates (:data:`QP_ACTIVE_SETS`,
    by size) are tried in turn; the first one that is feasible with multipliers >= 0
    is the minimiser (strict convexity: the KKT point is unique). Should rounding leave
    none verified, the feasible candidate of least cost is taken (any feasible
    candidate costs at least the minimum). ``tests/test_safety.py`` checks it against
    cvxpy."""
    best = np.inf
    b0 = b1 = b2 = 0.0
    found = False
    tol = QP_FEASIBILITY_TOL
    for r in range(QP_ACTIVE_SETS.shape[0]):
        k = QP_ACTIVE_SETS[r, 0]
        i, j, l = QP_ACTIVE_SETS[r, 1], QP_ACTIVE_SETS[r, 2], QP_ACTIVE_SETS[r, 3]
        if (k >= 1 and m <= i < 2) or (k >= 2 and m <= j < 2) or (k >= 3 and m <= l < 2):
            continue  # a half-space the problem does not have
        l1 = l2 = l3 = 0.0
        if k == 0:
            x0, x1, x2 = t[0], t[1], t[2]
        elif k == 1:
            a0, a1, a2, bi = _row(G, g, lim, i)
            nn = a0 * a0 + a1 * a1 + a2 * a2
            if nn == 0.0:
                continue
            l1 = (bi - (a0 * t[0] + a1 * t[1] + a2 * t[2])) / nn
            x0, x1, x2 = t[0] + l1 * a0, t[1] + l1 * a1, t[2] + l1 * a2
        elif k == 2:
            a0, a1, a2, bi = _row(G, g, lim, i)
            c0, c1, c2, bj = _row(G, g, lim, j)
            g11 = a0 * a0 + a1 * a1 + a2 * a2
            g22 = c0 * c0 + c1 * c1 + c2 * c2
            g12 = a0 * c0 + a1 * c1 + a2 * c2
            det = g11 * g22 - g12 * g12
            if not det > QP_INDEPENDENCE_TOL * g11 * g22:
                continue
            r1 = bi - (a0 * t[0] + a1 * t[1] + a2 * t[2])
            r2 = bj - (c0 * t[0] + c1 * t[1] + c2 * t[2])
            l1 = (g22 * r1 - g12 * r2) / det
            l2 = (g11 * r2 - g12 * r1) / det
            x0 = t[0] + l1 * a0 + l2 * c0
            x1 = t[1] + l1 * a1 + l2 * c1
            x2 = t[2] + l1 * a2 + l2 * c2
        else:  # three independent rows: the point of the three planes (Cramer)
            a00, a01, a02, bi = _row(G, g, lim, i)
            a10, a11, a12, bj = _row(G, g, lim, j)
            a20, a21, a22, bl = _row(G, g, lim, l)
            c00 = a11 * a22 - a12 * a21
            c01 = a12 * a20 - a10 * a22
            c02 = a10 * a21 - a11 * a20
            det = a00 * c00 + a01 * c01 + a02 * c02
            norms = (math.sqrt(a00 * a00 + a01 * a01 + a02 * a02)
                     * math.sqrt(a10 * a10 + a11 * a11 + a12 * a12)
                     * math.sqrt(a20 * a20 + a21 * a21 + a22 * a22))
            if not abs(det) > QP_INDEPENDENCE_TOL * norms:
                continue
            x0 = (bi * c00 + bj * (a02 * a21 - a01 * a22) + bl * (a01 * a12 - a02 * a11)) / det
            x1 = (bi * c01 + bj * (a00 * a22 - a02 * a20) + bl * (a02 * a10 - a00 * a12)) / det
            x2 = (bi * c02 + bj * (a01 * a20 - a00 * a21) + bl * (a00 * a11 - a01 * a10)) / det
            # multipliers: A_S^T lambda = x - t (the transpose system, Cramer again)
            e0, e1, e2 = x0 - t[0], x1 - t[1], x2 - t[2]
            l1 = (e0 * c00 + e1 * c01 + e2 * c02) / det
            l2 = (e0 * (a21 * a02 - a01 * a22) + e1 * (a00 * a22 - a20 * a02)
                  + e2 * (a20 * a01 - a00 * a21)) / det
            l3 = (e0 * (a01 * a12 - a11 * a02) + e1 * (a10 * a02 - a00 * a12)
                  + e2 * (a00 * a11 - a10 * a01)) / det
        if not _feasible(G, g, m, lim, x0, x1, x2, tol):
            continue
        cost = (x0 - t[0]) ** 2 + (x1 - t[1]) ** 2 + (x2 - t[2]) ** 2
        if cost < best:
            best = cost
            b0, b1, b2 = x0, x1, x2
            found = True
        scale = tol * (1.0 + math.sqrt(cost))
        if l1 >= -scale and l2 >= -scale and l3 >= -scale:
            b0, b1, b2 = x0, x1, x2  # the KKT point: the minimiser
            break
    if found:
        x[0] = min(max(b0, -lim[0]), lim[0])  # the box exactly (met to rounding)
        x[1] = min(max(b1, -lim[1]), lim[1])
        x[2] = min(max(b2, -lim[2]), lim[2])
    return found


# --- the keep-out barrier ------------------------------------------------------------
@njit(cache=True)
def barrier(s, sdot, r_s, a):
    """h = s - r_s - max(-sdot, 0)^2 / (2 a): the braking-distance barrier of the
    separation s (m) along a fixed direction and its rate sdot (m/s)."""
    closing = -sdot if sdot < 0.0 else 0.0
    return s - r_s - closing * closing / (2.0 * a)


@njit(cache=True)
def _hold_is_safe(s0, v0, c, a, T):
    """Whether the worst case of one hold, s(tau) >= s0 + v0 tau + c tau^2 / 2 (s0 the
    margin n.d - r_s, v0 = n.v, c the lower bound of n.(d'') over the hold), keeps
    s >= 0 over [0, T] and ends with h >= 0. Monotone in c."""
    if s0 < 0.0:
        return False
    pT = s0 + v0 * T + 0.5 * c * T * T
    vT = v0 + c * T
    if vT < 0.0:
        if pT < vT * vT / (2.0 * a):
            return False
    elif pT < 0.0:
        return False
    if c > 0.0 and v0 < 0.0 and -v0 < c * T:  # the minimum inside the hold
        if s0 - v0 * v0 / (2.0 * c) < 0.0:
            return False
    return True


#: bisection steps of the least safe acceleration (each halves the bracket)
THRESHOLD_BISECTIONS = 64


@njit(cache=True)
def required_acceleration(s0, v0, a, T, c_floor, c_ceiling):
    """The least c in [c_floor, c_ceiling] with :func:`_hold_is_safe` (to 2^-64 of the
    bracket, rounded towards safety): -inf if c_floor already is, +inf if not even
    c_ceiling is."""
    if _hold_is_safe(s0, v0, c_floor, a, T):
        return -np.inf
    if not _hold_is_safe(s0, v0, c_ceiling, a, T):
        return np.inf
    lo, hi = c_floor, c_ceiling
    for _ in range(THRESHOLD_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if _hold_is_safe(s0, v0, mid, a, T):
            hi = mid
        else:
            lo = mid
    return hi


@njit(cache=True)
def relative_motion(x):
    """(d, v, rho): the follower's position and velocity relative to the leader (ECI)
    and its distance."""
    d = np.empty(3)
    v = np.empty(3)
    for i in range(3):
        d[i] = x[FOLLOWER + S_B + i] - x[LEADER + S_B + i]
        v[i] = x[FOLLOWER + S_V + i] - x[LEADER + S_V + i]
    return d, v, math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])


@njit(cache=True)
def certificate(d, v, rho, fp, fstate, n):
    """The direction n (into ``n``) whose barrier certifies the state: the line of sight
    d / rho or the stored direction, whichever has the larger h (the stored one is
    certified by the previous hold). Returns that h."""
    r_s, a = fp[SF_R_S], fp[SF_A1]
    best = -np.inf
    if rho > 0.0:
        s = rho
        sdot = (d[0] * v[0] + d[1] * v[1] + d[2] * v[2]) / rho
        best = barrier(s, sdot, r_s, a)
        for i in range(3):
            n[i] = d[i] / rho
    nn = fstate[FS_DIR] ** 2 + fstate[FS_DIR + 1] ** 2 + fstate[FS_DIR + 2] ** 2
    if nn > 0.5:  # a stored direction (a unit vector; zero before the first step)
        s = fstate[FS_DIR] * d[0] + fstate[FS_DIR + 1] * d[1] + fstate[FS_DIR + 2] * d[2]
        sdot = fstate[FS_DIR] * v[0] + fstate[FS_DIR + 1] * v[1] + fstate[FS_DIR + 2] * v[2]
        h = barrier(s, sdot, r_s, a)
        if h > best:
            best = h
            for i in range(3):
                n[i] = fstate[FS_DIR + i]
    return best


@njit(cache=True)
def hold_bounds(x, rho, speed, T, fp, phi_max):
    """(W, theta): bounds over one hold of T of ||w||, the relative acceleration beside
    the follower's own force (the disturbance over the lightest mass, the point-mass
    and J2 gravity differences over the reachable separation, the second-order gravity
    forces of both bodies) in m/s^2, and of the follower's rotation angle (rad)
    (docs/model.md §12.2)."""
    mu = fp[SF_MU]
    m_lo = fp[SF_M_LO]
    a_max = math.sqrt(3.0) * phi_max / m_lo + fp[SF_DIST_ACC]
    rho_max = rho + speed * T + a_max * T * T  # twice the force's reach: gravity is far less
    r0 = 0.0
    v0sq = 0.0
    for i in range(3):
        r0 += x[LEADER + S_B + i] ** 2
        v0sq += x[LEADER + S_V + i] ** 2
    r_min = math.sqrt(r0) - math.sqrt(v0sq) * T - rho_max  # either body, over the hold
    if not r_min > 0.0:
        return np.inf, np.inf
    tidal = 2.0 * mu * rho_max / r_min ** 3
    j2 = fp[SF_J2_COEF] * rho_max / r_min ** 5
    gg = fp[SF_GG_COEF] / r_min ** 4
    w = fp[SF_DIST_ACC] + tidal + j2 + gg
    if tidal + j2 + gg > a_max:  # the reach above assumed gravity below the force's
        return np.inf, np.inf
    om = 0.0
    for i in range(3):
        om += x[FOLLOWER + S_OMEGA + i] ** 2
    om = math.sqrt(om)
    alpha0 = fp[SF_ALPHA0] + fp[SF_MG_COEF] / r_min ** 3
    om_max = om + alpha0 * T
    alpha = alpha0 + fp[SF_GYRO] * om_max * om_max
    theta = om * T + 0.5 * alpha * T * T
    return w, theta


@njit(cache=True)
def speed_limit(rho_e, v0, k, a2):
    """(V, dV/drho) at rho_e = rho - r_s >= 0: v0 + k rho_e up to V* = a2 / k, then the
    braking curve sqrt(V*^2 + 2 a2 (rho_e - rho*)) (so V V' <= a2 everywhere)."""
    if rho_e < 0.0:
        rho_e = 0.0
    v_star = a2 / k
    if v_star <= v0:  # the braking curve from v0 at once
        V = math.sqrt(v0 * v0 + 2.0 * a2 * rho_e)
        return V, a2 / V
    rho_star = (v_star - v0) / k
    if rho_e <= rho_star:
        return v0 + k * rho_e, k
    V = math.sqrt(v_star * v_star + 2.0 * a2 * (rho_e - rho_star))
    return V, a2 / V


@njit(cache=True)
def _body(R, x, off, out):
    """out = R^T u for the ECI vector u = x[off:off+3] (R body -> ECI, row-major)."""
    for j in range(3):
        out[j] = R[j] * x[off] + R[3 + j] * x[off + 1] + R[6 + j] * x[off + 2]


#: h (m) down to which a state counts as inside the keep-out barrier's set: the rounding of
#: the relative position, a difference of ECI positions of ~1e7 m (one ulp ~ 1e-9 m, a few
#: per step); the shortfall is far below ``margin_m``
SAFE_SET_TOL = 1e-6

#: a constraint's right-hand side is raised by this fraction of phi_max, so that the QP's
#: rounding (QP_FEASIBILITY_TOL) never leaves it short
CONSTRAINT_TIGHTENING = 1e-9


@njit(cache=True)
def filter_force(x, phi, T, fp, phi_lim, fstate, out):
    """The filtered force (follower axes, N) into ``out`` for the force ``phi`` the
    actuators would apply (inside the box ``phi_lim``), held for T s from the state x.
    Updates the certificate direction in ``fstate``; returns the FILTER_* bits."""
    R = x[FOLLOWER + S_R:FOLLOWER + S_R + 9]
    d, v, rho = relative_motion(x)
    speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    phi_max = max(phi_lim[0], max(phi_lim[1], phi_lim[2]))
    phi_min = min(phi_lim[0], min(phi_lim[1], phi_lim[2]))
    m_lo, m_hi = fp[SF_M_LO], fp[SF_M_HI]
    G = np.zeros((2, 3))
    g = np.zeros(2)
    m = 0
    code = 0
    w, theta = hold_bounds(x, rho, speed, T, fp, phi_max)
    # 1. keep-out: n1 . phi >= beta1 (n1 = R^T n)
    n = np.zeros(3)
    h = certificate(d, v, rho, fp, fstate, n)
    s0 = n[0] * d[0] + n[1] * d[1] + n[2] * d[2] - fp[SF_R_S]
    v0 = n[0] * v[0] + n[1] * v[1] + n[2] * v[2]
    n1 = np.empty(3)
    for j in range(3):
        n1[j] = R[j] * n[0] + R[3 + j] * n[1] + R[6 + j] * n[2]
    reach = abs(n1[0]) * phi_lim[0] + abs(n1[1]) * phi_lim[1] + abs(n1[2]) * phi_lim[2]
    rot = math.sqrt(3.0) * phi_max * theta  # the hold's rotation of the force, worst case
    c_floor = -(reach + rot) / m_lo - w  # no force of the box gives less
    c_ceiling = (reach - rot) / m_hi - w  # what the box guarantees
    c = required_acceleration(max(s0, 0.0), v0, fp[SF_A1], T, c_floor, c_ceiling) \
        if math.isfinite(w) and h >= -SAFE_SET_TOL else np.inf
    if c == np.inf or not c_ceiling > c_floor:  # outside the certified set: brake
        code |= FILTER_UNCERTIFIED
        for j in range(3):
            out[j] = phi_lim[j] if n1[j] > 0.0 else (-phi_lim[j] if n1[j] < 0.0 else phi[j])
    else:
        if c > -np.inf:
            need = c + w
            beta1 = rot + (m_hi * need if need >= 0.0 else m_lo * need)
            for j in range(3):
                G[m, j] = n1[j]
            g[m] = beta1 + CONSTRAINT_TIGHTENING * phi_max
            m += 1
        keep_m = m
        # 2. the speed limit: (R^T v/|v|) . phi <= m q, as -(..) . phi >= -m q
        if fp[SF_SPEED_ON] != 0.0 and speed > 0.0 and rho > 0.0 and math.isfinite(w):
            V, dV = speed_limit(rho - fp[SF_R_S], fp[SF_V0], fp[SF_K], fp[SF_A2])
            rho_dot = (d[0] * v[0] + d[1] * v[1] + d[2] * v[2]) / rho
            q = dV * rho_dot + fp[SF_ALPHA2] * (V - speed) - w
            beta2 = -(m_lo * q if q >= 0.0 else m_hi * q)
            for j in range(3):
                G[m, j] = -(R[j] * v[0] + R[3 + j] * v[1] + R[6 + j] * v[2]) / speed
            g[m] = beta2 + CONSTRAINT_TIGHTENING * phi_max
            m += 1
        # the command itself when it meets every constraint (no intervention) ...
        ok = True
        for i in range(m):
            if G[i, 0] * phi[0] + G[i, 1] * phi[1] + G[i, 2] * phi[2] < g[i]:
                ok = False
        if ok:
            for j in range(3):
                out[j] = phi[j]
        elif not project_box_halfspaces(phi, G, g, m, phi_lim, out):
            code |= FILTER_RELAXED  # ... else the nearest force, or without the speed limit
            if not project_box_halfspaces(phi, G, g, keep_m, phi_lim, out):
                code |= FILTER_UNCERTIFIED  # the keep-out's reach lost to rounding: brake
                for j in range(3):
                    out[j] = phi_lim[j] if n1[j] > 0.0 else (
                        -phi_lim[j] if n1[j] < 0.0 else phi[j])
    for j in range(3):
        fstate[FS_DIR + j] = n[j]
        if out[j] != phi[j]:
            code |= FILTER_CHANGED
    _ = phi_min
    return code
