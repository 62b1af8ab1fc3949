"""Native batched ``ProxOps`` environments: N episodes stepped in one compiled call.

    envs = gym.make_vec("prox_env/ProxOps-v0", num_envs=256)       # this class
    envs = gym.make_vec("prox_env/ProxOps-v0", num_envs=8,
                        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)

Row i is exactly a :class:`~prox_env.envs.env.ProxOpsEnv` with the same constructor
arguments (the one :class:`~prox_env.envs.env_setup.EnvOptions` schema): the batch kernels of
:mod:`prox_env.task.kernel` run the env's own :func:`~prox_env.task.kernel.transition` on every row (RK4, relative state, observation,
reward terms), and resets draw what :func:`prox_env.task.episode.sample_episode` draws
with one ``np_random`` per row; ``reset(seed=s)`` seeds row i with s + i, as
:class:`gymnasium.vector.SyncVectorEnv` does. Each row's generator is held as its PCG64
state (:mod:`prox_env.scenario.streams`), and a reset or autoreset of many rows draws and
packs them together (:func:`prox_env.task.episode.sample_episodes`,
:func:`~prox_env.task.episode.episode_arrays_batch`: compiled draws, stacked NumPy, the
same numbers as the row path); reset options, pinned conditions and the settings
:func:`~prox_env.task.episode.batch_draw_supported` refuses go row by row. Observations, rewards, flags and the
``infos`` (Gymnasium's vector convention: each key an array over rows plus a ``_key``
mask, nested for ``metrics``; ``final_obs`` / ``final_info`` in SAME_STEP mode) are
those of a ``SyncVectorEnv`` over N single envs, value for value (with ``info="lean"``,
as the lean single env's: ``status`` and ``t`` for the running rows, every key for the
rows that end or reset).

Autoreset modes (``autoreset_mode``): NEXT_STEP (default; a finished row is reset by
the next ``step``, whose action for it is ignored, with reward 0), SAME_STEP (reset
within the finishing step; its last observation / info go to ``final_obs`` /
``final_info``; what Stable-Baselines3 expects, see :mod:`prox_env.envs.sb3`) and
DISABLED (call ``reset(options={"reset_mask": mask})``).

``parallel`` picks the compiled loop over rows: numba ``prange`` threads (default) or a
plain serial loop (``parallel=False``, e.g. inside worker processes). Measured on the
2-core development machine at N = 256: ~6.5-8 µs per env-step with prange on 2 threads,
~12.5 µs with prange on 1 thread (numba's gufunc lowering of the same row function
is faster) and ~16 µs with the serial loop; the single env's own kernel is ~16 µs.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..scenario.config import Scenario
from .env_setup import (EnvOptions, as_action, check_reset_position, make_setup, make_spaces,
                        reset_info, step_info)
from ..scenario import streams
from ..task.episode import (CONDITION_SIZE, EpisodeConditions, batch_draw_supported,
                            conditions_row, episode_arrays, episode_arrays_batch,
                            sample_episode, sample_episodes)
from ..task.kernel import (ACC_SIZE, C_NAV_ON, INFO_COLUMNS, METRIC_COLUMNS, O_ATT_ERR, O_POS_ERR,
                           O_REWARD, O_T, O_U_APPLIED, OUT_SIZE, REWARD_COLUMNS, STATUS_COLLISION,
                           STATUS_NAMES, STATUS_RUNNING, STATUS_TIME_LIMIT, STEP_VECTORS,
                           first_bad_action, policy_snapshot, start_record,
                           start_record_rows_parallel, start_record_rows_serial,
                           transition_batch_parallel, transition_batch_serial)
from ..physics.layout import P_NAV_KEY, PARAM_SIZE, STATE_SIZE
from ..task.observation import OBS_SIZE
from ..task.navigation import navigation_key
from ..task.scoring import is_success

_STATUS_OBJECTS = np.array(STATUS_NAMES, dtype=object)

#: How numba's OpenMP threads wait between the threaded steps (``OMP_WAIT_POLICY``), unless
#: the user set it: libgomp's default spins each idle thread after every parallel region,
#: and on a busy machine the spinning thread takes the core the working one needs.
#: Measured at N = 256 on 2 cores at load ~2.2 (other jobs): threads / serial loop 0.58
#: with the default, 1.01 with PASSIVE (single env ~53k steps/s, serial ~55k either way).
#: Read by libgomp when numba starts its threads (the first threaded step), so it is set
#: here, at import; it changes no number, only the waiting.
OMP_WAIT_POLICY_DEFAULT = "PASSIVE"
os.environ.setdefault("OMP_WAIT_POLICY", OMP_WAIT_POLICY_DEFAULT)


#: Most rows one vector env serves. A reset draws and packs every row and a step
#: integrates every row; measured on this project's 2-core machine under a load average of
#: ~16 (other jobs running), before the batched reset: a reset ~2 ms a row (row path; the
#: batched one is ~50 times cheaper), a 1 s control step ~65 us a row, ~3.4 kB
#: of Python objects a row (tracemalloc). At 16,384 rows a reset took ~35 s and a step ~1 s
#: there; a million rows would take ~35 min a reset and ~1 min a step, without a word. More
#: episodes: a campaign, whose chunks are vector envs of at most 10,000 rows.
MAX_NUM_ENVS = 16_384


def _is_seed(value: Any) -> bool:
    """An integer >= 0 (numpy integers included, bool excluded): what seeds a generator."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)) \
        and value >= 0


def _masked(values: np.ndarray, mask: np.ndarray, every: bool) -> np.ndarray:
    """``values`` where ``mask`` (rows), zero elsewhere (SyncVectorEnv's fill); a copy
    of ``values`` when ``every`` row is selected."""
    if every:
        return values.copy()
    m = mask if values.ndim == 1 else mask[:, None]
    return np.where(m, values, np.zeros((), dtype=values.dtype))


class ProxOpsVectorEnv(VectorEnv):
    """N :class:`~prox_env.envs.env.ProxOpsEnv` episodes in lockstep, stepped by one compiled
    call. Constructor arguments: ``num_envs``, the env options of ``ProxOpsEnv``
    (:class:`~prox_env.envs.env_setup.EnvOptions`, same defaults; ``render_mode`` must be
    None), ``autoreset_mode`` and ``parallel`` (see module)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 parallel: bool = True, render_mode: str | None = None, **options: Any):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) \
                or not 1 <= num_envs <= MAX_NUM_ENVS:
            raise ValueError(f"num_envs must be an integer in [1, {MAX_NUM_ENVS:,}] (each "
                             f"reset and step runs every row; a campaign runs more episodes "
                             f"in chunks), got {num_envs!r}")
        if render_mode is not None:
            raise ValueError(f"render_mode: the vector env does not render, got {render_mode!r}")
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be one of "
                             f"{[m.value for m in AutoresetMode]}, got {autoreset_mode!r}") from None
        self.setup = make_setup(EnvOptions.from_kwargs(options))
        n = self.num_envs = int(num_envs)
        self.render_mode = None
        self.metadata = {"render_modes": [], "autoreset_mode": self.autoreset_mode}
        self.single_observation_space, self.single_action_space = make_spaces(
            self.setup.options.obs_extra)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self.parallel = bool(parallel)
        self._batch = transition_batch_parallel if self.parallel else transition_batch_serial
        self._start_rows = start_record_rows_parallel if self.parallel else start_record_rows_serial
        # the batched reset (task.episode.sample_episodes) where it reproduces the row path
        self._batched = batch_draw_supported(self.setup.scenario, self.setup.randomization,
                                             self.setup.pinned)
        self._lean = self.setup.options.info == "lean"
        self._cfg = self.setup.cfg
        self._xs = np.zeros((n, STATE_SIZE))
        self._ps = np.zeros((n, PARAM_SIZE))
        self._ks = np.zeros(n, dtype=np.int64)
        self._accs = np.zeros((n, ACC_SIZE))
        self._obs = np.zeros((n, OBS_SIZE + self.setup.options.obs_extra), dtype=np.float32)
        self._outs = np.zeros((n, OUT_SIZE))
        self._status = np.full(n, STATUS_RUNNING, dtype=np.int64)
        self._needs_reset = np.zeros(n, dtype=bool)  # finished last step (autoreset due)
        # each row's generator, a PCG64 state (scenario.streams; _has_stream: created)
        self._streams = np.zeros((n, streams.STREAM_WORDS), dtype=np.uint64)
        self._has_stream = np.zeros(n, dtype=bool)
        self._seeds: list[int | None] = [None] * n
        self._started = False
        # each row's conditions: an object (row path), or None and the row of _cond
        # (batched path, built when asked for)
        self._conds: list[EpisodeConditions | None] = [None] * n
        self._cond = np.zeros((n, CONDITION_SIZE))
        self._cond_in_array = np.zeros(n, dtype=bool)
        self._conditions: list[EpisodeConditions | None] | None = None  # conditions' list

    # ---------------------------------------------------------------- properties
    @property
    def scenario(self) -> Scenario:
        """The scenario as the env runs it (integration set to dt / control_period / t_f)."""
        return self.setup.scenario

    @property
    def options(self) -> EnvOptions:
        """The validated constructor options (the same for every row)."""
        return self.setup.options

    @property
    def limits(self) -> np.ndarray:
        """Per-axis actuator limits [τ_max ×3; φ_max ×3] (N·m, N): action = u / limits."""
        return self.setup.limits.copy()

    @property
    def states(self) -> np.ndarray:
        """A copy of the rows' two-body states (N, 36)."""
        return self._xs.copy()

    @property
    def applied_wrench(self) -> np.ndarray:
        """A copy of the saturated wrench [τ; φ] (N, 6) (N·m, N) each row applied over
        its last step (``info["u_applied"]`` of that step, whatever the ``info`` option)."""
        return self._outs[:, O_U_APPLIED:O_U_APPLIED + 6].copy()

    def row_info(self, i: int) -> dict:
        """The full ``info`` of row ``i``'s last step (every key of the single env's Info
        section, whatever the ``info`` option), or of its reset if it has not stepped
        since: the single env's ``step_info()`` of that row."""
        if self._ks[i] == 0:
            return reset_info(self._outs[i])
        return step_info(self._outs[i].tolist(), int(self._status[i]))

    @property
    def conditions(self) -> list[EpisodeConditions | None]:
        """Each row's :class:`~prox_env.task.episode.EpisodeConditions` of its current
        episode (None before its first reset)."""
        if self._conditions is None:  # built once per reset / autoreset, when asked for
            self._conditions = [conditions_row(self._cond[i]) if self._cond_in_array[i] else c
                                for i, c in enumerate(self._conds)]
        return self._conditions

    @property
    def np_random_seed(self) -> tuple[int | None, ...]:
        """The seed each row's generator was created from (None before its first reset),
        like ``SyncVectorEnv.np_random_seed``."""
        return tuple(self._seeds)

    def control_snapshot(self, i: int, *, truth: bool = False):
        """The :class:`~prox_env.physics.relative.ControlSnapshot` of row i: of the measured state
        (with the scenario's navigation errors, what every policy reads; the truth while
        they are off), or of the true state with ``truth=True``."""
        return policy_snapshot(self._xs[i], float(self._outs[i, O_T]), self._ps[i],
                               self.setup.p_f, self._cfg, self._accs[i], truth)

    # ---------------------------------------------------------------- resets
    def _draw_row(self, i: int, seed: int | None, options: Mapping[str, Any] | None):
        """(generator, its seed, conditions, navigation key) of row i's next episode,
        without changing the row: the row path (:func:`sample_episode` on a NumPy
        generator in the row's stream state, a new object; reset options, pinned
        conditions and the settings :func:`batch_draw_supported` refuses)."""
        if seed is not None or not self._has_stream[i]:
            rng, rng_seed = seeding.np_random(seed)
        else:
            rng, rng_seed = streams.to_generator(self._streams[i]), self._seeds[i]
        key = navigation_key(rng) if self._cfg[C_NAV_ON] != 0.0 else None
        cond = sample_episode(rng, self.setup.scenario, self.setup.randomization, options,
                              fixed=self.setup.pinned)
        if options and "position" in options:
            check_reset_position(self.setup, cond)
        return rng, rng_seed, cond, key

    def _commit_row(self, i: int, rng, rng_seed, cond: EpisodeConditions,
                    key: int | None) -> None:
        streams.from_generator(rng, self._streams[i])
        self._has_stream[i], self._seeds[i] = True, rng_seed
        self._xs[i], self._ps[i] = episode_arrays(self.setup.scenario, cond, key)
        self._conds[i], self._cond_in_array[i] = cond, False
        self._conditions = None
        self._ks[i] = 0
        self._status[i] = STATUS_RUNNING
        start_record(self._xs[i], self._ps[i], self._cfg, self._obs[i], self._outs[i],
                     self._accs[i])

    def _reset_rows_one_by_one(self, rows: np.ndarray, seeds: Sequence[int | None] | None,
                               options: Mapping[str, Any] | None) -> None:
        """The row path of :meth:`_reset_rows` (``seeds[j]`` for row ``rows[j]``, None: its
        own generator): every row drawn before any is committed, so a bad option leaves
        every row as it was."""
        drawn = [(int(i), self._draw_row(int(i), None if seeds is None else seeds[j], options))
                 for j, i in enumerate(rows)]
        for i, row in drawn:
            self._commit_row(i, *row)

    def _reset_rows(self, rows: np.ndarray, seeds: Sequence[int | None] | None) -> None:
        """Draw and commit the next episode of each row in ``rows`` (int array) at once,
        ``seeds[j]`` seeding row ``rows[j]`` (None: its own generator, or a fresh random
        one before its first episode): the batched path where it applies (every row's
        draws in compiled code on its PCG64 state, the arrays packed by stacked NumPy,
        the same numbers as the row path), else row by row. Only a bad option can raise
        (row path), before any row changes."""
        if not self._batched:
            self._reset_rows_one_by_one(rows, seeds, None)
            return
        st = self._streams[rows]  # a copy: drawn on, committed below
        new_seeds = [self._seeds[i] for i in rows]
        compiled, compiled_seeds = [], []
        for j, i in enumerate(rows):
            s = None if seeds is None else seeds[j]
            if s is not None and s < streams.MAX_COMPILED_SEED:
                compiled.append(j)
                compiled_seeds.append(s)
                new_seeds[j] = s
            elif s is not None or not self._has_stream[i]:
                rng, new_seeds[j] = seeding.np_random(s)  # a big seed, or OS entropy
                streams.from_generator(rng, st[j])
        if compiled:
            part = np.empty((len(compiled), streams.STREAM_WORDS), dtype=np.uint64)
            streams.seed_streams(np.array(compiled_seeds, dtype=np.uint64), part)
            st[compiled] = part
        keys = ([navigation_key(streams.to_generator(s)) for s in st]
                if self._cfg[C_NAV_ON] != 0.0 else None)
        cond = sample_episodes(st, np.arange(len(rows)), self.setup.scenario,
                               self.setup.randomization)
        xs, ps = np.empty((len(rows), STATE_SIZE)), np.empty((len(rows), PARAM_SIZE))
        episode_arrays_batch(self.setup.scenario, cond, xs, ps)
        if keys is not None:
            ps[:, P_NAV_KEY] = np.array(keys, dtype=float)
        self._streams[rows], self._has_stream[rows] = st, True
        for j, i in enumerate(rows):
            self._seeds[i], self._conds[i] = new_seeds[j], None
        self._cond[rows], self._cond_in_array[rows] = cond, True
        self._conditions = None
        self._xs[rows], self._ps[rows] = xs, ps
        self._ks[rows] = 0
        self._status[rows] = STATUS_RUNNING
        self._start_rows(rows, self._xs, self._ps, self._cfg, self._obs, self._outs,
                         self._accs)

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None):
        """Reset every row (or the rows of ``options["reset_mask"]``); ``seed``: None,
        an int s (row i gets s + i) or one seed per row (each None or an integer >= 0).
        Other ``options`` pin episode values on every reset row (see
        :mod:`prox_env.task.episode`); autoresets, like ``SyncVectorEnv``'s, draw without them.
        Everything is checked, and every row's next episode drawn, before any row
        changes: a bad seed or option leaves the env as it was."""
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif _is_seed(seed):
            seeds = [int(seed) + i for i in range(n)]
        else:
            if isinstance(seed, (str, bytes)) or not isinstance(seed, Sequence):
                raise ValueError(f"seed must be None, an integer >= 0 or a list of num_envs = "
                                 f"{n} of them, got {seed!r}")
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: a list of seeds must have num_envs = {n} entries, "
                                 f"got {len(seeds)}")
            for i, s in enumerate(seeds):
                if s is not None and not _is_seed(s):
                    raise ValueError(f"seed[{i}] must be None or an integer >= 0, got {s!r}")
            seeds = [None if s is None else int(s) for s in seeds]
        options = dict(options) if options else {}
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (n,):
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},), "
                                 f"got {mask!r}")
            if not mask.any():
                raise ValueError("options['reset_mask'] must select at least one row")
        rows = np.flatnonzero(mask)
        if options:  # pinned values: the row path
            self._reset_rows_one_by_one(rows, [seeds[i] for i in rows], options)
        else:
            self._reset_rows(rows, [seeds[i] for i in rows])
        self._needs_reset[mask] = False
        self._started = True
        return self._obs.copy(), self._reset_infos(mask)

    def _reset_infos(self, rows: np.ndarray) -> dict[str, Any]:
        infos: dict[str, Any] = {}
        self._add_common(infos, rows)
        return infos

    def _add_common(self, infos: dict[str, Any], rows: np.ndarray,
                    detail: np.ndarray | None = None) -> None:
        """Keys every step and reset info has: status and t for ``rows``, the errors and
        effort totals for the rows of ``detail`` (default: ``rows``; with the lean info,
        the rows whose info is full)."""
        outs = self._outs
        every = bool(rows.all())
        status = _STATUS_OBJECTS[self._status]
        if not every:
            status[~rows] = None
        infos["status"], infos["_status"] = status, rows.copy()
        if detail is None:
            detail, every_detail = rows, every
        else:
            every_detail = bool(detail.all())
        any_detail = every_detail or bool(detail.any())
        for key, col in INFO_COLUMNS:
            if col == O_T:
                infos[key], infos[f"_{key}"] = _masked(outs[:, col], rows, every), rows.copy()
            elif any_detail:
                infos[key], infos[f"_{key}"] = (_masked(outs[:, col], detail, every_detail),
                                                detail.copy())

    def _add_step_only(self, infos: dict[str, Any], rows: np.ndarray,
                       ended: np.ndarray) -> None:
        """Keys only a step info has (reward terms, wrenches), and at an episode end
        ``metrics`` and ``is_success``; ``rows``: the rows whose step info this is."""
        if not rows.any():
            return
        outs = self._outs
        every = bool(rows.all())
        for key, col in REWARD_COLUMNS:
            infos[key], infos[f"_{key}"] = _masked(outs[:, col], rows, every), rows.copy()
        for key, cols in STEP_VECTORS:
            infos[key] = _masked(outs[:, cols], rows, every)
        for key, _ in STEP_VECTORS:
            infos[f"_{key}"] = rows.copy()
        ended = ended & rows
        if ended.any():
            metrics: dict[str, Any] = {}
            for key, col in METRIC_COLUMNS:
                metrics[key], metrics[f"_{key}"] = _masked(outs[:, col], ended, False), ended.copy()
            infos["metrics"], infos["_metrics"] = metrics, ended.copy()
            success = is_success(outs[:, O_POS_ERR], outs[:, O_ATT_ERR]) & ended
            infos["is_success"], infos["_is_success"] = success, ended.copy()

    def _step_infos(self, rows: np.ndarray) -> dict[str, Any]:
        """The step infos of ``rows`` (SyncVectorEnv's merge of their single-env infos)."""
        infos: dict[str, Any] = {}
        self._add_common(infos, rows)
        self._add_step_only(infos, rows, self._status != STATUS_RUNNING)
        return infos

    # ---------------------------------------------------------------- step
    def step(self, actions):
        """Apply ``actions`` (num_envs, 6) to every row for one control period; a finished row
        resets as the autoreset mode says."""
        if not self._started:
            raise RuntimeError("step() before reset()")
        n = self.num_envs
        actions = as_action(actions, (n, 6))
        mode = self.autoreset_mode
        if mode == AutoresetMode.NEXT_STEP:
            to_reset = self._needs_reset.copy()
        else:
            if mode == AutoresetMode.DISABLED and self._needs_reset.any():
                raise RuntimeError(
                    f"step() on finished rows {np.flatnonzero(self._needs_reset).tolist()} "
                    "with autoreset disabled: reset them with options={'reset_mask': mask}")
            to_reset = np.zeros(n, dtype=bool)
        active = ~to_reset
        bad = first_bad_action(actions, active, self._cfg)
        if bad >= 0:
            raise ValueError(f"actions[{bad}] must be finite (and action * limits "
                             f"representable), got {actions[bad].tolist()}")
        status = self._status
        self._batch(self._xs, self._ks, actions, self._ps, self._cfg, self._accs, self._obs,
                    self._outs, active, status)
        rewards = np.where(active, self._outs[:, O_REWARD], 0.0)
        terminated = active & (status >= STATUS_COLLISION)
        truncated = active & (status == STATUS_TIME_LIMIT)
        done = terminated | truncated
        every = np.ones(n, dtype=bool)
        infos: dict[str, Any] = {}
        if mode == AutoresetMode.SAME_STEP:
            if done.any():
                final_obs = np.full(n, None, dtype=object)
                for i in np.flatnonzero(done):
                    final_obs[i] = self._obs[i].copy()
                infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
                infos["final_info"], infos["_final_info"] = self._step_infos(done), done.copy()
                self._reset_rows(np.flatnonzero(done), None)
            stepped = active & ~done  # the others' top-level info is their reset info
        else:
            if to_reset.any():  # NEXT_STEP: last step's finished rows
                self._reset_rows(np.flatnonzero(to_reset), None)
            self._needs_reset = done
            stepped = active
        if self._lean:  # running rows: status and t; ended and reset rows: full infos
            self._add_common(infos, every, detail=done | to_reset)
            self._add_step_only(infos, stepped & done, done)
        else:
            self._add_common(infos, every)
            self._add_step_only(infos, stepped, done)
        return self._obs.copy(), rewards, terminated, truncated, infos
