# Residual PPO on AVFTC, second stage (rl-baselines3-zoo's format, agents/config.py):
# continues a 3M-step run of configs/agents/residual.yaml (fuel 3) with a fuel weight of
# 10, for 3M more steps (the shipped agents/models/residual: the best of this stage's
# evaluations, at 4.1M steps in all). The policy adds 0.2 x its low-pass filtered action
# to AVFTC's command (prox_env/ProxOpsResidual-v1, the base command clipped to the
# actuator limits).
#   prox-env train --algo ppo --config residual --out runs/residual
#   prox-env train --algo ppo --config residual_finetune --resume runs/residual \
#       --out runs/residual_finetune --timesteps 3000000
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
      fuel: 10.0                     # cost of the applied force's magnitude (Δv): 3 left Δv at 1.01x AVFTC's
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
