"""Episode initial conditions: the paper case, randomised draws, and pinned values.

An episode is fixed by an :class:`EpisodeConditions`: the Table 2 relative state
(position, velocity, attitude, angular velocity), the follower's true inertia and
mass (the parameter uncertainty of docs/model.md §3) and the phase of the Eq. 68-69
disturbance. :func:`sample_episode` is the ONE function that draws them; the single
env and the vector env both call it with their own ``np_random``, so sub-env i of a
vector env seeded with s reproduces a single env seeded with s + i.

Randomised ranges (:class:`RandomizationRanges`, defaults), all around the scenario's
paper case (docs/model.md §6):

===========================  =======================================================
quantity                     draw
===========================  =======================================================
position X(0)                scenario X(0) + U[-200, 200] m per axis (leader axes)
velocity dX/dt(0)            scenario value + U[-1, 1] m/s per axis
attitude Q(0)                principal angle U[60, 150] deg about a uniformly random
                             axis (normalised standard normal: uniform on the sphere)
angular velocity Q w~(0)     scenario value + U[-2e-3, 2e-3] rad/s per axis
                             (the leader's rate follows [D8]: the follower starts
                             non-rotating)
follower inertia J_true      J_nom scaled by f_i ~ U[0.7, 1.3] per principal axis:
                             J_true = D J_nom D, D = diag(sqrt(f)) (so J_ii -> f_i J_ii;
                             symmetric positive definite by construction). A draw
                             whose principal moments break the triangle inequality is
                             rejected and redrawn (up to ``max_inertia_draws``); for
                             the paper's J_nom no draw is ever rejected.
follower mass m_true         m_nom * U[0.9, 1.1]
disturbance phase            U[0, 2000) s: the follower feels d(t + phase)
===========================  =======================================================

The draws happen in the order of this table, and ALL of them happen even when
``options`` pins some values, so pinning one quantity never changes the others.
Without ranges (``ranges=None``, the paper env) nothing is drawn and every unpinned
value is the scenario's: :func:`paper_conditions`, which :func:`prox_env.task.sim.simulate`
flies too. :func:`episode_arrays` is the one path from conditions to the kernels'
arrays.

``reset(options=...)`` keys (any subset; unknown keys raise ``ValueError``):
``position`` (3, m), ``velocity`` (3, m/s), ``attitude_angle_deg`` (deg, [0, 180]),
``attitude_axis`` (3, nonzero), ``angular_velocity`` (3, rad/s), ``inertia_factor``
(3 factors f, > 0), ``mass_factor`` (> 0), ``disturbance_phase`` (s).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..scenario.config import (MAX_RELATIVE_POSITION_M, MAX_RELATIVE_VELOCITY_MPS,
                               MAX_UNCERTAINTY_FACTOR, MIN_UNCERTAINTY_FACTOR, Scenario)
from numba import njit

from ..physics.layout import PARAM_LAYOUT, STATE_LAYOUT
from ..physics.lie import exp_so3
from ..scenario.derived import (initial_state, leader_initial_rate, leader_initial_state,
                                pack_params, relative_attitude)
from ..scenario import streams
from ..scenario.streams import standard_normal, uniform
from ..scenario.validation import (ConfigError, Section, integer, interval, real, vector,
                                   inertia_violation)

#: |axis| below which the drawn attitude axis is redrawn (:func:`_draw`'s loop).
_MIN_AXIS_NORM = 1e-9

OPTION_KEYS = ("position", "velocity", "attitude_angle_deg", "attitude_axis",
               "angular_velocity", "inertia_factor", "mass_factor", "disturbance_phase")


@dataclass(frozen=True)
class RandomizationRanges(Section):
    """Ranges of the randomised episodes (``prox_env/ProxOps-v0``); see the module table.

    Offsets are half-widths of uniform draws around the scenario's value; pairs are
    ``(low, high)`` of a uniform draw. A zero half-width or ``low == high`` fixes
    that quantity. Bad values raise ``ConfigError`` (a ``ValueError``) naming the field
    (``randomization.<field>``, the env argument).
    """

    _PATH: ClassVar[str] = "randomization"

    #: Half-width (m) of the per-axis uniform offset of X(0).
    position_offset_m: float = 200.0
    #: Half-width (m/s) of the per-axis uniform offset of dX/dt(0).
    velocity_offset_mps: float = 1.0
    #: Principal angle of Q(0) (deg), uniform in [low, high], within [0, 180].
    attitude_angle_deg: tuple[float, float] = (60.0, 150.0)
    #: Half-width (rad/s) of the per-axis uniform offset of Q w~(0).
    angular_velocity_offset_radps: float = 2e-3
    #: Factor f_i of each principal moment of J_nom, uniform in [low, high], > 0.
    inertia_factor: tuple[float, float] = (0.7, 1.3)
    #: Factor of m_nom, uniform in [low, high], > 0.
    mass_factor: tuple[float, float] = (0.9, 1.1)
    #: Disturbance phase (s), uniform in [low, high).
    disturbance_phase_s: tuple[float, float] = (0.0, 2000.0)
    #: Inertia draws tried before giving up on the triangle inequality (RuntimeError).
    max_inertia_draws: int = 100

    def __post_init__(self) -> None:
        for name, top in (("position_offset_m", MAX_RELATIVE_POSITION_M),
                          ("velocity_offset_mps", MAX_RELATIVE_VELOCITY_MPS),
                          ("angular_velocity_offset_radps", 10.0)):
            self._norm(name, real, (">=", 0.0), ("<=", top))
        self._norm("attitude_angle_deg", interval, 0.0, 180.0)
        for name in ("inertia_factor", "mass_factor"):
            self._norm(name, interval, MIN_UNCERTAINTY_FACTOR, MAX_UNCERTAINTY_FACTOR)
        self._norm("disturbance_phase_s", interval, -1e9, 1e9)
        self._norm("max_inertia_draws", integer, 1, 10_000)

    def position_box(self, scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) corners of the box X(0) is drawn from (m, leader axes)."""
        centre = np.asarray(scenario.initial_relative.position, dtype=float)
        return centre - self.position_offset_m, centre + self.position_offset_m


@dataclass(frozen=True)
class EpisodeConditions:
    """Everything that distinguishes one episode from another (SI units, leader axes).

    ``inertia_factor`` None means the scenario's own J_true (its ``inertia_factor``
    applied element-wise, [D3]); otherwise J_true = D J_nom D with D = diag(sqrt(f)).
    """

    position: tuple[float, float, float]  # X(0), m
    velocity: tuple[float, float, float]  # dX/dt(0) = Q nu~(0), m/s
    attitude_angle_deg: float  # principal angle of Q(0), deg
    attitude_axis: tuple[float, float, float]  # axis of Q(0), any nonzero length
    angular_velocity: tuple[float, float, float]  # Q w~(0), rad/s
    inertia_factor: tuple[float, float, float] | None  # f per principal axis, or None
    mass_factor: float  # m_true / m_nom
    disturbance_phase: float  # s

    def attitude(self) -> np.ndarray:
        """Q(0) (3, 3) (:func:`prox_env.scenario.derived.relative_attitude`)."""
        return relative_attitude(self.attitude_angle_deg, self.attitude_axis)

    def follower_inertia(self, scenario: Scenario) -> np.ndarray:
        """True follower inertia (3, 3), kg m^2."""
        if self.inertia_factor is None:
            return scenario.follower.inertia_true
        return scaled_inertia(np.asarray(scenario.follower.inertia_nominal, dtype=float),
                              np.asarray(self.inertia_factor, dtype=float))

    def follower_mass(self, scenario: Scenario) -> float:
        """True follower mass (kg), computed as ``Follower.mass_true`` does."""
        return self.mass_factor * scenario.follower.mass_nominal


def scaled_inertia(J_nom: np.ndarray, f: np.ndarray) -> np.ndarray:
    """D J_nom D with D = diag(sqrt(f)): entry (i, j) times sqrt(f_i f_j), the diagonal
    exactly f_i J_ii. Symmetric positive definite whenever J_nom is."""
    F = np.sqrt(np.outer(f, f))
    np.fill_diagonal(F, f)
    return F * J_nom


def inertia_is_physical(J: np.ndarray) -> bool:
    """Symmetric positive definite with principal moments obeying the triangle
    inequality: :func:`prox_env.scenario.validation.inertia_violation`, the scenario's check."""
    return inertia_violation(J) is None


def paper_conditions(scenario: Scenario) -> EpisodeConditions:
    """The scenario's own (paper) initial conditions and parameters."""
    rel = scenario.initial_relative
    follower = scenario.follower
    return EpisodeConditions(
        position=rel.position, velocity=rel.velocity,
        attitude_angle_deg=rel.attitude_angle_deg, attitude_axis=rel.attitude_axis,
        angular_velocity=rel.angular_velocity, inertia_factor=None,
        mass_factor=follower.mass_factor, disturbance_phase=scenario.disturbance.phase)


def _check_options(options: Mapping[str, Any], scenario: Scenario) -> dict[str, Any]:
    """Validated pinned values: a ValueError names the option and the problem."""
    if not isinstance(options, Mapping):
        raise ConfigError(f"reset options must be a dict, got {type(options).__name__}")
    unknown = [k for k in options if k not in OPTION_KEYS]
    if unknown:
        raise ConfigError(f"unknown reset option(s) {unknown}; allowed: {', '.join(OPTION_KEYS)}")
    out: dict[str, Any] = {}
    for key, value in options.items():
        name = f"options[{key!r}]"
        if key in ("position", "velocity", "angular_velocity", "attitude_axis",
                   "inertia_factor"):
            vec = vector(name, value, 3)
            if key == "attitude_axis" and not any(vec):
                raise ConfigError(f"{name} must be a nonzero vector, got {list(vec)}")
            if key == "inertia_factor":
                if min(vec) <= 0.0:
                    raise ConfigError(f"{name} must be 3 factors > 0, got {list(vec)}")
                J = scaled_inertia(np.asarray(scenario.follower.inertia_nominal, float),
                                   np.asarray(vec))
                if not inertia_is_physical(J):
                    raise ConfigError(f"{name} = {list(vec)} gives a true inertia whose "
                                      f"principal moments violate the triangle inequality")
            out[key] = vec
        elif key == "attitude_angle_deg":
            out[key] = real(name, value, (">=", 0.0), ("<=", 180.0))
        elif key == "mass_factor":
            out[key] = real(name, value, (">", 0.0))
        else:
            out[key] = real(name, value)
    return out


def _draw(rng: np.random.Generator, ranges: RandomizationRanges,
          scenario: Scenario) -> dict[str, Any]:
    """One draw of every randomised quantity, in the documented order."""
    rel = scenario.initial_relative
    d_pos = rng.uniform(-ranges.position_offset_m, ranges.position_offset_m, 3)
    d_vel = rng.uniform(-ranges.velocity_offset_mps, ranges.velocity_offset_mps, 3)
    angle = rng.uniform(*ranges.attitude_angle_deg)
    axis = rng.standard_normal(3)
    while not np.linalg.norm(axis) > _MIN_AXIS_NORM:  # measure zero; a well-defined axis
        axis = rng.standard_normal(3)
    axis = axis / np.linalg.norm(axis)
    d_rate = rng.uniform(-ranges.angular_velocity_offset_radps,
                         ranges.angular_velocity_offset_radps, 3)
    J_nom = np.asarray(scenario.follower.inertia_nominal, dtype=float)
    checked = _inertia_draw_checked(ranges, scenario)  # False: every draw proven physical
    for _ in range(ranges.max_inertia_draws):
        f = rng.uniform(*ranges.inertia_factor, 3)
        if not checked or inertia_is_physical(scaled_inertia(J_nom, f)):
            break
    else:
        raise RuntimeError(
            f"RandomizationRanges.inertia_factor {ranges.inertia_factor}: no physical inertia "
            f"in {ranges.max_inertia_draws} draws (triangle inequality); narrow the range")
    mass = rng.uniform(*ranges.mass_factor)
    phase = rng.uniform(*ranges.disturbance_phase_s)
    return dict(
        position=tuple((np.asarray(rel.position) + d_pos).tolist()),
        velocity=tuple((np.asarray(rel.velocity) + d_vel).tolist()),
        attitude_angle_deg=float(angle), attitude_axis=tuple(axis.tolist()),
        angular_velocity=tuple((np.asarray(rel.angular_velocity) + d_rate).tolist()),
        inertia_factor=tuple(f.tolist()), mass_factor=float(mass),
        disturbance_phase=float(phase))


def sample_episode(rng: np.random.Generator, scenario: Scenario,
                   ranges: RandomizationRanges | None,
                   options: Mapping[str, Any] | None = None,
                   fixed: Mapping[str, Any] | None = None) -> EpisodeConditions:
    """The conditions of the next episode: drawn from ``ranges`` with ``rng`` (or the
    scenario's own values when ``ranges`` is None), then ``fixed`` (conditions the env
    pins for every episode: :data:`prox_env.envs.env_setup.DRAWN_FIELDS`, already valid)
    and ``options`` (this reset's) pinned over them. Every draw happens either way."""
    pinned = _check_options(options, scenario) if options else {}
    if ranges is not None:
        pinned = {**_draw(rng, ranges, scenario), **(fixed or {}), **pinned}
    base = paper_conditions(scenario)
    return dataclasses.replace(base, **pinned) if pinned else base


def episode_arrays(scenario: Scenario, conditions: EpisodeConditions | None = None,
                   navigation_key: int | None = None):
    """(x0 (36,), params (PARAM_SIZE,)): the initial two-body state and the parameter vector of
    :mod:`prox_env.physics.layout` for an episode with ``conditions`` (default: the scenario's
    own, :func:`paper_conditions`) and the navigation errors keyed by ``navigation_key``
    (the envs': :func:`prox_env.task.navigation.navigation_key` of the episode's
    generator; None: the scenario's ``navigation.seed``)."""
    if conditions is None:
        conditions = paper_conditions(scenario)
    c = conditions
    x0 = initial_state(scenario, position=c.position, velocity=c.velocity,
                       attitude=c.attitude(), angular_velocity=c.angular_velocity)
    p = pack_params(scenario, follower_inertia=c.follower_inertia(scenario),
                    follower_mass=c.follower_mass(scenario),
                    disturbance_phase=c.disturbance_phase, navigation_key=navigation_key)
    return x0, p


# ----------------------------------------------------------------- many episodes at once
# The vector env's reset draws and packs every row's episode here, on the rows' PCG64
# states (:mod:`prox_env.scenario.streams`): the same draws, in the same order, as
# :func:`sample_episode` with each row's generator, and the arrays of :func:`episode_arrays`
# from the same NumPy operations applied to stacks (a stacked ``matmul`` / ``inv`` runs the
# same BLAS / LAPACK call on every 3x3 slice as the row's own ``@`` / ``inv``), bit for bit
# (``tests/test_batch_reset.py``). :func:`batch_draw_supported` says which settings take it;
# the others take the row path.

#: One row of :func:`sample_episodes`: each condition's columns, in the order of the draws.
CONDITION_COLUMNS = (("position", slice(0, 3)), ("velocity", slice(3, 6)),
                     ("attitude_angle_deg", 6), ("attitude_axis", slice(7, 10)),
                     ("angular_velocity", slice(10, 13)), ("inertia_factor", slice(13, 16)),
                     ("mass_factor", 16), ("disturbance_phase", 17))
#: Columns of one row of :func:`sample_episodes`.
CONDITION_SIZE = 18
#: Relative margin by which every corner of the inertia-factor box must satisfy the
#: triangle inequality for :func:`inertia_box_always_physical` (far above the rounding of
#: a moment, ~1e-16, and above the 1e-12 slack of the check).
INERTIA_BOX_MARGIN = 1e-9


@functools.lru_cache(maxsize=64)
def inertia_box_always_physical(J_nom: tuple, low: float, high: float) -> bool:
    """True when EVERY factor draw f in [low, high]^3 gives a physical J_true = D J_nom D:
    proven, not sampled, for a diagonal J_nom (then J_true = diag(f_i J_ii), whose
    principal moments are its diagonal: each triangle inequality f_a J_a <= f_b J_b + f_c J_c
    is linear in f, so it holds on the whole box when it holds at the 8 corners, here with
    the relative margin :data:`INERTIA_BOX_MARGIN`; positive definite as low > 0 and
    J_ii > 0). False otherwise (a non-diagonal J_nom, or a box with a corner near or past
    the boundary): each draw is then checked by :func:`inertia_is_physical`."""
    J = np.asarray(J_nom, dtype=float)
    if not (low > 0.0 and np.array_equal(J, np.diag(np.diag(J))) and (np.diag(J) > 0).all()):
        return False
    d = np.diag(J)
    for corner in itertools.product((low, high), repeat=3):
        m = np.asarray(corner) * d
        for a in range(3):
            if not m[a] <= (m.sum() - m[a]) * (1.0 - INERTIA_BOX_MARGIN) \
                    - INERTIA_BOX_MARGIN * m.sum():
                return False
    return True


def _inertia_draw_checked(ranges: RandomizationRanges, scenario: Scenario) -> bool:
    """Whether each inertia-factor draw must be checked (not proven by the box)."""
    return not inertia_box_always_physical(scenario.follower.inertia_nominal,
                                           *ranges.inertia_factor)


def batch_draw_supported(scenario: Scenario, ranges: RandomizationRanges | None,
                         fixed: Mapping[str, Any] | None) -> bool:
    """Whether :func:`sample_episodes` / :func:`episode_arrays_batch` reproduce the row path
    for these settings: randomised, nothing pinned, Table 2 velocities in leader axes and
    an inertia box proven physical (:func:`inertia_box_always_physical`), and the compiled
    streams giving NumPy's numbers in this process (:func:`~prox_env.scenario.streams.matches_numpy`)."""
    return (ranges is not None and not fixed and scenario.initial_relative.frame == "leader"
            and not _inertia_draw_checked(ranges, scenario) and streams.matches_numpy())


@njit(cache=True)
def _draw_rows(streams, rows, half_widths, pairs, out):
    """The raw draws of :func:`_draw` for ``streams[rows[j]]`` into ``out[j]`` (offsets,
    angle, unnormalised axis, factors): half_widths = (position, velocity, rate),
    pairs (4, 2) = (angle, inertia factor, mass factor, phase) ranges."""
    for j in range(rows.shape[0]):
        s = streams[rows[j]]
        o = out[j]
        for k in range(3):
            o[k] = uniform(s, -half_widths[0], half_widths[0])
        for k in range(3):
            o[3 + k] = uniform(s, -half_widths[1], half_widths[1])
        o[6] = uniform(s, pairs[0, 0], pairs[0, 1])
        while True:
            for k in range(3):
                o[7 + k] = standard_normal(s)
            if math.sqrt(o[7] * o[7] + o[8] * o[8] + o[9] * o[9]) > _MIN_AXIS_NORM:
                break
        for k in range(3):
            o[10 + k] = uniform(s, -half_widths[2], half_widths[2])
        for k in range(3):
            o[13 + k] = uniform(s, pairs[1, 0], pairs[1, 1])
        o[16] = uniform(s, pairs[2, 0], pairs[2, 1])
        o[17] = uniform(s, pairs[3, 0], pairs[3, 1])


def _norm_rows(a: np.ndarray) -> np.ndarray:
    """``np.linalg.norm`` of each row of ``a`` (n, 3) as the row's own call computes it
    (the square root of the same BLAS dot, through a stacked matmul)."""
    return np.sqrt(np.matmul(a[:, None, :], a[:, :, None])[:, 0, 0])


def _mv(M: np.ndarray, V: np.ndarray) -> np.ndarray:
    """M @ v for each row v of ``V`` (n, 3); M (3, 3) or (n, 3, 3): the row's own gemv."""
    return np.matmul(M, V[:, :, None])[:, :, 0]


def sample_episodes(streams: np.ndarray, rows: np.ndarray, scenario: Scenario,
                    ranges: RandomizationRanges) -> np.ndarray:
    """The episode conditions :func:`sample_episode` draws with each row's generator, for
    ``streams[rows]`` (PCG64 states, advanced in place), as an (len(rows),
    :data:`CONDITION_SIZE`) array (:data:`CONDITION_COLUMNS`); needs
    :func:`batch_draw_supported`."""
    raw = np.empty((len(rows), CONDITION_SIZE))
    _draw_rows(streams, np.asarray(rows, dtype=np.int64),
               np.array([ranges.position_offset_m, ranges.velocity_offset_mps,
                         ranges.angular_velocity_offset_radps]),
               np.array([ranges.attitude_angle_deg, ranges.inertia_factor, ranges.mass_factor,
                         ranges.disturbance_phase_s], dtype=float), raw)
    rel = scenario.initial_relative
    cond = raw  # in place, column by column as _draw composes them
    cond[:, 0:3] = np.asarray(rel.position) + raw[:, 0:3]
    cond[:, 3:6] = np.asarray(rel.velocity) + raw[:, 3:6]
    axis = raw[:, 7:10]
    cond[:, 7:10] = axis / _norm_rows(axis)[:, None]
    cond[:, 10:13] = np.asarray(rel.angular_velocity) + raw[:, 10:13]
    return cond


def conditions_row(row: np.ndarray) -> EpisodeConditions:
    """The :class:`EpisodeConditions` of one row of :func:`sample_episodes`."""
    values = row.tolist()
    return EpisodeConditions(**{name: (tuple(values[c]) if isinstance(c, slice) else values[c])
                                for name, c in CONDITION_COLUMNS})


@njit(cache=True)
def _exp_so3_rows(theta, out):
    """exp_so3 of each row of ``theta`` (n, 3) into ``out`` (n, 3, 3)."""
    for i in range(theta.shape[0]):
        out[i] = exp_so3(theta[i])


def episode_arrays_batch(scenario: Scenario, cond: np.ndarray, xs: np.ndarray,
                         ps: np.ndarray) -> None:
    """:func:`episode_arrays` (without navigation errors) of each row of ``cond`` (from
    :func:`sample_episodes`) into the rows of ``xs`` (n, 36) and ``ps`` (n, PARAM_SIZE):
    the same operations on stacks, bit for bit."""
    n = cond.shape[0]
    X, X_dot, omega_L = cond[:, 0:3], cond[:, 3:6], cond[:, 10:13]
    # relative_attitude: unit_axis, then exp_so3(radians(angle) * axis)
    axis = cond[:, 7:10]
    axis = axis / np.max(np.abs(axis), axis=1)[:, None]
    axis = axis / _norm_rows(axis)[:, None]
    Q = np.empty((n, 3, 3))
    _exp_so3_rows(np.ascontiguousarray((cond[:, 6] * (math.pi / 180.0))[:, None] * axis), Q)
    # initial_state (leader frame)
    R0, b0, v0 = leader_initial_state(scenario)
    Omega0 = leader_initial_rate(scenario, omega_L)
    if Omega0.ndim == 1:
        Omega0 = np.broadcast_to(Omega0, (n, 3))
    nu0 = R0.T @ v0
    QT = Q.transpose(0, 2, 1)
    omega_tilde = _mv(QT, omega_L)
    cross = np.stack([Omega0[:, 1] * X[:, 2] - Omega0[:, 2] * X[:, 1],
                      Omega0[:, 2] * X[:, 0] - Omega0[:, 0] * X[:, 2],
                      Omega0[:, 0] * X[:, 1] - Omega0[:, 1] * X[:, 0]], axis=1)  # cross3
    v = _mv(R0, X_dot + nu0 + cross)
    STATE_LAYOUT.pack_rows(xs, dict(
        leader=dict(R=R0, b=b0, Omega=Omega0, v=v0),
        follower=dict(R=np.matmul(R0, Q), b=b0 + _mv(R0, X),
                      Omega=omega_tilde + _mv(QT, Omega0), v=v)))
    # pack_params: the scenario's constants, the row's true inertia, mass and phase
    f = cond[:, 13:16]
    F = np.sqrt(f[:, :, None] * f[:, None, :])  # scaled_inertia
    F[:, [0, 1, 2], [0, 1, 2]] = f
    J1 = F * np.asarray(scenario.follower.inertia_nominal, dtype=float)
    template = pack_params(scenario, follower_inertia=J1[0], follower_mass=1.0,
                           disturbance_phase=0.0)
    values = PARAM_LAYOUT.unpack(template)
    values.update(follower_j=J1, follower_jinv=np.linalg.inv(J1),
                  follower_m=cond[:, 16] * scenario.follower.mass_nominal,
                  dist_phase=cond[:, 17])
    PARAM_LAYOUT.pack_rows(ps, values)
