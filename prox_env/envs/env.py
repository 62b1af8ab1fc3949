"""``prox_env/ProxOps-v0`` and ``prox_env/ProxOpsPaper-v0`` (and their v1, v2): the
Gymnasium environment and its manual (the class docstring).

The env orchestrates the compiled kernel of :mod:`prox_env.task.kernel` (one call per
control step); it holds no physics of its own. Its arguments are the
:class:`~prox_env.envs.env_setup.EnvOptions` schema, shared with the vector env
(:mod:`prox_env.envs.vector_env`), which steps the same kernel on every row.
"""

from __future__ import annotations

import copy
import inspect
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import utils

from .env_setup import (EnvOptions, as_action, check_reset_position, make_setup, make_spaces,
                        options_table, reset_info, step_info)
from ..task.episode import EpisodeConditions, sample_episode, episode_arrays
from ..task.kernel import (B_ACC, B_CFG, B_OBS, B_OUT, B_P, B_X, BUF_SIZE, C_NAV_ON, O_ATT_ERR,
                           O_POS_ERR, STATUS_COLLISION, STATUS_NAMES,
                           STATUS_RUNNING, STATUS_TIME_LIMIT, policy_snapshot,
                           start_record_buffer, step_buffer)
from ..scenario.config import Scenario
from ..task.observation import OBS_SIZE, observation_table
from ..physics.relative import relative_pose
from ..task.navigation import navigation_key
from ..task.safety import safety_filter_table
from ..task.scoring import reward_weights_table


class ProxOpsEnv(gym.Env, utils.EzPickle):
    r"""
    ## Description
    Spacecraft proximity operations on SE(3), after D. Lee, G. Vukovich, H. Gui,
    *Adaptive variable-structure finite-time mode control for spacecraft proximity
    operations with actuator saturation*, Adv. Space Res. 2017. A follower spacecraft
    must reach the point p_f = [0, 5, 0] m in the body frame of a tumbling leader on a
    Molniya orbit, with its attitude synchronised to the leader's and zero relative
    velocity, by t_f, under saturated actuators, a periodic disturbance (Eq. 68-69)
    and an uncertain inertia and mass. The truth model integrates both bodies in
    ECI with two-body gravity, J2 and the gravity-gradient wrench (docs/model.md §3), by
    fixed-step RKMK4 (RK4 with the attitude on SO(3), the translation in ECI): at the
    paper's 0.1 s, or (v2, `stepping="budgeted"`) at the step chosen for an error budget
    of 1 mm and 1e-6 rad over t_f (docs/model.md §3.3).
    Sliding-mode controllers (TSMC, AVFTC) fly the same physics through
    :class:`prox_env.envs.policy_adapter.ControllerPolicy`.

    Registered ids of this class:

    * `prox_env/ProxOps-v0`: each reset draws the initial state, the inertia and mass
      uncertainty and the disturbance phase from the ranges of `randomization`.
    * `prox_env/ProxOpsPaper-v0`: the paper's fixed case (`randomization=None`):
      `load_scenario("paper_tf600")`, docs/model.md §6 initial state and parameters.
    * `prox_env/ProxOps-v1`, `prox_env/ProxOpsPaper-v1`: the same tasks with the v1
      action path and observation (`action_filter_s` = 3 s, `observation="v1"`).
    * `prox_env/ProxOps-v2`, `prox_env/ProxOpsPaper-v2`: v0's tasks, observation and
      action at the accuracy-budgeted step (`stepping="budgeted"`) with the lean step
      info (`info="lean"`): the fast ids.

    The residual ids `prox_env/ProxOpsResidual-v1` / `ProxOpsResidualPaper-v1`
    (:mod:`prox_env.baselines.residual`) add the action to AVFTC's command.

    ## Action Space
    `Box(-1, 1, (6,), float32)`: the commanded wrench u_cmd = action * [τ_max; φ_max]
    as a fraction of the scenario's per-axis limits, torque first (docs/model.md §1)
    (v1: the action passes the filter first; residual: u_cmd = sat(u_law) +
    action_scale · f · limits). The
    actuator saturation sat(u_cmd) (Eq. 44) is the only clip, so |action| > 1 is
    accepted and saturates. float64 actions are used as given (never rounded to
    float32). A non-finite action or a wrong shape raises `ValueError`.

    | Num | Action                              | Min | Max | Type (Unit)        |
    |-----|-------------------------------------|-----|-----|--------------------|
    | 0-2 | torque τ_c / τ_max, follower axes   | -1  | 1   | torque (N·m)       |
    | 3-5 | force φ_c / φ_max, follower axes    | -1  | 1   | force (N)          |

    With the paper scenario τ_max = 0.01 N·m and φ_max = 5.67 N [D9].

    ## Observation Space
    `Box(float32, (13,))`: what a model-free controller may know, the tracking error
    η̃ (Eq. 22), the relative twist ξ̃ (Eq. 24) and the time left. Each physical
    component x is compressed as y = sign(x)·log1p(min(|x|, c)/s) (see
    :mod:`prox_env.task.observation`, whose `decode` inverts it), so the 500 m start and a
    centimetre-level final error are both resolved.

<<OBSERVATION_TABLE>>

    ## Rewards
    Per control step of duration Δt (:mod:`prox_env.task.scoring`, the one reward):

    r = −(Δt/T)·[w_a c(‖a‖) + w_Θ c(‖Θ̃‖) + w_ν c(‖ν̃‖) + w_ω c(‖ω̃‖) + w_u ‖u/limits‖²/6]
        + [Φ(s_{k+1}) − Φ(s_k)] + r_terminal,

    c(e) = min(1, log1p(e/s)/log1p(E/s)), with the errors at the end of the step and
    the resolution scales s, saturations E, weights w and time scale T of
    `RewardWeights` (table below). Every term lies in [−wΔt/T, 0]: dense, bounded, and
    the return does not depend on the control period. The optional progress term (off
    by default, `RewardWeights.progress` = w_p) is potential-based shaping with
    Φ = −w_p[c_Θ(‖Θ̃ + T_p ω̃‖) + g_p c_a(‖β̃ + T_p ν̃‖)]: it telescopes to
    Φ(s_end) − Φ(s_0) over an episode; the shipped agents train with it on (their
    configs name the values). On a physical termination
    r_terminal = −w_terminal·(Σw + w_u)·(t_f − t)/T (the worst return the remaining
    time could give) is charged once, so crashing never pays. `info` carries each term
    (`reward_pos`, `reward_att`, `reward_vel`, `reward_angvel`, `reward_effort`,
    `reward_progress`, `reward_terminal`); they sum, in this order, exactly to the
    reward.

<<REWARD_TABLE>>

    ## Starting State
    `ProxOpsPaper-v0`: Table 2, X(0) = [500, 500, 300] m, Ẋ(0) = [3.17, 1.39, 1.89] m/s,
    Q(0) a 120° rotation about [1, 1, 1]/√3, Qω̃(0) = [3.105, 1.397, 1.891]e-3 rad/s,
    J_true = 1.3 J_nom, m_true = 1.1 m_nom, disturbance phase 0 [D3, D10].
    `ProxOps-v0` draws from `RandomizationRanges` with `self.np_random` (defaults):
    X(0) + U[−200, 200] m per axis, Ẋ(0) + U[−1, 1] m/s per axis, principal angle
    U[60°, 150°] about a uniformly random axis, Qω̃(0) + U[−2e-3, 2e-3] rad/s per axis,
    principal moments of J_nom × U[0.7, 1.3] each (rejection keeps the triangle
    inequality), m_nom × U[0.9, 1.1], disturbance phase U[0, 2000) s
    (:mod:`prox_env.task.episode`). `reset(options=...)` pins any of `position`,
    `velocity`, `attitude_angle_deg`, `attitude_axis`, `angular_velocity`,
    `inertia_factor`, `mass_factor`, `disturbance_phase`; an unknown key raises.
    On a randomised id an explicit `scenario_overrides` entry (`--set` on the command
    line) of a drawn quantity -- `follower.inertia_factor`, `follower.mass_factor`,
    `disturbance.phase`, `initial_relative.attitude_angle_deg` or `attitude_axis` --
    wins: it pins that quantity to the given value in every episode (the other draws are
    unchanged); overrides of the other initial values move the centre of their draws.

    ## Episode End
    ### Termination
    Physical events only, checked on the `dt` grid (0.1 s): after every RK4 step, or
    with `stepping="budgeted"` at the grid points of each 1 s step on its cubic
    interpolant (the control step is cut short there): `info["status"]` is
    `"collision"` (‖X‖ < `keep_out_radius`),
    `"out_of_range"` (‖X‖ > `max_range`) or `"non_finite"` (a state entry is not
    finite; the observation then repeats the last finite one).
    ### Truncation
    At t = t_f (`info["status"] == "time_limit"`): t_f / control_period steps, 600 for
    the registered ids. While running, `info["status"] == "running"`. At the end of an episode
    (either way) `info["metrics"]` holds the Table 3 indices (`METRIC_KEYS`) and
    `info["is_success"]` is final ‖a‖ < 0.5 m and ‖Θ̃‖ < 1°
    (`scoring.SUCCESS_POS_ERR_M`, `SUCCESS_ATT_ERR_DEG`). Stepping an ended episode
    raises `RuntimeError`.

    ## Info
    Every step: `t` (s, end of the step), `status`, the physical errors `pos_err_m`,
    `att_err_deg`, `vel_err_mps`, `angvel_err_radps` (`scoring.tracking_errors`), the
    reward terms, `u_cmd` and `u_applied` (N·m, N), the running `delta_v_mps` and
    `torque_impulse_Nms` (`scoring.effort_increment`). `reset` returns `t`, `status`,
    the errors and the (zero) effort totals. With `info="lean"` (v2) a step that leaves
    the episode running returns only `t` and `status`; the step that ends it, and every
    reset, return the full info above; `env.unwrapped.step_info()` gives the full info of
    the last step at any time (the vector env's `applied_wrench`, each row's `u_applied`).

    ## Navigation errors and on-off thrusters
    Two scenario sections (set them in the scenario file or through `scenario_overrides`),
    both off by default, when every id is bit-identical to a scenario without them:

    * `navigation.scale` (default 0: off) multiplies the standard deviations of the
      relative-navigation errors (docs/model.md §13): white noise plus a Gauss–Markov bias
      (`navigation.correlation_time_s`, 100 s) on the relative attitude
      (`attitude_white_deg` 0.2, `attitude_bias_deg` 0.2), position (`position_white_m`
      0.02, `position_bias_m` 0.02), angular velocity (`angular_velocity_white_radps`
      2e-4, `angular_velocity_bias_radps` 1e-4) and velocity (`velocity_white_mps` 2e-3,
      `velocity_bias_mps` 1e-3). The observation, the base laws and
      `control_snapshot()` read the measured state; the reward, `info` and the metrics
      the truth (`control_snapshot(truth=True)`).
    * `actuators.mode` (default `continuous`): `on_off` delivers the force with per-axis
      on-off thrusters of thrust `force_max`, pulse-width modulated within each control
      period, with a minimum impulse bit (`actuators.min_impulse_bit_Ns`, 0.05 N s) and an
      on-time resolution (`actuators.pulse_quantum_s`, 0.005 s) (docs/model.md §14);
      `info["u_applied"]` is then the mean delivered force and `delta_v_mps` integrates
      the pulses.

    ## Safety filter
    `safety_filter=True` (or a dict of the settings below) flies any policy under the
    run-time-assurance filter of docs/model.md §12, in the compiled step: the force the
    actuators would apply, sat(φ_cmd), is replaced by the nearest force in the per-axis
    box that keeps a braking-distance barrier of the keep-out sphere (certified under
    the mass, inertia and disturbance bounds) and a speed limit ‖v‖ ≤ V(ρ) that shrinks
    towards the leader (yielding first). Off by default: every registered id is
    unchanged. Each step's `info` reports `safety_code` (its FILTER_* bits: 1 changed,
    2 the speed limit yielded, 4 outside the certified set) and, like every reset, the
    running `safety_interventions` (fraction of control steps where it changed the
    force), `safety_delta_u` (mean ‖Δφ/φ_max‖ it added), `safety_relaxed` and
    `safety_uncertified` (0 without the filter).

<<SAFETY_TABLE>>

    ## Arguments
<<ARGUMENTS_TABLE>>
    | `render_mode` | `None` | `"rgb_array"`: an (H, W, 3) uint8 image of the relative pose (matplotlib, `pip install 'prox_env[plot]'`); `"human"` is not supported |

    A bad value raises `ValueError` naming the argument; an unknown one `TypeError`.

    ## Timing
    The scenario owns t_f, the RK4 step and the control period (`integration.tf`, `dt`,
    `control_period`). The keywords `tf`, `dt` and `control_period` are shorthands for
    the `scenario_overrides` entries `integration.tf`, ... (None: no override).
    Precedence, lowest first: the scenario (its file with its `base` chain, or a
    `Scenario` object), the keywords, `scenario_overrides`. Every registered id sets
    `control_period=1.0` (`prox_env.REGISTERED_TIMING`) over its scenario, so
    `gym.make(id, scenario="mine.yaml")` flies 1 s whatever the file says
    (`control_period=None` flies the file's); the class constructed directly flies its
    scenario's own timing (`paper_tf600`: 0.1 s, 6000 steps).

    ## Version History
    * v2 (unreleased): v0's task, observation, action and reward at the
      accuracy-budgeted integration step (`stepping="budgeted"`: 1 s steps sub-stepped
      above 0.1 rad, within 1 mm and 1e-6 rad of DOP853 over t_f in every case of
      `tools/integrator_accuracy.py budget`; docs/model.md §3.3), the separation checked on
      the same 0.1 s grid as v0; the lean step info (`info="lean"`). Its numbers agree
      with v0's to the budget (not bit for bit); v0 and v1 are unchanged. `gym.make`
      returns the env itself (no OrderEnforcing / PassiveEnvChecker wrapper: the env
      refuses step() and render() before reset() on its own).
    * v1 (0.2.0): the action passes a first-order low-pass filter (`action_filter_s`,
      3 s) and the observation appends the filter state (19 entries); the residual ids
      add the action, scaled by `action_scale` (0.2), to AVFTC's command clipped to the
      limits, and also observe the controller's next command (25 entries). The task,
      the physics and the benchmark reward are v0's.
    * v0 (0.2.0): the truth model integrates translation in ECI and the attitude by
      RKMK4 (within 1 cm / 1e-6 rad of a converged solution at any spin the actuators
      allow); runs leaving the model's validity end with a status (`not_orthonormal`,
      `unbound_orbit`, `rate_beyond_validated`); `info` gains `min_separation_m`,
      `u_law`, `reward_rate`, `reward_fuel` (0 in the benchmark reward). Paper-case
      numbers agree with 0.1.0 to the digits printed.
    * v0 (0.1.0): Initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, *, render_mode: str | None = None, **options: Any):
        utils.EzPickle.__init__(self, render_mode=render_mode, **options)
        if render_mode == "human":
            raise ValueError("render_mode 'human' is not supported (the env opens no window); "
                             "use render_mode='rgb_array' and show the frames yourself")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        self.setup = make_setup(EnvOptions.from_kwargs(options))
        self.render_mode = render_mode
        self.observation_space, self.action_space = make_spaces(self.setup.options.obs_extra)
        self._cfg = self.setup.cfg
        self._n_ctrl = self.setup.n_control_steps
        self._lean = self.setup.options.info == "lean"
        self._buf = np.zeros(BUF_SIZE)  # every per-episode array (kernel.B_*), views below
        self._buf[B_CFG:B_ACC] = self._cfg
        self._bind_views()
        self._k = 0
        self._t = 0.0
        self._status = None  # None until the first reset
        self.conditions: EpisodeConditions | None = None
        self._trail: list[np.ndarray] = []
        self._renderer = None

    # ---------------------------------------------------------------- pickling
    _EPISODE_FIELDS = ("_buf", "_k", "_t", "_status", "conditions", "_trail")

    def _bind_views(self) -> None:
        """The state, parameter, accumulator, record and observation views of the episode
        buffer ``_buf`` (kernel.B_* offsets)."""
        buf = self._buf
        self._x = buf[B_X:B_P]
        self._p = buf[B_P:B_CFG]
        self._acc = buf[B_ACC:B_OUT]
        self._out = buf[B_OUT:B_OBS]
        self._obs = buf[B_OBS:].view(np.float32)[:OBS_SIZE + self.setup.options.obs_extra]

    def __getstate__(self) -> dict:
        """The constructor arguments (``EzPickle``) and, mid-episode, the episode itself
        (state, records, step, random generator), so that a pickled or deep-copied env
        continues exactly where it was instead of coming back fresh."""
        state = utils.EzPickle.__getstate__(self)
        if self._status is not None:
            episode = {name: copy.deepcopy(getattr(self, name)) for name in self._EPISODE_FIELDS}
            episode["np_random"] = copy.deepcopy(self._np_random)
            episode["np_random_seed"] = self._np_random_seed
            state["_episode"] = episode
        return state

    def __setstate__(self, state: dict) -> None:
        state = dict(state)
        episode = state.pop("_episode", None)
        utils.EzPickle.__setstate__(self, state)
        if episode is not None:
            self._np_random = episode.pop("np_random")
            self._np_random_seed = episode.pop("np_random_seed")
            for name, value in episode.items():
                setattr(self, name, value)
            self._bind_views()

    # ---------------------------------------------------------------- properties
    @property
    def scenario(self) -> Scenario:
        """The scenario as this env runs it (integration set to dt / control_period / t_f)."""
        return self.setup.scenario

    @property
    def control_period(self) -> float:
        """Zero-order-hold period of the action (s): each step lasts this long."""
        return self.setup.scenario.integration.control_period

    @property
    def limits(self) -> np.ndarray:
        """Per-axis actuator limits [τ_max ×3; φ_max ×3] (N·m, N): action = u / limits."""
        return self.setup.limits.copy()

    @property
    def control_step(self) -> int:
        """Index k of the current control step (t = k * control_period), 0 after reset."""
        return self._k

    @property
    def t(self) -> float:
        """Current time (s)."""
        return self._t

    @property
    def options(self) -> EnvOptions:
        """The validated constructor options."""
        return self.setup.options

    @property
    def state(self) -> np.ndarray:
        """A copy of the two-body state (36,) (layout of :mod:`prox_env.physics.layout`)."""
        return self._x.copy()

    @property
    def params(self) -> np.ndarray:
        """A copy of the episode's parameter vector (layout of :mod:`prox_env.physics.layout`):
        constants, the leader and the follower's true inertia and mass."""
        return self._p.copy()

    @property
    def status(self) -> str | None:
        """The episode status string, None before the first reset."""
        return None if self._status is None else STATUS_NAMES[self._status]

    def control_snapshot(self, *, truth: bool = False):
        """The :class:`~prox_env.physics.relative.ControlSnapshot` of the current state: the
        privileged state a controller (TSMC, AVFTC) reads, from the env's own state. With
        the scenario's navigation errors on it is the MEASURED state (the same the
        observation and the kernel's base laws read); ``truth=True``: the true state."""
        if self._status is None:
            raise RuntimeError("control_snapshot() before reset()")
        return policy_snapshot(self._x, self._t, self._p, self.setup.p_f, self._cfg,
                               self._acc, truth)

    # ---------------------------------------------------------------- Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode: ``(observation, info)``. ``seed`` reseeds ``np_random``;
        ``options`` pins initial conditions (Starting State in the class docstring)."""
        super().reset(seed=seed)
        # reads the generator, draws nothing; without errors the scenario's seed (as simulate)
        key = navigation_key(self.np_random) if self._cfg[C_NAV_ON] != 0.0 else None
        cond = sample_episode(self.np_random, self.setup.scenario, self.setup.randomization,
                              options, fixed=self.setup.pinned)
        if options and "position" in options:
            check_reset_position(self.setup, cond)
        self._x[:], self._p[:] = episode_arrays(self.setup.scenario, cond, key)
        self.conditions = cond
        self._k = 0
        self._t = 0.0
        self._status = STATUS_RUNNING
        start_record_buffer(self._buf)
        if self.render_mode is not None:
            self._trail = [relative_pose(self._x)[1]]
        return self._obs.copy(), reset_info(self._out)

    def step(self, action):
        """Apply ``action`` for one control period: ``(observation, reward, terminated,
        truncated, info)`` (the class docstring says what each holds)."""
        action = as_action(action, (6,))
        if self._status != STATUS_RUNNING:
            raise RuntimeError(
                "step() before reset()" if self._status is None else
                f"step() after the episode ended (status {STATUS_NAMES[self._status]!r}); "
                "call reset()")
        status, t, reward = step_buffer(self._buf, self._k, action)
        if status < 0:
            raise ValueError(f"action must be finite (and action * limits representable), "
                             f"got {action.tolist()}")
        self._k += 1
        self._t = t
        self._status = status
        if self.render_mode is not None:
            self._trail.append(relative_pose(self._x)[1])
        if status == STATUS_RUNNING:  # neither terminated nor truncated
            info = {"status": "running", "t": t} if self._lean \
                else step_info(self._out.tolist(), status)
            return self._obs.copy(), reward, False, False, info
        return (self._obs.copy(), reward, status >= STATUS_COLLISION,
                status == STATUS_TIME_LIMIT, step_info(self._out.tolist(), status))

    def step_info(self) -> dict:
        """The full ``info`` of the last step (every key of the Info section, whatever
        the ``info`` option), or of the reset if no step was taken since."""
        if self._status is None:
            raise RuntimeError("step_info() before reset()")
        if self._k == 0:
            return reset_info(self._out)
        return step_info(self._out.tolist(), self._status)

    def render(self):
        """An (H, W, 3) uint8 image of the relative pose and the trail so far
        (``render_mode="rgb_array"``); None without a render mode. Before the first
        reset a RuntimeError, whatever the render mode (what Gymnasium's OrderEnforcing
        wrapper guards, kept by the env itself for the ids made without it)."""
        if self._status is None:
            raise RuntimeError("render() before reset()")
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self._renderer is None:
            from .render import PoseRenderer
            self._renderer = PoseRenderer()
        Q, X = relative_pose(self._x)
        return self._renderer.render(np.array(self._trail), Q, self.setup.p_f, t=self._t,
                                     pos_err_m=float(self._out[O_POS_ERR]),
                                     att_err_deg=float(self._out[O_ATT_ERR]))

    def close(self):
        """Release the renderer, if one was made."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _indent(text: str, n: int = 4) -> str:
    return "\n".join(" " * n + line for line in text.splitlines())


ProxOpsEnv.__doc__ = (ProxOpsEnv.__doc__
                      .replace("<<OBSERVATION_TABLE>>", _indent(observation_table()))
                      .replace("<<ARGUMENTS_TABLE>>", _indent(options_table()))
                      .replace("<<REWARD_TABLE>>", _indent(reward_weights_table()))
                      .replace("<<SAFETY_TABLE>>", _indent(safety_filter_table())))
# The keyword arguments of the options schema, for help() and IDEs.
ProxOpsEnv.__init__.__signature__ = inspect.Signature(
    [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    + [inspect.Parameter("render_mode", inspect.Parameter.KEYWORD_ONLY, default=None)]
    + [p.replace(kind=inspect.Parameter.KEYWORD_ONLY)
       for p in inspect.signature(EnvOptions).parameters.values()])
