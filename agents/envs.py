"""Environments for training and evaluation, and the record that ties a model to
the observation layout it was trained on."""

from __future__ import annotations

import gymnasium as gym

import prox_env  # noqa: F401  (registers the ids)
from prox_env.envs.env_setup import INTERFACE_OPTIONS, fixed_case_kwargs

from .config import AgentConfig


#: The env arguments that make a policy's interface (observation meaning, action path,
#: base controller): a trained model is evaluated on any task with these of its own.
INTERFACE_KEYS = (*INTERFACE_OPTIONS, "base_controller")


def check_task_id(env_id, what: str = "env") -> str:
    """``env_id`` must be a registered prox_env id (``prox_env/ProxOps-v0``, ...): a
    ConfigError naming ``what`` otherwise (another package's env would run ProxOps
    episodes under its name)."""
    from prox_env.files import shown
    from prox_env.scenario.validation import ConfigError
    ids = sorted(k for k in gym.registry if k.startswith("prox_env/"))
    if not isinstance(env_id, str) or env_id not in gym.registry \
            or gym.registry[env_id].namespace != "prox_env":
        raise ConfigError(f"{what} must be a prox_env env id ({', '.join(ids)}), got "
                          f"{shown(env_id)}")
    return env_id


def _prox_env_of(env):
    """The prox_env env (single or native vector) under gym wrappers and SB3 VecEnvs."""
    for _ in range(10):
        if hasattr(env, "setup") and hasattr(env, "options"):
            return env
        if hasattr(env, "venv"):  # SB3 VecEnvWrapper, SB3VecEnv
            env = env.venv
        elif hasattr(env, "envs"):  # DummyVecEnv / SyncVectorEnv
            env = env.envs[0]
        elif hasattr(env, "venvs"):  # ConcatVecEnv (env_variants): the first variant's
            env = env.venvs[0]
        elif hasattr(env, "unwrapped") and env.unwrapped is not env:
            env = env.unwrapped
        else:
            break
    raise ValueError(f"not a prox_env environment: {type(env).__name__}")


def observation_layout_of(env) -> list[str]:
    """The observation layout strings of ``env`` (a model records them)."""
    from prox_env.task import observation
    return list(observation.observation_layout(_prox_env_of(env).options.obs_extra))


def env_spec_record(env_id: str, env_kwargs: dict) -> dict:
    """What a model depends on: the env id, its kwargs, its interface and the spaces'
    layout."""
    env = gym.make(env_id, **env_kwargs)
    record = {"env_id": env_id, "env_kwargs": env_kwargs,
              "interface": interface_kwargs(env_id, env_kwargs),
              "observation_shape": list(env.observation_space.shape),
              "observation_layout": observation_layout_of(env),
              "action_shape": list(env.action_space.shape)}
    env.close()
    return record


def interface_kwargs(env_id: str, env_kwargs: dict) -> dict:
    """The interface arguments (:data:`INTERFACE_KEYS`) given for ``env_id`` (registered or
    in ``env_kwargs``)."""
    merged = {**gym.spec(env_id).kwargs, **env_kwargs}
    return {k: merged[k] for k in INTERFACE_KEYS if k in merged}


def make_task_env(task_env_id: str, task_kwargs: dict | None = None,
                  policy_env_id: str | None = None, interface: dict | None = None):
    """The env a policy is evaluated on: the task of ``task_env_id`` (its registered
    scenario and randomisation, plus ``task_kwargs``) with the policy's own env
    (``policy_env_id``) and ``interface``; without a policy env, ``task_env_id`` itself."""
    env_id, kwargs = task_env_args(task_env_id, task_kwargs, policy_env_id, interface)
    return gym.make(env_id, **kwargs)


def task_env_args(task_env_id: str, task_kwargs: dict | None = None,
                  policy_env_id: str | None = None,
                  interface: dict | None = None) -> tuple[str, dict]:
    """(env id, keyword arguments) of the env :func:`make_task_env` builds: without a
    policy env, ``task_env_id`` and ``task_kwargs``; with one, the policy's env id and the
    task's registered arguments (its interface ones left out), the policy's ``interface``
    and ``task_kwargs`` over them: what a recording of that flight must name to be
    replayed on the same env."""
    if policy_env_id is None:
        return task_env_id, dict(task_kwargs or {})
    task = {k: v for k, v in gym.spec(task_env_id).kwargs.items() if k not in INTERFACE_KEYS}
    return policy_env_id, {**task, **(interface or {}), **(task_kwargs or {})}


#: The task ids of the evaluation commands (for messages).
_TASK_IDS_HINT = "prox_env/ProxOps-v0 or prox_env/ProxOpsPaper-v0"


def make_checked_task_env(task_env_id: str, task_kwargs: dict | None = None,
                          policy_env_id: str | None = None, interface: dict | None = None):
    """:func:`make_task_env`, or a ValueError naming the id (another env, an unknown id) or
    the bad argument."""
    from prox_env.envs.env import ProxOpsEnv
    try:
        gym.spec(task_env_id)
        env = make_task_env(task_env_id, task_kwargs, policy_env_id, interface)
    except gym.error.Error as exc:
        raise ValueError(f"env {task_env_id!r}: {exc}") from None
    except TypeError as exc:  # an unknown env keyword
        raise ValueError(f"env {task_env_id!r}: {exc}") from None
    if not isinstance(env.unwrapped, ProxOpsEnv):
        env.close()
        raise ValueError(f"env {task_env_id!r} is not a prox_env environment; use "
                         f"{_TASK_IDS_HINT}")
    return env


def make_training_env(cfg: AgentConfig):
    """The vectorised training env (native batched env by default), normalised."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    if cfg.vec_env == "native":
        from prox_env.envs.sb3 import make_sb3_vec_env
        threads = {} if cfg.env_parallel is None else {"parallel": cfg.env_parallel}
        if cfg.env_variants:  # one native vector env per variant, stepped as one
            rows = cfg.n_envs // len(cfg.env_variants)
            venv = ConcatVecEnv([make_sb3_vec_env(
                cfg.env_id, num_envs=rows, seed=cfg.seed + j * VARIANT_SEED_STRIDE, **threads,
                **variant_kwargs(cfg.env_kwargs, v)) for j, v in enumerate(cfg.env_variants)])
        else:
            venv = make_sb3_vec_env(cfg.env_id, num_envs=cfg.n_envs, seed=cfg.seed, **threads,
                                    **cfg.env_kwargs)
        venv = VecMonitor(venv)
    else:
        vec_cls = SubprocVecEnv if cfg.vec_env == "subproc" else DummyVecEnv
        option = _option_wrapper(cfg, cfg.hyperparams.get("gamma", 0.99))
        if cfg.env_variants:  # one make_vec_env per variant, stepped as one
            rows = cfg.n_envs // len(cfg.env_variants)
            venv = ConcatVecEnv([make_vec_env(
                importable_id(cfg.env_id), n_envs=rows, seed=cfg.seed + j * VARIANT_SEED_STRIDE,
                vec_env_cls=vec_cls, env_kwargs=variant_kwargs(cfg.env_kwargs, v), **option)
                for j, v in enumerate(cfg.env_variants)])
        else:
            venv = make_vec_env(importable_id(cfg.env_id), n_envs=cfg.n_envs, seed=cfg.seed,
                                vec_env_cls=vec_cls, env_kwargs=cfg.env_kwargs, **option)
    return _normalize(venv, cfg, training=True)


#: Variant j of ``env_variants`` seeds its rows from seed + j * this (row i: + i), so the
#: variants' training episodes never share a seed.
VARIANT_SEED_STRIDE = 100_000


def variant_kwargs(env_kwargs: dict, variant: dict) -> dict:
    """``env_kwargs`` with one ``env_variants`` overlay deep-merged over it."""
    from prox_env.scenario.config import deep_merge
    return deep_merge(env_kwargs, variant)


def ConcatVecEnv(venvs):  # noqa: N802 (a class factory: SB3 is imported lazily)
    """Several SB3 VecEnvs with the same spaces stepped as one (rows in order)."""
    import numpy as np
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    class _Concat(VecEnv):
        """The rows of ``venvs`` one after another."""

        def __init__(self, venvs):
            self.venvs = list(venvs)
            first = self.venvs[0]
            for v in self.venvs[1:]:
                if v.observation_space != first.observation_space \
                        or v.action_space != first.action_space:
                    raise ValueError("env_variants must keep the observation and action spaces")
            self._bounds = np.cumsum([0] + [v.num_envs for v in self.venvs])
            super().__init__(int(self._bounds[-1]), first.observation_space, first.action_space)

        def _split(self, values):
            return [values[a:b] for a, b in zip(self._bounds[:-1], self._bounds[1:])]

        def reset(self):
            """Reset every variant; the observations of all rows."""
            for v, seeds in zip(self.venvs, self._split(self._seeds)):
                if any(s is not None for s in seeds):
                    v.seed(seeds[0])
            obs = np.concatenate([v.reset() for v in self.venvs])
            self.reset_infos = [i for v in self.venvs for i in v.reset_infos]
            self._reset_seeds()
            return obs

        def step_async(self, actions):
            """Hand each variant its rows' actions."""
            for v, a in zip(self.venvs, self._split(actions)):
                v.step_async(a)

        def step_wait(self):
            """Step every variant; SB3's (observations, rewards, dones, infos)."""
            parts = [v.step_wait() for v in self.venvs]
            self.reset_infos = [i for v in self.venvs for i in v.reset_infos]
            return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
                    np.concatenate([p[2] for p in parts]), [i for p in parts for i in p[3]])

        def close(self):
            """Close every variant."""
            for v in self.venvs:
                v.close()

        def _pick(self, indices):
            idx = range(self.num_envs) if indices is None else (
                [indices] if isinstance(indices, int) else list(indices))
            return [(int(np.searchsorted(self._bounds, i, side="right") - 1), i) for i in idx]

        def get_attr(self, attr_name, indices=None):
            """The attribute of the variant of each requested row."""
            return [self.venvs[j].get_attr(attr_name, [i - self._bounds[j]])[0]
                    for j, i in self._pick(indices)]

        def set_attr(self, attr_name, value, indices=None):
            """Set the attribute on every variant holding a requested row."""
            for j in sorted({j for j, _ in self._pick(indices)}):
                self.venvs[j].set_attr(attr_name, value)

        def env_method(self, method_name, *args, indices=None, **kwargs):
            """Call the method on the variant of each requested row."""
            return [self.venvs[j].env_method(method_name, *args, indices=[i - self._bounds[j]],
                                             **kwargs)[0] for j, i in self._pick(indices)]

        def env_is_wrapped(self, wrapper_class, indices=None):
            """Whether each requested row's env is wrapped in ``wrapper_class`` (its
            variant's answer: False for a native vector env)."""
            return [self.venvs[j].env_is_wrapped(wrapper_class, [i - self._bounds[j]])[0]
                    for j, i in self._pick(indices)]

        def get_images(self):
            """Not supported: the vector env does not render."""
            raise NotImplementedError("the vector env does not render")

    return _Concat(venvs)


def is_fixed_case(env_id: str) -> bool:
    """Whether ``env_id`` is registered as a fixed case (no randomisation)."""
    spec = gym.spec(env_id)
    return "randomization" in spec.kwargs and spec.kwargs["randomization"] is None


def importable_id(env_id: str) -> str:
    """``prox_env:<id>``: makes a fresh worker process import prox_env (and register
    its ids) before ``gym.make``, as SubprocVecEnv's workers need."""
    return f"prox_env:{env_id}" if env_id.startswith("prox_env/") else env_id


def _option_wrapper(cfg: AgentConfig, discount: float) -> dict:
    """make_vec_env's ``wrapper_class`` for ``cfg.capture_option`` (the capture phase flown
    by that agent inside one step, returns discounted by ``discount``), or nothing."""
    if cfg.capture_option is None:
        return {}
    from .rlpd import wrap_capture_option
    spec = cfg.capture_option
    return {"wrapper_class": lambda env: wrap_capture_option(env, spec, discount)}


def make_eval_env(cfg: AgentConfig):
    """One evaluation env (``cfg.eval_env_id``) wrapped like the training env (so that
    EvalCallback can sync the normalisation statistics), with frozen statistics and raw
    rewards."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    kwargs = dict(cfg.env_kwargs)
    if is_fixed_case(cfg.eval_env_id):
        kwargs = fixed_case_kwargs(kwargs)
    if cfg.eval_reward == "benchmark":  # rank models by what the leaderboard scores
        kwargs.pop("reward_weights", None)
    if cfg.vec_env == "native":  # VecNormalize(VecMonitor(vector env))
        venv = VecMonitor(DummyVecEnv([lambda: gym.make(cfg.eval_env_id, **kwargs)]))
    else:  # VecNormalize(DummyVecEnv/SubprocVecEnv(Monitor(env)))
        wrap = _option_wrapper(cfg, 1.0).get("wrapper_class", lambda env: env)
        venv = DummyVecEnv([lambda: wrap(Monitor(gym.make(cfg.eval_env_id, **kwargs)))])
    return _normalize(venv, cfg, training=False)


def _normalize(venv, cfg: AgentConfig, training: bool):
    from stable_baselines3.common.vec_env import VecNormalize
    if not cfg.normalizes:
        return venv
    kwargs = dict(cfg.normalize)
    kwargs.setdefault("gamma", cfg.hyperparams.get("gamma", 0.99))  # discount of the returns
    if not training:
        kwargs["norm_reward"] = False
    env = VecNormalize(venv, **kwargs)
    env.training = training
    return env
