"""Agent training configuration: one YAML file per algorithm, in rl-baselines3-zoo's
format, so the same file trains with ``prox-env train`` and with rl-zoo::

    # configs/agents/ppo.yaml
    prox_env/ProxOps-v0:            # rl-zoo's section: the env id -> hyperparameters
      n_timesteps: 4000000
      policy: MlpPolicy
      n_envs: 16
      normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}   # VecNormalize, or false
      env_kwargs: {control_period: 1.0, reward_weights: {progress: 100.0}}
      policy_kwargs: "dict(net_arch=[256, 256], activation_fn=nn.Tanh)"  # zoo's string
      learning_rate: 3.0e-4         # every other key: an argument of the SB3 class
      ...
    prox_env:                       # what prox-env train adds (rl-zoo never reads it)
      algo: ppo                     # ppo | sac | tqc | crossq (sb3-contrib) | ppo_caps | rlpd
      vec_env: native               # native (batched env) | subproc | dummy
      eval_env_id: prox_env/ProxOpsPaper-v0
      eval_freq: 100000             # timesteps between evaluations
      eval_episodes: 1
      checkpoint_freq: 500000       # timesteps between checkpoints
      torch_threads: 1
      seed: 0

    python -m rl_zoo3.train --algo ppo --env prox_env/ProxOps-v0 --gym-packages prox_env \\
        -conf configs/agents/ppo.yaml

rl-zoo reads only the env-id section (and passes ``env_kwargs`` to its training envs,
not to its evaluation env). ``policy_kwargs`` is rl-zoo's Python expression; it is
parsed here without ``eval`` (``dict(...)``, lists, numbers, strings and ``nn.<Name>``
activations only). The earlier flat format (``algo:``, ``env_id:``, ``hyperparams:``
at the top level) still loads.

Every value is validated when the file loads, before anything is built, with one line
naming the key and its range (:data:`HYPERPARAMETERS`, :data:`NORMALIZE_KEYS`,
:data:`POLICY_KWARGS`; the env arguments through the env's own schema): a hyperparameter
the SB3 class does not accept, a type it would choke on (``learning_rate: "abc"``) or a
value outside what the algorithm means (``gamma: 2.0``). The file is read with the
bounded YAML loader (:func:`prox_env.scenario.config.load_yaml_file`).
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from prox_env.scenario.validation import ConfigError, boolean, integer, real

#: algorithm -> (module, class): Stable-Baselines3's and sb3-contrib's.
ALGO_CLASSES = {"ppo": ("stable_baselines3", "PPO"), "sac": ("stable_baselines3", "SAC"),
                "tqc": ("sb3_contrib", "TQC"), "crossq": ("sb3_contrib", "CrossQ"),
                # PPO with CAPS smoothness terms in the actor loss (agents/caps.py); saves
                # as a plain PPO model
                "ppo_caps": ("prox_env.agents.caps", "CAPSPPO"),
                # SAC with a demonstration buffer, LayerNorm critics (agents/rlpd.py)
                "rlpd": ("prox_env.agents.rlpd", "RLPD")}
ALGOS = tuple(ALGO_CLASSES)
#: Evaluation rewards of the model-selection callback (``eval_reward``).
EVAL_REWARDS = ("benchmark", "training")
VEC_ENVS = ("native", "subproc", "dummy")
#: The packaged agent configurations (``configs/agents/`` of the repository).
CONFIG_DIR = Path(str(resources.files("prox_env.configs") / "agents"))
# arguments of the SB3 constructors that train() sets itself, not the YAML
RESERVED_HYPERPARAMS = ("policy", "env", "policy_kwargs", "tensorboard_log", "verbose", "seed",
                        "device", "_init_setup_model")
#: Keys of the env-id section that rl-zoo consumes itself (the rest go to the SB3 class).
ZOO_KEYS = ("n_timesteps", "policy", "n_envs", "normalize", "env_kwargs", "policy_kwargs")
#: The section of prox-env train's own settings.
OWN_SECTION = "prox_env"
#: Activation names of the flat format -> torch.nn classes.
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU",
               "silu": "SiLU"}


class AgentConfigError(ConfigError):
    """Invalid agent configuration; the message names the key."""


#: Bounds of the run-level settings. Parallel envs: rows of one native vector env (each
#: row's state and buffers, and a PPO rollout of n_steps x n_envs in memory).
MAX_N_ENVS = 1024
MAX_TIMESTEPS = 10**10
MAX_THREADS = 256
MAX_EVAL_EPISODES = 10_000
#: Seeds are integers in [0, 2**32 - 1] (numpy's and torch's global generators).
MAX_SEED = 2**32 - 1
#: Largest replay buffer (transitions): at ~100 float32 entries a transition of the v1
#: observation, 10 million take ~4 GB.
MAX_BUFFER_SIZE = 10_000_000


def _unit(path, value, lo_open=True):
    return real(path, value, (">" if lo_open else ">=", 0.0), ("<=", 1.0))


def _int(lo, hi):
    return lambda path, value: integer(path, value, lo, hi)


def _pos(hi):
    return lambda path, value: real(path, value, (">", 0.0), ("<=", hi))


def _nonneg(hi):
    return lambda path, value: real(path, value, (">=", 0.0), ("<=", hi))


def _optional(check):
    return lambda path, value: None if value is None else check(path, value)


def _ent_coef(path, value):
    """PPO: a number >= 0; the off-policy algorithms also "auto" or "auto_<initial>"."""
    if isinstance(value, str):
        if value == "auto" or (value.startswith("auto_") and _is_number(value[5:])
                               and float(value[5:]) > 0):
            return value
        raise ConfigError(f"{path} must be a number >= 0, 'auto' or 'auto_<initial value>', "
                          f"got {value!r}")
    return real(path, value, (">=", 0.0), ("<=", 1e3))


def _is_number(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def _train_freq(path, value):
    if isinstance(value, (list, tuple)):
        if len(value) != 2 or value[1] not in ("step", "episode"):
            raise ConfigError(f"{path} must be an integer >= 1 or [N, 'step' | 'episode'], "
                              f"got {value!r}")
        integer(f"{path}[0]", value[0], 1, 10**6)
        return value
    return integer(path, value, 1, 10**6)


def _gradient_steps(path, value):
    if value == -1 and not isinstance(value, bool):
        return value
    return integer(path, value, 1, 10**6)


def _target_entropy(path, value):
    return value if value == "auto" else real(path, value, (">=", -1e6), ("<=", 1e6))


def _plain_mapping(path, value):
    from prox_env.files import shown
    if value is None:
        return value
    if not isinstance(value, dict) or not all(
            isinstance(v, (bool, int, float, str, type(None))) for v in value.values()):
        raise ConfigError(f"{path} must be a mapping of plain values, got {shown(value)}")
    return value


#: Most demonstration datasets an ``rlpd`` config may name.
MAX_DEMO_DATASETS = 64


def _dataset_list(path, value):
    """A list of at most :data:`MAX_DEMO_DATASETS` dataset folders (non-empty strings)."""
    from prox_env.files import shown
    if not isinstance(value, list) or not 1 <= len(value) <= MAX_DEMO_DATASETS or not all(
            isinstance(v, str) and v and len(v) <= 4096 for v in value):
        raise ConfigError(f"{path} must be a list of 1 to {MAX_DEMO_DATASETS} dataset folders, "
                          f"got {shown(value)}")
    return value


def _demo_handover(path, value):
    from .rlpd import DEMO_HANDOVERS
    if value not in DEMO_HANDOVERS:
        raise ConfigError(f"{path} must be one of {', '.join(DEMO_HANDOVERS)}, got {value!r}")
    return value


def _none_only(path, value):
    if value is not None:
        raise ConfigError(f"{path} cannot be set from a config file (only null)")
    return value


#: Every SB3 / sb3-contrib constructor argument a config may set, with its check (the
#: range says what the algorithm means: discount factors in (0, 1], rates > 0, ...).
HYPERPARAMETERS = {
    "learning_rate": _pos(1.0), "gamma": _unit, "gae_lambda": lambda p, v: _unit(p, v, False),
    "clip_range": _pos(10.0), "clip_range_vf": _optional(_pos(1e6)),
    "normalize_advantage": boolean, "ent_coef": _ent_coef, "vf_coef": _nonneg(1e3),
    "max_grad_norm": _pos(1e6), "n_steps": _int(1, 10**7), "batch_size": _int(1, 10**7),
    "n_epochs": _int(1, 10_000), "target_kl": _optional(_pos(1e3)), "use_sde": boolean,
    "sde_sample_freq": _int(-1, 10**7), "stats_window_size": _int(1, 10**6),
    "rollout_buffer_kwargs": _plain_mapping, "replay_buffer_kwargs": _plain_mapping,
    "rollout_buffer_class": _none_only, "replay_buffer_class": _none_only,
    "action_noise": _none_only, "buffer_size": _int(1, MAX_BUFFER_SIZE),
    "learning_starts": _int(0, MAX_TIMESTEPS), "tau": _unit, "train_freq": _train_freq,
    "gradient_steps": _gradient_steps, "optimize_memory_usage": boolean,
    "target_update_interval": _int(1, 10**7), "target_entropy": _target_entropy,
    "use_sde_at_warmup": boolean, "top_quantiles_to_drop_per_net": _int(0, 1000),
    "policy_delay": _int(1, 1000),
    # ppo_caps (agents/caps.py): the CAPS smoothness terms
    "caps_temporal": _nonneg(1e6), "caps_spatial": _nonneg(1e6), "caps_sigma": _pos(1e3),
    "caps_epochs": _int(0, 1000),
    # rlpd (agents/rlpd.py): the demonstration buffer and its schedule
    "demo_datasets": _dataset_list, "demo_ratio": _unit, "critic_subset": _optional(_int(1, 16)),
    "offline_steps": _int(0, 10**8), "actor_delay_steps": _int(0, 10**8),
    "bc_weight": _nonneg(1e6), "random_warmup": boolean, "demo_handover": _demo_handover,
}
#: VecNormalize's arguments a config's ``normalize`` may set.
NORMALIZE_KEYS = {"norm_obs": boolean, "norm_reward": boolean, "clip_obs": _pos(1e6),
                  "clip_reward": _pos(1e6), "gamma": _unit, "epsilon": _pos(1.0)}
#: Largest layer and number of layers of ``policy_kwargs.net_arch``.
MAX_LAYER, MAX_LAYERS = 4096, 16


def _net_arch(path, value):
    from prox_env.files import shown

    def layers(p, v):
        if not isinstance(v, list) or len(v) > MAX_LAYERS:
            raise ConfigError(f"{p} must be a list of at most {MAX_LAYERS} layer sizes, got "
                              f"{shown(v)}")
        for i, n in enumerate(v):
            integer(f"{p}[{i}]", n, 1, MAX_LAYER)
    if isinstance(value, dict):
        for key, v in value.items():
            if key not in ("pi", "vf", "qf"):
                raise ConfigError(f"{path} keys must be pi, vf or qf, got {key!r}")
            layers(f"{path}.{key}", v)
    else:
        layers(path, value)
    return value


def _activation_name(path, value):
    from torch.nn.modules import activation
    name = ACTIVATIONS.get(value, value) if isinstance(value, str) else value
    if name not in activation.__all__:
        raise ConfigError(f"{path} must be a torch.nn activation (e.g. nn.Tanh, nn.ReLU), got "
                          f"{value!r}")
    return value


#: ``policy_kwargs`` a config may set, with their checks (other keys are refused).
POLICY_KWARGS = {"net_arch": _net_arch, "activation_fn": _activation_name,
                 "log_std_init": lambda p, v: real(p, v, (">=", -20.0), ("<=", 5.0)),
                 "ortho_init": boolean, "use_sde": boolean, "full_std": boolean,
                 "use_expln": boolean, "squash_output": boolean,
                 "share_features_extractor": boolean, "n_critics": _int(1, 16),
                 "n_quantiles": _int(1, 1000), "clip_mean": _pos(1e3),
                 "normalize_images": boolean, "optimizer_kwargs": _plain_mapping,
                 "batch_norm": boolean, "batch_norm_momentum": _unit,
                 "batch_norm_eps": _pos(1.0), "renorm_warmup_steps": _int(0, 10**9),
                 "critic_layer_norm": boolean}


@dataclass(frozen=True)
class AgentConfig:
    """One training run's configuration (both file formats load into it)."""

    #: SB3 algorithm.
    algo: str
    #: Training env id (randomised episodes).
    env_id: str = "prox_env/ProxOps-v0"
    #: Keyword arguments of the training env (``EnvOptions`` fields).
    env_kwargs: dict = field(default_factory=dict)
    #: Total environment steps.
    n_timesteps: int = 1_000_000
    #: Parallel envs (rows of the native vector env).
    n_envs: int = 8
    #: native (the batched compiled env), subproc or dummy.
    vec_env: str = "native"
    #: VecNormalize keyword arguments, or false.
    normalize: Any = field(default_factory=lambda: {"norm_obs": True, "norm_reward": True})
    #: SB3 policy class name.
    policy: str = "MlpPolicy"
    #: Policy keyword arguments; ``activation_fn`` a torch.nn class name.
    policy_kwargs: dict = field(default_factory=dict)
    #: Every other constructor argument of the SB3 class.
    hyperparams: dict = field(default_factory=dict)
    #: Env the evaluation callback selects the best model on.
    eval_env_id: str = "prox_env/ProxOpsPaper-v0"
    #: Timesteps between evaluations.
    eval_freq: int = 100_000
    #: Episodes per evaluation.
    eval_episodes: int = 1
    #: Seed of the selection episodes (the same at every evaluation; keep it disjoint
    #: from the leaderboard's seeds 0-99 and any held-out test seeds).
    eval_seed: int = 1_000_000
    #: Reward the evaluation callback ranks models by: "benchmark" (the default reward,
    #: what the leaderboard scores) or "training" (with the config's training terms).
    eval_reward: str = "benchmark"
    #: Timesteps between checkpoints.
    checkpoint_freq: int = 500_000
    #: torch threads of the training process.
    torch_threads: int = 1
    #: Seed of the run (envs, torch, numpy).
    seed: int = 0
    #: Save an off-policy agent's replay buffer with every checkpoint (and on Ctrl-C), so
    #: a resumed run continues with it; None: as the resumed run did (off at the start).
    save_replay_buffer: bool | None = None
    #: Variants of the training env: a list of ``env_kwargs`` overlays (deep-merged), one
    #: vector env (native, or ``vec_env``'s SB3 one) of ``n_envs / len(env_variants)`` rows
    #: each, stepped as one VecEnv (e.g. several flight times t_f and leader rates); empty:
    #: one env of ``env_kwargs``.
    env_variants: list = field(default_factory=list)
    #: Warm start from demonstrations before the first step (agents/warmstart.py):
    #: ``{datasets: [Minari dataset folders], epochs, batch_size, learning_rate,
    #: value: true|false}``; None: none.
    warm_start: dict | None = None
    #: The native vector env's numba threads (``parallel`` of the vector env): None its
    #: default (threads), false one thread. Measured on the shared 2-core machine under load
    #: (16 rows of the guidance env): 285 steps/s with threads, 2,160 with one; the rows and
    #: their numbers are the same either way.
    env_parallel: bool | None = None
    #: Guidance env only: the folder of a capture agent (a shipped or run folder of an agent
    #: of the env's residual law, e.g. ``agents/models/residual``) that flies every episode
    #: from the capture on inside the step that reaches it, so the trained policy flies the
    #: approach alone and the hand-over transition carries the discounted return of the rest
    #: (an option / semi-MDP step: :class:`~prox_env.agents.rlpd.CaptureOption`); needs
    #: ``vec_env: dummy``. None: the policy flies the whole episode.
    capture_option: str | None = None
    #: A run or model folder whose actor (and observation statistics) the new model starts
    #: from instead of a random one (an off-policy algorithm with the same actor layout:
    #: :func:`~prox_env.agents.rlpd.init_actor_from`); None: none.
    init_actor: str | None = None

    @property
    def normalizes(self) -> bool:
        """Whether training wraps the env in VecNormalize (``normalize`` is a mapping,
        possibly empty for VecNormalize's defaults, as rl-zoo's ``normalize: true``)."""
        return self.normalize not in (False, None)

    def __post_init__(self):
        if self.algo not in ALGOS:
            raise AgentConfigError(f"algo: unknown algorithm {self.algo!r}; choose one of "
                                   f"{', '.join(ALGOS)}")
        if self.eval_reward not in EVAL_REWARDS:
            raise AgentConfigError(f"eval_reward must be one of {', '.join(EVAL_REWARDS)}, "
                                   f"got {self.eval_reward!r}")
        if self.vec_env not in VEC_ENVS:
            raise AgentConfigError(f"vec_env must be one of {', '.join(VEC_ENVS)}, "
                                   f"got {self.vec_env!r}")
        for key, hi in (("n_timesteps", MAX_TIMESTEPS), ("n_envs", MAX_N_ENVS),
                        ("eval_freq", MAX_TIMESTEPS), ("eval_episodes", MAX_EVAL_EPISODES),
                        ("checkpoint_freq", MAX_TIMESTEPS), ("torch_threads", MAX_THREADS),
                        ("eval_seed", MAX_SEED)):
            _as_config_error(integer, key, getattr(self, key), 1, hi)
        _as_config_error(integer, "seed", self.seed, 0, MAX_SEED)
        if self.save_replay_buffer not in (None, True, False):
            raise AgentConfigError(f"save_replay_buffer must be true, false or null, "
                                   f"got {self.save_replay_buffer!r}")
        for key in ("env_id", "eval_env_id", "policy"):
            if not isinstance(getattr(self, key), str) or not getattr(self, key):
                raise AgentConfigError(f"{key} must be a non-empty string, "
                                       f"got {getattr(self, key)!r}")
        for key in ("env_kwargs", "policy_kwargs", "hyperparams"):
            if not isinstance(getattr(self, key), dict):
                raise AgentConfigError(f"{key} must be a mapping, got {getattr(self, key)!r}")
        if not isinstance(self.env_variants, list) or not all(
                isinstance(v, dict) for v in self.env_variants):
            raise AgentConfigError(f"env_variants must be a list of env_kwargs mappings, "
                                   f"got {self.env_variants!r}")
        if self.env_variants and self.n_envs % len(self.env_variants):
            raise AgentConfigError(f"n_envs ({self.n_envs}) must be a multiple of the number "
                                   f"of env_variants ({len(self.env_variants)})")
        if self.env_parallel not in (None, True, False):
            raise AgentConfigError(f"env_parallel must be true, false or null, got "
                                   f"{self.env_parallel!r}")
        if self.warm_start is not None:
            from .warmstart import check_warm_start
            check_warm_start(self.warm_start)
        for key in ("capture_option", "init_actor"):
            value = getattr(self, key)
            if value is not None and (not isinstance(value, str) or not value.strip()):
                raise AgentConfigError(f"{key} must be null or a folder, got {value!r}")
        if self.init_actor is not None and self.warm_start is not None:
            raise AgentConfigError("init_actor and warm_start both set the starting actor: "
                                   "set one of them")
        if self.capture_option is not None and self.vec_env != "dummy":
            raise AgentConfigError(f"capture_option needs vec_env: dummy (it steps each env "
                                   f"alone), got vec_env {self.vec_env!r}")
        if self.normalize not in (False, None) and not isinstance(self.normalize, dict):
            raise AgentConfigError(f"normalize must be a mapping of VecNormalize arguments "
                                   f"or false, got {self.normalize!r}")
        for key, value in (self.normalize or {}).items():
            if key not in NORMALIZE_KEYS:
                raise AgentConfigError(f"normalize.{key} is not a VecNormalize argument; "
                                       f"allowed: {', '.join(NORMALIZE_KEYS)}")
            _as_config_error(NORMALIZE_KEYS[key], f"normalize.{key}", value)
        for key, value in self.policy_kwargs.items():
            if key not in POLICY_KWARGS:
                raise AgentConfigError(f"policy_kwargs.{key} cannot be set from a config; "
                                       f"allowed: {', '.join(POLICY_KWARGS)}")
            _as_config_error(POLICY_KWARGS[key], f"policy_kwargs.{key}", value)
        check_hyperparams(self.algo, self.hyperparams)
        for key, value in self.hyperparams.items():
            _as_config_error(HYPERPARAMETERS[key], key, value)
        if self.algo in ("ppo", "ppo_caps"):
            if isinstance(self.hyperparams.get("ent_coef"), str):
                raise AgentConfigError(f"ent_coef must be a number >= 0 for PPO, got "
                                       f"{self.hyperparams['ent_coef']!r}")
            n_steps = self.hyperparams.get("n_steps", 2048)
            if n_steps * self.n_envs < 2:
                raise AgentConfigError(f"n_steps x n_envs must be > 1 (PPO's advantage "
                                       f"normalisation), got {n_steps} x {self.n_envs}")
        self._check_envs()

    def _check_envs(self) -> None:
        """The env ids must be prox_env's and ``env_kwargs`` valid env arguments."""
        from prox_env.envs.env_setup import EnvOptions, make_setup

        from .envs import check_task_id
        import gymnasium as gym
        for key in ("env_id", "eval_env_id"):
            _as_config_error(check_task_id, getattr(self, key), key)
        from gymnasium.envs.registration import load_env_creator

        from prox_env.scenario.config import deep_merge
        spec = gym.spec(self.env_id)  # a prox_env id (check_task_id): its own entry point
        # the env class's translation of its arguments (the residual and guidance envs add
        # their base law and defaults), else the arguments are the env options
        env_options = getattr(load_env_creator(spec.entry_point), "env_options", dict)
        for i, variant in enumerate([{}, *self.env_variants]):
            what = "env_kwargs" if i == 0 else f"env_variants[{i - 1}]"
            try:
                make_setup(EnvOptions.from_kwargs(env_options(
                    {**spec.kwargs, **deep_merge(self.env_kwargs, variant)})))
            except (ValueError, TypeError) as exc:
                raise AgentConfigError(f"{what}: {exc}") from None

    def to_dict(self) -> dict:
        """Every field as plain data."""
        return dataclasses.asdict(self)

    def to_zoo(self) -> dict:
        """The configuration in the zoo format of this module (what ``config.yaml`` of a
        run holds; ``load_agent_config`` reads it back)."""
        section = {"n_timesteps": self.n_timesteps, "policy": self.policy, "n_envs": self.n_envs,
                   "normalize": self.normalize if self.normalizes else False,
                   "env_kwargs": self.env_kwargs}
        if self.policy_kwargs:
            section["policy_kwargs"] = format_policy_kwargs(self.policy_kwargs)
        section.update(self.hyperparams)
        own = {k: getattr(self, k) for k in ("algo", "vec_env", "eval_env_id", "eval_freq",
                                             "eval_episodes", "eval_seed", "eval_reward",
                                             "checkpoint_freq", "torch_threads", "seed",
                                             "save_replay_buffer")}
        if self.env_variants:
            own["env_variants"] = self.env_variants
        if self.warm_start is not None:
            own["warm_start"] = self.warm_start
        if self.env_parallel is not None:
            own["env_parallel"] = self.env_parallel
        for key in ("capture_option", "init_actor"):
            if getattr(self, key) is not None:
                own[key] = getattr(self, key)
        return {self.env_id: section, OWN_SECTION: own}


def algo_class(algo: str):
    """The SB3 class of ``algo`` (imports SB3 lazily)."""
    if algo not in ALGOS:
        raise AgentConfigError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    from prox_env.extras import require
    module, name = ALGO_CLASSES[algo]
    return getattr(require(module, f"the {algo.upper()} agent"), name)


def constructor_parameters(cls) -> dict:
    """The named constructor arguments of ``cls``, with those of its bases where a
    constructor passes ``**kwargs`` on (a subclass of an SB3 algorithm: ``ppo_caps``,
    ``rlpd``)."""
    params = {}
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        sig = inspect.signature(vars(klass)["__init__"]).parameters
        params.update({k: v for k, v in sig.items() if k not in params and v.kind not in (
            inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)})
        if not any(v.kind is inspect.Parameter.VAR_KEYWORD for v in sig.values()):
            break
    return params


def check_hyperparams(algo: str, hyperparams: dict) -> None:
    """Every key must be an argument of the SB3 class's constructor."""
    params = constructor_parameters(algo_class(algo))
    allowed = sorted(k for k in params if k not in RESERVED_HYPERPARAMS and k != "self")
    for key in hyperparams:
        if key in RESERVED_HYPERPARAMS:
            raise AgentConfigError(f"hyperparams.{key} is set by prox-env train itself; "
                                   f"remove it from the config")
        if key not in params:
            raise AgentConfigError(f"hyperparams.{key} is not an argument of "
                                   f"{'.'.join(ALGO_CLASSES[algo])}; allowed: "
                                   f"{', '.join(allowed)}")
        if key not in HYPERPARAMETERS:
            raise AgentConfigError(f"hyperparams.{key} cannot be set from a config (no check "
                                   f"for it); allowed: "
                                   f"{', '.join(k for k in allowed if k in HYPERPARAMETERS)}")


def _as_config_error(check, path, value, *args):
    """``check(path, value, *args)`` with its ConfigError as an AgentConfigError."""
    try:
        return check(path, value, *args)
    except AgentConfigError:
        raise
    except ConfigError as exc:
        raise AgentConfigError(str(exc)) from None


# --------------------------------------------------------------------------------------
# policy_kwargs: rl-zoo's expression string <-> a plain dict
# --------------------------------------------------------------------------------------


def parse_policy_kwargs(text: str) -> dict:
    """A dict from rl-zoo's ``policy_kwargs`` expression, e.g.
    ``"dict(net_arch=dict(pi=[64], vf=[64]), activation_fn=nn.Tanh, log_std_init=-1.0)"``,
    without ``eval``: only ``dict(...)`` calls, ``{...}`` literals, lists, tuples,
    numbers, strings, True/False/None and ``nn.<Name>`` (kept as the name ``"<Name>"``)."""
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise AgentConfigError(f"policy_kwargs is not a Python expression: {exc.msg}") from None
    value = _literal(tree.body, text)
    if not isinstance(value, dict):
        raise AgentConfigError(f"policy_kwargs must be a dict(...) expression, got {text!r}")
    return value


def _literal(node, text):
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, str, bool,
                                                                  type(None))):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        value = _literal(node.operand, text)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return -value
    if isinstance(node, (ast.List, ast.Tuple)):
        return [_literal(e, text) for e in node.elts]
    if isinstance(node, ast.Dict):
        return {_literal(k, text): _literal(v, text) for k, v in zip(node.keys, node.values)}
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" \
            and not node.args:
        return {kw.arg: _literal(kw.value, text) for kw in node.keywords}
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
            and node.value.id in ("nn", "th.nn"):
        return node.attr
    raise AgentConfigError(f"policy_kwargs: unsupported expression {ast.unparse(node)!r} in "
                           f"{text!r} (allowed: dict(...), lists, numbers, strings, nn.<Name>)")


def format_policy_kwargs(kwargs: dict) -> str:
    """rl-zoo's expression string of a policy_kwargs dict (inverse of
    :func:`parse_policy_kwargs`; activations as ``nn.<Name>``)."""
    def fmt(key, value):
        if key == "activation_fn" and isinstance(value, str):
            return f"nn.{ACTIVATIONS.get(value, value)}"
        if isinstance(value, dict):
            return "dict(" + ", ".join(f"{k}={fmt(k, v)}" for k, v in value.items()) + ")"
        if isinstance(value, (list, tuple)):
            return "[" + ", ".join(fmt(None, v) for v in value) + "]"
        return repr(value)
    return fmt(None, dict(kwargs))


def resolve_policy_kwargs(policy_kwargs: dict) -> dict:
    """Policy kwargs -> SB3's (an activation name, ``Tanh`` or the flat format's
    ``tanh``, -> the torch.nn class)."""
    out = dict(policy_kwargs)
    if "activation_fn" in out and isinstance(out["activation_fn"], str):
        import torch.nn
        name = out["activation_fn"]
        cls_name = ACTIVATIONS.get(name, name)
        if not isinstance(getattr(torch.nn, cls_name, None), type):
            raise AgentConfigError(f"policy_kwargs.activation_fn must be a torch.nn activation "
                                   f"(e.g. nn.Tanh, nn.ReLU), got {name!r}")
        out["activation_fn"] = getattr(torch.nn, cls_name)
    return out


# --------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------


def default_config_path(name: str) -> Path:
    """The packaged config ``configs/agents/<name>.yaml``."""
    return CONFIG_DIR / f"{name}.yaml"


def packaged_configs() -> list[str]:
    """Names of the packaged agent configs."""
    return sorted(p.stem for p in CONFIG_DIR.glob("*.yaml"))


def _from_zoo(data: dict, path: Path) -> dict:
    """AgentConfig keyword arguments of the zoo format."""
    env_ids = [k for k in data if k != OWN_SECTION]
    if len(env_ids) != 1:
        raise AgentConfigError(f"{path}: expected one env-id section (rl-zoo's format) beside "
                               f"'{OWN_SECTION}', got {env_ids or 'none'}")
    env_id = env_ids[0]
    section = data[env_id]
    own = data.get(OWN_SECTION) or {}
    if not isinstance(section, dict) or not isinstance(own, dict):
        raise AgentConfigError(f"{path}: the sections '{env_id}' and '{OWN_SECTION}' must be "
                               f"mappings")
    allowed_own = {f.name for f in dataclasses.fields(AgentConfig)} - set(ZOO_KEYS) \
        - {"env_id", "hyperparams"}
    for key in own:
        if key not in allowed_own:
            raise AgentConfigError(f"{path}: unknown key '{OWN_SECTION}.{key}'; allowed: "
                                   f"{', '.join(sorted(allowed_own))}")
    kwargs = dict(own, env_id=env_id)
    section = dict(section)
    for key in ZOO_KEYS:
        if key in section:
            kwargs[key] = section.pop(key)
    if isinstance(kwargs.get("policy_kwargs"), str):
        kwargs["policy_kwargs"] = parse_policy_kwargs(kwargs["policy_kwargs"])
    if kwargs.get("normalize") is True:
        kwargs["normalize"] = {}  # rl-zoo's true: VecNormalize's defaults
    if isinstance(kwargs.get("normalize"), str):
        kwargs["normalize"] = parse_policy_kwargs(kwargs["normalize"])
    kwargs["hyperparams"] = section
    return kwargs


def load_agent_config(path=None, *, algo: str | None = None) -> AgentConfig:
    """Load ``path`` (default: the packaged ``configs/agents/<algo>.yaml``) into an
    :class:`AgentConfig`; either file format (module docstring)."""
    from prox_env.scenario.config import load_yaml_file

    if algo is not None and algo not in ALGOS:
        raise AgentConfigError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    if path is None:
        if algo is None:
            raise AgentConfigError("give a config path or an algorithm")
        path = default_config_path(algo)
    path = Path(path)
    if not path.is_file() and path.suffix == "" and "/" not in str(path) \
            and default_config_path(str(path)).is_file():
        path = default_config_path(str(path))  # a packaged config by name: --config residual
    if not path.is_file():
        raise AgentConfigError(f"agent config not found: {path} (packaged: "
                               f"{', '.join(packaged_configs())})")
    try:
        data = load_yaml_file(path)
    except ConfigError as exc:
        raise AgentConfigError(str(exc)) from None
    if data is None:
        raise AgentConfigError(f"{path}: the file is empty; see configs/agents/ppo.yaml")
    if not isinstance(data, dict):
        raise AgentConfigError(f"{path}: top level must be a mapping")
    if "algo" in data or "hyperparams" in data:  # the earlier flat format
        kwargs = dict(data)
        allowed = {f.name for f in dataclasses.fields(AgentConfig)}
        for key in kwargs:
            if key not in allowed:
                raise AgentConfigError(f"{path}: unknown key {key!r}; allowed: "
                                       f"{', '.join(sorted(allowed))}")
    else:
        kwargs = _from_zoo(data, path)
    if algo is not None:
        if kwargs.get("algo", algo) != algo:
            raise AgentConfigError(f"{path} is a {kwargs['algo']!r} config, not {algo!r}")
        kwargs["algo"] = algo
    if "algo" not in kwargs:
        raise AgentConfigError(f"{path}: no algorithm: set '{OWN_SECTION}.algo'")
    try:
        return AgentConfig(**kwargs)
    except AgentConfigError as exc:
        raise AgentConfigError(f"{path}: {exc}") from None
    except TypeError as exc:
        raise AgentConfigError(f"{path}: {exc}") from None
