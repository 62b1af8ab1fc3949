"""Δv* beside every score: the fuel ratio of each evaluated episode.

Every episode that ``evaluate``, ``compare``, ``robustness`` or ``campaign`` flies gets the
fuel yardstick of its own initial conditions (:func:`prox_env.baselines.optimal.episode_yardstick`,
docs/model.md §10):

* ``delta_v_star_mps``: a *feasible* plan's Δv (force ball ‖φ‖ ≤ φ_max, flyable in any
  attitude): an **upper bound** of the least Δv the physics allows;
* ``delta_v_lower_mps``: the relaxation's bound (ball √3 φ_max, any control history): a
  **lower bound** of it;
* ``fuel_ratio`` = Δv / Δv*: how many times the feasible plan's fuel the policy spent.
  Since Δv* ≥ the optimum, the ratio to the true optimum is at least this
  (and at most Δv / Δv_lower); the tables show Δv / Δv*.

``fuel_ratio_status`` says why a ratio is missing (NaN, written ``null`` in JSON):
``no_thrust`` (Δv = 0: a policy that never moves has no ratio, never a silent 0),
``plan_<status>`` (the planner found no feasible plan: ``plan_infeasible``,
``plan_keep_out_unconverged``, ``plan_solver_failed``), ``non_finite_delta_v``.

Caching: the yardstick depends on the episode's scenario, conditions, keep-out radius and
plan settings only (never on the policy), through their digest
(:func:`~prox_env.baselines.optimal.yardstick_digest`). It is kept in memory and on disk, one
small JSON file per digest under :func:`cache_dir` (``$PROX_ENV_YARDSTICK_CACHE``, else
``$XDG_CACHE_HOME/prox_env/yardstick``, else ``~/.cache/prox_env/yardstick``;
``PROX_ENV_YARDSTICK_CACHE=off`` keeps it in memory only). The folder is safe to delete:
a missing or unreadable entry is computed again. Entries are validated when read (bounded
numbers, a known status, their own digest); an invalid one is recomputed and written over.

Needs the ``[control]`` extra (clarabel, scipy). Without it the fuel columns are absent and
:func:`unavailable_reason` gives the one line that says why; the rest of the evaluation runs.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prox_env import files

#: Environment variable naming the yardstick's disk cache folder (``off``: none).
CACHE_ENV = "PROX_ENV_YARDSTICK_CACHE"
#: Values of :data:`CACHE_ENV` that switch the disk cache off.
CACHE_OFF = ("off", "none", "0", "")
#: Version of the cache entries' format (and of what they hold): part of each file's name,
#: so that a change of it never reads an older entry.
CACHE_FORMAT = 1
#: Largest cache file read (bytes): an entry is a few hundred bytes.
CACHE_MAX_BYTES = 4096
#: Largest Δv (m/s) a cache entry may hold (anything above is not a plan of this task).
CACHE_MAX_DELTA_V = 1e6

#: Per-episode keys the yardstick adds (evaluate's results, campaign rows).
EPISODE_KEYS = ("delta_v_star_mps", "delta_v_lower_mps", "fuel_ratio", "fuel_ratio_status")
#: The ``fuel_ratio_status`` of an episode with a ratio.
OK = "ok"
#: The policy spent no fuel (Δv = 0): no ratio.
NO_THRUST = "no_thrust"
#: The episode's Δv is not a finite number: no ratio.
NON_FINITE = "non_finite_delta_v"


def _plan_statuses() -> tuple[str, ...]:
    """``plan_<status>`` of each planner status other than ``optimal`` (one source: the
    planner's :data:`~prox_env.baselines.optimal.STATUSES`, read lazily: that module
    compiles numba kernels on import)."""
    from prox_env.baselines.optimal import STATUSES
    return tuple(f"plan_{s}" for s in STATUSES if s != "optimal")


def ratio_statuses() -> tuple[str, ...]:
    """Every value ``fuel_ratio_status`` can take."""
    return (OK, NO_THRUST, NON_FINITE, *_plan_statuses())


def unavailable_reason() -> str | None:
    """None if the yardstick can be computed here, else the one line saying why not (the
    missing ``[control]`` extra)."""
    from prox_env.extras import MissingExtraError, require
    try:
        require("clarabel", "the fuel ratio (Δv*, the minimum-fuel plan)")
        require("scipy.sparse", "the fuel ratio (Δv*, the minimum-fuel plan)")
    except MissingExtraError as exc:
        return str(exc)
    return None


def resolve(yardstick: "bool | str | None") -> bool:
    """Whether to compute the yardstick: ``True`` (a missing extra raises its
    :class:`~prox_env.extras.MissingExtraError`), ``False`` (skip), ``"auto"`` or None
    (compute when the extra is installed, else skip with a warning naming it)."""
    if yardstick is True:
        reason = unavailable_reason()
        if reason is not None:
            from prox_env.extras import MissingExtraError
            raise MissingExtraError(reason)
        return True
    if yardstick is False:
        return False
    if yardstick not in (None, "auto"):
        raise ValueError(f"yardstick must be True, False or 'auto', got {yardstick!r}")
    reason = unavailable_reason()
    if reason is not None:
        warnings.warn(f"no fuel_ratio / delta_v_star_mps columns: {reason}", stacklevel=3)
        return False
    return True


def cache_dir() -> Path | None:
    """The disk cache folder (module docstring), or None when :data:`CACHE_ENV` is off."""
    value = os.environ.get(CACHE_ENV)
    if value is not None:
        return None if value.strip().lower() in CACHE_OFF else Path(value).expanduser()
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "prox_env" / "yardstick"


@dataclass
class CacheStats:
    """What the yardstick cache did in this process: ``memory`` and ``disk`` hits,
    ``computed`` plans, ``invalid`` disk entries (recomputed and written over)."""

    memory: int = 0
    disk: int = 0
    computed: int = 0
    invalid: int = 0


#: The counters of this process (tests read them).
STATS = CacheStats()
_MEMORY: dict[str, object] = {}


def _entry_path(folder: Path, digest: str) -> Path:
    return folder / digest[:2] / f"{digest}.v{CACHE_FORMAT}.json"


def _number(value, *, nan_ok: bool) -> float:
    """A cache entry's number: finite in [0, CACHE_MAX_DELTA_V], or (``nan_ok``) null."""
    if value is None and nan_ok:
        return float("nan")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"not a number: {value!r}")
    value = float(value)
    if not (math.isfinite(value) and 0.0 <= value <= CACHE_MAX_DELTA_V):
        raise ValueError(f"out of range: {value!r}")
    return value


def _read_entry(path: Path, digest: str):
    """The :class:`~prox_env.baselines.optimal.Yardstick` of a cache file, or None if it
    is missing; ValueError if it is not a valid entry of ``digest``."""
    from prox_env.baselines.optimal import STATUSES, Yardstick
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        return None
    if size > CACHE_MAX_BYTES:
        raise ValueError(f"{size} bytes")
    data = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("format") != CACHE_FORMAT \
            or data.get("digest") != digest:
        raise ValueError("not an entry of this digest and format")
    status = data.get("status")
    if status not in STATUSES:
        raise ValueError(f"unknown status {status!r}")
    star = _number(data.get("delta_v_star_mps"), nan_ok=status != "optimal")
    lower = _number(data.get("delta_v_lower_mps"), nan_ok=True)
    return Yardstick(star, lower, status, _number(data.get("solve_s"), nan_ok=False))


def _write_entry(path: Path, digest: str, y) -> None:
    """Write a cache entry atomically (:func:`prox_env.files.atomic_write`: a temporary file
    renamed, removed if the write fails, so concurrent workers never read half a file and
    a full disk leaves no stray file). Not fsync-ed: an entry lost in a crash is recomputed."""
    from prox_env.baselines.report import dumps_json
    path.parent.mkdir(parents=True, exist_ok=True)
    with files.atomic_write(path, "w", fsync=False) as fh:
        fh.write(dumps_json({"format": CACHE_FORMAT, "digest": digest,
                             "delta_v_star_mps": y.delta_v_star_mps,
                             "delta_v_lower_mps": y.delta_v_lower_mps, "status": y.status,
                             "solve_s": y.solve_s}))


def cached_yardstick(scenario, conditions, keep_out_radius: float, *,
                     folder: "Path | None | str" = "default"):
    """The :class:`~prox_env.baselines.optimal.Yardstick` of one episode, from the memory
    cache, the disk cache under ``folder`` (``"default"``: :func:`cache_dir`; None: no
    disk cache) or the planner, in that order (module docstring)."""
    from prox_env.baselines.optimal import PlanSettings, episode_yardstick, yardstick_digest
    settings = PlanSettings()
    digest = yardstick_digest(scenario, conditions, keep_out_radius, settings)
    hit = _MEMORY.get(digest)
    if hit is not None:
        STATS.memory += 1
        return hit
    folder = cache_dir() if folder == "default" else (None if folder is None else Path(folder))
    path = None if folder is None else _entry_path(folder, digest)
    if path is not None:
        try:
            hit = _read_entry(path, digest)
        except (ValueError, OSError):
            STATS.invalid += 1
            hit = None
        if hit is not None:
            STATS.disk += 1
            _MEMORY[digest] = hit
            return hit
    y = episode_yardstick(scenario, conditions, keep_out_radius=keep_out_radius,
                          settings=settings)
    STATS.computed += 1
    _MEMORY[digest] = y
    if path is not None:
        try:
            _write_entry(path, digest, y)
        except (OSError, files.WriteFailed) as exc:  # a read-only cache folder costs
            # speed, not the result
            warnings.warn(f"yardstick cache {folder} not written: {exc}", stacklevel=2)
    return y


def clear_memory() -> None:
    """Empty the in-memory caches (this module's and the planner's)."""
    from prox_env.baselines import optimal
    _MEMORY.clear()
    optimal._CACHE.clear()


def episode_fuel(delta_v_mps: float, y) -> dict:
    """The per-episode keys (:data:`EPISODE_KEYS`) of an episode that spent ``delta_v_mps``
    and whose yardstick is ``y``: the ratio, or NaN with the status that says why."""
    dv = float(delta_v_mps)
    star, lower = float(y.delta_v_star_mps), float(y.delta_v_lower_mps)
    if y.status != "optimal" or not math.isfinite(star) or star <= 0.0:
        ratio, status = float("nan"), f"plan_{y.status}" if y.status != "optimal" \
            else "plan_solver_failed"
    elif not math.isfinite(dv):
        ratio, status = float("nan"), NON_FINITE
    elif dv <= 0.0:
        ratio, status = float("nan"), NO_THRUST
    else:
        ratio, status = dv / star, OK
    return {"delta_v_star_mps": star, "delta_v_lower_mps": lower, "fuel_ratio": ratio,
            "fuel_ratio_status": status}


def env_base(env):
    """The prox_env env (single or native vector) under wrappers."""
    from .envs import _prox_env_of
    return _prox_env_of(env)


def env_episode_fuel(env, seed: int, delta_v_mps: float, *,
                     folder: "Path | None | str" = "default") -> dict:
    """:func:`episode_fuel` of the episode ``env.reset(seed=seed)`` starts (a single or a
    native vector env: the conditions are drawn as its reset draws them, the env is not
    touched), with the env's scenario and keep-out radius."""
    from prox_env.baselines.optimal import env_episode_conditions
    base = env_base(env)
    y = cached_yardstick(base.scenario, env_episode_conditions(base, seed),
                         base.setup.keep_out_radius, folder=folder)
    return episode_fuel(delta_v_mps, y)


def _median(values) -> float:
    values = np.asarray([v for v in values if math.isfinite(v)], dtype=float)
    return float(np.median(values)) if values.size else float("nan")


def summarise(per_episode: list[dict]) -> dict:
    """The summary keys of a set of episodes' :func:`episode_fuel`: ``fuel_ratio`` (the
    median of the finite ratios; NaN if none), ``fuel_ratio_max``, ``fuel_ratio_episodes``
    (how many had a ratio), ``fuel_ratio_statuses`` ({status: count}), and the medians of
    ``delta_v_star_mps`` and ``delta_v_lower_mps``."""
    ratios = [e["fuel_ratio"] for e in per_episode]
    finite = [r for r in ratios if math.isfinite(r)]
    statuses = [e["fuel_ratio_status"] for e in per_episode]
    return {"fuel_ratio": _median(ratios),
            "fuel_ratio_max": float(max(finite)) if finite else float("nan"),
            "fuel_ratio_episodes": len(finite),
            "fuel_ratio_statuses": {s: statuses.count(s) for s in sorted(set(statuses))},
            "delta_v_star_mps": _median([e["delta_v_star_mps"] for e in per_episode]),
            "delta_v_lower_mps": _median([e["delta_v_lower_mps"] for e in per_episode])}


def ratio_text(value: float) -> str:
    """A fuel ratio as a table cell (``–`` when there is none)."""
    return f"{value:.3g}" if math.isfinite(value) else "–"


#: What every table with the ratio says about it (which bound it shows).
TABLE_NOTE = ("Δv/Δv*: median over the episodes of Δv divided by the episode's Δv*, a feasible "
              "minimum-fuel plan's Δv (an upper bound of the optimum, so the distance to the "
              "optimum is at least this); – where no episode has a ratio (no thrust, or no plan).")
