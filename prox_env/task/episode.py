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
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..scenario.config import (MAX_RELATIVE_POSITION_M, MAX_RELATIVE_VELOCITY_MPS,
                               MAX_UNCERTAINTY_FACTOR, MIN_UNCERTAINTY_FACTOR, Scenario)
from ..scenario.derived import initial_state, pack_params, relative_attitude
from ..scenario.validation import (ConfigError, Section, integer, interval, real, vector,
                                   inertia_violation)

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
    while not np.linalg.norm(axis) > 1e-9:  # measure zero; keeps the axis well defined
        axis = rng.standard_normal(3)
    axis = axis / np.linalg.norm(axis)
    d_rate = rng.uniform(-ranges.angular_velocity_offset_radps,
                         ranges.angular_velocity_offset_radps, 3)
    J_nom = np.asarray(scenario.follower.inertia_nominal, dtype=float)
    for _ in range(ranges.max_inertia_draws):
        f = rng.uniform(*ranges.inertia_factor, 3)
        if inertia_is_physical(scaled_inertia(J_nom, f)):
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
