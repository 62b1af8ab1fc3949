"""Typed, validated scenario configuration (docs/model.md §6).

Every number of the paper scenario lives in one of the frozen dataclasses below;
their defaults ARE the paper scenario with t_f = 600 s (the packaged
``configs/paper_tf600.yaml`` only names it, and the 300 s / 1800 s variants are
written as overrides of it). Choices the paper does not make are tagged with their
decision number **[Dn]** (docs/model.md).

Construction validates (the toolkit of :mod:`prox_env.scenario.validation`): any bad value
raises :class:`ConfigError` (a ``ValueError``) whose message names the dotted field
path inside a :class:`Scenario` (for example ``follower.mass_nominal``) and the allowed
range. Values are normalised on construction: numbers become ``float``, vectors and
matrices tuples of floats, so instances are hashable and
``scenario_from_dict(s.to_dict()) == s`` holds.

The ``controllers`` section holds the controllers' settings (gains, Γ schedule) as
plain values: their schema belongs to :mod:`prox_env.baselines`, which validates them
(``prox_env.baselines.check_scenario``); the env library itself never reads them.

Loading::

    s = load_scenario("paper_tf600")                      # packaged file
    s = load_scenario("configs/paper_tf600.yaml", ["tf=300", "disturbance.enabled=false"])
    s = load_scenario("paper_tf600", {"integration.tf": 300})
    s2 = apply_overrides(s, {"controllers.avftc.rho": 20})

A scenario file may start from another one: ``base: paper_tf600`` (a packaged name,
or a path relative to the file) loads that scenario's file first and merges this
file's keys over it (at most :data:`MAX_BASE_CHAIN` files deep).

Every YAML input of the project (scenarios, campaigns, sweeps, agent configs, readings,
``--set`` values) is read by :func:`load_yaml_file` / :func:`safe_load_yaml`, with bounds:
files of at most :data:`prox_env.files.MAX_INPUT_BYTES` bytes, at most
:data:`MAX_YAML_NODES` values once aliases are expanded and :data:`MAX_YAML_ALIASES` alias
uses (a "billion laughs" of a few hundred bytes is refused at once), nesting at most
:data:`prox_env.files.MAX_NESTING` deep; no Python tags (a SafeLoader), no duplicate keys.
YAML merge keys (``<<: *anchor``) are supported: the explicit keys of the mapping win over
the merged ones, as the YAML merge spec says, and the merged values count toward the
alias bounds.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import yaml

from .. import files
from ..physics.actuators import ACTUATOR_MODES
from ..physics.dynamics import (BUDGETED_MAX_ROTATION, BUDGETED_STEP_S,
                                DISTURBANCE_PERIOD_FAST, DISTURBANCE_PERIOD_SLOW,
                                MAX_ROTATION_PER_STEP, MAX_VALIDATED_RATE)
from .validation import (Bound, ConfigError, Section, Settings, allowed_keys, build_section,
                         check_inertia, fmt, matrix3, nonzero_vector, choice, optional_vector,
                         positive, real, section_type, text, to_plain, type_name,
                         unknown_key_error, vector, whole_multiple, boolean, is_sequence,
                         integer)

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
    "Navigation",
    "Perturbations",
    "Integration",
    "STEPPINGS",
    "Scenario",
    "OVERRIDE_ALIASES",
    "BASE_KEY",
    "default_scenario",
    "scenario_from_dict",
    "load_scenario",
    "apply_overrides",
    "parse_overrides",
    "deep_merge",
    "dump_scenario",
    "packaged_scenarios",
    "safe_load_yaml",
    "load_yaml_file",
    "MAX_YAML_NODES",
    "MAX_YAML_ALIASES",
    "MAX_BASE_CHAIN",
]


class ScenarioNotFoundError(ConfigError, FileNotFoundError):
    """Neither a scenario file nor a packaged scenario name (also a FileNotFoundError)."""


_GT0: Bound = (">", 0.0)

# Ranges where the code is valid (far beyond any spacecraft this benchmark models, and
# well inside what float64, the integrator and the memory of one run can take). A value
# outside its range is refused at load with the field and the range.
#: Range of either body's mass (kg), largest |inertia entry| and smallest principal
#: moment (kg·m^2): the disturbance torque (~1e-4 N·m) on a lighter body spins it
#: beyond the validated rates within a step.
MIN_MASS_KG, MAX_MASS_KG = 1e-3, 1e7
MAX_INERTIA = 1e9
MIN_PRINCIPAL_MOMENT = 1e-3
#: Largest |position| (m) of the initial relative state and of the target.
MAX_RELATIVE_POSITION_M = 1e6
#: Largest |velocity| (m/s) of the initial relative state.
MAX_RELATIVE_VELOCITY_MPS = 1e4
#: Range of the uncertainty factors of the true inertia or mass over the nominal ones.
MIN_UNCERTAINTY_FACTOR, MAX_UNCERTAINTY_FACTOR = 0.01, 100.0
#: Bounds of the RK4 step (s) and of the number of steps one run may take: beyond them
#: the arithmetic of t = k * dt loses the step (too small) or a run's histories exceed
#: memory (too many steps; simulate records every control step).
MIN_DT_S, MAX_DT_S = 1e-4, 10.0
MAX_STEPS_PER_CONTROL = 100_000
MAX_CONTROL_STEPS = 1_000_000
MAX_RK4_STEPS = 100_000_000
#: The fastest body rate (rad/s) the integrator's accuracy is validated to (it
#: sub-steps fast rotations; :data:`prox_env.physics.dynamics.MAX_VALIDATED_RATE`, docs/model.md
#: §3): faster initial rates are refused at load.
MAX_INITIAL_RATE_RADPS = MAX_VALIDATED_RATE

#: Shortest disturbance period (s): the integrator samples the disturbance at its RK4
#: stages, and 1 s keeps at least 10 steps a period at the default 0.1 s step (a faster
#: harmonic is beyond what the truth model is validated for).
MIN_DISTURBANCE_PERIOD_S = 1.0
#: Frames in which the Table 2 velocities may be read (``initial_relative.frame``) [D10].
INITIAL_RELATIVE_FRAMES = ("leader", "lvlh")

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]


# --------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Constants(Section):
    """Physical constants (docs/model.md §1) [D1]; a scenario may override them."""

    _PATH: ClassVar[str] = "constants"

    #: Earth gravitational parameter μ (m^3/s^2); paper 398600.44 km^3/s^2 [D1].
    mu: float = 3.9860044e14
    #: Earth J2 zonal coefficient (dimensionless) [D1].
    j2: float = 1.08263e-3
    #: Earth equatorial radius R⊕ (m), used by J2 and the perigee check [D1].
    r_earth: float = 6378000.0

    def __post_init__(self) -> None:
        self._norm("mu", real, (">", 0.0), ("<=", 1e17))
        self._norm("j2", real, (">=", 0.0), ("<=", 0.1))
        self._norm("r_earth", real, (">", 0.0), ("<=", 1e8))


@dataclass(frozen=True)
class OrbitElements(Section):
    """Classical orbital elements of the leader at t = 0 (docs/model.md §6, Table 1; Molniya)."""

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
        self._norm("a", real, (">", 0.0), ("<=", 1e10))
        self._norm("e", real, (">=", 0.0), ("<", 1.0))
        self._norm("i_deg", real, (">=", 0.0), ("<=", 180.0))
        for name in ("raan_deg", "argp_deg", "nu_deg"):
            self._norm(name, real, (">=", -360.0), ("<=", 360.0))

    @property
    def perigee_radius(self) -> float:
        """Perigee radius a(1 − e) (m)."""
        return self.a * (1.0 - self.e)

    @property
    def initial_radius(self) -> float:
        """Radius at t = 0, a(1 − e²)/(1 + e cos ν) (m)."""
        return self.a * (1.0 - self.e ** 2) / (1.0 + self.e * math.cos(math.radians(self.nu_deg)))


@dataclass(frozen=True)
class Leader(Section):
    """The leader (uncontrolled, undisturbed) spacecraft (docs/model.md §6)."""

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
    angular_velocity: Vec3 | None = field(default=None, metadata={"none_as": "auto"})

    def __post_init__(self) -> None:
        self._norm_sections()
        self._norm("mass", real, (">=", MIN_MASS_KG), ("<=", MAX_MASS_KG))
        self._norm("inertia", matrix3, (">=", -MAX_INERTIA), ("<=", MAX_INERTIA))
        check_inertia(self._path("inertia"), self.inertia, "", MIN_PRINCIPAL_MOMENT)
        self._norm("attitude_rotvec", vector, 3, (">=", -100.0), ("<=", 100.0))
        self._norm("angular_velocity", optional_vector, 3, "auto")


@dataclass(frozen=True)
class Follower(Section):
    """The controlled follower: nominal model and the true plant (docs/model.md §3, §6)."""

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
        self._norm("mass_nominal", real, (">=", MIN_MASS_KG), ("<=", MAX_MASS_KG))
        self._norm("inertia_nominal", matrix3, (">=", -MAX_INERTIA), ("<=", MAX_INERTIA))
        check_inertia(self._path("inertia_nominal"), self.inertia_nominal, "", MIN_PRINCIPAL_MOMENT)
        if is_sequence(self.inertia_factor):
            self._norm("inertia_factor", matrix3, (">=", MIN_UNCERTAINTY_FACTOR),
                       ("<=", MAX_UNCERTAINTY_FACTOR))
        else:
            self._norm("inertia_factor", real, (">=", MIN_UNCERTAINTY_FACTOR),
                       ("<=", MAX_UNCERTAINTY_FACTOR))
        check_inertia(
            self._path("inertia_factor"),
            self.inertia_true,
            " (true inertia = inertia_factor * inertia_nominal)",
            MIN_PRINCIPAL_MOMENT * MIN_UNCERTAINTY_FACTOR,
        )
        self._norm("mass_factor", real, (">=", MIN_UNCERTAINTY_FACTOR),
                   ("<=", MAX_UNCERTAINTY_FACTOR))

    @property
    def inertia_true(self) -> np.ndarray:
        """True (plant) inertia J_true = inertia_factor ∘ inertia_nominal (kg·m^2), 3x3 array."""
        return np.asarray(self.inertia_factor, dtype=float) * np.asarray(self.inertia_nominal, dtype=float)

    @property
    def mass_true(self) -> float:
        """True (plant) mass m_true = mass_factor * mass_nominal (kg) [D3]; Δv uses it [D12]."""
        return self.mass_factor * self.mass_nominal


@dataclass(frozen=True)
class InitialRelative(Section):
    """Initial follower state relative to the leader (docs/model.md §6, Table 2)."""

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
    #: Frame of the two Table 2 velocities [D10]: "leader" (as printed: ``velocity`` is
    #: Ẋ(0) and ``angular_velocity`` is Q ω̃(0), leader body axes) or "lvlh": ``velocity``
    #: is the relative velocity as seen in the LVLH frame of the leader's orbit at t = 0
    #: (x radial, z orbit normal) and ``angular_velocity`` the follower's rate relative to
    #: the leader, both in LVLH components (docs/reproduction.md §5). ``position`` stays in
    #: leader axes in both.
    frame: str = "leader"

    def __post_init__(self) -> None:
        p, v = MAX_RELATIVE_POSITION_M, MAX_RELATIVE_VELOCITY_MPS
        self._norm("position", vector, 3, (">=", -p), ("<=", p))
        self._norm("attitude_angle_deg", real, (">=", 0.0), ("<=", 180.0))
        self._norm("attitude_axis", nonzero_vector, 3)
        self._norm("velocity", vector, 3, (">=", -v), ("<=", v))
        self._norm("angular_velocity", vector, 3)
        self._norm("frame", choice, INITIAL_RELATIVE_FRAMES)


@dataclass(frozen=True)
class Target(Section):
    """Desired relative configuration h_f = [[I, p_f], [0, 1]] (docs/model.md §4)."""

    _PATH: ClassVar[str] = "target"

    #: Desired relative position p_f (m, leader body axes).
    position: Vec3 = (0.0, 5.0, 0.0)

    def __post_init__(self) -> None:
        p = MAX_RELATIVE_POSITION_M
        self._norm("position", vector, 3, (">=", -p), ("<=", p))


@dataclass(frozen=True)
class Actuators(Section):
    """Per-axis actuator saturation limits, sat(u_c) component-wise (Eq. 44)."""

    _PATH: ClassVar[str] = "actuators"

    #: Torque limit τ_max (N·m per body axis) [D9] (the text's 0.1 is not used).
    torque_max: float = 0.01
    #: Force limit φ_max (N per body axis) = 0.1 m/s^2 * 56.7 kg.
    force_max: float = 5.67
    #: How the force is delivered: ``continuous`` (the default: any force within the
    #: limits, held over the control period) or ``on_off``: per follower axis a pair of
    #: on-off thrusters of thrust ``force_max``, the saturated command realised by
    #: pulse-width modulation within each control period (on-time |φ_i| / φ_max x period
    #: from the period's start, docs/model.md §14). The torque stays continuous
    #: (reaction wheels).
    mode: str = "continuous"
    #: ``on_off``: the minimum impulse bit (N s): a pulse whose impulse φ_max x on-time is
    #: smaller is not fired. 0.05 N s is an on-time of 8.8 ms at 5.67 N, the order of the
    #: 10 ms minimum on-times of small monopropellant thrusters.
    min_impulse_bit_Ns: float = 0.05
    #: ``on_off``: resolution (s) of the on-times (the thruster driver's timing step): each
    #: on-time is rounded to the nearest multiple (0: exact). 0.005 s is a 200 Hz driver;
    #: with the default impulse bit the shortest pulse fired is then 10 ms (0.057 N s).
    pulse_quantum_s: float = 0.005

    def __post_init__(self) -> None:
        self._norm("torque_max", real, _GT0, ("<=", 1e3))
        self._norm("force_max", real, _GT0, ("<=", 1e5))
        self._norm("mode", choice, ACTUATOR_MODES)
        self._norm("min_impulse_bit_Ns", real, (">=", 0.0), ("<=", 1e6))
        self._norm("pulse_quantum_s", real, (">=", 0.0), ("<=", 1e3))


#: Relative-navigation error channels, in the order of the measured relative state
#: [Theta (3, rad); beta/X (3, m); omega (3, rad/s); nu (3, m/s)] (docs/model.md §13).
NAVIGATION_CHANNELS = ("attitude", "position", "angular_velocity", "velocity")


@dataclass(frozen=True)
class Navigation(Section):
    """Relative-navigation (measurement) errors on the follower's relative pose and twist
    (docs/model.md §13): on every axis of each channel, white noise plus a bias that
    drifts as a first-order Gauss-Markov process with time constant
    ``correlation_time_s`` (its stationary standard deviation is the ``*_bias`` value).
    Every policy reads the same measured state (RL observations, the kernel's base laws,
    Python controllers' snapshots); the truth model, the reward and the scores use the
    true state. ``scale`` multiplies every standard deviation; 0 (the default) is off
    and bit-identical to a scenario without the section.

    The default standard deviations are the order of magnitude of published close-range
    (tens of metres) relative-navigation accuracies of a LIDAR pose-tracking suite for a
    non-cooperative target (Opromolla, Fasano, Rufino, Grassi, IEEE Trans. Aerosp.
    Electron. Syst. 53(1), 431-447, 2017; review: Prog. Aerosp. Sci. 93, 53-72, 2017):
    centimetres in position and a few tenths of a degree in attitude; the rates are what a
    filter differentiating such poses at ~1 Hz gives (docs/model.md §13 says how they
    were chosen). They do not grow with range, so the far part of an approach is
    measured better than a real sensor would; the terminal accuracy, which the scores
    judge, is decided at close range.
    """

    _PATH: ClassVar[str] = "navigation"

    #: Multiplier of every standard deviation below (0: off, the default; 1: the cited
    #: accuracies; 3: a degraded suite).
    scale: float = 0.0
    #: White-noise std of the relative attitude, per follower axis (deg).
    attitude_white_deg: float = 0.2
    #: Stationary std of the drifting attitude bias, per axis (deg).
    attitude_bias_deg: float = 0.2
    #: White-noise std of the relative position X, per leader axis (m).
    position_white_m: float = 0.02
    #: Stationary std of the drifting position bias, per axis (m).
    position_bias_m: float = 0.02
    #: White-noise std of the follower's body rate, per axis (rad/s).
    angular_velocity_white_radps: float = 2e-4
    #: Stationary std of the drifting body-rate bias, per axis (rad/s).
    angular_velocity_bias_radps: float = 1e-4
    #: White-noise std of the follower's body velocity nu, per axis (m/s).
    velocity_white_mps: float = 2e-3
    #: Stationary std of the drifting velocity bias, per axis (m/s).
    velocity_bias_mps: float = 1e-3
    #: Correlation time tau (s) of the Gauss-Markov biases: b_{k+1} = e^(-T/tau) b_k +
    #: sqrt(1 - e^(-2T/tau)) sigma_b n_k at the control period T.
    correlation_time_s: float = 100.0
    #: Seed of the errors of :func:`prox_env.task.sim.simulate` (the envs derive theirs from
    #: each episode's generator instead, without drawing from it).
    seed: int = 0

    def __post_init__(self) -> None:
        self._norm("scale", real, (">=", 0.0), ("<=", 1e3))
        for name in ("attitude_white_deg", "attitude_bias_deg"):
            self._norm(name, real, (">=", 0.0), ("<=", 30.0))
        for name in ("position_white_m", "position_bias_m"):
            self._norm(name, real, (">=", 0.0), ("<=", 1e3))
        for name in ("angular_velocity_white_radps", "angular_velocity_bias_radps"):
            self._norm(name, real, (">=", 0.0), ("<=", 0.1))
        for name in ("velocity_white_mps", "velocity_bias_mps"):
            self._norm(name, real, (">=", 0.0), ("<=", 10.0))
        self._norm("correlation_time_s", real, (">", 0.0), ("<=", 1e7))
        self._norm("seed", integer, 0, 2 ** 53 - 1)

    def white_std(self) -> np.ndarray:
        """(12,) white-noise std of each measured channel, times ``scale`` (SI: rad, m,
        rad/s, m/s), in the order of :data:`NAVIGATION_CHANNELS`."""
        return self.scale * np.repeat([math.radians(self.attitude_white_deg),
                                       self.position_white_m,
                                       self.angular_velocity_white_radps,
                                       self.velocity_white_mps], 3)

    def bias_std(self) -> np.ndarray:
        """(12,) stationary bias std of each channel, times ``scale`` (SI)."""
        return self.scale * np.repeat([math.radians(self.attitude_bias_deg),
                                       self.position_bias_m,
                                       self.angular_velocity_bias_radps,
                                       self.velocity_bias_mps], 3)


@dataclass(frozen=True)
class Disturbance(Section):
    """External disturbance wrench on the follower, Eq. 68–69 [D2]."""

    _PATH: ClassVar[str] = "disturbance"

    #: Apply the disturbance at all.
    enabled: bool = True
    #: Multiplier on Eq. 68–69 (dimensionless, >= 0).
    scale: float = 1.0
    #: Time shift (s): the applied disturbance is d(t + phase) [D2].
    phase: float = 0.0
    #: Extra multiplier on the torque of Eq. 68 only (dimensionless, >= 0; on top of
    #: ``scale``): the extraction's exponent of Eq. 68 is in doubt [D2]; 0.1 reads it as
    #: 1e-6 N·m.
    torque_scale: float = 1.0
    #: Extra multiplier on the force of Eq. 69 only (dimensionless, >= 0; on top of
    #: ``scale``) [D2].
    force_scale: float = 1.0
    #: Period T1 (s) of the faster harmonic of Eq. 68-69, sin(pi t / T1) and cos(pi t / T1)
    #: (the extraction's 125 s) [D2].
    period_fast_s: float = DISTURBANCE_PERIOD_FAST
    #: Period T2 (s) of the slower harmonic, sin(pi t / T2) and cos(pi t / T2) (the
    #: extraction's 200 s) [D2].
    period_slow_s: float = DISTURBANCE_PERIOD_SLOW

    def __post_init__(self) -> None:
        self._norm("enabled", boolean)
        self._norm("scale", real, (">=", 0.0), ("<=", 1e6))
        self._norm("phase", real, (">=", -1e9), ("<=", 1e9))
        self._norm("torque_scale", real, (">=", 0.0), ("<=", 1e6))
        self._norm("force_scale", real, (">=", 0.0), ("<=", 1e6))
        for name in ("period_fast_s", "period_slow_s"):
            self._norm(name, real, (">=", MIN_DISTURBANCE_PERIOD_S), ("<=", 1e9))


@dataclass(frozen=True)
class Perturbations(Section):
    """Which orbital perturbations the truth model includes (docs/model.md §3)."""

    _PATH: ClassVar[str] = "perturbations"

    #: Include the J2 acceleration a_J2 (Eq. 7).
    j2: bool = True
    #: Include the second-order gravity terms (Eq. 5–6); False means point-mass gravity
    #: only, i.e. M_g = 0 and F_g = −m μ p / r^3.
    gravity_gradient: bool = True

    def __post_init__(self) -> None:
        self._norm("j2", boolean)
        self._norm("gravity_gradient", boolean)


@dataclass(frozen=True)
class Integration(Section):
    """Integration of the truth model (RKMK4: RK4 with the attitude on SO(3), see
    :mod:`prox_env.physics.dynamics`) and zero-order-hold control timing (docs/model.md §3)."""

    _PATH: ClassVar[str] = "integration"

    #: Time grid (s), in [1e-4, 10]: with ``stepping: fixed`` the integrator step; with
    #: ``stepping: budgeted`` the grid of the separation checks (<= 1 s), the integrator
    #: stepping over several of its points.
    dt: float = 0.1
    #: Control (zero-order hold) period (s); a whole multiple of dt within 1e-9 relative,
    #: at most 100,000 RK4 steps.
    control_period: float = 0.1
    #: Final time t_f (s); a whole multiple of control_period (paper: 300, 600, 1800), at
    #: most 1,000,000 control steps and 1e8 RK4 steps.
    tf: float = 600.0
    #: How the truth model is stepped (docs/model.md §3): "fixed", both bodies at dt, the
    #: separation checked after every step (the paper's 0.1 s; the v0/v1 ids), or
    #: "budgeted", the step chosen for the error budget of ``dynamics.BUDGET_POSITION_M``
    #: (1 mm) and ``BUDGET_ATTITUDE_RAD`` (1e-6 rad) over t_f against DOP853: the longest
    #: step <= ``dynamics.BUDGETED_STEP_S`` (1 s) that is a whole number of dt and divides
    #: the control period, sub-stepped above ``dynamics.BUDGETED_MAX_ROTATION`` (0.1 rad),
    #: the separation checked at every dt on the step's cubic interpolant (the v2 ids).
    stepping: str = "fixed"

    def __post_init__(self) -> None:
        self._norm("dt", real, (">=", MIN_DT_S), ("<=", MAX_DT_S))
        self._norm("control_period", real, (">=", self.dt * (1 - 1e-9)),
                   ("<=", self.dt * MAX_STEPS_PER_CONTROL))
        self._norm("tf", real, (">=", self.control_period * (1 - 1e-9)),
                   ("<=", self.control_period * MAX_CONTROL_STEPS))
        whole_multiple(self._path("control_period"), self.control_period, self.dt, self._path("dt"))
        whole_multiple(self._path("tf"), self.tf, self.control_period, self._path("control_period"))
        if self.n_steps > MAX_RK4_STEPS:
            raise ConfigError(f"integration.tf = {fmt(self.tf)} s is {self.n_steps} RK4 steps of "
                              f"dt = {fmt(self.dt)} s: at most {MAX_RK4_STEPS:g} per run")
        self._norm("stepping", choice, STEPPINGS)
        if self.stepping == "budgeted" and self.dt > BUDGETED_STEP_S * (1 + 1e-9):
            raise ConfigError(f"integration.dt = {fmt(self.dt)} s: with stepping budgeted, dt "
                              f"(the separation-check grid) must be <= {fmt(BUDGETED_STEP_S)} s")

    @property
    def steps_per_control(self) -> int:
        """Points of the dt grid per control period (int >= 1): the RK4 steps with
        ``stepping: fixed``."""
        return int(round(self.control_period / self.dt))

    @property
    def n_control_steps(self) -> int:
        """Control periods in [0, t_f] (int >= 1)."""
        return int(round(self.tf / self.control_period))

    @property
    def n_steps(self) -> int:
        """Points of the dt grid in [0, t_f] = n_control_steps * steps_per_control (the
        RK4 steps with ``stepping: fixed``, an upper bound of them with budgeted)."""
        return self.n_control_steps * self.steps_per_control

    @property
    def integrator_steps_per_control(self) -> int:
        """Integrator steps per control period: fixed, one per dt; budgeted, the fewest
        that divide the period into whole numbers of dt of at most BUDGETED_STEP_S each."""
        n = self.steps_per_control
        if self.stepping == "fixed":
            return n
        limit = BUDGETED_STEP_S * (1 + 1e-9)
        return next(d for d in range(1, n + 1) if n % d == 0 and (n // d) * self.dt <= limit)

    @property
    def checks_per_step(self) -> int:
        """Points of the dt grid (separation checks) per integrator step (1 with fixed)."""
        return self.steps_per_control // self.integrator_steps_per_control

    @property
    def step(self) -> float:
        """The integrator step (s): dt with fixed stepping, checks_per_step * dt with
        budgeted."""
        return self.dt if self.stepping == "fixed" else self.checks_per_step * self.dt

    @property
    def max_rotation(self) -> float:
        """Rotation (rad) per RKMK4 sub-step above which a step is sub-stepped:
        ``dynamics.MAX_ROTATION_PER_STEP`` (fixed) or ``BUDGETED_MAX_ROTATION``."""
        return MAX_ROTATION_PER_STEP if self.stepping == "fixed" else BUDGETED_MAX_ROTATION


#: The values of ``integration.stepping`` (:class:`Integration`).
STEPPINGS = ("fixed", "budgeted")


@dataclass(frozen=True)
class Scenario(Section):
    """A complete scenario: physics, initial conditions, timing and controller settings."""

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
    #: Relative-navigation errors (off by default: ``scale`` 0).
    navigation: Navigation = field(default_factory=Navigation)
    #: Controller settings by name (``tsmc``, ``avftc``, ``gamma_schedule``): plain values
    #: over each controller's own defaults, validated by :mod:`prox_env.baselines`
    #: [D4-D7, D11]. Empty: every controller at its paper gains.
    controllers: Settings = field(default_factory=Settings)

    def __post_init__(self) -> None:
        self._norm("name", text)
        self._norm_sections()
        if not isinstance(self.controllers, Settings):
            if not isinstance(self.controllers, Mapping):
                raise ConfigError(f"controllers must be a mapping of controller settings, "
                                  f"got {type_name(self.controllers)} {self.controllers!r}")
            object.__setattr__(self, "controllers", Settings(self.controllers, "controllers"))
        for key, value in self.controllers.items():
            if not isinstance(value, Mapping):
                raise ConfigError(f"controllers.{key} must be a mapping of settings, "
                                  f"got {type_name(value)} {value!r}")
        rp = self.leader.orbit.perigee_radius
        if rp <= self.constants.r_earth:
            raise ConfigError(
                f"leader.orbit: perigee radius a(1-e) = {fmt(rp)} m must be > "
                f"constants.r_earth = {fmt(self.constants.r_earth)} m "
                f"(a = {fmt(self.leader.orbit.a)}, e = {fmt(self.leader.orbit.e)})"
            )
        omega_L = np.asarray(self.initial_relative.angular_velocity)
        if self.leader.angular_velocity is None:  # auto [D8]: Ω⁰ = -ω_L, the follower at rest
            rates = (("initial_relative.angular_velocity (the leader's rate with "
                      "leader.angular_velocity: auto)", float(np.linalg.norm(omega_L))),)
        else:  # the follower's rate is |Q^T (ω_L + Ω⁰)| = |ω_L + Ω⁰|
            omega0 = np.asarray(self.leader.angular_velocity)
            rates = (("leader.angular_velocity", float(np.linalg.norm(omega0))),
                     ("initial_relative.angular_velocity (with leader.angular_velocity, the "
                      "follower's rate)", float(np.linalg.norm(omega_L + omega0))))
        for path, rate in rates:
            if rate > MAX_INITIAL_RATE_RADPS:
                raise ConfigError(
                    f"{path}: a body rate of {rate:g} rad/s is beyond the "
                    f"{MAX_INITIAL_RATE_RADPS:g} rad/s to which the integrator's accuracy is "
                    f"validated (||rate|| <= {MAX_INITIAL_RATE_RADPS:g} rad/s)")
        x_max = self.leader.orbit.initial_radius - self.constants.r_earth
        x = float(np.linalg.norm(self.initial_relative.position))
        if x >= x_max:
            raise ConfigError(
                f"initial_relative.position: {fmt(x)} m from the leader can put the follower "
                f"inside the Earth (the leader starts {fmt(self.leader.orbit.initial_radius)} m "
                f"from its centre, constants.r_earth = {fmt(self.constants.r_earth)} m): must be "
                f"< {fmt(x_max)} m")

    # --- serialisation ----------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (str keys; floats, bools, strings, lists) that YAML/JSON can dump.

        ``leader.angular_velocity`` None is written as "auto".
        ``scenario_from_dict(s.to_dict()) == s``.
        """
        return to_plain(self)

    def to_yaml(self) -> str:
        """YAML text of :meth:`to_dict` (no comments)."""
        return dump_scenario(self)


# --------------------------------------------------------------------------------------
# dict <-> dataclass
# --------------------------------------------------------------------------------------


def scenario_from_dict(d: Mapping[str, Any]) -> Scenario:
    """Build and validate a :class:`Scenario` from a (possibly partial) nested dict.

    Missing keys take the paper defaults; unknown keys, wrong types and out-of-range
    values raise :class:`ConfigError` naming the dotted path.
    """
    return build_section(Scenario, d, "", what="scenario")


def default_scenario() -> Scenario:
    """The paper scenario, t_f = 600 s (docs/model.md §6)."""
    return Scenario()


# --------------------------------------------------------------------------------------
# YAML
# --------------------------------------------------------------------------------------


#: Values (scalars, lists, mappings) a YAML document may hold once its aliases are
#: expanded: the largest packaged file has ~600; 100,000 leaves room for any hand-written
#: file while an alias bomb (9 levels of 9 aliases: 3.9e8 values) is refused at once.
MAX_YAML_NODES = 100_000
#: Alias uses (``*name``) in one YAML document.
MAX_YAML_ALIASES = 10_000
#: Files in one ``base:`` chain (a scenario, its base, the base's base, ...).
MAX_BASE_CHAIN = 16
#: Longest ``--set KEY=VALUE`` item (characters).
MAX_OVERRIDE_CHARS = 10_000
_MERGE_TAG = "tag:yaml.org,2002:merge"


class YAMLBoundError(yaml.YAMLError):
    """A YAML document beyond the bounds (size, alias expansion, nesting)."""


class _Loader(yaml.SafeLoader):
    """yaml.SafeLoader that also reads '1e-6' / '3.9860044e14' as floats, refuses a key
    given twice in one mapping (PyYAML keeps the last one silently), and bounds what a
    document may expand to (module docstring): nesting depth, alias uses and the number
    of values once aliases are expanded, counted while the document is composed (an alias
    is a reference to a node already built, so the count is exact and cheap).

    PyYAML implements YAML 1.1, where a float needs a '.' and a signed exponent, so
    plain ``yaml.safe_load("1e-6")`` is the *string* "1e-6". Packaged files are
    written in the portable form (``1.0e-06``) so either loader reads them the same.
    """

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0
        self._sizes: dict[int, int] = {}  # id(node) -> values once expanded

    def compose_node(self, parent, index):
        alias = self.check_event(yaml.AliasEvent)
        if alias:
            self._aliases += 1
            if self._aliases > MAX_YAML_ALIASES:
                raise YAMLBoundError(f"more than {MAX_YAML_ALIASES:,} alias uses (*name)")
        else:
            self._depth += 1
            if self._depth > files.MAX_NESTING:
                raise YAMLBoundError(f"nested more than {files.MAX_NESTING} levels deep")
        try:
            node = super().compose_node(parent, index)
        finally:
            if not alias:
                self._depth -= 1
        if alias:
            if id(node) not in self._sizes:
                raise YAMLBoundError("an alias refers to the mapping or list that holds it "
                                     "(a recursive alias)")
            return node
        if isinstance(node, yaml.SequenceNode):
            size = 1 + sum(self._sizes[id(child)] for child in node.value)
        elif isinstance(node, yaml.MappingNode):
            size = 1 + sum(self._sizes[id(k)] + self._sizes[id(v)] for k, v in node.value)
        else:
            size = 1
        if size > MAX_YAML_NODES:
            raise YAMLBoundError(f"more than {MAX_YAML_NODES:,} values once its aliases are "
                                 f"expanded (an alias bomb?)")
        self._sizes[id(node)] = size
        return node

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:  # '<<': merged keys may be overridden
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:  # an unhashable key: the base class reports it
                break
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark,
                    f"found duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


class _Dumper(yaml.SafeDumper):
    """yaml.SafeDumper that knows :class:`_Loader`'s floats, so it quotes a string such
    as "0e0" that the loader would otherwise read back as a number."""


_FLOAT_PATTERN = re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
            |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
            |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
            |[-+]?\.(?:inf|Inf|INF)
            |\.(?:nan|NaN|NAN))$""",
        re.X,
    )
for _cls in (_Loader, _Dumper):
    _cls.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_PATTERN, list("-+0123456789."))


def safe_load_yaml(text: str) -> Any:
    """``yaml.safe_load`` with YAML-1.2-style floats (``1e-6`` is a number), no duplicate
    keys, and the bounds of the module docstring (a :class:`YAMLBoundError`, a
    ``yaml.YAMLError``, beyond them)."""
    if len(text) > files.MAX_INPUT_BYTES:
        raise YAMLBoundError(f"{len(text):,} characters, more than the "
                             f"{files.MAX_INPUT_BYTES:,} a YAML input may have")
    return yaml.load(text, Loader=_Loader)  # noqa: S506 (SafeLoader subclass)


def load_yaml_file(path, source: str | None = None) -> Any:
    """A YAML file read and parsed within the bounds (module docstring); every problem
    is a :class:`ConfigError` naming ``source`` (default: the path): too large, not UTF-8,
    invalid YAML, beyond a bound."""
    source = source or str(path)
    try:
        text_data = files.read_text_bounded(path, source)
        return safe_load_yaml(text_data)
    except files.InputError as exc:
        raise ConfigError(str(exc)) from None
    except YAMLBoundError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: invalid YAML: "
                          f"{files.cut(str(exc), 300)}") from None


def dump_scenario(scenario: Scenario, path: str | os.PathLike[str] | None = None) -> str:
    """YAML text of ``scenario.to_dict()``; also written to ``path`` when given."""
    text = yaml.dump(scenario.to_dict(), Dumper=_Dumper, sort_keys=False, default_flow_style=None)
    if path is not None:
        from ..files import write_text
        write_text(path, text)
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
    YAML (:func:`safe_load_yaml`). Paths are checked against the scenario structure
    (below ``controllers`` any path is accepted; the baselines check it).
    """
    if overrides is None:
        return {}
    items: list[tuple[str, Any]] = []
    if isinstance(overrides, Mapping):
        items = list(overrides.items())
    elif isinstance(overrides, (str, bytes)) or not isinstance(overrides, Sequence):
        raise ConfigError(
            f"overrides must be a mapping or a list of 'key=value' strings, got {type_name(overrides)}"
        )
    else:
        for item in overrides:
            if not isinstance(item, str) or "=" not in item:
                raise ConfigError(f"override {files.shown(item)} must be a 'dotted.key=value' "
                                  f"string")
            key, text_value = item.split("=", 1)
            if len(item) > MAX_OVERRIDE_CHARS:
                raise ConfigError(f"override {key.strip()!r}: {len(item):,} characters, more "
                                  f"than the {MAX_OVERRIDE_CHARS:,} an override may have")
            try:
                value = safe_load_yaml(text_value)
            except yaml.YAMLError as exc:
                raise ConfigError(f"override {key.strip()!r}: value {files.shown(text_value)} "
                                  f"is not valid YAML "
                                  f"({files.cut(str(exc), 200)})") from None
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
        if not part:
            raise ConfigError(f"override path '{path}' has an empty component")
        if cls is Settings:  # a free-form section (controllers): the baselines check it
            return
        if cls is None:
            raise ConfigError(f"unknown override path '{path}': '{prefix}' is a value, not a section")
        if part not in allowed_keys(cls):
            raise ConfigError(f"unknown override path '{path}': {unknown_key_error(cls, prefix, part)}")
        sub = section_type(cls, part)
        if sub is None and _is_settings_field(cls, part):
            sub = Settings
        cls = sub
        done.append(part)


def _is_settings_field(cls: type, name: str) -> bool:
    return any(f.name == name and f.default_factory is Settings  # type: ignore[comparison-overlap]
               for f in dataclasses.fields(cls))


def deep_merge(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` updated by ``update``, mappings merged key by key (recursively), anything
    else replaced; neither input is changed."""
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def _apply_to_dict(data: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    result = deep_merge({}, data)
    for path, value in overrides.items():
        *parents, leaf = path.split(".")
        node = result
        for part in parents:
            child = node.get(part)
            child = dict(child) if isinstance(child, Mapping) else {}
            node[part] = child
            node = child
        if isinstance(value, Mapping) and isinstance(node.get(leaf), Mapping):
            node[leaf] = deep_merge(node[leaf], value)  # section override merges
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
        raise ConfigError(f"scenario must be a mapping, got {type_name(base)}")
    return scenario_from_dict(_apply_to_dict(base, parse_overrides(overrides)))


# --------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------

#: Top-level key of a scenario file naming the scenario it starts from.
BASE_KEY = "base"


def packaged_scenarios() -> list[str]:
    """Names of the packaged scenario files (``configs/`` of the repository, installed
    as ``prox_env.configs``)."""
    root = resources.files("prox_env.configs")
    return sorted(p.name[: -len(".yaml")] for p in root.iterdir()
                  if p.name.endswith(".yaml") and p.is_file())


def _read_scenario_text(path_or_name: str | os.PathLike[str]) -> tuple[Path, str, Path | None]:
    """(file, source description, directory for relative bases or None) of a file path
    or a packaged scenario name."""
    path = Path(path_or_name)
    if path.is_file():
        return path, str(path), path.resolve().parent
    name = os.fspath(path_or_name)
    stem = name[: -len(".yaml")] if name.endswith(".yaml") else name
    if stem and "/" not in stem and os.sep not in stem:
        packaged = resources.files("prox_env.configs") / f"{stem}.yaml"
        if packaged.is_file():
            return Path(str(packaged)), f"configs/{stem}.yaml", None
    raise ScenarioNotFoundError(
        f"scenario {files.shown(name)} not found: no such file, and not a packaged scenario name "
        f"(packaged: {', '.join(packaged_scenarios()) or 'none'})"
    )


def _scenario_data(path_or_name, _chain: tuple[str, ...] = ()) -> tuple[dict[str, Any], str]:
    """(merged mapping, source) of a scenario file, its ``base`` chain resolved (at most
    :data:`MAX_BASE_CHAIN` files)."""
    file, source, folder = _read_scenario_text(path_or_name)
    if source in _chain:
        raise ConfigError(f"{source}: '{BASE_KEY}' chain loops ({' -> '.join(_chain + (source,))})")
    if len(_chain) >= MAX_BASE_CHAIN:
        raise ConfigError(f"{_chain[0]}: '{BASE_KEY}' chain longer than {MAX_BASE_CHAIN} files "
                          f"(reached {source})")
    data = load_yaml_file(file, source)
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: a scenario file must hold a mapping, got {type_name(data)}")
    data = dict(data)
    base = data.pop(BASE_KEY, None)
    if base is None:
        return data, source
    if not isinstance(base, str) or not base:
        raise ConfigError(f"{source}: '{BASE_KEY}' must name a scenario (a packaged name or a "
                          f"path), got {base!r}")
    if folder is not None and (folder / base).is_file():
        base = str(folder / base)
    base_data, _ = _scenario_data(base, _chain + (source,))
    return deep_merge(base_data, data), source


def load_scenario(
    path_or_name: str | os.PathLike[str],
    overrides: Mapping[str, Any] | Sequence[str] | None = None,
) -> Scenario:
    """Load, override and validate a scenario.

    ``path_or_name`` is a YAML file path, or a bare name such as ``"paper_tf600"`` that
    resolves to the packaged ``configs/paper_tf600.yaml`` (an existing file takes
    precedence). ``overrides``: see :func:`parse_overrides`. Errors are
    :class:`ConfigError` (:class:`ScenarioNotFoundError` for a missing file); errors in
    the file's content name the source file.
    """
    data, source = _scenario_data(path_or_name)
    overrides = parse_overrides(overrides)
    try:
        return scenario_from_dict(_apply_to_dict(data, overrides))
    except ConfigError as exc:
        raise ConfigError(f"{exc} [in {source}{' with overrides' if overrides else ''}]") from None
