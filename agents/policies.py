"""Everything that can fly the follower: one :class:`Policy` object per ``--policy`` spec.

Policy specs (``prox-env evaluate --policy ...``)::

    zero | random | tsmc | avftc     the controller registry (and plugins: --import MODULE,
                                     or an entry point of group prox_env.controllers)
    ppo | sac | tqc | residual ...   the shipped agents (agents/models/<name>/)
    ALGO:PATH                        a run directory of prox-env train or of rl-zoo
                                     (logs/ppo/prox_env-ProxOps-v0_1), or a model .zip

A spec is parsed once, here (:meth:`Policy.parse`), into an object that knows what it
is and the env its interface needs (a trained agent's env id and interface record), and
flies either

* one env: :meth:`Policy.single` gives an object with SB3's ``predict(observation,
  state=None, episode_start=None, deterministic=True) -> (action, state)``: a registered
  controller through :class:`~prox_env.envs.policy_adapter.ControllerPolicy`, an agent through
  its model and observation normalisation; or
* a native vector env (:meth:`Policy.make_vector_env`, then :meth:`Policy.batched`):
  actions for every row at once. A controller with a compiled form (its registry entry's
  :class:`~prox_env.baselines.CompiledLaw`: zero, TSMC, AVFTC) runs as the kernel's base
  law, in the same compiled call as the dynamics; any other controller (``random``, a
  plugin without a compiled law) as one Python controller per row, each reading its
  row's control snapshot; an agent by one batched ``predict``.

``evaluate``, ``compare``, ``robustness``, ``campaign`` and ``tune`` all take these
objects (or specs, parsed here).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .config import ALGOS
from .serialization import POLICY_RECORD, UnsafeModelFile

SHIPPED_MODELS = Path(__file__).resolve().parent / "models"
#: Longest policy spec accepted (characters): a name, or ALGO:PATH with a PATH_MAX path.
MAX_SPEC = 4096


class PolicyLoadError(ValueError):
    """A policy spec or model file that cannot be used; the message says why."""


def _zoo_stats(folder: Path):
    """(vecnormalize.pkl or None, rl-zoo config.yml or None) of an rl-zoo run folder: the
    zoo keeps them in a subfolder named after the env (``prox_env-ProxOps-v0/``)."""
    for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
        config = sub / "config.yml"
        if config.is_file():
            stats = sub / "vecnormalize.pkl"
            return (stats if stats.is_file() else None), config
    return None, None


def _zoo_normalizes(config_yml: Path) -> bool:
    """Whether an rl-zoo run's config.yml asks for VecNormalize (the zoo writes it with
    Python tags, so it is scanned as text rather than loaded)."""
    from prox_env.files import read_bounded
    text = read_bounded(config_yml).decode("utf-8", errors="replace")
    for line in text.splitlines():
        stripped = line.strip().lstrip("- ").strip()
        if stripped.startswith("normalize"):
            rest = stripped.split(":", 1)[-1].strip() if ":" in stripped else ""
            return rest.lower() not in ("false", "null", "none", "'false'")
    return False


_CHECKPOINT = re.compile(r"(?P<prefix>.+)_(?P<steps>\d+)_steps\.zip")


def _run_normalizes(run: Path, zoo_config: Path | None) -> tuple[bool | None, str]:
    """(whether the run says it trained with observation normalisation, where it says so);
    None: nothing says either way."""
    from prox_env.scenario.config import load_yaml_file
    from prox_env.files import read_json
    spec = run / "env_spec.json"
    if spec.is_file():
        record = read_json(spec)
        if isinstance(record, dict) and isinstance(record.get("normalize"), bool):
            return record["normalize"], str(spec)
    config = run / "config.yaml"
    if config.is_file():
        try:
            data = load_yaml_file(config)
        except ValueError:
            data = None
        if isinstance(data, dict):
            sections = [v for k, v in data.items() if k != "prox_env" and isinstance(v, dict)]
            if "normalize" in data:  # the earlier flat format
                return data["normalize"] not in (False, None), str(config)
            if sections and "normalize" in sections[0]:
                return sections[0]["normalize"] not in (False, None), str(config)
    if zoo_config is not None:
        return _zoo_normalizes(zoo_config), str(zoo_config)
    return None, ""


def _run_files(path: Path):
    """(model file, statistics file or None, env_spec.json or None) of a run directory
    (prox-env train's, or rl-zoo's ``logs/<algo>/<env>_<n>/``), a policy record
    (``policy.json``) or a model zip. A folder's policy record wins over its zip (the same
    model, stored without pickles).

    The statistics are the model's own: ``vecnormalize.json`` (or ``.pkl``) beside
    ``model.zip`` / ``best_model.zip``, ``<prefix>_vecnormalize_<N>_steps.json`` beside a
    checkpoint ``<prefix>_<N>_steps.zip``, what a policy record names. A model trained with
    observation normalisation is never loaded without them: if its run says it normalised
    (env_spec.json, config.yaml, an rl-zoo config.yml) but they are missing, a
    PolicyLoadError says so; where nothing says, a warning goes to stderr."""
    from prox_env.files import shown
    path = Path(path)
    if not str(path).strip():
        raise PolicyLoadError("the model path is empty (ALGO:PATH needs a PATH)")
    try:
        return _locate_run_files(path)
    except OSError as exc:  # a name too long, a folder that cannot be read, ...
        raise PolicyLoadError(f"cannot read the model at {shown(str(path))}: "
                              f"{exc.strerror or exc}") from None


def _locate_run_files(path: Path):
    """:func:`_run_files` (the files located; an OSError passes up)."""
    import sys

    from prox_env.files import shown
    zoo_config = None
    if path.is_dir():
        zoo_stats, zoo_config = _zoo_stats(path)
        names = [POLICY_RECORD, "model.zip", f"best/{POLICY_RECORD}", "best/best_model.zip"]
        if zoo_config is not None:  # rl-zoo: the final model is <env name>.zip
            names.append(f"{zoo_config.parent.name}.zip")
        names.append("best_model.zip")
        for name in names:
            if (path / name).is_file():
                model = path / name
                break
        else:
            raise PolicyLoadError(f"no model in {path} (looked for {', '.join(names)})")
    elif path.is_file():
        model = path
    elif path.with_suffix(".zip").is_file():
        model = path.with_suffix(".zip")
    else:
        raise PolicyLoadError(f"model file not found: {shown(str(path))}")
    if model.suffix not in (".zip", ".json"):
        raise UnsafeModelFile(f"{model}: not a model file prox-env reads (policy.json with "
                              f"policy.safetensors, or an SB3 model .zip); pickled models "
                              f"(.pkl, .pth) are never loaded")
    folder = model.parent
    run = folder.parent if folder.name in ("checkpoints", "best") else folder
    spec = next((f / "env_spec.json" for f in (folder, run) if (f / "env_spec.json").is_file()),
                None)
    if model.suffix == ".json":  # the policy format names its statistics (load_policy)
        return model, None, spec
    from .serialization import find_stats
    match = _CHECKPOINT.fullmatch(model.name)
    stem = f"{match['prefix']}_vecnormalize_{match['steps']}_steps" if match else "vecnormalize"
    stats = find_stats(folder, stem)
    if stats is None and zoo_config is None:
        _, zoo_config = _zoo_stats(folder) if folder.is_dir() else (None, None)
    if stats is None and zoo_config is not None:
        stats = find_stats(zoo_config.parent)
    if stats is None:
        normalizes, where = _run_normalizes(run, zoo_config)
        if normalizes:
            raise PolicyLoadError(
                f"{where} says {model} was trained with observation normalisation, but its "
                f"statistics {folder / stem}.json (or .pkl) are missing: refusing to run it "
                f"without")
        if normalizes is None:
            print(f"prox-env: warning: nothing beside {model} says whether it was trained with "
                  f"observation normalisation (no env_spec.json, config.yaml or statistics): "
                  f"it runs on raw observations", file=sys.stderr)
    return model, stats, spec


def check_env_spec(spec_path, env) -> None:
    """Refuse a model trained on a different observation layout than ``env`` (a single
    env, or a vector env: its rows' layout) has."""
    if spec_path is None:
        return
    from prox_env.files import read_json

    from .envs import observation_layout_of
    spec = read_json(spec_path)
    layout = observation_layout_of(env)
    shape = list(getattr(env, "single_observation_space", env.observation_space).shape)
    if spec.get("observation_layout") != layout or spec.get("observation_shape") != shape:
        raise PolicyLoadError(
            f"model was trained on observation layout {spec.get('observation_layout')} "
            f"(shape {spec.get('observation_shape')}), but this env has {layout} (shape {shape}); "
            f"retrain it with the current prox_env ({spec_path})")


def saved_algo(zip_path) -> str | None:
    """The algorithm a model was saved by ("ppo", "sac", ...): a policy record's ``algo``, or
    read from an SB3 zip's ``data`` member (the policy class's module, or PPO's on-policy
    keys); None if it cannot tell."""
    from .serialization import read_policy_record, zip_data
    try:
        if Path(zip_path).suffix == ".json":
            return read_policy_record(zip_path).get("algo")
        data = zip_data(zip_path)
    except ValueError:
        return None
    policy_class = data.get("policy_class")
    module = str(policy_class.get("__module__", "")) if isinstance(policy_class, dict) else ""
    for name in ("rlpd", "sac", "tqc", "crossq", "td3", "ddpg", "a2c", "ppo"):
        if f".{name}." in module or module.endswith(f".{name}"):
            return name
    if "n_epochs" in data and "clip_range" in data:
        return "ppo"
    return None


def load_model(algo: str, path, env=None):
    """(model, normalisation statistics or None) from a run directory, a policy record or
    a model zip, without unpickling anything (:mod:`prox_env.agents.serialization`; the
    statistics a :class:`~prox_env.agents.serialization.NormStats`). The model has SB3's
    ``predict``. ``env``: checked against the model's observation layout."""
    from .config import algo_class
    from .serialization import load_policy, load_sb3_zip, load_stats
    cls = algo_class(algo)  # a missing [rl] extra fails here, before any file is read
    import torch
    torch.set_num_threads(1)  # inference of small MLPs: threads only contend (measured 3.8x)

    model_path, stats_path, spec_path = _run_files(path)
    saved = saved_algo(model_path)
    if saved is not None and saved != algo:
        raise PolicyLoadError(f"{model_path} is a {saved.upper()} model, not {algo.upper()}: "
                              f"use --policy {saved}:{path}")
    if env is not None:
        check_env_spec(spec_path, env)
    if model_path.suffix == ".json":
        return load_policy(model_path, algo=algo)
    try:
        model = load_sb3_zip(cls, model_path, spaces_from=env, device="cpu")
    except UnsafeModelFile:
        raise
    except Exception as exc:  # SB3 raises assorted errors for a wrong or corrupt file
        from prox_env.files import shown
        raise PolicyLoadError(f"cannot load {algo.upper()} model {model_path}: "
                              f"{shown(' '.join(str(exc).split()), 200)}") from exc
    return model, (load_stats(stats_path) if stats_path is not None else None)


class SB3Policy:
    """A trained SB3 model plus the observation normalisation it was trained with."""

    def __init__(self, model, stats=None, name: str = ""):
        self.model, self.stats, self.name = model, stats, name

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """SB3's ``predict``, on the observation normalised as in training."""
        obs = np.asarray(observation, dtype=np.float32)
        if self.stats is not None and self.stats.norm_obs:
            obs = self.stats.normalize_obs(obs).astype(np.float32)
        action, _ = self.model.predict(obs, deterministic=deterministic)
        return action, state


#: The shipped agents, in leaderboard order (a folder of agents/models/ with model.zip).
SHIPPED_ORDER = ("ppo", "sac", "tqc", "crossq", "residual")


def shipped_agents() -> tuple[str, ...]:
    """Names of the shipped agents (``--policy NAME``)."""
    names = [d.name for d in SHIPPED_MODELS.iterdir()
             if (d / POLICY_RECORD).is_file() or (d / "model.zip").is_file()]
    return tuple(sorted(names, key=lambda n: (SHIPPED_ORDER.index(n) if n in SHIPPED_ORDER
                                              else len(SHIPPED_ORDER), n)))


#: The env options with which a controller's compiled law flies alone in the native
#: vector env: the kernel steps the law (the env's ``base_law``) and the action adds
#: nothing (scale 0, no filter, the 13 observation entries of v0).
KERNEL_LAW_INTERFACE = {"action_scale": 0.0, "observation": "v0", "action_filter_s": 0.0}


@dataclass(frozen=True)
class Policy:
    """A ``--policy`` spec parsed once (:meth:`parse`): a controller of the registry, or
    a trained model (its algorithm, files, the env it was trained on and its interface).
    It builds the env its interface needs (:meth:`make_env`, :meth:`make_vector_env`)
    and flies one env (:meth:`single`) or every row of a native vector env at once
    (:meth:`batched`). Plain data: it pickles to worker processes."""

    #: The spec as given (the policy's name in results).
    spec: str
    #: The registered controller's name (None for an agent).
    controller: str | None = None
    #: The agent's algorithm (``ppo``, ``sac``, ...; None for a controller).
    algo: str | None = None
    #: The agent's run directory or model zip.
    path: Path | None = None
    #: The env the model was trained on (None: the task's own).
    env_id: str | None = None
    #: The model's interface arguments (observation layout, action path, base controller).
    interface: dict | None = field(default=None, hash=False)

    @classmethod
    def parse(cls, spec: "str | Policy") -> "Policy":
        """Parse ``spec``: a registered controller (``avftc``; a plugin is loaded by its
        entry point on first use), a shipped agent (``ppo``, ``residual``), or
        ``ALGO:PATH`` (a run directory or model zip). The files of an agent are located
        (not loaded) here. A :class:`Policy` is returned as it is."""
        if isinstance(spec, Policy):
            return spec
        from prox_env.files import PLAIN_NAME, shown
        if not isinstance(spec, str) or not spec.strip() or len(spec) > MAX_SPEC:
            raise PolicyLoadError(f"a policy spec must be a non-empty string of at most "
                                  f"{MAX_SPEC} characters, got {shown(spec)}")
        from prox_env import baselines
        name, colon, path = spec.partition(":")
        if colon and not path.strip():
            raise PolicyLoadError(f"policy {spec!r}: ALGO:PATH needs a PATH (a run directory or "
                                  f"model file); for a shipped agent write its name alone")
        if not path and baselines.find_controller(name) is not None:
            return cls(spec, controller=name)
        if not path and re.fullmatch(PLAIN_NAME, name) and (
                (SHIPPED_MODELS / name / POLICY_RECORD).is_file()
                or (SHIPPED_MODELS / name / "model.zip").is_file()):
            folder = SHIPPED_MODELS / name
            record = folder / POLICY_RECORD
            algo = saved_algo(record if record.is_file() else folder / "model.zip")
            if algo is None or algo not in ALGOS:
                raise PolicyLoadError(f"shipped agent {name}: cannot tell its algorithm from "
                                      f"{record if record.is_file() else folder / 'model.zip'}")
            return cls._agent(spec, algo, folder)
        if path and name in ALGOS:
            return cls._agent(spec, name, Path(path))
        from prox_env.baselines.registry import known_names_text
        raise PolicyLoadError(f"unknown policy {shown(spec)}; use one of {known_names_text()}, "
                              f"a shipped agent ({', '.join(shipped_agents()) or 'none'}), or "
                              f"ALGO:PATH with ALGO one of {', '.join(ALGOS)}")

    @classmethod
    def _agent(cls, spec: str, algo: str, path: Path) -> "Policy":
        _, _, spec_path = _run_files(path)
        env_id, interface = None, {}
        if spec_path is not None:
            from prox_env.files import read_json
            record = read_json(spec_path)  # bounded, one line naming the file
            if not isinstance(record, dict):
                raise PolicyLoadError(f"{spec_path}: not an env record (a JSON object)")
            env_id = record.get("env_id")
            if env_id is not None:  # untrusted: a "module:Env" id would make gym.make import it
                from .envs import check_task_id
                try:
                    check_task_id(env_id, f"{spec_path}: env_id")
                except ValueError as exc:
                    raise PolicyLoadError(str(exc)) from None
            interface = record.get("interface")
            if interface is not None and not isinstance(interface, dict):
                raise PolicyLoadError(f"{spec_path}: interface must be a JSON object")
            if interface is None:  # recorded before interfaces were: derive it
                from .envs import interface_kwargs
                interface = interface_kwargs(env_id, record.get("env_kwargs") or {})
        return cls(spec, algo=algo, path=path, env_id=env_id, interface=interface)

    # ------------------------------------------------------------------ what it is
    @property
    def name(self) -> str:
        """The policy's name in results: its spec."""
        return self.spec

    @property
    def is_agent(self) -> bool:
        """Whether the spec is a trained model (not a controller)."""
        return self.algo is not None

    @property
    def entry(self):
        """The controller's registry entry (:class:`~prox_env.baselines.ControllerEntry`);
        ValueError for an agent."""
        if self.controller is None:
            raise ValueError(f"policy {self.spec!r} is a trained agent, not a controller")
        from prox_env.baselines import controller_entry
        return controller_entry(self.controller)

    @property
    def compiled(self):
        """The controller's compiled form (:class:`~prox_env.baselines.CompiledLaw`), or
        None (an agent, or a controller without one)."""
        return None if self.controller is None else self.entry.compiled

    @property
    def batched_kind(self) -> str:
        """How :meth:`batched` flies a vector env: ``"kernel law"`` (the compiled law in
        the kernel), ``"controller per row"`` (one Python controller per row) or
        ``"agent"`` (one batched ``predict``)."""
        if self.is_agent:
            return "agent"
        return "kernel law" if self.compiled is not None else "controller per row"

    # ------------------------------------------------------------------ its envs
    def make_env(self, task: str, task_kwargs: dict | None = None):
        """The single env this policy is scored on for the task ``task`` (an env id) with
        ``task_kwargs``: the task's own env for a controller, the task with the agent's
        env and interface for a trained agent (:func:`.envs.make_checked_task_env`)."""
        from .envs import make_checked_task_env
        return make_checked_task_env(task, task_kwargs, self.env_id, self.interface)

    def vector_env_kwargs(self, task: str, task_kwargs: dict | None = None) -> dict:
        """The keyword arguments of the native vector env :meth:`make_vector_env` builds:
        the task's registered arguments (without the interface ones), ``task_kwargs`` over
        them (merged key by key), then this policy's interface (an agent's record; for a
        compiled controller :data:`KERNEL_LAW_INTERFACE` and the packed ``base_law``)."""
        import gymnasium as gym

        import prox_env  # noqa: F401  (registers the ids)
        from prox_env.scenario.config import deep_merge

        from .envs import INTERFACE_KEYS
        registered = {k: v for k, v in gym.spec(task).kwargs.items() if k not in INTERFACE_KEYS}
        kwargs = deep_merge(registered, dict(task_kwargs or {}))
        if self.is_agent:
            return {**kwargs, **(self.interface or {})}
        if self.compiled is None:
            return kwargs
        clash = sorted(set(kwargs) & {*KERNEL_LAW_INTERFACE, "base_law"})
        if clash:
            raise ValueError(f"policy {self.spec}: env argument(s) {', '.join(clash)} belong to "
                             f"its interface (its compiled law flies with "
                             f"{KERNEL_LAW_INTERFACE}), not to the task")
        from prox_env.baselines.residual import base_law_options
        return base_law_options(self.controller, {**kwargs, **KERNEL_LAW_INTERFACE})

    def make_vector_env(self, task: str, num_envs: int, task_kwargs: dict | None = None,
                        **vector_options):
        """A native vector env of ``num_envs`` rows of the task ``task`` as this policy
        flies it (:meth:`vector_env_kwargs`); ``vector_options``: ``autoreset_mode``,
        ``parallel``."""
        import gymnasium as gym
        kwargs = self.vector_env_kwargs(task, task_kwargs)
        if self.is_agent:
            return gym.make_vec(self.env_id or task, num_envs=num_envs,
                                vectorization_mode="vector_entry_point", **vector_options,
                                **kwargs)
        from prox_env.envs.vector_env import ProxOpsVectorEnv
        return ProxOpsVectorEnv(num_envs, **vector_options, **kwargs)

    # ------------------------------------------------------------------ flying
    def single(self, env, seed: int | None = None):
        """An object with SB3's ``predict`` flying ``env`` (a single env built by
        :meth:`make_env`). ``seed``: a stochastic controller's (``random``: its stream
        restarts from it at every episode)."""
        if self.controller is not None:
            from prox_env.envs.policy_adapter import ControllerPolicy
            controller = self.entry.build(env.unwrapped.scenario, seed)
            return ControllerPolicy(controller, env)
        from .phased import phased_or_plain
        model, stats = load_model(self.algo, self.path, env=env)
        return phased_or_plain(SB3Policy(model, stats, name=self.spec), self.path, env,
                               self.spec)

    def batched(self, venv, seeds=None) -> "BatchedPolicy":
        """A :class:`BatchedPolicy` giving the actions of every row of ``venv`` (a native
        vector env built by :meth:`make_vector_env`) at once. ``seeds``: one seed per row
        for stochastic controllers (row i's controller is built with ``seeds[i]``, as
        :meth:`single` with that seed builds it); None: unseeded."""
        n = venv.num_envs
        if seeds is not None and len(seeds) != n:
            raise ValueError(f"seeds: one per row of the vector env ({n}), got {len(seeds)}")
        if self.is_agent:
            from .phased import phased_or_plain
            model, stats = load_model(self.algo, self.path, env=venv)
            return AgentBatch(phased_or_plain(SB3Policy(model, stats, name=self.spec),
                                              self.path, venv, self.spec), n)
        from .envs import _prox_env_of
        base = _prox_env_of(venv)
        compiled = self.compiled
        if compiled is not None:
            options = base.options
            if options.base_law != compiled(base.scenario) or options.action_scale != 0.0:
                raise ValueError(f"policy {self.spec}: this vector env does not run its compiled "
                                 f"law alone; build it with Policy.make_vector_env")
            return KernelLawBatch(n)
        entry = self.entry
        seeds = [None] * n if seeds is None else list(seeds)
        return ControllerBatch([entry.build(base.scenario, s) for s in seeds], base, self.spec)


def as_policy(policy: "str | Policy") -> Policy:
    """``policy`` as a :class:`Policy` (a spec is parsed by :meth:`Policy.parse`)."""
    return Policy.parse(policy)


class BatchedPolicy:
    """The actions of every row of a native vector env at once (:meth:`Policy.batched`):
    :meth:`reset` when every row starts an episode, then :meth:`act` at each step.
    ``diverged`` marks the rows whose controller raised
    :class:`~prox_env.task.control.ControllerDiverged` in the last :meth:`act` (their
    episode ends there, as :func:`~prox_env.agents.evaluate.run_episode` ends it)."""

    def __init__(self, num_envs: int):
        self.num_envs = num_envs
        self.diverged = np.zeros(num_envs, dtype=bool)

    def reset(self) -> None:
        """Every row starts an episode (after the vector env's ``reset``)."""
        self.diverged[:] = False

    def act(self, observations: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """The actions (num_envs, 6) for ``observations``; rows not ``active`` (episodes
        already recorded) may get any action."""
        raise NotImplementedError


class KernelLawBatch(BatchedPolicy):
    """A compiled law flying in the kernel: the env's base law commands, the action adds
    nothing (zeros)."""

    def __init__(self, num_envs: int):
        super().__init__(num_envs)
        self._zeros = np.zeros((num_envs, 6))

    def act(self, observations, active=None):
        """Zeros: the command is the kernel's base law."""
        return self._zeros


class ControllerBatch(BatchedPolicy):
    """One Python controller per row, each reading its row's control snapshot; the
    action is ``u_cmd / limits`` as :class:`~prox_env.envs.policy_adapter.ControllerPolicy`
    gives it."""

    def __init__(self, controllers, venv, name: str):
        super().__init__(len(controllers))
        self.controllers, self.venv, self.name = list(controllers), venv, name
        self._limits = venv.limits

    def reset(self) -> None:
        """Reset every row's controller."""
        super().reset()
        for c in self.controllers:
            c.reset()

    def act(self, observations, active=None):
        """Each active row's controller command for its row's state, as a fraction of
        the limits; a row whose controller diverges gets zeros and is marked."""
        from prox_env.task.control import ControllerDiverged, check_wrench
        actions = np.zeros((self.num_envs, 6))
        self.diverged[:] = False
        rows = range(self.num_envs) if active is None else np.flatnonzero(active)
        for i in rows:
            try:
                u = self.controllers[i](self.venv.control_snapshot(int(i)))
            except ControllerDiverged:
                self.diverged[i] = True
                continue
            actions[i] = check_wrench(u, self.name) / self._limits
        return actions


class AgentBatch(BatchedPolicy):
    """A trained agent: one batched ``predict`` for every row."""

    def __init__(self, policy: SB3Policy, num_envs: int):
        super().__init__(num_envs)
        self.policy = policy

    def act(self, observations, active=None):
        """The model's deterministic actions for the batch of observations."""
        return self.policy.predict(observations)[0]


# The names of earlier versions, kept: a spec resolved is a Policy.
PolicySpec = Policy


def resolve_policy(spec: "str | Policy") -> Policy:
    """:meth:`Policy.parse` (the name of earlier versions)."""
    return Policy.parse(spec)


def make_policy(spec: "str | Policy", env, seed: int | None = None):
    """``Policy.parse(spec).single(env, seed)``: the policy for ``env`` (a single env; for
    an agent, one with the agent's interface: :meth:`Policy.make_env`)."""
    return Policy.parse(spec).single(env, seed=seed)
