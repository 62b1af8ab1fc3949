"""Typed, validated scenario configuration (SPEC §6).

Every number of the paper scenario lives in one of the frozen dataclasses below;
the defaults are the paper scenario with t_f = 600 s. Choices the paper does not
make are tagged with their SPEC decision number **[Dn]**.

Construction validates: any bad value raises :class:`ConfigError` (a
``ValueError``) whose message names the dotted field path inside a
:class:`Scenario` (for example ``follower.mass_nominal``) and the allowed range.
Each section class knows its own place in the scenario tree (``_PATH``), so the
path is the same whether a section is built directly, through
:func:`dataclasses.replace`, or by :func:`scenario_from_dict`.

Values are normalised on construction: numbers become ``float``, vectors and
matrices become tuples of floats, so instances are hashable and
``scenario_from_dict(s.to_dict()) == s`` holds.

Loading::

    s = load_scenario("paper_tf600")                      # packaged file
    s = load_scenario("configs/paper_tf600.yaml", ["tf=300", "disturbance.enabled=false"])
    s = load_scenario("paper_tf600", {"integration.tf": 300})
    s2 = apply_overrides(s, {"controllers.avftc.rho": 20})
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import os
import re
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import yaml

__all__ = [
    "ConfigError",
    "ScenarioNotFoundError",
    "Constants",
    "OrbitElements",
    "Leader",
    "Follower",
    "InitialRelative",
    "Target",
    "Actuators",
    "Disturbance",
    "Perturbations",
    "Integration",
    "TSMCGains",
    "AVFTCGains",
    "GammaSchedule",
    "Controllers",
    "Scenario",
    "BOUNDARY_LAYERS",
    "ADAPTATION_REGRESSORS",
    "GAMMA_SCHEDULE_MODES",
    "OVERRIDE_ALIASES",
    "default_scenario",
    "scenario_from_dict",
    "load_scenario",
    "apply_overrides",
    "parse_overrides",
    "dump_scenario",
    "packaged_scenarios",
    "safe_load_yaml",
]


class ConfigError(ValueError):
    """Invalid scenario configuration; the message names the dotted field path."""


class ScenarioNotFoundError(ConfigError, FileNotFoundError):
    """Neither a scenario file nor a packaged scenario name (also a FileNotFoundError)."""


# --------------------------------------------------------------------------------------
# Validation helpers: one per kind of check. Each takes the dotted path of the field
# and the raw value, and returns the normalised value or raises ConfigError.
# --------------------------------------------------------------------------------------

_Bound = tuple[str, float]  # (operator, limit), operator in {">", ">=", "<", "<="}

_OPS = {
    ">": lambda x, b: x > b,
    ">=": lambda x, b: x >= b,
    "<": lambda x, b: x < b,
    "<=": lambda x, b: x <= b,
}


def _fmt(x: float) -> str:
    return f"{x:g}"


def _describe_bounds(bounds: Sequence[_Bound]) -> str:
    """Human-readable range: '> 0', 'in (0, 1)', 'in [0, 1)'."""
    if len(bounds) == 2:
        (lo_op, lo), (hi_op, hi) = sorted(bounds, key=lambda b: b[0][0] == "<")
        left = "(" if lo_op == ">" else "["
        right = ")" if hi_op == "<" else "]"
        return f"in {left}{_fmt(lo)}, {_fmt(hi)}{right}"
    return " and ".join(f"{op} {_fmt(b)}" for op, b in bounds)


def _type_name(value: Any) -> str:
    return type(value).__name__


def _real(path: str, value: Any, *bounds: _Bound) -> float:
    """A finite real number (bool rejected), optionally within ``bounds``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{path} must be a number, got {_type_name(value)} {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(f"{path} must be finite, got {x!r}")
    if not all(_OPS[op](x, b) for op, b in bounds):
        raise ConfigError(f"{path} must be {_describe_bounds(bounds)}, got {x!r}")
    return x


def _positive(path: str, value: Any) -> float:
    return _real(path, value, (">", 0.0))


def _bool(path: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigError(f"{path} must be true or false, got {_type_name(value)} {value!r}")
    return bool(value)


def _text(path: str, value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(f"{path} must be a non-empty string, got {_type_name(value)} {value!r}")
    return value


def _choice(path: str, value: Any, choices: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in choices:
        allowed = ", ".join(repr(c) for c in choices)
        raise ConfigError(f"{path} must be one of {allowed}, got {value!r}")
    return value


def _is_sequence(value: Any) -> bool:
    return isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes))


def _vector(path: str, value: Any, n: int, *bounds: _Bound) -> tuple[float, ...]:
    """Exactly ``n`` finite reals, each within ``bounds``; returned as a tuple."""
    if not _is_sequence(value):
        raise ConfigError(f"{path} must be a list of {n} numbers, got {_type_name(value)} {value!r}")
    if len(value) != n:
        raise ConfigError(f"{path} must have exactly {n} entries, got {len(value)}")
    return tuple(_real(f"{path}[{k}]", v, *bounds) for k, v in enumerate(value))


def _nonzero_vector(path: str, value: Any, n: int) -> tuple[float, ...]:
    vec = _vector(path, value, n)
    if not any(vec):
        raise ConfigError(f"{path} must be a nonzero vector, got {list(vec)}")
    return vec


def _optional_vector(path: str, value: Any, n: int, none_word: str) -> tuple[float, ...] | None:
    """``None`` (or the string ``none_word``) or a vector of ``n`` reals."""
    if value is None or (isinstance(value, str) and value == none_word):
        return None
    if isinstance(value, str):
        raise ConfigError(f"{path} must be {none_word!r} or a list of {n} numbers, got {value!r}")
    return _vector(path, value, n)


def _matrix3(path: str, value: Any, *bounds: _Bound) -> tuple[tuple[float, ...], ...]:
    """A 3x3 matrix of finite reals (nested lists), returned as a tuple of row tuples."""
    if not _is_sequence(value) or len(value) != 3 or not all(_is_sequence(row) for row in value):
        raise ConfigError(f"{path} must be a 3x3 matrix (3 lists of 3 numbers), got {value!r}")
    return tuple(_vector(f"{path}[{i}]", row, 3, *bounds) for i, row in enumerate(value))


def _check_inertia(path: str, matrix: Any, what: str = "") -> None:
    """Symmetric, positive definite, principal moments obey the triangle inequality."""
    J = np.asarray(matrix, dtype=float)
    scale = float(np.max(np.abs(J)))
    label = f"{path}{what}"
    if not np.allclose(J, J.T, rtol=0.0, atol=1e-12 * scale):
        raise ConfigError(f"{label} must be symmetric, got {J.tolist()}")
    eig = np.linalg.eigvalsh(0.5 * (J + J.T))
    if eig[0] <= 0.0:
        raise ConfigError(
            f"{label} must be positive definite (all principal moments > 0), "
            f"got principal moments {eig.tolist()}"
        )
    total = float(np.sum(eig))
    for lam in eig:
        if lam > (total - lam) * (1.0 + 1e-12):
            raise ConfigError(
                f"{label} violates the triangle inequality of principal moments "
                f"(each must be <= the sum of the other two), got principal moments {eig.tolist()}"
            )


def _whole_multiple(path: str, value: float, base: float, base_path: str, rtol: float = 1e-9) -> int:
    """``value`` must equal k * base for an integer k >= 1 (relative tolerance rtol)."""
    k = round(value / base)
    if k < 1 or abs(value - k * base) > rtol * abs(value):
        raise ConfigError(
            f"{path} must be a whole multiple (>= 1) of {base_path} = {_fmt(base)} "
            f"within {rtol:g} relative, got {_fmt(value)} ({value / base:.12g} x {base_path})"
        )
    return int(k)


class _Section:
    """Mixin for the config dataclasses: path-aware normalisation of fields."""

    _PATH: ClassVar[str] = ""

    def _path(self, name: str) -> str:
        return f"{self._PATH}.{name}" if self._PATH else name

    def _norm(self, name: str, check: Any, *args: Any) -> None:
        """Replace field ``name`` by ``check(path, value, *args)`` (frozen-safe)."""
        object.__setattr__(self, name, check(self._path(name), getattr(self, name), *args))

    def _norm_sections(self) -> None:
        """Nested section fields must hold an instance of their section class."""
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            cls = _section_type(type(self), f.name)
            if cls is not None and not isinstance(getattr(self, f.name), cls):
                value = getattr(self, f.name)
                raise ConfigError(
                    f"{self._path(f.name)} must be a {cls.__name__}, got {_type_name(value)} {value!r}"
                )


_GT0: _Bound = (">", 0.0)
_R_RANGE: tuple[_Bound, _Bound] = ((">", 0.0), ("<", 1.0))

BOUNDARY_LAYERS = ("corless_leitmann", "literal")
ADAPTATION_REGRESSORS = ("xi", "psi")
GAMMA_SCHEDULE_MODES = ("inverse_tf", "fixed")

Vec3 = tuple[float, float, float]
Vec6 = tuple[float, float, float, float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]


# --------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Constants(_Section):
    """Physical constants (SPEC §1) [D1]; a scenario may override them."""

    _PATH: ClassVar[str] = "constants"

    #: Earth gravitational parameter μ (m^3/s^2); paper 398600.44 km^3/s^2 [D1].
    mu: float = 3.9860044e14
    #: Earth J2 zonal coefficient (dimensionless) [D1].
    j2: float = 1.08263e-3
    #: Earth equatorial radius R⊕ (m), used by J2 and the perigee check [D1].
    r_earth: float = 6378000.0

    def __post_init__(self) -> None:
        self._norm("mu", _positive)
        self._norm("j2", _real, (">=", 0.0))
        self._norm("r_earth", _positive)


@dataclass(frozen=True)
class OrbitElements(_Section):
    """Classical orbital elements of the leader at t = 0 (SPEC §6, Table 1; Molniya)."""

    _PATH: ClassVar[str] = "leader.orbit"

    #: Semi-major axis a (m).
    a: float = 26628000.0
    #: Eccentricity e (dimensionless), 0 <= e < 1.
    e: float = 0.7417
    #: Inclination i (deg), 0..180.
    i_deg: float = 63.4
    #: Right ascension of the ascending node Ω (deg).
    raan_deg: float = 0.0
    #: Argument of perigee ω (deg).
    argp_deg: float = 90.0
    #: True anomaly ν (deg).
    nu_deg: float = 150.0

    def __post_init__(self) -> None:
        self._norm("a", _positive)
        self._norm("e", _real, (">=", 0.0), ("<", 1.0))
        self._norm("i_deg", _real, (">=", 0.0), ("<=", 180.0))
        self._norm("raan_deg", _real)
        self._norm("argp_deg", _real)
        self._norm("nu_deg", _real)

    @property
    def perigee_radius(self) -> float:
        """Perigee radius a(1 − e) (m)."""
        return self.a * (1.0 - self.e)


@dataclass(frozen=True)
class Leader(_Section):
    """The leader (uncontrolled, undisturbed) spacecraft (SPEC §6)."""

    _PATH: ClassVar[str] = "leader"

    #: Orbit of the leader's centre of mass at t = 0.
    orbit: OrbitElements = field(default_factory=OrbitElements)
    #: Leader mass m⁰ (kg).
    mass: float = 60.7
    #: Leader inertia J⁰ about its centre of mass, body axes (kg·m^2).
    inertia: Mat3 = ((4.85, 0.0, 0.0), (0.0, 5.10, 0.0), (0.0, 0.0, 4.76))
    #: Initial attitude as a rotation vector (rad): R⁰(0) = exp([rotvec]×) [D8] (paper: R⁰(0) = I).
    attitude_rotvec: Vec3 = (0.0, 0.0, 0.0)
    #: Initial angular velocity Ω⁰(0) (rad/s, leader body axes), or None == "auto":
    #: Ω⁰(0) = −Q(0) ω̃(0) so that the follower starts non-rotating, Ω(0) = 0 [D8].
    #: In YAML: ``auto`` or a list of 3 numbers.
    angular_velocity: Vec3 | None = None

    def __post_init__(self) -> None:
        self._norm_sections()
        self._norm("mass", _positive)
        self._norm("inertia", _matrix3)
        _check_inertia(self._path("inertia"), self.inertia)
        self._norm("attitude_rotvec", _vector, 3)
        self._norm("angular_velocity", _optional_vector, 3, "auto")


@dataclass(frozen=True)
class Follower(_Section):
    """The controlled follower: nominal model and the true plant (SPEC §3, §6)."""

    _PATH: ClassVar[str] = "follower"

    #: Nominal mass m (kg), used by model-based controllers (TSMC).
    mass_nominal: float = 56.7
    #: Nominal inertia J (kg·m^2, body axes), used by model-based controllers (TSMC).
    inertia_nominal: Mat3 = ((4.85, 0.0, 0.0), (0.0, 4.76, 0.0), (0.0, 0.0, 5.10))
    #: Plant inertia J_true = factor * J_nom element-wise (dimensionless; a scalar or a 3x3
    #: matrix, every entry > 0) [D3] (paper: 1.3).
    inertia_factor: float | Mat3 = 1.3
    #: Plant mass m_true = factor * m_nom (dimensionless, > 0) [D3] (paper: 1.1).
    mass_factor: float = 1.1

    def __post_init__(self) -> None:
        self._norm("mass_nominal", _positive)
        self._norm("inertia_nominal", _matrix3)
        _check_inertia(self._path("inertia_nominal"), self.inertia_nominal)
        if _is_sequence(self.inertia_factor):
            self._norm("inertia_factor", _matrix3, _GT0)
        else:
            self._norm("inertia_factor", _positive)
        _check_inertia(
            self._path("inertia_factor"),
            self.inertia_true,
            " (true inertia = inertia_factor * inertia_nominal)",
        )
        self._norm("mass_factor", _positive)

    @property
    def inertia_true(self) -> np.ndarray:
        """True (plant) inertia J_true = inertia_factor ∘ inertia_nominal (kg·m^2), 3x3 array."""
        return np.asarray(self.inertia_factor, dtype=float) * np.asarray(self.inertia_nominal, dtype=float)

    @property
    def mass_true(self) -> float:
        """True (plant) mass m_true = mass_factor * mass_nominal (kg) [D3]; Δv uses it [D12]."""
        return self.mass_factor * self.mass_nominal


@dataclass(frozen=True)
class InitialRelative(_Section):
    """Initial follower state relative to the leader (SPEC §6, Table 2)."""

    _PATH: ClassVar[str] = "initial_relative"

    #: Initial relative position X(0) (m, leader body axes) [D10].
    position: Vec3 = (500.0, 500.0, 300.0)
    #: Principal angle of the initial relative attitude Q(0) (deg), 0..180.
    attitude_angle_deg: float = 120.0
    #: Axis of Q(0) (leader axes; normalised by the code that uses it; nonzero) [D10].
    attitude_axis: Vec3 = (1.0, 1.0, 1.0)
    #: Initial relative velocity Ẋ(0) = Q ν̃(0) (m/s, leader body axes) [D10].
    velocity: Vec3 = (3.17, 1.39, 1.89)
    #: Initial relative angular velocity Q ω̃(0) (rad/s, leader body axes) [D10].
    angular_velocity: Vec3 = (3.105e-3, 1.397e-3, 1.891e-3)

    def __post_init__(self) -> None:
        self._norm("position", _vector, 3)
        self._norm("attitude_angle_deg", _real, (">=", 0.0), ("<=", 180.0))
        self._norm("attitude_axis", _nonzero_vector, 3)
        self._norm("velocity", _vector, 3)
        self._norm("angular_velocity", _vector, 3)

    @property
    def attitude_axis_unit(self) -> np.ndarray:
        """Unit axis of Q(0)."""
        axis = np.asarray(self.attitude_axis, dtype=float)
        return axis / np.linalg.norm(axis)

    @property
    def attitude_rotvec(self) -> np.ndarray:
        """Rotation vector Θ of Q(0) = exp([Θ]×) (rad): angle * unit axis."""
        return math.radians(self.attitude_angle_deg) * self.attitude_axis_unit


@dataclass(frozen=True)
class Target(_Section):
    """Desired relative configuration h_f = [[I, p_f], [0, 1]] (SPEC §4)."""

    _PATH: ClassVar[str] = "target"

    #: Desired relative position p_f (m, leader body axes).
    position: Vec3 = (0.0, 5.0, 0.0)

    def __post_init__(self) -> None:
        self._norm("position", _vector, 3)


@dataclass(frozen=True)
class Actuators(_Section):
    """Per-axis actuator saturation limits, sat(u_c) component-wise (Eq. 44)."""

    _PATH: ClassVar[str] = "actuators"

    #: Torque limit τ_max (N·m per body axis) [D9] (the text's 0.1 is not used).
    torque_max: float = 0.01
    #: Force limit φ_max (N per body axis) = 0.1 m/s^2 * 56.7 kg.
    force_max: float = 5.67

    def __post_init__(self) -> None:
        self._norm("torque_max", _positive)
        self._norm("force_max", _positive)


@dataclass(frozen=True)
class Disturbance(_Section):
    """External disturbance wrench on the follower, Eq. 68–69 [D2]."""

    _PATH: ClassVar[str] = "disturbance"

    #: Apply the disturbance at all.
    enabled: bool = True
    #: Multiplier on Eq. 68–69 (dimensionless, >= 0).
    scale: float = 1.0
    #: Time shift (s): the applied disturbance is d(t + phase) [D2].
    phase: float = 0.0

    def __post_init__(self) -> None:
        self._norm("enabled", _bool)
        self._norm("scale", _real, (">=", 0.0))
        self._norm("phase", _real)


@dataclass(frozen=True)
class Perturbations(_Section):
    """Which orbital perturbations the truth model includes (SPEC §3)."""

    _PATH: ClassVar[str] = "perturbations"

    #: Include the J2 acceleration a_J2 (Eq. 7).
    j2: bool = True
    #: Include the second-order gravity terms (Eq. 5–6); False means point-mass gravity
    #: only, i.e. M_g = 0 and F_g = −m μ p / r^3.
    gravity_gradient: bool = True

    def __post_init__(self) -> None:
        self._norm("j2", _bool)
        self._norm("gravity_gradient", _bool)


@dataclass(frozen=True)
class Integration(_Section):
    """Fixed-step RK4 integration and zero-order-hold control timing (SPEC §3)."""

    _PATH: ClassVar[str] = "integration"

    #: RK4 step (s).
    dt: float = 0.1
    #: Control (zero-order hold) period (s); a whole multiple of dt within 1e-9 relative.
    control_period: float = 0.1
    #: Final time t_f (s); a whole multiple of control_period (paper: 300, 600, 1800).
    tf: float = 600.0

    def __post_init__(self) -> None:
        self._norm("dt", _positive)
        self._norm("control_period", _positive)
        self._norm("tf", _positive)
        _whole_multiple(self._path("control_period"), self.control_period, self.dt, self._path("dt"))
        _whole_multiple(self._path("tf"), self.tf, self.control_period, self._path("control_period"))

    @property
    def steps_per_control(self) -> int:
        """RK4 steps per control period (int >= 1)."""
        return int(round(self.control_period / self.dt))

    @property
    def n_control_steps(self) -> int:
        """Control periods in [0, t_f] (int >= 1)."""
        return int(round(self.tf / self.control_period))

    @property
    def n_steps(self) -> int:
        """RK4 steps in [0, t_f] = n_control_steps * steps_per_control."""
        return self.n_control_steps * self.steps_per_control


@dataclass(frozen=True)
class TSMCGains(_Section):
    """Terminal sliding-mode controller, Eq. 35, 37 (SPEC §5)."""

    _PATH: ClassVar[str] = "controllers.tsmc"

    #: Sliding-surface exponent r, 0 < r < 1 (paper 19/20).
    r: float = 0.95
    #: Γ = diag(gamma) of s = ξ̃ + Γ sig(η̃)^r (1/s), 6 entries > 0; scaled by the
    #: gamma_schedule [D11].
    gamma: Vec6 = (0.016,) * 6
    #: K_H = diag(k_h), switching gain (N·m, N), 6 entries > 0.
    k_h: Vec6 = (1.0, 1.0, 1.0, 5.0, 5.0, 5.0)
    #: Boundary-layer width ε of sat(s, ε) (same unit as s), > 0.
    epsilon: float = 0.98
    #: Guard δ in |η̃_i|^(r−1) → max(|η̃_i|, δ)^(r−1), > 0 [D4].
    delta: float = 1e-6

    def __post_init__(self) -> None:
        self._norm("r", _real, *_R_RANGE)
        self._norm("gamma", _vector, 6, _GT0)
        self._norm("k_h", _vector, 6, _GT0)
        self._norm("epsilon", _positive)
        self._norm("delta", _positive)


@dataclass(frozen=True)
class AVFTCGains(_Section):
    """Adaptive variable-structure finite-time controller, Eq. 53–55, 64 (SPEC §5)."""

    _PATH: ClassVar[str] = "controllers.avftc"

    #: Sliding-surface and sig(s)^r exponent r, 0 < r < 1 (paper 19/20).
    r: float = 0.95
    #: Γ = diag(gamma) of the sliding surface (1/s), 6 entries > 0; scaled by the
    #: gamma_schedule [D11].
    gamma: Vec6 = (0.016,) * 6
    #: P = diag(p), linear gain of −P s, 6 entries > 0.
    p: Vec6 = (0.016,) * 6
    #: L = diag(l), gain of −L sig(s)^r, 6 entries > 0.
    l: Vec6 = (1.0, 1.0, 1.0, 5.0, 5.0, 5.0)  # noqa: E741 (paper symbol)
    #: ρ of γ_τ = ρ ĉ₁ k̂₁ ‖ψ_τ‖ and of Eq. 55c–d; the paper requires ρ > 1.
    rho: float = 40.0
    #: ρ₁, adaptation rate of k̂₁ (Eq. 55a), > 0.
    rho1: float = 0.1
    #: ρ₂, adaptation rate of k̂₂ (Eq. 55b), > 0.
    rho2: float = 0.1
    #: Boundary-layer width ε of u_s (Eq. 64), > 0.
    epsilon: float = 0.98
    #: Initial estimate k̂₁(0), > 0.
    k1_0: float = 40.0
    #: Initial estimate k̂₂(0), > 0.
    k2_0: float = 50.0
    #: Initial estimate ĉ₁(0), > 0.
    c1_0: float = 1.5e-3
    #: Initial estimate ĉ₂(0), > 0.
    c2_0: float = 1.5e-5
    #: u_s switching law [D5]: "corless_leitmann" (switch on γ‖s‖ > ε, continuous) or
    #: "literal" (switch on ‖s‖ ≤ ε).
    boundary_layer: str = "corless_leitmann"
    #: Regressor of k̂̇₁, k̂̇₂ [D6]: "xi" (‖ξ̃_τ‖, ‖ξ̃_φ‖ as printed) or "psi" (‖ψ_τ‖, ‖ψ_φ‖).
    adaptation_regressor: str = "xi"
    #: An adaptive estimate above this (or non-finite) is reported as a failure
    #: (ĉ̇ ∝ ĉ³ can escape in finite time; estimates are forward-Euler at the control
    #: period [D7]), > 0.
    estimate_limit: float = 1e12

    def __post_init__(self) -> None:
        self._norm("r", _real, *_R_RANGE)
        for name in ("gamma", "p", "l"):
            self._norm(name, _vector, 6, _GT0)
        self._norm("rho", _real, (">", 1.0))
        for name in ("rho1", "rho2", "epsilon", "k1_0", "k2_0", "c1_0", "c2_0", "estimate_limit"):
            self._norm(name, _positive)
        self._norm("boundary_layer", _choice, BOUNDARY_LAYERS)
        self._norm("adaptation_regressor", _choice, ADAPTATION_REGRESSORS)


@dataclass(frozen=True)
class GammaSchedule(_Section):
    """How the scheduled flight time t_f enters Γ (Table 4) [D11]."""

    _PATH: ClassVar[str] = "controllers.gamma_schedule"

    #: "inverse_tf": Γ := Γ · t_ref / t_f; "fixed": Γ as given [D11]. P, L, K_H never scale.
    mode: str = "inverse_tf"
    #: Reference flight time t_ref (s) at which the configured Γ applies, > 0.
    t_ref: float = 600.0

    def __post_init__(self) -> None:
        self._norm("mode", _choice, GAMMA_SCHEDULE_MODES)
        self._norm("t_ref", _positive)


@dataclass(frozen=True)
class Controllers(_Section):
    """Gains of both controllers and the Γ schedule."""

    _PATH: ClassVar[str] = "controllers"

    #: TSMC gains (Eq. 37).
    tsmc: TSMCGains = field(default_factory=TSMCGains)
    #: AVFTC gains (Eq. 53–55, 64).
    avftc: AVFTCGains = field(default_factory=AVFTCGains)
    #: Γ schedule over t_f [D11].
    gamma_schedule: GammaSchedule = field(default_factory=GammaSchedule)

    def __post_init__(self) -> None:
        self._norm_sections()

    def gamma_scale(self, tf: float) -> float:
        """Factor applied to Γ for flight time ``tf`` (s): t_ref / tf ("inverse_tf") or 1 ("fixed")."""
        tf = _positive("tf", tf)
        if self.gamma_schedule.mode == "fixed":
            return 1.0
        return self.gamma_schedule.t_ref / tf

    def scaled_gamma(self, gamma: Sequence[float], tf: float) -> np.ndarray:
        """Γ after the schedule [D11]: ``np.asarray(gamma) * gamma_scale(tf)``, shape (6,).

        ``gamma`` is a controller's configured Γ diagonal (``self.tsmc.gamma`` or
        ``self.avftc.gamma``), ``tf`` the scheduled flight time (s). With the default
        "inverse_tf" mode and t_ref = 600 s, t_f = 300 s doubles Γ and 1800 s divides it by 3.
        """
        return np.asarray(gamma, dtype=float) * self.gamma_scale(tf)


@dataclass(frozen=True)
class Scenario(_Section):
    """A complete scenario: physics, initial conditions, timing and controller gains."""

    _PATH: ClassVar[str] = ""

    #: Scenario name (free text; files use their stem, e.g. "paper_tf600").
    name: str = "paper_tf600"
    #: Physical constants [D1].
    constants: Constants = field(default_factory=Constants)
    #: Leader spacecraft and orbit.
    leader: Leader = field(default_factory=Leader)
    #: Follower nominal model and true plant [D3].
    follower: Follower = field(default_factory=Follower)
    #: Initial relative state [D10].
    initial_relative: InitialRelative = field(default_factory=InitialRelative)
    #: Desired relative configuration.
    target: Target = field(default_factory=Target)
    #: Actuator saturation [D9].
    actuators: Actuators = field(default_factory=Actuators)
    #: Disturbance wrench [D2].
    disturbance: Disturbance = field(default_factory=Disturbance)
    #: Orbital perturbation switches.
    perturbations: Perturbations = field(default_factory=Perturbations)
    #: RK4 / control timing and t_f.
    integration: Integration = field(default_factory=Integration)
    #: Controller gains and Γ schedule.
    controllers: Controllers = field(default_factory=Controllers)

    def __post_init__(self) -> None:
        self._norm("name", _text)
        self._norm_sections()
        rp = self.leader.orbit.perigee_radius
        if rp <= self.constants.r_earth:
            raise ConfigError(
                f"leader.orbit: perigee radius a(1-e) = {_fmt(rp)} m must be > "
                f"constants.r_earth = {_fmt(self.constants.r_earth)} m "
                f"(a = {_fmt(self.leader.orbit.a)}, e = {_fmt(self.leader.orbit.e)})"
            )

    # --- derived quantities -----------------------------------------------------------

    @property
    def leader_angular_velocity(self) -> np.ndarray:
        """Resolved Ω⁰(0) (rad/s, leader axes) [D8]: the configured value, or for "auto"
        −Q(0) ω̃(0) = −initial_relative.angular_velocity, so that Ω(0) = 0."""
        if self.leader.angular_velocity is None:
            return -np.asarray(self.initial_relative.angular_velocity, dtype=float)
        return np.asarray(self.leader.angular_velocity, dtype=float)

    def scaled_gamma(self, controller: str) -> np.ndarray:
        """Scheduled Γ of ``controller`` ("tsmc" or "avftc") for this scenario's t_f [D11]."""
        gains = getattr(self.controllers, _choice("controller", controller, ("tsmc", "avftc")))
        return self.controllers.scaled_gamma(gains.gamma, self.integration.tf)

    # --- serialisation ----------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (str keys; floats, bools, strings, lists) that YAML/JSON can dump.

        ``leader.angular_velocity`` None is written as "auto".
        ``scenario_from_dict(s.to_dict()) == s``.
        """
        return _to_plain(self)

    def to_yaml(self) -> str:
        """YAML text of :meth:`to_dict` (no comments)."""
        return dump_scenario(self)


# --------------------------------------------------------------------------------------
# dict <-> dataclass
# --------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def _section_type(cls: type, name: str) -> type | None:
    """The section dataclass held by field ``name`` of ``cls``, or None for a leaf."""
    hint = typing.get_type_hints(cls)[name]
    return hint if isinstance(hint, type) and dataclasses.is_dataclass(hint) else None


def _to_plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out: dict[str, Any] = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if isinstance(obj, Leader) and f.name == "angular_velocity" and value is None:
                value = "auto"
            out[f.name] = _to_plain(value)
        return out
    if isinstance(obj, (tuple, list)):
        return [_to_plain(v) for v in obj]
    return obj


def _allowed_keys(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]


def _unknown_key_error(cls: type, prefix: str, key: Any) -> ConfigError:
    where = f"under '{prefix}'" if prefix else "at top level"
    full = f"{prefix}.{key}" if prefix else str(key)
    return ConfigError(f"unknown key '{full}' (allowed keys {where}: {', '.join(_allowed_keys(cls))})")


def _build(cls: type, data: Any, prefix: str) -> Any:
    if isinstance(data, cls):
        return data
    if not isinstance(data, Mapping):
        raise ConfigError(f"{prefix or 'scenario'} must be a mapping, got {_type_name(data)} {data!r}")
    names = set(_allowed_keys(cls))
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key not in names:
            raise _unknown_key_error(cls, prefix, key)
        path = f"{prefix}.{key}" if prefix else key
        sub = _section_type(cls, key)
        kwargs[key] = _build(sub, value, path) if sub is not None else value
    return cls(**kwargs)


def scenario_from_dict(d: Mapping[str, Any]) -> Scenario:
    """Build and validate a :class:`Scenario` from a (possibly partial) nested dict.

    Missing keys take the paper defaults; unknown keys, wrong types and out-of-range
    values raise :class:`ConfigError` naming the dotted path.
    """
    return _build(Scenario, d, "")


def default_scenario() -> Scenario:
    """The paper scenario, t_f = 600 s (SPEC §6)."""
    return Scenario()


# --------------------------------------------------------------------------------------
# YAML
# --------------------------------------------------------------------------------------


class _Loader(yaml.SafeLoader):
    """yaml.SafeLoader that also reads '1e-6' / '3.9860044e14' as floats.

    PyYAML implements YAML 1.1, where a float needs a '.' and a signed exponent, so
    plain ``yaml.safe_load("1e-6")`` is the *string* "1e-6". The packaged files are
    written in the portable form (``1.0e-06``) so either loader reads them the same.
    """


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
            |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
            |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
            |[-+]?\.(?:inf|Inf|INF)
            |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def safe_load_yaml(text: str) -> Any:
    """``yaml.safe_load`` with YAML-1.2-style floats (``1e-6`` is a number)."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 (SafeLoader subclass)


def dump_scenario(scenario: Scenario, path: str | os.PathLike[str] | None = None) -> str:
    """YAML text of ``scenario.to_dict()``; also written to ``path`` when given."""
    text = yaml.safe_dump(scenario.to_dict(), sort_keys=False, default_flow_style=None)
    if path is not None:
        Path(path).write_text(text, encoding="utf-8")
    return text


# --------------------------------------------------------------------------------------
# Overrides
# --------------------------------------------------------------------------------------

#: Short override keys and the dotted paths they stand for.
OVERRIDE_ALIASES: dict[str, str] = {
    "tf": "integration.tf",
    "dt": "integration.dt",
    "control_period": "integration.control_period",
}


def parse_overrides(overrides: Mapping[str, Any] | Sequence[str] | None) -> dict[str, Any]:
    """Normalise overrides to ``{dotted_path: value}`` (aliases expanded).

    Accepts a mapping ``{"integration.tf": 300}`` or CLI-style strings
    ``["integration.tf=300", "disturbance.enabled=false"]`` whose values are parsed as
    YAML (:func:`safe_load_yaml`). Paths are checked against the scenario structure.
    """
    if overrides is None:
        return {}
    items: list[tuple[str, Any]] = []
    if isinstance(overrides, Mapping):
        items = list(overrides.items())
    elif isinstance(overrides, (str, bytes)) or not isinstance(overrides, Sequence):
        raise ConfigError(
            f"overrides must be a mapping or a list of 'key=value' strings, got {_type_name(overrides)}"
        )
    else:
        for item in overrides:
            if not isinstance(item, str) or "=" not in item:
                raise ConfigError(f"override {item!r} must be a 'dotted.key=value' string")
            key, text = item.split("=", 1)
            try:
                value = safe_load_yaml(text)
            except yaml.YAMLError as exc:
                raise ConfigError(f"override {item!r}: value is not valid YAML ({exc})") from None
            items.append((key.strip(), value))
    out: dict[str, Any] = {}
    for key, value in items:
        if not isinstance(key, str) or not key:
            raise ConfigError(f"override key must be a non-empty string, got {key!r}")
        path = OVERRIDE_ALIASES.get(key, key)
        _check_override_path(path)
        out[path] = value
    return out


def _check_override_path(path: str) -> None:
    cls: type | None = Scenario
    done: list[str] = []
    for part in path.split("."):
        prefix = ".".join(done)
        if cls is None:
            raise ConfigError(f"unknown override path '{path}': '{prefix}' is a value, not a section")
        if part not in _allowed_keys(cls):
            raise ConfigError(f"unknown override path '{path}': {_unknown_key_error(cls, prefix, part)}")
        cls = _section_type(cls, part)
        done.append(part)


def _deep_merge(base: dict[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _deep_merge(dict(out[key]), value)
        else:
            out[key] = value
    return out


def _apply_to_dict(data: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    result = _deep_merge({}, data)
    for path, value in overrides.items():
        *parents, leaf = path.split(".")
        node = result
        for part in parents:
            child = node.get(part)
            child = dict(child) if isinstance(child, Mapping) else {}
            node[part] = child
            node = child
        if isinstance(value, Mapping) and isinstance(node.get(leaf), Mapping):
            node[leaf] = _deep_merge(dict(node[leaf]), value)  # section override merges
        else:
            node[leaf] = value
    return result


def apply_overrides(
    scenario: Scenario | Mapping[str, Any],
    overrides: Mapping[str, Any] | Sequence[str] | None,
) -> Scenario:
    """A new validated Scenario with ``overrides`` (see :func:`parse_overrides`) applied.

    A mapping value given for a section path is merged into that section.
    """
    base = scenario.to_dict() if isinstance(scenario, Scenario) else scenario
    if not isinstance(base, Mapping):
        raise ConfigError(f"scenario must be a mapping, got {_type_name(base)}")
    return scenario_from_dict(_apply_to_dict(base, parse_overrides(overrides)))


# --------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------


def packaged_scenarios() -> list[str]:
    """Names of the packaged scenario files (``configs/`` of the repository, installed
    as ``prox_env.configs``)."""
    root = resources.files("prox_env.configs")
    if not root.is_dir():
        return []
    return sorted(p.name[: -len(".yaml")] for p in root.iterdir() if p.name.endswith(".yaml"))


def _read_scenario_text(path_or_name: str | os.PathLike[str]) -> tuple[str, str]:
    """(text, source description) for a file path or a packaged scenario name."""
    path = Path(path_or_name)
    if path.is_file():
        return path.read_text(encoding="utf-8"), str(path)
    name = os.fspath(path_or_name)
    stem = name[: -len(".yaml")] if name.endswith(".yaml") else name
    if stem and "/" not in stem and os.sep not in stem:
        packaged = resources.files("prox_env.configs") / f"{stem}.yaml"
        if packaged.is_file():
            return packaged.read_text(encoding="utf-8"), f"configs/{stem}.yaml"
    raise ScenarioNotFoundError(
        f"scenario {name!r} not found: no such file, and not a packaged scenario name "
        f"(packaged: {', '.join(packaged_scenarios()) or 'none'})"
    )


def load_scenario(
    path_or_name: str | os.PathLike[str],
    overrides: Mapping[str, Any] | Sequence[str] | None = None,
) -> Scenario:
    """Load, override and validate a scenario.

    ``path_or_name`` is a YAML file path, or a bare name such as ``"paper_tf600"`` that
    resolves to the packaged ``configs/paper_tf600.yaml`` (an existing file
    takes precedence). ``overrides``: see :func:`parse_overrides`. Errors are
    :class:`ConfigError` (:class:`ScenarioNotFoundError` for a missing file); errors in
    the file's content name the source file.
    """
    text, source = _read_scenario_text(path_or_name)
    try:
        data = safe_load_yaml(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: invalid YAML: {exc}") from None
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: a scenario file must hold a mapping, got {_type_name(data)}")
    overrides = parse_overrides(overrides)
    try:
        return scenario_from_dict(_apply_to_dict(data, overrides))
    except ConfigError as exc:
        raise ConfigError(f"{exc} [in {source}{' with overrides' if overrides else ''}]") from None
