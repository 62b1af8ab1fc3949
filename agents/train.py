"""Train a PPO or SAC agent on prox_env.

    prox-env train --algo ppo [--config configs/agents/ppo.yaml] [--timesteps N]
                   [--seed S] [--n-envs K] [--out DIR] [--resume DIR_OR_ZIP]

Output directory layout (one run)::

    DIR/model.zip             final model
    DIR/vecnormalize.pkl      observation / reward normalisation statistics
    DIR/config.yaml           the resolved configuration (what actually ran)
    DIR/env_spec.json         env id, observation layout and spaces (checked on load)
    DIR/best/best_model.zip   best model on the evaluation env (+ best/vecnormalize.pkl)
    DIR/checkpoints/          periodic checkpoints (+ their normalisation stats)
    DIR/eval/evaluations.npz  evaluation history;  DIR/training_curve.png
    DIR/tb/                   TensorBoard logs
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import yaml

from .config import AgentConfig, algo_class, load_agent_config, resolve_policy_kwargs
from .envs import env_spec_record, make_eval_env, make_training_env


def _seed_everything(seed: int) -> None:
    import random

    import numpy as np
    import torch
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def _callbacks(cfg: AgentConfig, out: Path, train_env, eval_env):
    from stable_baselines3.common.callbacks import (BaseCallback, CallbackList,
                                                    CheckpointCallback, EvalCallback)

    class SaveNormalizationOnBest(BaseCallback):
        """EvalCallback saves best_model.zip; keep its normalisation stats beside it."""

        def _on_step(self) -> bool:
            if hasattr(train_env, "obs_rms"):
                train_env.save(str(out / "best" / "vecnormalize.pkl"))
            return True

    per_env = max(cfg.n_envs, 1)
    evaluation = EvalCallback(eval_env, callback_on_new_best=SaveNormalizationOnBest(),
                              n_eval_episodes=cfg.eval_episodes,
                              eval_freq=max(cfg.eval_freq // per_env, 1),
                              log_path=str(out / "eval"), best_model_save_path=str(out / "best"),
                              deterministic=True, verbose=0)
    checkpoints = CheckpointCallback(save_freq=max(cfg.checkpoint_freq // per_env, 1),
                                     save_path=str(out / "checkpoints"), name_prefix=cfg.algo,
                                     save_vecnormalize=True)
    return CallbackList([evaluation, checkpoints])


def train(cfg: AgentConfig, out_dir, *, resume=None, progress_bar: bool = True,
          verbose: int = 0):
    """Train according to ``cfg`` into ``out_dir``; returns the trained model."""
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(cfg.torch_threads)
    _seed_everything(cfg.seed)
    train_env = make_training_env(cfg)
    eval_env = make_eval_env(cfg)
    cls = algo_class(cfg.algo)
    if resume is not None:
        from .policies import load_model
        model, stats = load_model(cfg.algo, resume, env=train_env)
        if stats is not None and isinstance(train_env, VecNormalize):
            train_env.obs_rms, train_env.ret_rms = stats.obs_rms, stats.ret_rms
        model.set_env(train_env)
        model.tensorboard_log = str(out / "tb")  # the loaded model points at its old run
    else:
        model = cls(cfg.policy, train_env, policy_kwargs=resolve_policy_kwargs(cfg.policy_kwargs),
                    tensorboard_log=str(out / "tb"), seed=cfg.seed, verbose=verbose,
                    device="cpu", **cfg.hyperparams)
    (out / "config.yaml").write_text(yaml.safe_dump(cfg.to_zoo(), sort_keys=False))
    (out / "env_spec.json").write_text(json.dumps(env_spec_record(cfg.env_id, cfg.env_kwargs),
                                                  indent=2))
    t0 = time.perf_counter()
    model.learn(total_timesteps=cfg.n_timesteps, callback=_callbacks(cfg, out, train_env, eval_env),
                progress_bar=progress_bar, reset_num_timesteps=resume is None,
                tb_log_name=cfg.algo)
    wall = time.perf_counter() - t0
    model.save(str(out / "model.zip"))
    if isinstance(train_env, VecNormalize):
        train_env.save(str(out / "vecnormalize.pkl"))
    summary = {"algo": cfg.algo, "timesteps": int(model.num_timesteps), "wall_time_s": wall,
               "timesteps_per_s": cfg.n_timesteps / wall}
    (out / "training.json").write_text(json.dumps(summary, indent=2))
    from .plots import plot_training_curve
    plot_training_curve(out / "eval" / "evaluations.npz", out / "training_curve.png",
                        title=f"{cfg.algo.upper()} on {cfg.eval_env_id}")
    train_env.close()
    eval_env.close()
    return model


def train_from_cli(algo: str, config=None, timesteps=None, seed=None, n_envs=None, out=None,
                   resume=None, progress_bar=True) -> Path:
    cfg = load_agent_config(config, algo=algo)
    overrides = {k: v for k, v in (("n_timesteps", timesteps), ("seed", seed),
                                   ("n_envs", n_envs)) if v is not None}
    cfg = dataclasses.replace(cfg, **overrides)
    out = Path(out or f"runs/{algo}_seed{cfg.seed}")
    train(cfg, out, resume=resume, progress_bar=progress_bar)
    return out
