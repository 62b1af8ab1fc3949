"""Agent training configuration: one YAML file per algorithm (rl-baselines3-zoo style).

    algo: ppo                      # ppo | sac
    env_id: prox_env/ProxOps-v0    # training env (randomised episodes)
    env_kwargs: {control_period: 1.0}
    n_timesteps: 3000000
    n_envs: 16
    vec_env: native                # native (batched env) | subproc | dummy
    normalize: {norm_obs: true, norm_reward: true}   # VecNormalize kwargs, or false
    policy: MlpPolicy
    policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
    hyperparams: {learning_rate: 3.0e-4, n_steps: 256, ...}  # passed to the SB3 class
    eval_env_id: prox_env/ProxOpsPaper-v0
    eval_freq: 100000              # timesteps between evaluations
    eval_episodes: 1
    checkpoint_freq: 500000        # timesteps between checkpoints
    torch_threads: 1
    seed: 0

Unknown keys, and hyperparameters the SB3 class does not accept, fail at load
with a message naming the key.
"""

from __future__ import annotations

import dataclasses
import inspect
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

ALGOS = ("ppo", "sac")
VEC_ENVS = ("native", "subproc", "dummy")
#: The packaged agent configurations (``configs/agents/`` of the repository).
CONFIG_DIR = Path(str(resources.files("prox_env.configs") / "agents"))
# arguments of the SB3 constructors that train() sets itself, not the YAML
RESERVED_HYPERPARAMS = ("policy", "env", "policy_kwargs", "tensorboard_log", "verbose", "seed",
                        "device", "_init_setup_model")
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU",
               "silu": "SiLU"}


class AgentConfigError(ValueError):
    """Invalid agent configuration; the message names the key."""


@dataclass(frozen=True)
class AgentConfig:
    algo: str
    env_id: str = "prox_env/ProxOps-v0"
    env_kwargs: dict = field(default_factory=dict)
    n_timesteps: int = 1_000_000
    n_envs: int = 8
    vec_env: str = "native"
    normalize: Any = field(default_factory=lambda: {"norm_obs": True, "norm_reward": True})
    policy: str = "MlpPolicy"
    policy_kwargs: dict = field(default_factory=dict)
    hyperparams: dict = field(default_factory=dict)
    eval_env_id: str = "prox_env/ProxOpsPaper-v0"
    eval_freq: int = 100_000
    eval_episodes: int = 1
    checkpoint_freq: int = 500_000
    torch_threads: int = 1
    seed: int = 0

    def __post_init__(self):
        if self.algo not in ALGOS:
            raise AgentConfigError(f"algo: unknown algorithm {self.algo!r}; choose one of "
                                   f"{', '.join(ALGOS)}")
        if self.vec_env not in VEC_ENVS:
            raise AgentConfigError(f"vec_env must be one of {', '.join(VEC_ENVS)}, "
                                   f"got {self.vec_env!r}")
        for key in ("n_timesteps", "n_envs", "eval_freq", "eval_episodes", "checkpoint_freq",
                    "torch_threads"):
            value = getattr(self, key)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise AgentConfigError(f"{key} must be an integer >= 1, got {value!r}")
        if self.normalize not in (False, None) and not isinstance(self.normalize, dict):
            raise AgentConfigError(f"normalize must be a mapping of VecNormalize arguments "
                                   f"or false, got {self.normalize!r}")
        check_hyperparams(self.algo, self.hyperparams)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def algo_class(algo: str):
    """The SB3 class of ``algo`` (imports SB3 lazily)."""
    if algo not in ALGOS:
        raise AgentConfigError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    from prox_env.extras import require
    stable_baselines3 = require("stable_baselines3", f"the {algo.upper()} agent")
    return getattr(stable_baselines3, algo.upper())


def check_hyperparams(algo: str, hyperparams: dict) -> None:
    """Every key must be an argument of the SB3 class's constructor."""
    params = inspect.signature(algo_class(algo).__init__).parameters
    allowed = sorted(k for k in params if k not in RESERVED_HYPERPARAMS and k != "self")
    for key in hyperparams:
        if key in RESERVED_HYPERPARAMS:
            raise AgentConfigError(f"hyperparams.{key} is set by prox-env train itself; "
                                   f"remove it from the config")
        if key not in params:
            raise AgentConfigError(f"hyperparams.{key} is not an argument of "
                                   f"stable_baselines3.{algo.upper()}; allowed: "
                                   f"{', '.join(allowed)}")


def default_config_path(algo: str) -> Path:
    return CONFIG_DIR / f"{algo}.yaml"


def load_agent_config(path=None, *, algo: str | None = None) -> AgentConfig:
    """Load ``path`` (default ``configs/agents/<algo>.yaml``) into an :class:`AgentConfig`."""
    if algo is not None and algo not in ALGOS:
        raise AgentConfigError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    if path is None:
        if algo is None:
            raise AgentConfigError("give a config path or an algorithm")
        path = default_config_path(algo)
    path = Path(path)
    if not path.is_file():
        raise AgentConfigError(f"agent config not found: {path}")
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict):
        raise AgentConfigError(f"{path}: top level must be a mapping")
    if algo is not None:
        if data.get("algo", algo) != algo:
            raise AgentConfigError(f"{path} is a {data['algo']!r} config, not {algo!r}")
        data["algo"] = algo
    allowed = {f.name for f in dataclasses.fields(AgentConfig)}
    for key in data:
        if key not in allowed:
            raise AgentConfigError(f"{path}: unknown key {key!r}; allowed: "
                                   f"{', '.join(sorted(allowed))}")
    try:
        return AgentConfig(**data)
    except AgentConfigError as exc:
        raise AgentConfigError(f"{path}: {exc}") from None
    except TypeError as exc:
        raise AgentConfigError(f"{path}: {exc}") from None


def resolve_policy_kwargs(policy_kwargs: dict) -> dict:
    """YAML-friendly policy kwargs -> SB3's (activation names -> torch classes)."""
    out = dict(policy_kwargs)
    if "activation_fn" in out and isinstance(out["activation_fn"], str):
        import torch.nn
        name = out["activation_fn"]
        if name not in ACTIVATIONS:
            raise AgentConfigError(f"policy_kwargs.activation_fn must be one of "
                                   f"{', '.join(ACTIVATIONS)}, got {name!r}")
        out["activation_fn"] = getattr(torch.nn, ACTIVATIONS[name])
    return out
