"""Warm start for a pure-RL PPO on ``prox_env/ProxOps-v1`` from a v0 PPO agent.

    python tools/warm_start_v1.py agents/models/ppo_v0 runs/warm_v1

The v1 observation is the v0 one followed by the 6 action-filter states. The new
policy copies the v0 weights, the first layers padded with zero columns for the new
inputs (so it starts as the v0 policy, ignoring them); its normalisation statistics
copy v0's, the new entries at mean 0, variance 0.25 (the filter state lies in [-1, 1]).
The result is a model folder that ``prox-env train --resume`` continues::

    prox-env train --algo ppo --config ppo_v1_finetune --resume runs/warm_v1 --out runs/ppo_v1

The network and PPO settings are read from the config (``--config``, default
``ppo_v1_finetune``), so the warm start and the fine-tuning agree.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def warm_start(source, dest, config: str = "ppo_v1_finetune") -> Path:
    """Write ``dest/model.zip`` with its statistics (``vecnormalize.json`` and ``.pkl``)
    and policy files (module docstring); the source is read without unpickling."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import prox_env  # noqa: F401  (registers the ids)
    from prox_env.agents.config import load_agent_config, resolve_policy_kwargs
    from prox_env.agents.serialization import find_stats, load_sb3_zip, load_stats
    from prox_env.agents.train import save_model_files

    source, dest = Path(source), Path(dest)
    if dest.exists():
        raise SystemExit(f"error: {dest} exists; pick a new folder")
    cfg = load_agent_config(config, algo="ppo")
    src = load_sb3_zip(PPO, source / "model.zip", device="cpu")
    src_stats = load_stats(find_stats(source))
    env = DummyVecEnv([lambda: gym.make(cfg.env_id, **cfg.env_kwargs)])
    new_inputs = env.observation_space.shape[0] - src.observation_space.shape[0]
    if new_inputs < 0:
        raise SystemExit(f"error: {source} observes more than {cfg.env_id}")
    dst = PPO(cfg.policy, env, policy_kwargs=resolve_policy_kwargs(cfg.policy_kwargs),
              device="cpu", seed=cfg.seed, **cfg.hyperparams)
    state_src, state_dst = src.policy.state_dict(), dst.policy.state_dict()
    for key, value in state_src.items():
        if state_dst[key].shape == value.shape:
            state_dst[key] = value.clone()
        else:  # a first layer: (width, n_v0) -> (width, n_v0 + new_inputs)
            padded = torch.zeros_like(state_dst[key])
            padded[:, :value.shape[1]] = value
            state_dst[key] = padded
    dst.policy.load_state_dict(state_dst)
    dst.num_timesteps = 0
    stats = VecNormalize(env, norm_obs=True, norm_reward=False,
                         clip_obs=src_stats.clip_obs, gamma=cfg.hyperparams.get("gamma", 0.99))
    stats.obs_rms.mean = np.r_[src_stats.obs_mean, np.zeros(new_inputs)]
    stats.obs_rms.var = np.r_[src_stats.obs_var, np.full(new_inputs, 0.25)]
    stats.obs_rms.count = src_stats.obs_count
    save_model_files(dst, stats, dest, "model.zip", "vecnormalize", "ppo", policy=True)
    return dest


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", help="a v0 PPO model folder (model.zip and its statistics)")
    parser.add_argument("dest", help="a new folder for the warm-start model")
    parser.add_argument("--config", default="ppo_v1_finetune")
    args = parser.parse_args(argv)
    print(f"warm start in {warm_start(args.source, args.dest, args.config)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
