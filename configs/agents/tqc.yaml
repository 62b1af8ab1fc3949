# TQC (sb3-contrib) on ProxOps-v1, in rl-baselines3-zoo's format (agents/config.py):
# the off-policy agent. Same env and training reward as ppo_v1.yaml.
#   prox-env train --algo tqc
prox_env/ProxOps-v1:
  n_timesteps: 1500000
  policy: MlpPolicy
  n_envs: 4
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0
    reward_weights:                  # training-only terms; evaluation scores the benchmark reward
      progress: 100.0
      progress_translation_gain: 10.0
      action_rate: 2.0               # L1 rate cost (lower than PPO's 10: the max-entropy
                                     # policy explores with noise the cost would charge)
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2, n_quantiles=25)"
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1                      # every vector step (4 transitions) ...
  gradient_steps: 1                  # ... one gradient step
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
prox_env:
  algo: tqc
  vec_env: native
  eval_env_id: prox_env/ProxOps-v1
  eval_freq: 100000
  eval_episodes: 10
  eval_seed: 1000000
  eval_reward: training
  checkpoint_freq: 500000
  torch_threads: 1
  seed: 7000000                      # training episodes: generators seeded 7,000,000+
  save_replay_buffer: false
