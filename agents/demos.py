"""Demonstrations as Minari datasets (issue 16 item 4).

    prox-env demos --policy avftc --episodes 100 [--env prox_env/ProxOps-v0]
                   [--env-kwargs JSON] [--set KEY=VALUE] [--seed 7000000] --out DIR
                   [--name NAME] [--expert CONTROLLER]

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
``prox_env_policy``), the env flown, its id and its arguments (``prox_env_env_id``,
``prox_env_env_kwargs``, JSON: for a trained agent its own env id and interface over the
task's arguments, :func:`~.envs.task_env_args`; the dataset's namespace is the task's
``--env``), the seeds (``prox_env_seeds``)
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

**DAgger labels** (``--expert CONTROLLER``): the env is flown by ``--policy`` and, at every
step, the expert controller (reset with the episode, fed every state the policy visits)
labels the observation with the action it would take, mapped as above; the labels are the
info ``expert_action``. An expert whose adaptive law diverges on the policy's states is
reset there (the metadata's ``prox_env_expert_resets`` counts it). With ``--expert-fraction β``
(β-mixture DAgger, Ross et al. 2011), each step is flown by the expert's label with probability
β (drawn from a generator seeded by the episode's seed), else by ``--policy``; the actions
are those flown, the labels the expert's throughout. :func:`demo_transitions` reads the datasets back for training: the
transitions, their rewards replayed on the training env's reward, and the expert labels.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prox_env.envs.env_setup import INTERFACE_OPTIONS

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
#: The info of a dataset recorded with an expert (``--expert``): the expert's action for
#: the observation of the same row (n + 1 rows; the last, after the end, zero).
EXPERT_ACTION_KEY = "expert_action"
#: Most episodes one command records (a dataset of 600-step episodes, ~2 kB a step).
MAX_DEMO_EPISODES = 100_000
#: Offset of the generator of the β-mixture draws from the episode's seed (so the draws are
#: not the env's own random stream).
EXPERT_FRACTION_SEED_OFFSET = 0x5EED_BE7A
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


def _episode(env, policy, controller: bool, seed: int, index: int, expert=None,
             expert_fraction: float = 0.0):
    """One episode as a Minari EpisodeBuffer, its success and its action mapping; with an
    ``expert`` (a controller's policy on the same env) its action for every observation
    is kept as the info :data:`EXPERT_ACTION_KEY`, the env being flown by ``policy`` (or,
    with probability ``expert_fraction`` at each step, by that label: β-mixture DAgger)."""
    from minari.data_collector import EpisodeBuffer
    obs, info = env.reset(seed=seed)
    observations, actions, rewards, terms, truncs = [obs], [], [], [], []
    infos = {k: [float(info[k])] for k in INFO_KEYS}
    infos.update({k: [np.zeros(6)] for k in INFO_VECTORS})
    labels, resets = [], [0]
    mapping, start = "the agent's own action", True
    mix = np.random.default_rng(seed + EXPERT_FRACTION_SEED_OFFSET) if expert_fraction else None
    while True:
        if expert is not None:  # the expert sees every state, so its own state follows them
            labels.append(_expert_label(env, expert, obs, start, resets))
        action, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
        start = False
        if controller:
            action, mapping = controller_action(env, obs, action)
        if mix is not None and mix.random() < expert_fraction:
            action = labels[-1]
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
        infos={k: np.asarray(v, dtype=float).reshape(len(v), -1) for k, v in {
            **infos, **({EXPERT_ACTION_KEY: labels + [np.zeros(6, dtype=np.float32)]}
                        if expert is not None else {})}.items()})
    return buffer, bool(info.get("is_success", False)), mapping, resets[0]


def _expert_label(env, expert, obs, start: bool, resets: list) -> np.ndarray:
    """The expert's action for the current state of ``env``. An expert whose adaptive law
    diverges on the policy's states (``ControllerDiverged``) is reset there and asked
    again, as if the episode started in that state (``resets[0]`` counts it)."""
    from prox_env.task.control import ControllerDiverged
    try:
        label, _ = expert.predict(obs, episode_start=np.array([start]), deterministic=True)
    except ControllerDiverged:
        resets[0] += 1
        expert.reset()
        label, _ = expert.predict(obs, episode_start=np.array([False]), deterministic=True)
    return controller_action(env, obs, label)[0].astype(np.float32)


def record_demos(policy: str, episodes: int, out, *, env_id: str = DEFAULT_DEMO_ENV,
                 env_kwargs: dict | None = None, seed: int = DEFAULT_DEMO_SEED,
                 name: str | None = None, progress: bool = True,
                 expert: str | None = None, expert_fraction: float = 0.0) -> DemoResult:
    """Record ``episodes`` episodes of ``policy`` on ``env_id`` (seeds ``seed`` ... ``seed +
    episodes - 1``) as a Minari dataset under ``out`` (module docstring). An existing dataset
    of the same id is never overwritten (:class:`DemoError`). ``expert``: a registered
    controller that labels every state the policy visits with its own action (DAgger;
    the info :data:`EXPERT_ACTION_KEY`); ``expert_fraction`` β in [0, 1]: each step is flown
    by the expert's label with probability β (module docstring; needs ``expert``)."""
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
    expert_spec = None
    if expert is not None:
        expert_spec = Policy.parse(expert)
        if expert_spec.controller is None:
            raise DemoError(f"--expert must be a registered controller, got {expert!r}")
    if isinstance(expert_fraction, bool) or not isinstance(expert_fraction, (int, float)) \
            or not 0.0 <= expert_fraction <= 1.0:
        raise DemoError(f"--expert-fraction must be a number in [0, 1], got {expert_fraction!r}")
    if expert_fraction and expert is None:
        raise DemoError("--expert-fraction needs --expert (the controller whose labels fly)")
    env_kwargs = dict(env_kwargs or {})
    env = spec.make_env(env_id, env_kwargs)
    # the env flown: an agent flies the task on its own env id and interface (the
    # metadata names that env, so that a replay rebuilds it; the dataset's namespace
    # stays the task's, ``env_id``)
    from .envs import task_env_args
    flown_id, flown_kwargs = task_env_args(env_id, env_kwargs, spec.env_id, spec.interface)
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
    teacher = expert_spec.single(env, seed=seed) if expert_spec is not None else None
    buffers, successes, mapping, expert_resets = [], 0, "", 0
    seeds = range(seed, seed + episodes)
    items = seeds
    if progress:
        from tqdm import tqdm
        items = tqdm(seeds, desc=f"demos {policy}", unit="episode")
    try:
        for i, s in enumerate(items):
            buffer, ok, mapping, resets = _episode(env, pol, spec.controller is not None, s, i,
                                                   expert=teacher,
                                                   expert_fraction=float(expert_fraction))
            expert_resets += resets
            buffers.append(buffer)
            successes += ok
    finally:
        env.close()
    import shutil

    import gymnasium as gym
    import minari
    # written into a staging root beside it and renamed into place whole: a failure (a
    # full disk, Ctrl-C) never leaves a half-written dataset under its name
    staging = out / f".demos-staging-{os.getpid()}"
    previous = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(staging.resolve())
    try:
        with warnings.catch_warnings():  # minari's advice on author, permalink, eval env
            warnings.simplefilter("ignore", UserWarning)
            ds = minari.create_dataset_from_buffers(
                dataset_id=ds_id, buffer=buffers, env=gym.spec(flown_id),
                eval_env=gym.spec(flown_id),
                algorithm_name=policy, author="prox-env demos",
                description=f"{episodes} episodes of {policy} on {env_id}, seeds {seed}-"
                            f"{seed + episodes - 1} (prox-env demos); actions: {mapping}",
                observation_space=env.observation_space, action_space=env.action_space,
                data_format=DATA_FORMAT)
        ds.storage.update_metadata({
            "prox_env_policy": policy, "prox_env_env_id": flown_id,
            "prox_env_env_kwargs": json.dumps(flown_kwargs, sort_keys=True),
            "prox_env_seeds": [seed, seed + episodes - 1], "prox_env_action_mapping": mapping,
            "prox_env_successes": successes, "prox_env_expert": expert or "",
            "prox_env_expert_resets": expert_resets,
            "prox_env_expert_fraction": float(expert_fraction)})
        target.parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging / ds_id, target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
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


# --------------------------------------------------------------------------------------
# Transitions for training: the datasets replayed on the training env
# --------------------------------------------------------------------------------------


@dataclasses.dataclass
class Transitions:
    """Flat arrays of demonstration transitions (raw observations, actions in [-1, 1])."""

    observations: np.ndarray
    next_observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    #: 1 where the episode ended after the transition (termination or truncation).
    dones: np.ndarray
    #: 1 where it ended by truncation at t_f (SB3 bootstraps there, as online).
    timeouts: np.ndarray
    #: The expert's action at each observation (a dataset recorded with ``--expert``: the
    #: policy flew, the expert labelled), else the action flown.
    expert_actions: np.ndarray
    episodes: int

    def __len__(self) -> int:
        return len(self.rewards)


def interface_of(setup) -> dict:
    """What a demonstration's transitions depend on beside the task, for an env's setup:
    its interface options (``INTERFACE_OPTIONS``: action path, observation), whether it has
    a base law, and the control period and RK4 step it runs."""
    options = setup.options
    out = {k: getattr(options, k) for k in INTERFACE_OPTIONS}
    out["base_law"] = options.base_law is not None
    out["control_period"] = float(setup.scenario.integration.control_period)
    out["dt"] = float(setup.scenario.integration.dt)
    return out


def training_env_setup(env):
    """The setup (options, scenario) of the prox_env env under an SB3 VecEnv stack."""
    from .envs import _prox_env_of
    return _prox_env_of(env).setup


def demo_transitions(datasets, setup=None, *, observation_shape=None) -> Transitions:
    """The transitions of the Minari ``datasets`` (folders of ``prox-env demos``); with
    ``setup`` (the training env's), their rewards are those of its reward weights and their
    env must have its interface (:func:`interface_of`, else ``DemoError``).

    Rewards are recomputed by replaying each episode's actions on the env it was recorded
    on (the dataset's env id and arguments, with the training reward weights) from its
    seed; a replay whose observations differ from the recorded ones raises
    ``ValueError`` (the dataset was not made with this prox_env)."""
    obs, nxt, act, rew, done, tout, expert, episodes = [], [], [], [], [], [], [], 0
    for path in datasets:
        ds = load_demos(Path(path))
        env_id, kwargs, first_seed = recorded_env(ds, path, check_id=setup is not None)
        env = None if setup is None else replay_env(env_id, kwargs, setup, path)
        for ep in ds.iterate_episodes():
            o = np.asarray(ep.observations, dtype=np.float32)
            a = np.asarray(ep.actions, dtype=np.float32)
            r = np.asarray(ep.rewards, dtype=np.float64)
            if observation_shape is not None and tuple(o.shape[1:]) != tuple(observation_shape):
                raise DemoError(f"{path}: observations of shape {o.shape[1:]}, the training "
                                f"env's {tuple(observation_shape)}: record them on it")
            if env is not None:
                r = _replayed_rewards(env, episode_seed(ds, ep, first_seed), o, a, path)
            n = len(r)
            terms = np.asarray(ep.terminations, dtype=bool)
            truncs = np.asarray(ep.truncations, dtype=bool)
            obs.append(o[:-1])
            nxt.append(o[1:])
            act.append(np.clip(a, -1.0, 1.0))
            label = ep.infos.get(EXPERT_ACTION_KEY)
            expert.append(np.clip(np.asarray(label, dtype=np.float32)[:-1], -1.0, 1.0)
                          if label is not None else act[-1])
            rew.append(r.astype(np.float32))
            d = np.zeros(n, dtype=np.float32)
            d[-1] = 1.0  # every recorded episode ends (terminated or truncated)
            done.append(d)
            t = np.zeros(n, dtype=np.float32)
            t[-1] = float(truncs[-1] and not terms[-1])
            tout.append(t)
            episodes += 1
        if env is not None:
            env.close()
    return Transitions(np.concatenate(obs), np.concatenate(nxt), np.concatenate(act),
                       np.concatenate(rew), np.concatenate(done), np.concatenate(tout),
                       np.concatenate(expert), episodes)


def recorded_env(ds, path, check_id: bool = True) -> tuple[str, dict, int]:
    """(env id, env kwargs, first seed) that the dataset ``ds`` (loaded from ``path``)
    records. ``check_id``: the id must be a registered prox_env id
    (:func:`~.envs.check_task_id`; untrusted: a "module:Env" id would make gym.make import
    it); the kwargs must be a JSON object (else ValueError)."""
    meta = ds.storage.metadata
    env_id = meta.get("prox_env_env_id")
    if check_id:
        from .envs import check_task_id
        check_task_id(env_id, f"demonstrations {path}: prox_env_env_id")
    kwargs = json.loads(meta.get("prox_env_env_kwargs") or "{}")
    if not isinstance(kwargs, dict):
        raise ValueError(f"demonstrations {path}: prox_env_env_kwargs must be a JSON object")
    return env_id, kwargs, int(np.asarray(meta.get("prox_env_seeds"))[0])


def replay_env(env_id: str, kwargs: dict, setup, path, wrap=None):
    """The env a dataset was recorded on (``env_id``, ``kwargs``: :func:`recorded_env`)
    with the reward weights of ``setup`` (the training env's), wrapped by ``wrap`` if
    given; ``DemoError`` (the env closed) if its interface (:func:`interface_of`) is not
    ``setup``'s."""
    import gymnasium as gym

    import prox_env  # noqa: F401  (registers the ids)
    rw = dataclasses.asdict(setup.options.reward_weights)
    env = gym.make(env_id, **{**kwargs, "reward_weights": rw})
    if wrap is not None:
        env = wrap(env)
    recorded, wanted = interface_of(env.unwrapped.setup), interface_of(setup)
    if recorded != wanted:
        diff = ", ".join(f"{k} {recorded[k]!r} (training env: {wanted[k]!r})"
                         for k in recorded if recorded[k] != wanted[k])
        env.close()
        raise DemoError(f"{path}: recorded on an env with another interface: {diff}")
    return env


def episode_seed(ds, ep, first_seed: int) -> int:
    """The reset seed of episode ``ep`` of the dataset ``ds``: its recorded ``seed``, else
    ``first_seed`` + its index."""
    seed = next(iter(ds.storage.get_episode_metadata([ep.id]))).get("seed")
    return first_seed + int(ep.id) if seed is None else int(seed)


#: Largest difference (in observation units) a replayed observation may have from the
#: recorded one: the replay is deterministic, so only float32 storage rounding is allowed.
REPLAY_OBS_TOLERANCE = 1e-5


def _replayed_rewards(env, seed: int, observations: np.ndarray, actions: np.ndarray,
                      path) -> np.ndarray:
    """The rewards of replaying ``actions`` on ``env`` from ``seed``, checked against the
    recorded ``observations``."""
    o, _ = env.reset(seed=seed)
    rewards = np.empty(len(actions))
    for k, a in enumerate(actions):
        if np.max(np.abs(np.asarray(o, dtype=np.float32) - observations[k])) > REPLAY_OBS_TOLERANCE:
            raise ValueError(f"{path}: episode of seed {seed} does not replay at step {k} "
                             f"(recorded with another prox_env, or another env)")
        o, rewards[k], term, trunc, _ = env.step(a)
        if (term or trunc) != (k == len(actions) - 1):
            raise ValueError(f"{path}: episode of seed {seed} ends at step {k + 1} on replay, "
                             f"recorded with {len(actions)}")
    return rewards
