"""Demonstrations as Minari datasets (issue 16 item 4).

    prox-env demos --policy avftc --episodes 100 [--env prox_env/ProxOps-v0]
                   [--env-kwargs JSON] [--set KEY=VALUE] [--seed 7000000] --out DIR
                   [--name NAME]

records ``episodes`` episodes of a policy (any registered controller, a shipped agent or
``ALGO:PATH``) on an env (default ``prox_env/ProxOps-v0``), seeds ``seed`` ...
``seed + episodes - 1`` (default: training seeds, 7,000,000+; never the evaluation
seeds), as the Minari dataset ``prox_env/<env name>/<policy>-v0`` under DIR::

    import os, minari
    os.environ["MINARI_DATASETS_PATH"] = "DIR"
    ds = minari.load_dataset("prox_env/ProxOps-v0/avftc-v0")
    for ep in ds.iterate_episodes():
        ep.observations, ep.actions, ep.rewards, ep.terminations, ep.truncations, ep.infos

Each episode holds the observations (n + 1, from the reset on), the actions the env was
stepped with (n), the rewards, terminations and truncations, and the infos of
:data:`INFO_KEYS` (n + 1 rows, one column each) and :data:`INFO_VECTORS` (n + 1 rows of 6;
zero at the reset). The dataset's
metadata (``ds.storage.metadata``) names the policy (``algorithm_name`` and
``prox_env_policy``), the env id and its extra arguments (``prox_env_env_id``,
``prox_env_env_kwargs``, JSON), the seeds (``prox_env_seeds``)
and the action mapping (``prox_env_action_mapping``).

**Controllers through another env's action space.** A controller computes a wrench; how it
becomes the env's action depends on the env's action path (:func:`controller_action`):

* no base law (v0, v1): the action whose low-pass filtered value f equals the controller's
  command / limits (the filter inverted, clipped to the action box), so a filtered env
  flies the controller up to the clip;
* a base law without guidance (the residual env): zero, the base law flies;
* the guidance env: zero torque residual, and the controller's force / φ_max (filter
  inverted) during the approach; zero after capture (the base law flies).

A trained agent's own action is recorded as it is (it was trained on that env).
"""

from __future__ import annotations

import json
import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The first seed of a demonstration set by default: the training seeds (7,000,000+),
#: disjoint from selection (1,000,000+), the leaderboard (0-99) and robustness (100,000+).
DEFAULT_DEMO_SEED = 7_000_000
#: The env demonstrations are recorded on by default.
DEFAULT_DEMO_ENV = "prox_env/ProxOps-v0"
#: The per-step info entries a dataset keeps (each present at every step and the reset).
INFO_KEYS = ("t", "pos_err_m", "att_err_deg", "vel_err_mps", "angvel_err_radps",
             "delta_v_mps", "min_separation_m")
#: ... and the 6-vectors (zero at the reset).
INFO_VECTORS = ("u_applied", "u_law")
#: Most episodes one command records (a dataset of 600-step episodes, ~2 kB a step).
MAX_DEMO_EPISODES = 100_000
#: Minari's storage format: Arrow (pyarrow, a dependency of the [rl] extra; HDF5 would need h5py).
DATA_FORMAT = "arrow"
_NAME = re.compile(r"[A-Za-z0-9_.]+")


class DemoError(ValueError):
    """A demonstration request that cannot be carried out; the message says why."""


def dataset_id(env_id: str, name: str) -> str:
    """``prox_env/<env name>/<name>-v0``: the Minari id of a demonstration set."""
    env_name = env_id.split("/")[-1]
    return f"prox_env/{env_name}/{name}-v0"


def default_name(policy: str) -> str:
    """The dataset name of a policy spec: the spec with anything but letters, digits,
    '_' and '.' replaced by '_' (``ppo:runs/x`` -> ``ppo_runs_x``)."""
    return re.sub(r"[^A-Za-z0-9_.]+", "_", policy).strip("_") or "policy"


def _action_path(env):
    """(filter alpha, has base law, guidance) of a prox_env env."""
    from prox_env.task.kernel import C_FILTER_ALPHA
    setup = env.unwrapped.setup
    return (float(setup.cfg[C_FILTER_ALPHA]), setup.options.base_law is not None,
            setup.options.guidance is not None)


def controller_action(env, obs: np.ndarray, u_over_limits: np.ndarray) -> tuple[np.ndarray, str]:
    """(action, mapping name) making ``env`` fly a controller's command ``u_over_limits``
    (u_cmd / limits) through its own action path (module docstring)."""
    from prox_env.task.observation import OBS_SIZE
    alpha, has_law, guidance = _action_path(env)
    target = np.clip(np.asarray(u_over_limits, dtype=float), -1.0, 1.0)
    if has_law and not guidance:
        return np.zeros(6), "zero (the base law flies)"
    f_prev = np.asarray(obs[OBS_SIZE:OBS_SIZE + 6], dtype=float) if alpha else np.zeros(6)
    if guidance:
        phase = float(obs[OBS_SIZE + 12])
        if phase != 0.0:
            return np.zeros(6), "guidance: force / phi_max until capture, then zero"
        target = np.concatenate([np.zeros(3), target[3:]])
    action = target if not alpha else (target - alpha * f_prev) / (1.0 - alpha)
    mapping = ("guidance: force / phi_max until capture, then zero" if guidance
               else "command / limits" + (" (filter inverted)" if alpha else ""))
    return np.clip(action, -1.0, 1.0), mapping


@dataclass
class DemoResult:
    """What :func:`record_demos` wrote."""

    dataset_id: str
    path: Path
    episodes: int
    steps: int
    successes: int
    mapping: str


def _episode(env, policy, controller: bool, seed: int, index: int):
    """One episode as a Minari EpisodeBuffer, its success and its action mapping."""
    from minari.data_collector import EpisodeBuffer
    obs, info = env.reset(seed=seed)
    observations, actions, rewards, terms, truncs = [obs], [], [], [], []
    infos = {k: [float(info[k])] for k in INFO_KEYS}
    infos.update({k: [np.zeros(6)] for k in INFO_VECTORS})
    mapping, start = "the agent's own action", True
    while True:
        action, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
        start = False
        if controller:
            action, mapping = controller_action(env, obs, action)
        action = np.asarray(action, dtype=np.float32).reshape(6)
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        actions.append(action)
        rewards.append(float(reward))
        terms.append(bool(terminated))
        truncs.append(bool(truncated))
        for k in INFO_KEYS:
            infos[k].append(float(info[k]))
        for k in INFO_VECTORS:
            infos[k].append(np.asarray(info[k], dtype=float))
        if terminated or truncated:
            break
    buffer = EpisodeBuffer(
        id=index, seed=seed, observations=np.asarray(observations, dtype=np.float32),
        actions=np.asarray(actions, dtype=np.float32), rewards=rewards, terminations=terms,
        truncations=truncs,
        # (n + 1, 1) columns for the scalars: minari's Arrow storage cannot read back an
        # info whose per-step value is a 0-d scalar
        infos={k: np.asarray(v, dtype=float).reshape(len(v), -1) for k, v in infos.items()})
    return buffer, bool(info.get("is_success", False)), mapping


def record_demos(policy: str, episodes: int, out, *, env_id: str = DEFAULT_DEMO_ENV,
                 env_kwargs: dict | None = None, seed: int = DEFAULT_DEMO_SEED,
                 name: str | None = None, progress: bool = True) -> DemoResult:
    """Record ``episodes`` episodes of ``policy`` on ``env_id`` (seeds ``seed`` ... ``seed +
    episodes - 1``) as a Minari dataset under ``out`` (module docstring). An existing dataset
    of the same id is never overwritten (:class:`DemoError`)."""
    from prox_env.extras import require
    require("minari", "prox-env demos")
    if not isinstance(episodes, int) or isinstance(episodes, bool) \
            or not 1 <= episodes <= MAX_DEMO_EPISODES:
        raise DemoError(f"--episodes must be an integer in [1, {MAX_DEMO_EPISODES}], "
                        f"got {episodes!r}")
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed <= 2**63 - episodes:
        raise DemoError(f"--seed must be an integer in [0, 2^63 - episodes], got {seed!r}")
    name = name or default_name(policy)
    if not _NAME.fullmatch(name):
        raise DemoError(f"--name must be letters, digits, '_' and '.', got {name!r}")
    from .policies import Policy
    spec = Policy.parse(policy)
    env_kwargs = dict(env_kwargs or {})
    env = spec.make_env(env_id, env_kwargs)
    ds_id = dataset_id(env_id, name)
    out = Path(out)
    target = out / ds_id
    if target.exists():
        env.close()
        raise DemoError(f"{target} exists: a dataset {ds_id} is already there (choose another "
                        f"--name or --out; nothing was overwritten)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        env.close()
        raise DemoError(f"--out {out}: cannot create it ({exc.strerror or exc})") from None
    pol = spec.single(env, seed=seed)
    buffers, successes, mapping = [], 0, ""
    seeds = range(seed, seed + episodes)
    items = seeds
    if progress:
        from tqdm import tqdm
        items = tqdm(seeds, desc=f"demos {policy}", unit="episode")
    try:
        for i, s in enumerate(items):
            buffer, ok, mapping = _episode(env, pol, spec.controller is not None, s, i)
            buffers.append(buffer)
            successes += ok
    finally:
        env.close()
    import gymnasium as gym
    import minari
    previous = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(out.resolve())
    try:
        with warnings.catch_warnings():  # minari's advice on author, permalink, eval env
            warnings.simplefilter("ignore", UserWarning)
            ds = minari.create_dataset_from_buffers(
                dataset_id=ds_id, buffer=buffers, env=gym.spec(env_id), eval_env=gym.spec(env_id),
                algorithm_name=policy, author="prox-env demos",
                description=f"{episodes} episodes of {policy} on {env_id}, seeds {seed}-"
                            f"{seed + episodes - 1} (prox-env demos); actions: {mapping}",
                observation_space=env.observation_space, action_space=env.action_space,
                data_format=DATA_FORMAT)
        ds.storage.update_metadata({
            "prox_env_policy": policy, "prox_env_env_id": env_id,
            "prox_env_env_kwargs": json.dumps(env_kwargs, sort_keys=True),
            "prox_env_seeds": [seed, seed + episodes - 1], "prox_env_action_mapping": mapping,
            "prox_env_successes": successes})
    finally:
        if previous is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = previous
    steps = sum(len(b.rewards) for b in buffers)
    return DemoResult(ds_id, target, episodes, steps, successes, mapping)


def load_demos(path, dataset: str | None = None):
    """The Minari dataset at ``path``: a dataset folder (``.../<name>-v0``, holding
    ``data/``), or a datasets root with ``dataset`` its id."""
    from prox_env.extras import require
    require("minari", "loading demonstrations")
    import minari
    path = Path(path)
    if dataset is None:
        if not (path / "data").is_dir():
            raise DemoError(f"{path} is not a Minari dataset folder (no data/ in it)")
        parts = path.resolve().parts
        if len(parts) < 4:
            raise DemoError(f"{path}: cannot tell the dataset id from the path")
        root, dataset = Path(*parts[:-3]), "/".join(parts[-3:])
    else:
        root = path
    previous = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    try:
        return minari.load_dataset(dataset)
    except Exception as exc:  # minari raises assorted errors for a missing or bad dataset
        raise DemoError(f"cannot load dataset {dataset} under {root}: "
                        f"{' '.join(str(exc).split())}") from None
    finally:
        if previous is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = previous
