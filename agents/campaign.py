"""Monte-Carlo campaigns: policies x a grid of scenario variants x episodes, on one
machine or a Ray cluster, with results identical row for row whatever the backend.

    prox-env campaign configs/campaigns/robustness_grid.yaml [--backend local|ray]
                      [--address ADDR] [--workers N] [--out DIR] [--resume]

A campaign file::

    name: robustness_grid
    task: prox_env/ProxOps-v0          # the task (randomised episodes)
    env_kwargs: {}                     # env arguments of every cell
    policies: [avftc, tsmc, zero]      # any --policy spec (controllers, agents, ALGO:PATH)
    grid:                              # axes, crossed: 4 x 4 = 16 cells
      disturbance.scale: [0, 1, 3, 10]
      follower.inertia_factor: [0.7, 1.0, 1.3, 1.6]
    episodes: 100                      # per cell and policy
    seed: 0                            # base seed
    yardstick: true                    # each episode's Δv* and fuel ratio (default true)

A grid axis is a scenario field (``disturbance.scale``, any dotted path of the scenario
schema), an env option (``control_period``, ``randomization.position_offset_m``,
``reward_weights.<field>``), or one of :data:`CAMPAIGN_AXES`: ``follower.inertia_factor``
and ``follower.mass_factor`` pin the per-episode draws of a randomised task (the
scenario's own factor only sets the paper case), ``actuator_limit_fraction`` scales both
actuator limits, ``initial_range_m`` is the half-width of the initial-position draw.

Determinism: episode e of cell c starts from ``reset(seed=episode_seed(seed, c, e))``
(a numpy ``SeedSequence`` of the base seed, the cell and the episode index), the same for
every policy and never a function of scheduling. The work is split into chunks
(:func:`plan`: one policy, one cell, a block of episodes); a chunk's rows depend on the
chunk alone, so every backend and worker count gives the same table.

Execution: every chunk runs on the native vector env, one episode per row, its policy
(:class:`~prox_env.agents.policies.Policy`, batched): the controllers with a compiled
form (zero, TSMC, AVFTC) run in the kernel, every episode of a chunk in one batched call
per control step; any other registered controller (``random``, a plugin's) as one Python
controller per row, each built with its episode's seed; a trained agent by one batched
``predict``. ``--backend local`` runs the chunks in this process (the vector env's
threads on the cores) or, with ``--workers N``, in N local worker processes of one
thread each; ``--backend ray`` sends chunks as Ray tasks (retried if a worker dies;
numba and torch on one thread per worker). Plugin modules (``--import MODULE``) are
imported by every worker and task, and recorded in ``campaign.json`` for ``--resume``.

Limits (checked when the file loads, each refusal one line naming the field):
``name`` is a plain name (it names the default folder ``results/campaigns/<name>``:
letters, digits, ``.``, ``_``, ``-``, at most 100 characters, no ``..``); ``task`` a
registered prox_env id; ``policies`` a list of distinct specs (at most
:data:`MAX_POLICIES`); ``grid`` a mapping of axes to non-empty lists of distinct values
(at most :data:`MAX_CELLS` cells); ``episodes`` at most :data:`MAX_EPISODES` per cell and
the whole campaign at most :data:`MAX_TOTAL_EPISODES` episodes (its table is held in
memory to write the tables); ``chunk_episodes`` at most :data:`MAX_CHUNK_EPISODES`.

Outputs in the campaign folder: ``campaign.json`` (the plan's fingerprint: the campaign's
digest and its values), ``campaign.yaml`` (what ran), ``chunks/`` (one file per
finished chunk, each row carrying the campaign's digest: Ctrl-C and SIGTERM keep them;
``--resume`` checks every chunk against the plan -- its rows, episode indices, seeds,
policy, cell, axis values and digest -- and runs again, naming it, any chunk that is
missing, empty, cut short, swapped or from another campaign; ``--force`` empties the
folder first, so no chunk of an earlier campaign is ever reported),
``episodes.csv`` (and ``episodes.parquet`` with pyarrow; one row per episode: policy,
cell, axis values, episode, seed, status, success, return, every metric of the scoring
module and, with ``yardstick: true``, the episode's ``delta_v_star_mps``,
``delta_v_lower_mps``, ``fuel_ratio`` and ``fuel_ratio_status``: :mod:`.yardstick`),
``summary.csv`` / ``summary.md`` (per policy and cell: success with its 95 %
Wilson interval, medians, p90) and ``campaign.png`` (success and Δv against each axis).

The yardstick (a minimum-fuel plan per episode, ~0.12 s each) costs more than the episodes
of a batched controller (~190 AVFTC episodes/s): it is computed in the workers, once per
episode whatever the number of policies (cached in memory and on disk by the episode's
digest, so the policies after the first, a ``--resume`` and a rerun read it), and a
campaign that does not need it says ``yardstick: false`` (or ``--no-yardstick``).
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from prox_env import files
from prox_env.scenario.config import deep_merge
from prox_env.task.safety import SAFETY_KEYS
from prox_env.task.scoring import METRIC_KEYS, SMOOTHNESS_KEYS, SmoothnessTracker
from prox_env.scenario.validation import ConfigError

from .serialization import TRUST_PICKLE_ENV  # --trust-pickle reaches Ray workers too

#: Campaign axes beyond the scenario schema and the env options: name -> a function of
#: the value giving env keyword arguments (merged into the cell's).
CAMPAIGN_AXES: dict[str, Callable[[Any], dict]] = {
    "follower.inertia_factor": lambda v: {"randomization": {"inertia_factor": (v, v)}},
    "follower.mass_factor": lambda v: {"randomization": {"mass_factor": (v, v)}},
    "actuator_limit_fraction": lambda v: {"scenario_overrides": {
        "actuators.torque_max": 0.01 * v, "actuators.force_max": 5.67 * v}},
    "initial_range_m": lambda v: {"randomization": {"position_offset_m": v}},
}
#: Episodes of one cell run together in one vector env (a larger cell is split).
DEFAULT_CHUNK_EPISODES = 500
#: Ray task retries when a worker dies.
RAY_MAX_RETRIES = 3
#: Set by the fault test: a chunk task writes its process id into this folder.
PID_DIR_ENV = "PROX_ENV_CAMPAIGN_PID_DIR"
ROW_KEYS = ("policy", "cell", "episode", "seed", "status", "success", "return", "t_end",
            *METRIC_KEYS, *SMOOTHNESS_KEYS, *SAFETY_KEYS)
#: The column of a chunk file holding the campaign's digest (not in episodes.csv).
DIGEST_KEY = "campaign"
#: Bounds of a campaign file. Policies and cells: each cell of each policy is at least one
#: chunk, one vector env built and one file written.
MAX_POLICIES = 64
MAX_CELLS = 10_000
#: Episodes per cell and policy, and of the whole campaign: every row is kept in memory
#: (about 3 kB a row as Python objects) to write episodes.csv/.parquet and the summary,
#: so 1,000,000 rows take ~3 GB.
MAX_EPISODES = 1_000_000
MAX_TOTAL_EPISODES = 1_000_000
#: Episodes of one chunk: the rows of one vector env (prox_env.envs.vector_env.MAX_NUM_ENVS
#: bounds it further).
MAX_CHUNK_EPISODES = 10_000
#: Values of one grid axis.
MAX_AXIS_VALUES = 1_000
#: What a campaign writes in its folder (name patterns): ``--force`` clears a folder of an
#: earlier version (no run marker) only if it holds nothing else.
OUTPUT_NAMES = ("campaign.json", "campaign.yaml", "chunks", "episodes.csv", "episodes.parquet",
                "summary.csv", "summary.md", "campaign.png")
#: Seconds ``--backend ray --address HOST:PORT`` waits for the cluster to answer.
RAY_CONNECT_TIMEOUT_S = 5.0


def row_keys(campaign: "Campaign") -> tuple[str, ...]:
    """The columns of a campaign's episode rows: :data:`ROW_KEYS`, then (``yardstick``)
    the per-episode keys of :data:`.yardstick.EPISODE_KEYS`."""
    from .yardstick import EPISODE_KEYS
    return (*ROW_KEYS, *(EPISODE_KEYS if campaign.yardstick else ()))


@dataclass(frozen=True)
class Campaign:
    """A validated campaign (module docstring)."""

    name: str
    policies: tuple
    grid: dict
    episodes: int
    seed: int = 0
    task: str = "prox_env/ProxOps-v0"
    env_kwargs: dict = field(default_factory=dict)
    chunk_episodes: int = DEFAULT_CHUNK_EPISODES
    #: Each episode's Δv* (the minimum-fuel plan of its initial conditions) and fuel ratio
    #: in the rows (:mod:`.yardstick`); false skips the planner.
    yardstick: bool = True

    def __post_init__(self):
        from prox_env.files import shown
        from prox_env.scenario.validation import integer
        try:
            files.check_plain_name("name", self.name, "results/campaigns")
        except files.InputError as exc:
            raise ConfigError(str(exc)) from None
        if isinstance(self.policies, str) or not isinstance(self.policies, (list, tuple)):
            raise ConfigError(f"policies must be a list of policy specs, e.g. [avftc, zero], got "
                              f"{type(self.policies).__name__} {shown(self.policies)}")
        if not self.policies or len(self.policies) > MAX_POLICIES:
            raise ConfigError(f"policies must list 1 to {MAX_POLICIES} policy specs, got "
                              f"{len(self.policies)}")
        for i, spec in enumerate(self.policies):
            if not isinstance(spec, str) or not spec.strip():
                raise ConfigError(f"policies[{i}] must be a policy spec (a string), got "
                                  f"{shown(spec)}")
        duplicates = sorted({p for p in self.policies if self.policies.count(p) > 1})
        if duplicates:
            raise ConfigError(f"policies lists {', '.join(duplicates)} more than once (its "
                              f"episodes would be counted twice)")
        if not isinstance(self.grid, dict):
            raise ConfigError(f"grid must be a mapping of axis -> list of values (or {{}} for one "
                              f"cell), got {type(self.grid).__name__} {shown(self.grid)}")
        cells = 1
        for axis, values in self.grid.items():
            if not isinstance(axis, str) or not axis:
                raise ConfigError(f"grid: an axis must be a name, got {shown(axis)}")
            if isinstance(values, str) or not isinstance(values, (list, tuple)) or not values:
                raise ConfigError(f"grid.{axis} must be a non-empty list of values, got "
                                  f"{shown(values)}")
            if len(values) > MAX_AXIS_VALUES:
                raise ConfigError(f"grid.{axis} has {len(values)} values, more than "
                                  f"{MAX_AXIS_VALUES}")
            texts = [json.dumps(v, sort_keys=True, default=str) for v in values]
            if len(set(texts)) != len(texts):
                raise ConfigError(f"grid.{axis} lists a value more than once (its cells would "
                                  f"be counted twice): {shown(list(values))}")
            cells *= len(values)
            if cells > MAX_CELLS:
                raise ConfigError(f"grid has more than {MAX_CELLS:,} cells (the product of its "
                                  f"axes' lengths)")
        integer("episodes", self.episodes, 1, MAX_EPISODES)
        integer("chunk_episodes", self.chunk_episodes, 1, MAX_CHUNK_EPISODES)
        integer("seed", self.seed, 0, 2**63 - 1)
        total = self.episodes * cells * len(self.policies)
        if total > MAX_TOTAL_EPISODES:
            raise ConfigError(f"episodes: {self.episodes:,} per cell x {cells:,} cells x "
                              f"{len(self.policies)} policies = {total:,} episodes, more than "
                              f"the {MAX_TOTAL_EPISODES:,} a campaign may have (its table is "
                              f"held in memory)")
        if not isinstance(self.task, str) or not self.task:
            raise ConfigError(f"task must be a prox_env env id, got {shown(self.task)}")
        if not isinstance(self.env_kwargs, dict):
            raise ConfigError(f"env_kwargs must be a mapping of env arguments, got "
                              f"{shown(self.env_kwargs)}")
        if not isinstance(self.yardstick, bool):
            raise ConfigError(f"yardstick must be true or false, got {shown(self.yardstick)}")

    @property
    def axes(self) -> tuple[str, ...]:
        """The grid's axis names, in order."""
        return tuple(self.grid)

    def cells(self) -> list[dict]:
        """Every cell of the grid (axis -> value), in row-major order of the axes."""
        axes = self.axes
        return [dict(zip(axes, combo)) for combo in itertools.product(*self.grid.values())] \
            if axes else [{}]

    def to_dict(self) -> dict:
        """The campaign as plain data (what ``campaign.yaml`` of a run holds)."""
        d = asdict(self)
        d["policies"] = list(self.policies)
        d["grid"] = {k: list(v) for k, v in self.grid.items()}
        return d

    def digest(self) -> str:
        """A hash of everything that decides the rows (resuming needs the same)."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()[:16]


def load_campaign(path) -> Campaign:
    """A :class:`Campaign` from a YAML file (bounded: :func:`prox_env.scenario.config.load_yaml_file`);
    every cell's env arguments are checked at once (a bad axis or value fails before
    anything runs), every error one line naming the file and the field."""
    from prox_env.scenario.config import load_yaml_file
    path = Path(path)
    if not path.is_file():
        from importlib import resources
        packaged = Path(str(resources.files("prox_env.configs") / "campaigns" / f"{path.stem}.yaml"))
        if path.suffix in ("", ".yaml") and "/" not in str(path) and packaged.is_file():
            path = packaged
        else:
            raise ConfigError(f"campaign file not found: {files.shown(str(path))}")
    data = load_yaml_file(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a campaign file must hold a mapping (name, task, policies, "
                          f"grid, episodes, ...)")
    allowed = set(Campaign.__dataclass_fields__)
    unknown = sorted(set(map(str, data)) - allowed)
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {unknown}; allowed: {', '.join(sorted(allowed))}")
    data.setdefault("name", path.stem)
    missing = [k for k in ("policies", "episodes") if k not in data]
    if missing:
        raise ConfigError(f"{path}: missing key(s) {missing} (a campaign needs policies and "
                          f"episodes)")
    if isinstance(data.get("policies"), list):
        data["policies"] = tuple(data["policies"])
    if data.get("grid") is None:  # absent or null: one cell, the task's own values
        data["grid"] = {}
    if data.get("env_kwargs") is None:
        data["env_kwargs"] = {}
    try:
        campaign = Campaign(**data)
        check_campaign(campaign)
    except TypeError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return campaign


def check_campaign(campaign: Campaign) -> None:
    """Check the task, resolve every policy and build every cell's env options, so that a
    bad task, axis, value or policy fails before the campaign starts."""
    from prox_env.envs.env_setup import EnvOptions, make_setup

    from .envs import check_task_id
    from .policies import resolve_policy
    check_task_id(campaign.task, "task")
    for i, spec in enumerate(campaign.policies):
        try:
            resolve_policy(spec)
        except ValueError as exc:
            raise ConfigError(f"policies[{i}]: {exc}") from None
    for index, cell in enumerate(campaign.cells()):
        kwargs = cell_env_kwargs(campaign, cell)
        try:
            make_setup(EnvOptions.from_kwargs({**_task_kwargs(campaign.task), **kwargs}))
        except (ValueError, TypeError) as exc:
            raise ConfigError(f"grid cell {index} {files.shown(cell)}: {exc}") from None


def _task_kwargs(task: str) -> dict:
    import gymnasium as gym

    import prox_env  # noqa: F401
    return dict(gym.spec(task).kwargs)


def cell_env_kwargs(campaign: Campaign, cell: dict) -> dict:
    """The env keyword arguments of one cell: the campaign's, then each axis value."""
    from prox_env.scenario.config import parse_overrides
    from prox_env.envs.env_setup import OPTION_NAMES
    kwargs = dict(campaign.env_kwargs)
    for axis, value in cell.items():
        if axis in CAMPAIGN_AXES:
            add = CAMPAIGN_AXES[axis](value)
        elif axis in OPTION_NAMES:
            add = {axis: value}
        elif axis.split(".")[0] in ("randomization", "reward_weights") and "." in axis:
            head, field_name = axis.split(".", 1)
            add = {head: {field_name: value}}
        else:
            try:
                parse_overrides({axis: value})
            except ConfigError as exc:
                raise ConfigError(f"grid axis {axis!r} is neither a scenario field, an env "
                                  f"option nor a campaign axis ({', '.join(CAMPAIGN_AXES)}): "
                                  f"{exc}") from None
            add = {"scenario_overrides": {axis: value}}
        kwargs = deep_merge(kwargs, add)
    return kwargs


def episode_seed(base: int, cell: int, episode: int) -> int:
    """The reset seed of episode ``episode`` of cell ``cell``: a function of the base seed,
    the cell and the episode index only (never of the policy or the scheduling)."""
    return int(np.random.SeedSequence(base, spawn_key=(cell, episode)).generate_state(1)[0])


@dataclass(frozen=True)
class Chunk:
    """One unit of work: episodes [start, stop) of one cell for one policy."""

    policy_index: int
    cell: int
    start: int
    stop: int

    @property
    def key(self) -> str:
        """The chunk's file name stem in ``chunks/``: policy, cell and episode range."""
        return f"p{self.policy_index:02d}_c{self.cell:04d}_e{self.start:06d}-{self.stop:06d}"


def plan(campaign: Campaign) -> list[Chunk]:
    """Every chunk of the campaign, in a fixed order (policy, cell, episodes)."""
    chunks = []
    for p in range(len(campaign.policies)):
        for c in range(len(campaign.cells())):
            for start in range(0, campaign.episodes, campaign.chunk_episodes):
                chunks.append(Chunk(p, c, start, min(start + campaign.chunk_episodes,
                                                     campaign.episodes)))
    return chunks


# --------------------------------------------------------------------------------------
# Running one chunk (a pure function of the campaign and the chunk)
# --------------------------------------------------------------------------------------


def _row(policy: str, chunk: Chunk, episode: int, seed: int, status: str, success: bool,
         ret: float, t_end: float, metrics: dict) -> dict:
    row = {"policy": policy, "cell": chunk.cell, "episode": episode, "seed": seed,
           "status": status, "success": bool(success), "return": float(ret),
           "t_end": float(t_end)}
    for key in (*METRIC_KEYS, *SMOOTHNESS_KEYS, *SAFETY_KEYS):
        row[key] = float(metrics[key])
    return row


def _vector_rows(venv, seeds, batch, policy: str, chunk: Chunk) -> list[dict]:
    """Run one episode per row of ``venv`` (reset with ``seeds``), ``batch`` (a
    :class:`~.policies.BatchedPolicy`) giving the actions; rows that finish are ignored
    afterwards (their autoreset runs on, unrecorded). A row whose Python controller
    diverges ends there with status ``controller_diverged`` and the indices of the state
    it had reached, as :func:`~.evaluate.run_episode` ends a single env's episode."""
    base = venv.unwrapped if hasattr(venv, "unwrapped") else venv
    n = len(seeds)
    obs, infos = venv.reset(seed=list(seeds))
    batch.reset()
    tracker = SmoothnessTracker(n, base.limits, base.scenario.integration.control_period,
                                base.scenario.integration.tf)
    active = np.ones(n, dtype=bool)
    returns = np.zeros(n)
    rows: list[dict | None] = [None] * n
    while active.any():
        actions = batch.act(obs, active)
        for i in np.flatnonzero(batch.diverged & active):
            # the state it had reached; a lean info (v2) holds only status and t while a
            # row runs: its full info then comes from the vector env
            if "_pos_err_m" in infos and infos["_pos_err_m"][i]:
                last = {key: infos[key][i]
                        for key in (*METRIC_KEYS, "min_separation_m", *SAFETY_KEYS)}
            else:
                last = base.row_info(int(i))
            metrics = {key: last[key] for key in METRIC_KEYS}
            metrics.update(tracker.result(int(i)), min_separation_m=last["min_separation_m"])
            metrics.update({key: last[key] for key in SAFETY_KEYS})
            rows[i] = _row(policy, chunk, chunk.start + int(i), int(seeds[i]),
                           "controller_diverged", False, returns[i], infos["t"][i], metrics)
            active[i] = False
        if not active.any():
            break
        obs_next, rewards, terminated, truncated, infos = venv.step(actions)
        returns[active] += rewards[active]
        tracker.update(base.applied_wrench, active)  # also with the lean infos of v2
        done = active & (terminated | truncated)
        for i in np.flatnonzero(done):
            metrics = {key: infos["metrics"][key][i] for key in METRIC_KEYS}
            metrics.update(tracker.result(int(i)), min_separation_m=infos["min_separation_m"][i])
            metrics.update({key: infos[key][i] for key in SAFETY_KEYS})
            rows[i] = _row(policy, chunk, chunk.start + int(i), int(seeds[i]),
                           str(infos["status"][i]), bool(infos["is_success"][i]), returns[i],
                           infos["t"][i], metrics)
        active &= ~done
        obs = obs_next
    return rows  # type: ignore[return-value]


def run_chunk(campaign: Campaign, chunk: Chunk) -> list[dict]:
    """The rows of one chunk (one per episode). Deterministic: a function of the chunk.

    The chunk's policy (:class:`~.policies.Policy`) builds the native vector env it flies
    (every episode of the chunk a row) and its batched form gives the actions: a compiled
    controller's law in the kernel, a Python controller per row (row i's built with the
    episode's seed), or an agent's batched ``predict``."""
    import gymnasium as gym

    from .policies import Policy

    pid_dir = os.environ.get(PID_DIR_ENV)
    if pid_dir:
        Path(pid_dir, f"{chunk.key}.pid").write_text(str(os.getpid()))
    spec = campaign.policies[chunk.policy_index]
    cell = campaign.cells()[chunk.cell]
    seeds = [episode_seed(campaign.seed, chunk.cell, e) for e in range(chunk.start, chunk.stop)]
    policy = Policy.parse(spec)
    venv = policy.make_vector_env(campaign.task, len(seeds), cell_env_kwargs(campaign, cell),
                                  autoreset_mode=gym.vector.AutoresetMode.NEXT_STEP)
    try:
        rows = _vector_rows(venv, seeds, policy.batched(venv, seeds=seeds), spec, chunk)
        if campaign.yardstick:
            from .yardstick import env_episode_fuel
            for row in rows:
                row.update(env_episode_fuel(venv, row["seed"], row["delta_v_mps"]))
        return rows
    finally:
        venv.close()


#: What a worker adds to a policy it cannot resolve (a registration made in the parent only).
_WORKER_HINT = ("in a campaign worker process: a controller registered in the parent process "
                "only is not seen there; register it in a module named by --import MODULE "
                "(run_campaign(..., imports=[...])) or declared as an entry point of group "
                "prox_env.controllers")


def _run_chunk_task(campaign_dict: dict, chunk_dict: dict, imports: Sequence[str] = ()) \
        -> list[dict]:
    """The task of a Ray or local worker process: the plugin modules ``imports`` imported
    (once per process), then one chunk, numba on one thread (through the worker's
    environment or initializer); a learned policy's torch is put on one thread where it is
    loaded (:func:`prox_env.agents.policies.load_model`), so a controller-only chunk never
    imports torch."""
    from prox_env.baselines.plugins import import_plugins

    from .policies import PolicyLoadError
    import_plugins(imports)
    campaign = Campaign(**{**campaign_dict, "policies": tuple(campaign_dict["policies"])})
    try:
        return run_chunk(campaign, Chunk(**chunk_dict))
    except PolicyLoadError as exc:
        raise PolicyLoadError(f"{exc} ({_WORKER_HINT})") from None


# --------------------------------------------------------------------------------------
# Backends
# --------------------------------------------------------------------------------------


def _one_thread_worker() -> None:
    """Initializer of a local worker process: numba on one thread (and torch, where a
    policy loads it), as on Ray, so that N processes use N cores without oversubscribing
    them; Ctrl-C and SIGTERM are the parent's (one line, no traceback; it stops the
    workers itself)."""
    import numba

    from .signals import ignore_in_worker
    numba.set_num_threads(1)
    ignore_in_worker()


def run_local(campaign: Campaign, chunks: Sequence[Chunk], on_done, *,
              workers: int | None = None, imports: Sequence[str] = ()) -> None:
    """Every chunk on this machine. ``workers`` None or 1: in this process, the vector
    env's numba threads using the cores. ``workers`` N > 1: N worker processes (spawned),
    each running whole chunks on one thread; on a 2-core machine two processes did about
    25 % more episodes per second than one process with two threads (the campaigns page
    has the figures). The rows are the same either way: a chunk's rows depend on the chunk
    alone, and this process writes them as they arrive. ``imports``: plugin modules each
    worker imports before its first chunk (``--import``)."""
    if workers is None or workers == 1:
        for chunk in chunks:
            on_done(chunk, run_chunk(campaign, chunk))
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_one_thread_worker,
                               mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {pool.submit(_run_chunk_task, campaign.to_dict(), asdict(c), tuple(imports)): c
                   for c in chunks}
        for future in as_completed(futures):
            on_done(futures[future], future.result())
    except BaseException:  # Ctrl-C, SIGTERM or a failed chunk: stop the workers now (the
        # finished chunks are on disk; --resume reruns the rest). They ignore SIGTERM: kill.
        for process in list((getattr(pool, "_processes", None) or {}).values()):
            process.kill()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def run_ray(campaign: Campaign, chunks: Sequence[Chunk], on_done, *, address: str | None = None,
            workers: int | None = None, imports: Sequence[str] = ()) -> None:
    """Every chunk as a Ray task (local Ray by default, or the cluster at ``address``);
    a task whose worker dies is retried (``RAY_MAX_RETRIES``); results are written by
    this process as they arrive, so none is lost or duplicated. ``imports``: plugin
    modules each task imports first (``--import``; they must be importable on the
    workers: installed, or on their PYTHONPATH)."""
    from prox_env.extras import require
    ray = require("ray", "--backend ray")
    check_ray_address(address)
    env_vars = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    for name in (PID_DIR_ENV, TRUST_PICKLE_ENV):
        if name in os.environ:
            env_vars[name] = os.environ[name]
    started_here = not ray.is_initialized()
    if started_here:
        init = {"runtime_env": {"env_vars": env_vars}, "include_dashboard": False,
                "log_to_driver": False}
        if address:
            ray.init(address=address, **init)
        else:
            ray.init(num_cpus=workers or os.cpu_count(), **init)
    task = ray.remote(num_cpus=1, max_retries=RAY_MAX_RETRIES)(_run_chunk_task)
    try:
        pending = {task.remote(campaign.to_dict(), asdict(c), tuple(imports)): c for c in chunks}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            chunk = pending.pop(done[0])
            on_done(chunk, ray.get(done[0]))
    finally:
        if started_here:
            ray.shutdown()


def check_ray_address(address: str | None) -> None:
    """``--address``: ``auto``, ``HOST:PORT`` or ``ray://HOST:PORT``; a HOST:PORT where
    nothing answers within :data:`RAY_CONNECT_TIMEOUT_S` is refused at once with one line
    (Ray itself would retry for minutes)."""
    import socket
    if address is None or address in ("auto", "local"):
        return
    text = address[len("ray://"):] if address.startswith("ray://") else address
    host, _, port = text.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(f"--address must be auto, HOST:PORT or ray://HOST:PORT, got "
                          f"{files.shown(address)}")
    try:
        socket.create_connection((host.strip("[]"), int(port)),
                                 timeout=RAY_CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        reason = "no answer" if isinstance(exc, socket.timeout) else (exc.strerror or str(exc))
        raise ConfigError(f"--address {address}: no Ray cluster reachable there ({reason} "
                          f"within {RAY_CONNECT_TIMEOUT_S:g} s)") from None


# --------------------------------------------------------------------------------------
# Files, summaries, plots
# --------------------------------------------------------------------------------------


def _fieldnames(keys: Sequence[str], axes: Sequence[str], digest: bool) -> list[str]:
    """A chunk's or episodes.csv's columns: the row keys with the axes after the first two,
    and (a chunk) the campaign's digest last."""
    return [*keys[:2], *axes, *keys[2:], *((DIGEST_KEY,) if digest else ())]


def _write_rows(path: Path, rows: list[dict], axes: Sequence[str],
                digest: str | None = None) -> None:
    """Rows as CSV, written atomically (:func:`prox_env.files.atomic_write`); a chunk's
    rows carry the campaign's ``digest`` in their last column."""
    keys = [k for k in rows[0] if k not in axes and k != DIGEST_KEY] if rows else list(ROW_KEYS)
    with files.atomic_write(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=_fieldnames(keys, axes, digest is not None))
        writer.writeheader()
        writer.writerows(rows if digest is None else
                         ({**r, DIGEST_KEY: digest} for r in rows))


def _read_rows(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def verify_chunk(path: Path, campaign: Campaign, chunk: Chunk, *, cells=None,
                 digest: str | None = None) -> tuple[list[dict] | None, str]:
    """(rows, "") of a chunk file that holds exactly what the plan says (module
    docstring), or (None, why not): a missing, empty, header-only, cut-short, swapped,
    edited or foreign file is never trusted. ``cells``, ``digest``: the campaign's, if
    already computed."""
    if not path.is_file():
        return None, "missing"
    axes = campaign.axes
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            header = reader.fieldnames
            rows = list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        return None, f"unreadable ({type(exc).__name__})"
    if header is None:
        return None, "empty"
    if list(header) != _fieldnames(row_keys(campaign), axes, True):
        return None, "not a chunk of this campaign's layout (its columns differ)"
    want = chunk.stop - chunk.start
    if len(rows) != want:
        return None, f"{len(rows)} rows, the plan has {want}"
    spec = campaign.policies[chunk.policy_index]
    cell = (cells if cells is not None else campaign.cells())[chunk.cell]
    digest = digest or campaign.digest()
    values = {a: json.dumps(cell[a]) for a in axes}
    for i, row in enumerate(rows):
        e = chunk.start + i
        if None in row or any(v is None for v in row.values()):
            return None, f"row {i + 1} is cut short"
        if row[DIGEST_KEY] != digest:
            return None, "written by another campaign (its digest differs)"
        expect = {"policy": spec, "cell": str(chunk.cell), "episode": str(e),
                  "seed": str(episode_seed(campaign.seed, chunk.cell, e)), **values}
        for key, value in expect.items():
            if row[key] != value:
                return None, f"row {i + 1}: {key} {files.shown(row[key], 40)}, the plan has " \
                             f"{files.shown(value, 40)}"
        if row["success"] not in ("True", "False") or not row["status"]:
            return None, f"row {i + 1}: status or success unreadable"
        try:
            for key in ("return", "t_end", *METRIC_KEYS, *SMOOTHNESS_KEYS,
                        *(k for k in FUEL_FLOATS if k in row)):
                float(row[key]) if row[key] != "" else None
        except ValueError:
            return None, f"row {i + 1}: {key} is not a number"
    return rows, ""


def _typed(rows: list[dict], axes: Sequence[str]) -> list[dict]:
    out = []
    for r in rows:
        t = dict(r)
        for key in ("cell", "episode", "seed"):
            t[key] = int(t[key])
        t["success"] = str(t["success"]) in ("True", "true", "1")
        for key in ("return", "t_end", *METRIC_KEYS, *SMOOTHNESS_KEYS, *SAFETY_KEYS,
                    *FUEL_FLOATS):
            if key in t:
                t[key] = float(t[key]) if t[key] not in ("", None) else float("nan")
        for axis in axes:
            t[axis] = json.loads(t[axis]) if isinstance(t[axis], str) else t[axis]
        out.append(t)
    return out


def wilson_interval(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate k / n."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, centre - half), min(1.0, centre + half))


SUMMARY_MEDIANS = ("pos_err_m", "att_err_deg", "delta_v_mps", "torque_impulse_Nms",
                   "sign_flip_rate", "mean_abs_delta_u", "return")
SUMMARY_P90 = ("pos_err_m", "att_err_deg", "delta_v_mps")
#: the safety filter's figures, averaged over the episodes (0 without the filter)
SUMMARY_MEANS = ("safety_interventions", "safety_delta_u")
#: The yardstick's numeric row keys (medians in the summary when the rows have them).
FUEL_FLOATS = ("fuel_ratio", "delta_v_star_mps", "delta_v_lower_mps")


def _finite_median(values) -> float:
    values = [v for v in values if math.isfinite(v)]
    return float(np.median(values)) if values else float("nan")


def summarise(rows: list[dict], campaign: Campaign) -> list[dict]:
    """Per policy and cell: episodes, success rate with its 95 % interval, collisions,
    medians, 90th percentiles and the safety filter's means (computed from the episode
    table, never kept apart)."""
    out = []
    cells = campaign.cells()
    for spec in campaign.policies:
        for c, cell in enumerate(cells):
            sel = [r for r in rows if r["policy"] == spec and r["cell"] == c]
            if not sel:
                continue
            k = sum(r["success"] for r in sel)
            lo, hi = wilson_interval(k, len(sel))
            s = {"policy": spec, "cell": c, **cell, "episodes": len(sel),
                 "success_rate": k / len(sel), "success_lo": lo, "success_hi": hi,
                 "collisions": sum(r["status"] == "collision" for r in sel)}
            for key in SUMMARY_MEDIANS:
                s[f"median_{key}"] = float(np.nanmedian([r[key] for r in sel]))
            for key in SUMMARY_P90:
                s[f"p90_{key}"] = float(np.nanpercentile([r[key] for r in sel], 90))
            for key in SUMMARY_MEANS:
                s[f"mean_{key}"] = float(np.nanmean([r[key] for r in sel]))
            if campaign.yardstick:
                for key in FUEL_FLOATS:
                    s[f"median_{key}"] = _finite_median([r[key] for r in sel])
                s["fuel_ratio_episodes"] = sum(math.isfinite(r["fuel_ratio"]) for r in sel)
            out.append(s)
    return out


def summary_markdown(summary: list[dict], campaign: Campaign) -> str:
    """A markdown table of a campaign's summary: one row per policy and cell."""
    from prox_env.baselines.report import markdown_table
    from .yardstick import TABLE_NOTE, ratio_text
    fuel = campaign.yardstick
    heads = ["policy", *campaign.axes, "success (95 % CI)", "collisions", "median ‖a‖ m",
             "median ‖Θ̃‖ deg", "median Δv m/s", *(["median Δv/Δv*"] if fuel else []),
             "p90 ‖a‖ m", "filter acted"]
    rows = [[s["policy"], *(f"{s[a]:g}" if isinstance(s[a], (int, float)) else str(s[a])
                            for a in campaign.axes),
             f"{100 * s['success_rate']:.0f} % [{100 * s['success_lo']:.0f}, "
             f"{100 * s['success_hi']:.0f}]", str(s["collisions"]),
             f"{s['median_pos_err_m']:.3g}", f"{s['median_att_err_deg']:.3g}",
             f"{s['median_delta_v_mps']:.3g}",
             *([ratio_text(s["median_fuel_ratio"])] if fuel else []),
             f"{s['p90_pos_err_m']:.3g}",
             f"{100 * s['mean_safety_interventions']:.2g} %"] for s in summary]
    table = markdown_table(heads, rows)
    return f"{table}\n\n{TABLE_NOTE}" if fuel else table


def plot_campaign(rows: list[dict], campaign: Campaign, out_png) -> bool:
    """Success rate and median Δv against each grid axis (the other axes pooled), one
    line per policy."""
    if not campaign.axes:
        return False
    from .plots import _pyplot
    plt = _pyplot()
    n = len(campaign.axes)
    fig, axes = plt.subplots(2, n, figsize=(4.2 * n, 6.5), dpi=110, squeeze=False)
    for j, axis in enumerate(campaign.axes):
        values = campaign.grid[axis]
        for i, spec in enumerate(campaign.policies):
            succ, dv = [], []
            for v in values:
                sel = [r for r in rows if r["policy"] == spec and r[axis] == v]
                succ.append(100 * np.mean([r["success"] for r in sel]) if sel else np.nan)
                dv.append(np.nanmedian([r["delta_v_mps"] for r in sel]) if sel else np.nan)
            x = np.arange(len(values))
            axes[0, j].plot(x, succ, marker="o", color=f"C{i % 10}", label=spec)
            axes[1, j].plot(x, dv, marker="o", color=f"C{i % 10}", label=spec)
        for row in (0, 1):
            axes[row, j].set_xticks(np.arange(len(values)))
            axes[row, j].set_xticklabels([f"{v:g}" if isinstance(v, (int, float)) else str(v)
                                          for v in values])
            axes[row, j].grid(alpha=0.3)
        axes[1, j].set_xlabel(axis)
        axes[0, j].set_ylim(-3, 103)
    axes[0, 0].set_ylabel("success (%)")
    axes[1, 0].set_ylabel("median Δv (m/s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"campaign {campaign.name}: {campaign.episodes} episodes per cell and policy")
    fig.tight_layout()
    files.save_figure(fig, out_png)
    plt.close(fig)
    return True


# --------------------------------------------------------------------------------------
# The whole campaign
# --------------------------------------------------------------------------------------


#: Most plugin modules a campaign record may name (``--resume`` checks that each is passed
#: with ``--import``; a campaign folder never makes this process import anything).
MAX_IMPORTS = 64


def recorded_imports(out_dir) -> tuple[str, ...]:
    """The plugin modules recorded in a campaign folder's ``campaign.json`` (what
    ``--resume`` needs passed with ``--import``); none if the folder has no record."""
    record = Path(out_dir) / "campaign.json"
    if not record.is_file():
        return ()
    data = files.read_json(record)  # bounded; a broken file is one line naming it
    if not isinstance(data, dict):
        raise ConfigError(f"{record}: not a campaign record (not a JSON object)")
    from prox_env.baselines.plugins import _MODULE_NAME
    imports = data.get("imports") or []
    if not isinstance(imports, list) or len(imports) > MAX_IMPORTS or not all(
            isinstance(m, str) and _MODULE_NAME.match(m) for m in imports):
        raise ConfigError(f"{record}: 'imports' must be a list of at most {MAX_IMPORTS} "
                          f"dotted module names, got {files.shown(imports)}")
    return tuple(imports)


def check_resume_imports(out_dir, imports: Sequence[str]) -> None:
    """Refuse to resume the campaign in ``out_dir`` unless every plugin module its
    ``campaign.json`` records is in ``imports`` (the ``--import`` of the resume command).
    A campaign folder is untrusted input: it is read, never executed, so the modules it
    names are imported only when the user names them again; a :class:`ConfigError` (one
    line) names the missing ones and the flag to pass."""
    missing = [m for m in recorded_imports(out_dir) if m not in set(imports)]
    if missing:
        flags = " ".join(f"--import {m}" for m in missing)  # dotted names (recorded_imports)
        raise ConfigError(f"--resume {out_dir}: the campaign ran with plugin module(s) "
                          f"{', '.join(missing)}, which a campaign folder never imports by "
                          f"itself; pass {flags} to resume it")


def _merged_imports(*lists: Sequence[str]) -> tuple[str, ...]:
    """The modules of ``lists`` in order, each once."""
    return tuple(dict.fromkeys(m for names in lists for m in names))


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM: ``terminated``) during a campaign; the message is the one line
    to print."""

    def __init__(self, message: str, terminated: bool = False):
        super().__init__(message)
        self.terminated = terminated


def _read_record(out: Path) -> dict:
    """The campaign.json of a campaign folder (bounded; errors name the file)."""
    record = out / "campaign.json"
    if not record.is_file():
        raise FileNotFoundError(f"--resume {out}: no campaign.json there (not a campaign "
                                f"folder)")
    data = files.read_json(record)
    if not isinstance(data, dict) or not isinstance(data.get("digest"), str):
        raise ConfigError(f"{record}: not a campaign record (no digest)")
    return data


def run_campaign(campaign: Campaign, out_dir, *, backend: str = "local",
                 address: str | None = None, workers: int | None = None, resume: bool = False,
                 progress: bool = True, plots: bool = True, log=None,
                 imports: Sequence[str] = ()) -> dict:
    """Run ``campaign`` into ``out_dir`` (see the module docstring); returns
    ``{"rows": [...], "summary": [...], "files": {...}, "wall_time_s": ..., "episodes_per_s": ...,
    "rerun": [...]}``. ``resume``: continue a campaign folder, running only the chunks
    whose file does not hold exactly what the plan says (the campaign must be the same
    one); each chunk run again for another reason than being missing is named on ``log``
    (default stderr) and listed in ``rerun``. ``imports``: plugin modules (``--import``)
    imported here and by every worker process or Ray task, and recorded in
    ``campaign.json``; a resumed campaign must be given every module its record names
    (:func:`check_resume_imports`: the folder's record is never imported from)."""
    if backend not in ("local", "ray"):
        raise ConfigError(f"--backend must be local or ray, got {backend!r}")
    if campaign.yardstick:
        from .yardstick import unavailable_reason
        reason = unavailable_reason()
        if reason is not None:  # the rows go without the yardstick's columns: say why
            import dataclasses
            import warnings
            warnings.warn(f"campaign {campaign.name}: no fuel_ratio / delta_v_star_mps "
                          f"columns: {reason}", stacklevel=2)
            campaign = dataclasses.replace(campaign, yardstick=False)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ConfigError(f"--workers must be an integer >= 1, got {workers!r}")
    if backend == "ray":
        check_ray_address(address)
    log = sys.stderr if log is None else log
    out = Path(out_dir)
    chunks_dir = out / "chunks"
    record = out / "campaign.json"
    if resume:
        stored = _read_record(out)
        if stored.get("digest") != campaign.digest():
            raise ConfigError(f"--resume {out}: that folder holds another campaign "
                              f"({files.shown(stored.get('name'))}); the file or its values "
                              f"changed")
        check_resume_imports(out, imports)
        files.mark_run(out, "campaign")
    from prox_env.baselines.plugins import import_plugins
    imports = import_plugins(_merged_imports(imports))
    chunks_dir.mkdir(parents=True, exist_ok=True)
    files.write_json(record, {"name": campaign.name, "digest": campaign.digest(),
                              "campaign": campaign.to_dict(), "imports": list(imports)})
    import yaml
    files.write_text(out / "campaign.yaml", yaml.safe_dump(campaign.to_dict(), sort_keys=False))
    axes = campaign.axes
    cells = campaign.cells()
    digest = campaign.digest()
    todo, rerun = [], []
    for c in plan(campaign):
        path = chunks_dir / f"{c.key}.csv"
        if not path.exists():
            todo.append(c)
            continue
        rows, why = verify_chunk(path, campaign, c, cells=cells, digest=digest)
        if rows is None:
            print(f"prox-env campaign: {path}: {why}; running that chunk again", file=log)
            todo.append(c)
            rerun.append(str(path))
    total = campaign.episodes * len(cells) * len(campaign.policies)
    done_before = total - sum(c.stop - c.start for c in todo)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=total, initial=done_before, unit="episode", desc=campaign.name,
                   dynamic_ncols=True)

    def on_done(chunk: Chunk, rows: list[dict]) -> None:
        for r in rows:
            for axis in axes:
                r[axis] = json.dumps(cells[chunk.cell][axis])
        _write_rows(chunks_dir / f"{chunk.key}.csv", rows, axes, digest)
        if bar is not None:
            bar.update(len(rows))

    t0 = time.perf_counter()
    try:
        if backend == "local":
            run_local(campaign, todo, on_done, workers=workers, imports=imports)
        else:
            run_ray(campaign, todo, on_done, address=address, workers=workers, imports=imports)
    except KeyboardInterrupt as exc:
        from .signals import Terminated
        finished = sum(verify_chunk(chunks_dir / f"{c.key}.csv", campaign, c, cells=cells,
                                    digest=digest)[0] is not None for c in plan(campaign))
        raise CampaignInterrupted(
            f"{'terminated' if isinstance(exc, Terminated) else 'interrupted'}: {finished} of "
            f"{len(plan(campaign))} chunks are in {chunks_dir}; continue with --resume --out "
            f"{out}", terminated=isinstance(exc, Terminated)) from None
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    rows = []
    for chunk in plan(campaign):
        path = chunks_dir / f"{chunk.key}.csv"
        chunk_rows, why = verify_chunk(path, campaign, chunk, cells=cells, digest=digest)
        if chunk_rows is None:  # written by this run a moment ago: a defect, never reported
            raise RuntimeError(f"{path}: {why} right after it was written")
        rows += [{k: v for k, v in r.items() if k != DIGEST_KEY} for r in chunk_rows]
    rows = _typed(rows, axes)
    files_out = {"episodes_csv": str(out / "episodes.csv")}
    _write_rows(out / "episodes.csv", [{**r, **{a: json.dumps(r[a]) for a in axes}} for r in rows],
                axes)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
        table = pa.Table.from_pylist([{**r, **{a: r[a] for a in axes}} for r in rows])
        with files.atomic_write(out / "episodes.parquet") as fh:
            pq.write_table(table, fh)
        files_out["episodes_parquet"] = str(out / "episodes.parquet")
    except ImportError:
        pass
    summary = summarise(rows, campaign)
    from prox_env.baselines.report import write_csv
    if summary:
        write_csv(out / "summary.csv", list(summary[0]), [list(s.values()) for s in summary])
    files.write_text(out / "summary.md", summary_markdown(summary, campaign) + "\n")
    files_out.update(summary_csv=str(out / "summary.csv"), summary_md=str(out / "summary.md"))
    if not plots:
        (out / "campaign.png").unlink(missing_ok=True)  # never an earlier run's plot
    elif plot_campaign(rows, campaign, out / "campaign.png"):
        files_out["plot"] = str(out / "campaign.png")
    ran = total - done_before
    return {"rows": rows, "summary": summary, "files": files_out, "wall_time_s": wall,
            "episodes_run": ran, "episodes_per_s": ran / wall if wall > 0 else float("nan"),
            "rerun": rerun}
