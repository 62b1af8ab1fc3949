# Residual PPO on AVFTC (rl-baselines3-zoo's format, agents/config.py): the policy adds
# 0.2 x its low-pass filtered action to AVFTC's command (prox_env/ProxOpsResidual-v1).
#   prox-env train --algo ppo --config residual
prox_env/ProxOpsResidual-v1:
  n_timesteps: 3000000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0
    reward_weights:                  # training-only terms; evaluation scores the benchmark reward
      action_rate: 2.0               # L1 cost of the residual's change per step (smoothness)
      fuel: 3.0                      # cost of the applied force's magnitude (Δv)
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh, log_std_init=-1.0)"
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
prox_env:
  algo: ppo
  vec_env: native
  eval_env_id: prox_env/ProxOpsResidual-v1   # randomised selection episodes ...
  eval_freq: 100000
  eval_episodes: 10
  eval_seed: 1000000                 # ... seeds 1,000,000-1,000,009 (the leaderboard: 0-99)
  eval_reward: training              # rank by the training reward (accuracy, fuel, smoothness)
  checkpoint_freq: 500000
  torch_threads: 1
  seed: 7000000                      # training episodes: generators seeded 7,000,000+ (disjoint from any evaluation)
