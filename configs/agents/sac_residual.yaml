# Residual SAC on AVFTC (rl-baselines3-zoo's format, agents/config.py): the off-policy
# counterpart of residual.yaml: SAC adds 0.2 x its low-pass filtered action to AVFTC's
# command (prox_env/ProxOpsResidual-v1, the base law clipped to the actuator limits).
#   prox-env train --algo sac --config sac_residual
# Measured, not shipped: with these settings SAC's selection return went -1472 -> -1491 over
# 350k steps (AVFTC alone: -1369 on the same episodes and reward) with 0 % success in
# training and selection episodes (AVFTC alone: 93 % on the leaderboard's); the PPO
# residual of residual.yaml beat AVFTC after 400k steps. Kept so that the result can be
# reproduced and improved on.
prox_env/ProxOpsResidual-v1:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 8
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0
    reward_weights:                  # training-only terms; evaluation scores the benchmark reward
      action_rate: 2.0               # L1 cost of the residual's change per step (smoothness)
      fuel: 3.0                      # cost of the applied force's magnitude (Δv), as residual.yaml
      # measured: with fuel 10 (and gamma 0.99, ent_coef auto from 1) SAC settled on a biased
      # residual that saved fuel and lost the target: 0 % success, selection return -2392 to
      # -2419 over 300k steps against AVFTC's -2281
  policy_kwargs: "dict(net_arch=[128, 128], activation_fn=nn.ReLU)"
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 2000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1                      # every vector step (8 transitions) ...
  gradient_steps: 2                  # ... 2 gradient steps
  ent_coef: auto_0.1                 # start from 0.1: a residual explored at full width is bias
prox_env:
  algo: sac
  vec_env: native
  eval_env_id: prox_env/ProxOpsResidual-v1   # randomised selection episodes ...
  eval_freq: 50000
  eval_episodes: 10
  eval_seed: 1000000                 # ... seeds 1,000,000-1,000,009 (the leaderboard: 0-99)
  eval_reward: training              # rank by the training reward (accuracy, fuel, smoothness)
  checkpoint_freq: 200000
  torch_threads: 1
  seed: 7000000                      # training episodes: generators seeded 7,000,000+
  save_replay_buffer: false          # a 1M-transition buffer is ~0.6 GB on disk
