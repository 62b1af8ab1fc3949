"""What the single env and the vector env share: ONE options schema and what it gives.

* :class:`EnvOptions` is the schema of every constructor argument of
  :class:`~prox_env.envs.env.ProxOpsEnv` and :class:`~prox_env.envs.vector_env.ProxOpsVectorEnv`
  (besides render / vectorisation ones): adding an argument means adding a field here.
  Each field's ``#:`` comment is its documentation (the envs' manual table is generated
  from it).
* :func:`make_setup` validates them into an :class:`EnvSetup`: the scenario as the env
  runs it, and the kernel configuration vector of :mod:`prox_env.task.kernel`.
* The spaces, the action check and the ``info`` records of a step or a reset.

Randomised episodes and scenario overrides: an explicit ``scenario_overrides`` entry for
a quantity that the randomisation draws in every episode (:data:`DRAWN_FIELDS`: the
follower's inertia and mass factors, the disturbance phase, the initial attitude) WINS:
it pins that quantity to the scenario's value for every episode (the draw still happens,
so the other draws are unchanged); a scenario file's own value of it is the paper case
only (the fixed-case ids fly it).

Timing has one owner, the scenario (``integration.dt``, ``control_period``, ``tf``):
the keywords ``control_period``, ``tf`` and ``dt`` are shorthands for the
``scenario_overrides`` entries ``integration.<name>`` (:data:`TIMING_KEYWORDS`), and
None (their default) overrides nothing. Precedence, lowest first: the scenario (its
file and ``base`` chain, or a :class:`~prox_env.scenario.config.Scenario` object), the keywords,
``scenario_overrides``. The registered ids set ``control_period=1.0``
(``prox_env/__init__.py``); a bare ``ProxOpsEnv()`` flies the scenario's own period.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from ..physics.actuators import wrench_limits
from ..scenario.config import (STEPPINGS, Scenario, apply_overrides, load_scenario,
                               parse_overrides)
from ..task.episode import EpisodeConditions, RandomizationRanges
from ..physics.actuators import ACTUATOR_MODES
from ..task.navigation import navigation_settings
from ..task.kernel import (CFG_LAYOUT, INFO_COLUMNS, METRIC_COLUMNS, O_ATT_ERR, O_POS_ERR,
                           OBS_EXTRA_FILTER, OBS_EXTRA_FILTER_LAW, OBS_EXTRA_GUIDANCE,
                           OBS_EXTRA_NONE, OBS_EXTRA_SIZES, REWARD_COLUMNS, STATUS_NAMES,
                           STATUS_RUNNING, STEP_VECTORS)
from ..task.laws import LAW_NONE, LAW_PARAMS_SIZE, BaseLaw
from ..task.safety import DEFAULT_KEEP_OUT_RADIUS_M, SF_SIZE, SafetyFilter, filter_params
from ..task.observation import observation_bounds
from ..task.scoring import RewardWeights, is_success
from ..scenario.validation import (ConfigError, Section, boolean, build_section, choice, field_docs,
                                   real, type_name)

#: Scenario fields that the randomisation replaces by a draw in every episode -> the
#: episode condition each sets (:class:`~prox_env.task.episode.EpisodeConditions`): an
#: explicit scenario override of one pins that condition to the scenario's value.
DRAWN_FIELDS = {"follower.inertia_factor": "inertia_factor",
                "follower.mass_factor": "mass_factor", "disturbance.phase": "disturbance_phase",
                "initial_relative.attitude_angle_deg": "attitude_angle_deg",
                "initial_relative.attitude_axis": "attitude_axis"}

#: The timing keywords of the env and the scenario path each is a shorthand for.
TIMING_KEYWORDS = {"control_period": "integration.control_period", "tf": "integration.tf",
                   "dt": "integration.dt", "stepping": "integration.stepping"}


@dataclass(frozen=True)
class GuidanceOptions(Section):
    """The guidance action path (env option ``guidance``; :mod:`prox_env.baselines.guidance`).

    Until capture the policy's filtered action commands the force with full authority
    (f limits) and the torque is the base law's plus ``approach_torque_scale`` f limits;
    capture begins, for good, at the first control instant where ||a|| < ``capture_radius_m``
    and ||nu_tilde|| < ``capture_speed_mps``, or where the arrival is too fast to brake
    (``capture_brake_fraction``, off by default), or at the latest at t_f - ``capture_lead_s``;
    from then on the command is the residual law's, sat(u_law) + ``action_scale`` f limits.
    """

    _PATH: ClassVar[str] = "guidance"

    #: Capture radius (m): ||a|| below which (with the speed below) the base law takes over.
    capture_radius_m: float = 5.0
    #: Capture speed (m/s): ||nu_tilde|| below which (inside the radius) the base law takes over.
    capture_speed_mps: float = 0.1
    #: Latest hand-over (s before t_f): the base law flies at least the last this many seconds.
    capture_lead_s: float = 150.0
    #: Authority (fraction of the torque limit) of the policy's torque residual during the approach.
    approach_torque_scale: float = 0.2
    #: Brake hand-over, a fraction beta of the nominal thrust acceleration a_max = force_max / m_nom: the base law also takes over at the first control instant where the stopping distance at beta a_max reaches the distance to the target pose, ||nu_tilde||^2 >= 2 beta a_max ||a|| (a fast arrival is handed over while there is room to brake); 0: off (``ProxOpsGuidance-v1``). In [0, 10].
    capture_brake_fraction: float = 0.0

    def __post_init__(self) -> None:
        self._norm("capture_radius_m", real, (">=", 0.0), ("<=", 1e6))
        self._norm("capture_speed_mps", real, (">=", 0.0), ("<=", 1e3))
        self._norm("capture_lead_s", real, (">=", 0.0), ("<=", 1e7))
        self._norm("approach_torque_scale", real, (">=", 0.0), ("<=", 1e3))
        self._norm("capture_brake_fraction", real, (">=", 0.0), ("<=", 10.0))


@dataclass(frozen=True)
class EnvOptions(Section):
    """The constructor arguments of the proximity-operations envs (single and vector),
    validated. Bad values raise :class:`~prox_env.scenario.validation.ConfigError` (a
    ``ValueError``) naming the argument."""

    _PATH: ClassVar[str] = ""

    #: Packaged scenario name, YAML path, or a `Scenario` (taken as is).
    scenario: str | os.PathLike | Scenario = "paper_tf600"
    #: Dotted-path overrides of the scenario, a dict or `["key=value", ...]` (`config.apply_overrides`); they win over the scenario file.
    scenario_overrides: Mapping[str, Any] | Sequence[str] | None = None
    #: Zero-order-hold period of the action (s), a whole multiple of `dt`: shorthand for `scenario_overrides["integration.control_period"]` (an entry there wins); None: the scenario's (paper_tf600: 0.1 s). The registered ids set 1.0.
    control_period: float | None = None
    #: Final time t_f (s), a whole multiple of `control_period`: shorthand for `scenario_overrides["integration.tf"]`; None: the scenario's (600 s).
    tf: float | None = None
    #: Time grid (s): the RK4 step with fixed stepping, the separation-check grid with budgeted: shorthand for `scenario_overrides["integration.dt"]`; None: the scenario's (0.1 s).
    dt: float | None = None
    #: Truth-model stepping (`integration.stepping`): "fixed" (RKMK4 at dt) or "budgeted" (the step chosen for 1 mm / 1e-6 rad over t_f, docs/model.md §3); None: the scenario's ("fixed").
    stepping: str | None = None
    #: Reward weights and normalisation (`scoring.RewardWeights` or a dict of its fields); None: the benchmark reward.
    reward_weights: RewardWeights | Mapping[str, float] | None = None
    #: Episode ranges (`episode.RandomizationRanges` or a dict of its fields); None: the scenario's fixed case.
    randomization: RandomizationRanges | Mapping[str, Any] | None = RandomizationRanges()
    #: Radius (m) of the keep-out sphere around the leader (collision), >= 0.
    keep_out_radius: float = DEFAULT_KEEP_OUT_RADIUS_M
    #: Separation (m) beyond which the episode terminates (out of range).
    max_range: float = 5000.0
    #: Time constant (s) of the first-order low-pass filter on the action path, f = α f + (1 − α) a with α = exp(−control_period / τ); 0: no filter (v0).
    action_filter_s: float = 0.0
    #: Fraction of the actuator limits one unit of (filtered) action commands; with a base law, the residual's authority (e.g. 0.2).
    action_scale: float = 1.0
    #: A compiled law (`laws.BaseLaw`, built by `prox_env.baselines.kernel_law`) whose command the action is added to (residual control); None: the action alone.
    base_law: BaseLaw | None = None
    #: Observation layout: "v0" (13 entries) or "v1" (+ the filtered action f, and the base law's next command with a base law).
    observation: str = "v0"
    #: With a base law: clip its command to the actuator limits before adding the action, so that the action corrects what the actuators would apply (a saturated channel can then be eased); False: add to the raw command.
    clip_base_law: bool = True
    #: What a step's `info` holds: "full" (every key of the Info section at every step) or "lean" (`status` and `t` while the episode runs, the full info on the step that ends it and at reset; the single env's `step_info()` gives the full info of the last step at any time); the vector env's infos follow the same rule row by row.
    info: str = "full"
    #: With a base law and the "v1" observation: the guidance action path (`GuidanceOptions` or a dict of its fields), the policy flying the approach's force until capture; the observation adds phase, time left, t_f and the leader's rate (18 entries beyond v0's 13 instead of 12). None: off.
    guidance: GuidanceOptions | Mapping[str, float] | None = None
    #: Run-time assurance (docs/model.md §12): `True` for the default filter, or `safety.SafetyFilter` / a dict of its fields (the manual's 'Safety filter' table); the applied force is then the nearest one in the box that keeps the keep-out barrier (certified) and the speed limit, and `info` reports `safety_interventions`, `safety_delta_u`, `safety_relaxed`, `safety_uncertified`. None or False (the default): off.
    safety_filter: SafetyFilter | Mapping[str, Any] | bool | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, (str, os.PathLike, Scenario)):
            raise ConfigError(f"scenario must be a Scenario, a scenario name or a YAML path, "
                              f"got {type_name(self.scenario)} {self.scenario!r}")
        for name in ("control_period", "tf", "dt"):
            if getattr(self, name) is not None:
                self._norm(name, real, (">", 0.0))
        if self.stepping is not None:
            self._norm("stepping", choice, STEPPINGS)
        if self.reward_weights is None:
            object.__setattr__(self, "reward_weights", RewardWeights())
        elif not isinstance(self.reward_weights, RewardWeights):
            object.__setattr__(self, "reward_weights", build_section(
                RewardWeights, self.reward_weights, "reward_weights"))
        if self.randomization is not None and not isinstance(self.randomization,
                                                             RandomizationRanges):
            object.__setattr__(self, "randomization", build_section(
                RandomizationRanges, self.randomization, "randomization"))
        self._norm("keep_out_radius", real, (">=", 0.0), ("<=", 1e6))
        self._norm("max_range", real, (">", self.keep_out_radius), ("<=", 1e9))
        self._norm("action_filter_s", real, (">=", 0.0), ("<=", 1e4))
        self._norm("action_scale", real, (">=", 0.0), ("<=", 1e3))
        if self.base_law is not None and not isinstance(self.base_law, BaseLaw):
            raise ConfigError(f"base_law must be a prox_env.laws.BaseLaw or None (build one "
                              f"with prox_env.baselines.kernel_law), got "
                              f"{type_name(self.base_law)}")
        self._norm("observation", choice, OBSERVATIONS)
        self._norm("clip_base_law", boolean)
        self._norm("info", choice, INFO_MODES)
        if self.guidance is not None:
            if not isinstance(self.guidance, GuidanceOptions):
                object.__setattr__(self, "guidance", build_section(
                    GuidanceOptions, self.guidance, "guidance"))
            if self.base_law is None or self.observation != "v1":
                raise ConfigError("guidance needs a base law (base_law) and the 'v1' "
                                  "observation: the base law flies the capture")
        object.__setattr__(self, "safety_filter", SafetyFilter.from_option(self.safety_filter))

    @property
    def obs_extra_code(self) -> int:
        """What the observation adds to the 13 entries of v0 (``kernel.OBS_EXTRA_*``)."""
        if self.observation == "v0":
            return OBS_EXTRA_NONE
        if self.guidance is not None:
            return OBS_EXTRA_GUIDANCE
        return OBS_EXTRA_FILTER_LAW if self.base_law is not None else OBS_EXTRA_FILTER

    @property
    def obs_extra(self) -> int:
        """The number of observation entries beyond the 13 of v0."""
        return OBS_EXTRA_SIZES[self.obs_extra_code]

    @classmethod
    def from_kwargs(cls, kwargs: Mapping[str, Any]) -> "EnvOptions":
        """Options from keyword arguments; an unknown one raises ``TypeError`` (as an
        unknown keyword argument does)."""
        unknown = sorted(set(kwargs) - set(OPTION_NAMES))
        if unknown:
            raise TypeError(f"unknown env argument(s) {', '.join(unknown)}; allowed: "
                            f"{', '.join(OPTION_NAMES)}")
        return cls(**kwargs)

    def kwargs(self) -> dict[str, Any]:
        """The options as keyword arguments (what ``EzPickle`` records)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


#: The observation layouts (``EnvOptions.observation``).
OBSERVATIONS = ("v0", "v1")
#: What a single env's step info holds (``EnvOptions.info``).
INFO_MODES = ("full", "lean")
#: The argument names of :class:`EnvOptions`, in order.
OPTION_NAMES = tuple(f.name for f in dataclasses.fields(EnvOptions))
#: The options that describe the episode distribution rather than the task: an env of
#: the fixed paper case takes every other option of a training env unchanged.
DISTRIBUTION_OPTIONS = ("randomization",)
#: The options that make a policy's interface to the env (what its observations mean and
#: what its actions do), as opposed to the task it is scored on: a policy is evaluated on
#: any task with its own interface.
INTERFACE_OPTIONS = ("observation", "action_filter_s", "action_scale", "clip_base_law",
                     "guidance")


def fixed_case_kwargs(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``kwargs`` of an env without the options of :data:`DISTRIBUTION_OPTIONS` (the
    paper case's evaluation env of a training env)."""
    return {k: v for k, v in kwargs.items() if k not in DISTRIBUTION_OPTIONS}


def options_table() -> str:
    """The markdown table of the env arguments (name, default, description), generated
    from :class:`EnvOptions` so the manual cannot drift from the code."""
    docs = field_docs(EnvOptions)
    rows = ["| Parameter | Default | Description |", "|---|---|---|"]
    for f in dataclasses.fields(EnvOptions):
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        shown = "RandomizationRanges()" if isinstance(default, RandomizationRanges) else repr(default)
        rows.append(f"| `{f.name}` | `{shown}` | {docs[f.name]} |")
    return "\n".join(rows)


@dataclass(frozen=True)
class EnvSetup:
    """The validated options of an env, and the kernel vector they give."""

    options: EnvOptions
    scenario: Scenario  # with integration.{dt, control_period, tf} as the env runs them
    limits: np.ndarray  # (6,) [tau_max x3; phi_max x3]
    p_f: np.ndarray  # (3,)
    cfg: np.ndarray  # (CFG_SIZE,) the kernel configuration vector (kernel.CFG_LAYOUT)
    #: Episode conditions pinned for every episode (explicit overrides of
    #: :data:`DRAWN_FIELDS` under randomisation): condition name -> value.
    pinned: dict = dataclasses.field(default_factory=dict)

    def __setstate__(self, state: dict) -> None:
        """A copy (pickle, deepcopy) keeps ``cfg`` read-only as :func:`make_setup` made it:
        numba types a read-only array apart from a writeable one, so a writeable copy would
        compile every kernel a second time (a minute) before its first step."""
        self.__dict__.update(state)
        self.cfg.setflags(write=False)

    @property
    def randomization(self) -> RandomizationRanges | None:
        """The episode ranges (None: the scenario's fixed case)."""
        return self.options.randomization

    @property
    def reward_weights(self) -> RewardWeights:
        """The reward weights the kernel scores with."""
        return self.options.reward_weights

    @property
    def keep_out_radius(self) -> float:
        """Radius (m) of the keep-out sphere around the leader (collision)."""
        return self.options.keep_out_radius

    @property
    def max_range(self) -> float:
        """Separation (m) beyond which an episode terminates (out of range)."""
        return self.options.max_range

    @property
    def n_control_steps(self) -> int:
        """Control steps of a whole episode, t_f / control_period."""
        return self.scenario.integration.n_control_steps


def _run_scenario(opts: EnvOptions) -> Scenario:
    """The scenario as the env runs it: ``opts.scenario`` with the timing keywords, then
    ``scenario_overrides``, applied in one validation (module docstring)."""
    overrides = {path: getattr(opts, name) for name, path in TIMING_KEYWORDS.items()
                 if getattr(opts, name) is not None}
    overrides.update(parse_overrides(opts.scenario_overrides))
    if isinstance(opts.scenario, Scenario):
        return apply_overrides(opts.scenario, overrides) if overrides else opts.scenario
    return load_scenario(opts.scenario, overrides)


def make_setup(options: EnvOptions | None = None, **kwargs: Any) -> EnvSetup:
    """Validate the env's options (an :class:`EnvOptions`, or its fields as keywords)
    into an :class:`EnvSetup`; every bad value raises ``ValueError`` naming the argument."""
    opts = options if options is not None else EnvOptions.from_kwargs(kwargs)
    scen = _run_scenario(opts)
    keep_out, rmax = opts.keep_out_radius, opts.max_range
    p_f = np.asarray(scen.target.position, dtype=float)
    if np.linalg.norm(p_f) <= keep_out:
        raise ConfigError(f"keep_out_radius = {keep_out:g} m must be smaller than the distance "
                          f"of the target point p_f = {p_f.tolist()} from the leader")
    # Every episode must start strictly between the keep-out sphere and max_range.
    if opts.randomization is None:
        lo = hi = np.asarray(scen.initial_relative.position, dtype=float)
    else:
        lo, hi = opts.randomization.position_box(scen)
    nearest = np.linalg.norm(np.clip(0.0, lo, hi))
    farthest = np.linalg.norm(np.maximum(np.abs(lo), np.abs(hi)))
    if nearest <= keep_out:
        raise ConfigError(f"keep_out_radius = {keep_out:g} m: initial positions can start "
                          f"inside it (nearest possible X(0) at {nearest:g} m)")
    if farthest >= rmax:
        raise ConfigError(f"max_range = {rmax:g} m: initial positions can start beyond it "
                          f"(farthest possible X(0) at {farthest:g} m)")

    integ_s = scen.integration
    limits = wrench_limits(scen.actuators.torque_max, scen.actuators.force_max)
    g = opts.guidance
    sf = opts.safety_filter
    cfg = CFG_LAYOUT.pack(
        dt=integ_s.step, n_sub=integ_s.integrator_steps_per_control,
        n_check=integ_s.checks_per_step, max_rotation=integ_s.max_rotation, period=integ_s.control_period,
        tf=integ_s.tf, n_ctrl=integ_s.n_control_steps, keep_out=keep_out, max_range=rmax,
        limits=limits, p_f=p_f, action_scale=opts.action_scale,
        filter_alpha=(math.exp(-integ_s.control_period / opts.action_filter_s)
                      if opts.action_filter_s > 0.0 else 0.0),
        obs_extra=opts.obs_extra_code,
        law=LAW_NONE if opts.base_law is None else opts.base_law.code,
        law_clip=float(opts.clip_base_law), rw=opts.reward_weights.to_array(),
        law_params=(np.zeros(LAW_PARAMS_SIZE) if opts.base_law is None
                    else opts.base_law.params),
        guidance=0.0 if g is None else 1.0,
        capture_radius=0.0 if g is None else g.capture_radius_m,
        capture_speed=0.0 if g is None else g.capture_speed_mps,
        capture_lead=0.0 if g is None else g.capture_lead_s,
        approach_torque_scale=0.0 if g is None else g.approach_torque_scale,
        capture_brake=(0.0 if g is None else 2.0 * g.capture_brake_fraction
                       * scen.actuators.force_max / scen.follower.mass_nominal),
        actuator_mode=float(ACTUATOR_MODES.index(scen.actuators.mode)),
        min_impulse_bit=scen.actuators.min_impulse_bit_Ns,
        pulse_quantum=scen.actuators.pulse_quantum_s,
        safety_on=0.0 if sf is None else 1.0,
        safety=(np.zeros(SF_SIZE) if sf is None
                else filter_params(sf, scen, opts.randomization, keep_out)),
        **navigation_settings(scen))
    cfg.setflags(write=False)
    return EnvSetup(options=opts, scenario=scen, limits=limits, p_f=p_f, cfg=cfg,
                    pinned=_pinned_conditions(opts, scen))


def _pinned_conditions(opts: EnvOptions, scenario: Scenario) -> dict:
    """The episode conditions an explicit scenario override pins (module docstring)."""
    if opts.randomization is None or not opts.scenario_overrides:
        return {}
    from ..task.episode import paper_conditions
    given = set()
    for path, value in parse_overrides(opts.scenario_overrides).items():
        given.add(path)
        if isinstance(value, Mapping):  # a section override: its leaves
            given |= {f"{path}.{key}" for key in value}
    own = paper_conditions(scenario)
    return {cond: getattr(own, cond) for path, cond in DRAWN_FIELDS.items() if path in given}


def check_reset_position(setup: EnvSetup, conditions: EpisodeConditions) -> None:
    """A pinned X(0) must start strictly between the keep-out sphere and max_range."""
    d = float(np.linalg.norm(conditions.position))
    if not setup.keep_out_radius < d < setup.max_range:
        raise ValueError(f"options['position'] = {list(conditions.position)} is {d:g} m from the "
                         f"leader: must be in ({setup.keep_out_radius:g}, {setup.max_range:g}) m")
    s = setup.scenario
    if d >= s.leader.orbit.initial_radius - s.constants.r_earth:
        raise ValueError(f"options['position'] = {list(conditions.position)} could put the "
                         f"follower inside the Earth (the leader is "
                         f"{s.leader.orbit.initial_radius:g} m from its centre)")


def make_spaces(extra: int = 0) -> tuple[spaces.Box, spaces.Box]:
    """(observation_space, action_space) of one env (``extra``: the observation's
    entries beyond the 13 of v0)."""
    low, high = observation_bounds(extra)
    obs_space = spaces.Box(low=low, high=high, dtype=np.float32)
    act_space = spaces.Box(low=-1.0, high=1.0, shape=(6,), dtype=np.float32)
    return obs_space, act_space


_ACTION_DTYPES = frozenset({np.dtype(np.float32), np.dtype(np.float64)})
#: The same two dtypes as objects: numpy's native float descriptors are singletons, so
#: an identity test recognises them without hashing a dtype (the fast path of a step).
_F32, _F64 = np.dtype(np.float32), np.dtype(np.float64)
#: numpy dtype kinds an action may have: real floats and integers (never bool, complex,
#: strings or objects, which numpy would otherwise coerce silently).
_REAL_KINDS = frozenset("fiu")


def as_action(action, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as a C-contiguous float32/float64 array of ``shape`` (float64 kept as
    is, never cast to float32; integers become float64), or a ValueError naming the
    problem. Only real numbers are accepted: no strings, booleans, complex numbers, or
    masked arrays (whose mask would be ignored)."""
    if type(action) is np.ndarray and (action.dtype is _F32 or action.dtype is _F64
                                       or action.dtype in _ACTION_DTYPES) \
            and action.flags.c_contiguous:
        arr = action
    else:
        if isinstance(action, np.ma.MaskedArray):
            raise ValueError("action must be a plain array of real numbers, got a masked "
                             "array (its mask would be ignored); fill it first")
        try:
            arr = np.asarray(action)
        except (TypeError, ValueError):
            raise ValueError(f"action must be an array of real numbers of shape {shape}, "
                             f"got {action!r}") from None
        if arr.dtype.kind not in _REAL_KINDS:
            raise ValueError(f"action must be real numbers (float or int), got dtype "
                             f"{arr.dtype} ({action!r})")
        if arr.dtype not in _ACTION_DTYPES:
            arr = arr.astype(np.float64)
        arr = np.ascontiguousarray(arr)
    if arr.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {arr.shape}")
    return arr


def step_info(o: list, status: int) -> dict:
    """The ``info`` of a step from the transition record ``o`` (as a list)."""
    info = {"status": STATUS_NAMES[status]}
    for key, col in INFO_COLUMNS:
        info[key] = o[col]
    for key, col in REWARD_COLUMNS:
        info[key] = o[col]
    for key, cols in STEP_VECTORS:
        info[key] = np.array(o[cols])
    if status != STATUS_RUNNING:
        info["metrics"] = {key: o[col] for key, col in METRIC_COLUMNS}
        info["is_success"] = is_success(o[O_POS_ERR], o[O_ATT_ERR])
    return info


def reset_info(out: np.ndarray) -> dict:
    """The ``info`` of a reset from the record ``out`` that :func:`start_record` wrote."""
    info = {"status": STATUS_NAMES[STATUS_RUNNING]}
    for key, col in INFO_COLUMNS:
        info[key] = float(out[col])
    return info
