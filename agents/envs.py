"""Environments for training and evaluation, and the record that ties a model to
the observation layout it was trained on."""

from __future__ import annotations

import gymnasium as gym

import prox_env  # noqa: F401  (registers the ids)
from prox_env.env_setup import fixed_case_kwargs

from .config import AgentConfig


def env_spec_record(env_id: str, env_kwargs: dict) -> dict:
    """What a model depends on: the env id, its kwargs and the spaces' layout."""
    from prox_env import observation
    env = gym.make(env_id, **env_kwargs)
    record = {"env_id": env_id, "env_kwargs": env_kwargs,
              "observation_shape": list(env.observation_space.shape),
              "observation_layout": list(observation.OBSERVATION_LAYOUT),
              "action_shape": list(env.action_space.shape)}
    env.close()
    return record


def make_training_env(cfg: AgentConfig):
    """The vectorised training env (native batched env by default), normalised."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    if cfg.vec_env == "native":
        from prox_env.sb3 import make_sb3_vec_env
        venv = make_sb3_vec_env(cfg.env_id, num_envs=cfg.n_envs, seed=cfg.seed, **cfg.env_kwargs)
        venv = VecMonitor(venv)
    else:
        vec_cls = SubprocVecEnv if cfg.vec_env == "subproc" else DummyVecEnv
        venv = make_vec_env(importable_id(cfg.env_id), n_envs=cfg.n_envs, seed=cfg.seed,
                            vec_env_cls=vec_cls, env_kwargs=cfg.env_kwargs)
    return _normalize(venv, cfg, training=True)


def importable_id(env_id: str) -> str:
    """``prox_env:<id>``: makes a fresh worker process import prox_env (and register
    its ids) before ``gym.make``, as SubprocVecEnv's workers need."""
    return f"prox_env:{env_id}" if env_id.startswith("prox_env/") else env_id


def make_eval_env(cfg: AgentConfig):
    """One evaluation env (``cfg.eval_env_id``) wrapped like the training env (so that
    EvalCallback can sync the normalisation statistics), with frozen statistics and raw
    rewards."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    kwargs = fixed_case_kwargs(cfg.env_kwargs)
    if cfg.vec_env == "native":  # VecNormalize(VecMonitor(vector env))
        venv = VecMonitor(DummyVecEnv([lambda: gym.make(cfg.eval_env_id, **kwargs)]))
    else:  # VecNormalize(DummyVecEnv/SubprocVecEnv(Monitor(env)))
        venv = DummyVecEnv([lambda: Monitor(gym.make(cfg.eval_env_id, **kwargs))])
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
