# Issue 17 item 3, route (a) without the fuel and terminal changes of
# ppo_caps_finetune.yaml: the shipped pure PPO (agents/models/ppo) fine-tuned with the
# CAPS terms alone (agents/caps.py) on exactly the training reward it was trained with, and
# a stronger temporal term (λ_T 1.0). Measured against ppo_caps_finetune.yaml (fuel 0.3,
# terminal 2, λ_T 0.5), whose selection success fell 40 → 20 % by 200k steps (agents/models/README.md).
#   prox-env train --algo ppo_caps --config ppo_caps_finetune_nofuel --resume agents/models/ppo \
#       --timesteps 300000 --out runs/ppo_caps_nofuel
prox_env/ProxOps-v1:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0
    action_filter_s: 1.0             # the shipped ppo's filter
    reward_weights:                  # training-only terms; evaluation scores the benchmark reward
      progress: 100.0                # as the shipped ppo was trained
      progress_translation_gain: 10.0
      progress_discount: 1.0         # the shaping the shipped ppo's value function learnt
      action_rate: 2.0               # L1 cost of the filtered action's change per step
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh, log_std_init=-1.0)"
  learning_rate: 1.0e-4              # below the shipped ppo's 3e-4: its fine-tuning degraded after ~200k steps
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  caps_temporal: 1.0                 # λ_T (0.5 in ppo_caps_finetune.yaml) ‖μ(s_t) − μ(s_t+1)‖
  caps_spatial: 0.5                  # λ_S ‖μ(s) − μ(s̃)‖
  caps_sigma: 0.05                   # s̃ ~ N(s, σ²), normalised observation units
prox_env:
  algo: ppo_caps
  vec_env: native
  env_parallel: false                # one numba thread (measured 8x faster on the shared machine)
  eval_env_id: prox_env/ProxOps-v1   # randomised selection episodes ...
  eval_freq: 50000
  eval_episodes: 10
  eval_seed: 1000000                 # ... seeds 1,000,000-1,000,009 (the leaderboard: 0-99)
  eval_reward: training
  checkpoint_freq: 50000
  torch_threads: 1
  seed: 7000000                      # training episodes: generators seeded 7,000,000+
