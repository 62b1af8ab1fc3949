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

Outputs in the campaign folder: ``campaign.yaml`` (what ran), ``chunks/`` (one file per
finished chunk: Ctrl-C keeps them, ``--resume`` runs only the missing ones),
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
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from prox_env.scenario.config import deep_merge
from prox_env.task.safety import SAFETY_KEYS
from prox_env.task.scoring import METRIC_KEYS, SMOOTHNESS_KEYS, SmoothnessTracker
from prox_env.scenario.validation import ConfigError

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
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"name must be a non-empty string, got {self.name!r}")
        if not self.policies or not all(isinstance(p, str) for p in self.policies):
            raise ConfigError(f"policies must be a non-empty list of policy specs, "
                              f"got {self.policies!r}")
        if not isinstance(self.grid, dict):
            raise ConfigError(f"grid must be a mapping of axis -> list of values, got {self.grid!r}")
        for axis, values in self.grid.items():
            if not isinstance(values, (list, tuple)) or not values:
                raise ConfigError(f"grid.{axis} must be a non-empty list of values, got {values!r}")
        for key in ("episodes", "chunk_episodes"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f"{key} must be an integer >= 1, got {v!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed must be an integer >= 0, got {self.seed!r}")
        if not isinstance(self.yardstick, bool):
            raise ConfigError(f"yardstick must be true or false, got {self.yardstick!r}")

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
    """A :class:`Campaign` from a YAML file; every cell's env arguments are checked at
    once (a bad axis or value fails before anything runs)."""
    from prox_env.scenario.config import safe_load_yaml
    path = Path(path)
    if not path.is_file():
        from importlib import resources
        packaged = Path(str(resources.files("prox_env.configs") / "campaigns" / f"{path.stem}.yaml"))
        if path.suffix in ("", ".yaml") and "/" not in str(path) and packaged.is_file():
            path = packaged
        else:
            raise ConfigError(f"campaign file not found: {path}")
    try:
        data = safe_load_yaml(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file") from None
    except Exception as exc:
        raise ConfigError(f"{path}: invalid YAML: {' '.join(str(exc).split())}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a campaign file must hold a mapping")
    allowed = set(Campaign.__dataclass_fields__)
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {unknown}; allowed: {', '.join(sorted(allowed))}")
    data.setdefault("name", path.stem)
    data["policies"] = tuple(data.get("policies") or ())
    data["grid"] = dict(data.get("grid") or {})
    try:
        campaign = Campaign(**data)
    except TypeError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    check_campaign(campaign)
    return campaign


def check_campaign(campaign: Campaign) -> None:
    """Build every cell's env options and resolve every policy, so that a bad axis, value
    or policy fails before the campaign starts."""
    from prox_env.envs.env_setup import EnvOptions, make_setup

    from .policies import resolve_policy
    for spec in campaign.policies:
        resolve_policy(spec)
    for index, cell in enumerate(campaign.cells()):
        kwargs = cell_env_kwargs(campaign, cell)
        try:
            make_setup(EnvOptions.from_kwargs({**_task_kwargs(campaign.task), **kwargs}))
        except (ValueError, TypeError) as exc:
            raise ConfigError(f"cell {index} {cell}: {exc}") from None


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
            metrics = {key: infos[key][i] for key in METRIC_KEYS}
            metrics.update(tracker.result(int(i)), min_separation_m=infos["min_separation_m"][i])
            metrics.update({key: infos[key][i] for key in SAFETY_KEYS})
            rows[i] = _row(policy, chunk, chunk.start + int(i), int(seeds[i]),
                           "controller_diverged", False, returns[i], infos["t"][i], metrics)
            active[i] = False
        if not active.any():
            break
        obs_next, rewards, terminated, truncated, infos = venv.step(actions)
        returns[active] += rewards[active]
        tracker.update(infos["u_applied"], active)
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
    them."""
    import signal

    import numba
    numba.set_num_threads(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's: one line, no traceback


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
    except BaseException:  # Ctrl-C or a failed chunk: stop the workers now (the finished
        # chunks are on disk; --resume reruns the rest)
        for process in list((getattr(pool, "_processes", None) or {}).values()):
            process.terminate()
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
    env_vars = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    if PID_DIR_ENV in os.environ:
        env_vars[PID_DIR_ENV] = os.environ[PID_DIR_ENV]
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


# --------------------------------------------------------------------------------------
# Files, summaries, plots
# --------------------------------------------------------------------------------------


def _write_rows(path: Path, rows: list[dict], axes: Sequence[str]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        keys = [k for k in rows[0] if k not in axes] if rows else list(ROW_KEYS)
        writer = csv.DictWriter(fh, fieldnames=[*keys[:2], *axes, *keys[2:]])
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp, path)


def _read_rows(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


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
    fig.savefig(out_png)
    plt.close(fig)
    return True


# --------------------------------------------------------------------------------------
# The whole campaign
# --------------------------------------------------------------------------------------


def recorded_imports(out_dir) -> tuple[str, ...]:
    """The plugin modules recorded in a campaign folder's ``campaign.json`` (what
    ``--resume`` imports again); none if the folder has no record."""
    record = Path(out_dir) / "campaign.json"
    if not record.is_file():
        return ()
    try:
        imports = json.loads(record.read_text()).get("imports") or []
    except (ValueError, AttributeError):
        raise ConfigError(f"{record}: not a campaign record (invalid JSON)") from None
    if not isinstance(imports, list) or not all(isinstance(m, str) for m in imports):
        raise ConfigError(f"{record}: 'imports' must be a list of module names, got {imports!r}")
    return tuple(imports)


def _merged_imports(*lists: Sequence[str]) -> tuple[str, ...]:
    """The modules of ``lists`` in order, each once."""
    return tuple(dict.fromkeys(m for names in lists for m in names))


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C during a campaign; the message is the one line to print."""


def run_campaign(campaign: Campaign, out_dir, *, backend: str = "local",
                 address: str | None = None, workers: int | None = None, resume: bool = False,
                 progress: bool = True, plots: bool = True,
                 imports: Sequence[str] = ()) -> dict:
    """Run ``campaign`` into ``out_dir`` (see the module docstring); returns
    ``{"rows": [...], "summary": [...], "files": {...}, "wall_time_s": ..., "episodes_per_s": ...}``.
    ``resume``: continue a campaign folder, running only its missing chunks (the
    campaign must be the same one). ``imports``: plugin modules (``--import``) imported
    here and by every worker process or Ray task, and recorded in ``campaign.json`` (a
    resumed campaign imports the recorded ones too)."""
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
    out = Path(out_dir)
    chunks_dir = out / "chunks"
    record = out / "campaign.json"
    if resume:
        if not record.is_file():
            raise FileNotFoundError(f"--resume {out}: no campaign.json there")
        stored = json.loads(record.read_text())
        if stored.get("digest") != campaign.digest():
            raise ConfigError(f"--resume {out}: that folder holds another campaign "
                              f"({stored.get('name')}); the file or its values changed")
        imports = _merged_imports(recorded_imports(out), imports)
    from prox_env.baselines.plugins import import_plugins
    imports = import_plugins(_merged_imports(imports))
    chunks_dir.mkdir(parents=True, exist_ok=True)
    record.write_text(json.dumps({"name": campaign.name, "digest": campaign.digest(),
                                  "campaign": campaign.to_dict(), "imports": list(imports)},
                                 indent=2))
    import yaml
    (out / "campaign.yaml").write_text(yaml.safe_dump(campaign.to_dict(), sort_keys=False))
    axes = campaign.axes
    cells = campaign.cells()
    todo = [c for c in plan(campaign) if not (chunks_dir / f"{c.key}.csv").is_file()]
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
        _write_rows(chunks_dir / f"{chunk.key}.csv", rows, axes)
        if bar is not None:
            bar.update(len(rows))

    t0 = time.perf_counter()
    try:
        if backend == "local":
            run_local(campaign, todo, on_done, workers=workers, imports=imports)
        else:
            run_ray(campaign, todo, on_done, address=address, workers=workers, imports=imports)
    except KeyboardInterrupt:
        finished = sum(1 for _ in chunks_dir.glob("*.csv"))
        raise CampaignInterrupted(
            f"interrupted: {finished} of {len(plan(campaign))} chunks are in {chunks_dir}; "
            f"continue with --resume --out {out}") from None
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    rows = []
    for chunk in plan(campaign):
        rows += _read_rows(chunks_dir / f"{chunk.key}.csv")
    rows = _typed(rows, axes)
    files = {"episodes_csv": str(out / "episodes.csv")}
    _write_rows(out / "episodes.csv", [{**r, **{a: json.dumps(r[a]) for a in axes}} for r in rows],
                axes)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
        table = pa.Table.from_pylist([{**r, **{a: r[a] for a in axes}} for r in rows])
        pq.write_table(table, out / "episodes.parquet")
        files["episodes_parquet"] = str(out / "episodes.parquet")
    except ImportError:
        pass
    summary = summarise(rows, campaign)
    from prox_env.baselines.report import write_csv
    if summary:
        write_csv(out / "summary.csv", list(summary[0]), [list(s.values()) for s in summary])
    (out / "summary.md").write_text(summary_markdown(summary, campaign) + "\n", encoding="utf-8")
    files.update(summary_csv=str(out / "summary.csv"), summary_md=str(out / "summary.md"))
    if plots and plot_campaign(rows, campaign, out / "campaign.png"):
        files["plot"] = str(out / "campaign.png")
    ran = total - done_before
    return {"rows": rows, "summary": summary, "files": files, "wall_time_s": wall,
            "episodes_run": ran, "episodes_per_s": ran / wall if wall > 0 else float("nan")}
