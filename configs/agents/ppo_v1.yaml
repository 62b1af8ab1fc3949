# Pure-RL PPO on ProxOps-v1 (rl-baselines3-zoo's format, agents/config.py): the action
# path is low-pass filtered (3 s) and the filter state observed; an L1 rate cost and a
# fuel cost while training, besides the progress shaping that the v0 agent needed.
#   prox-env train --algo ppo --config ppo_v1
prox_env/ProxOps-v1:
  n_timesteps: 6000000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0
    reward_weights:                  # training-only terms; evaluation scores the benchmark reward
      progress: 100.0                # potential-based progress term (scoring.progress_potential)
      progress_translation_gain: 10.0
      action_rate: 10.0              # L1 cost of the filtered action's change per step; 1 left
                                     # the policy dithering (sign flips at every step)
      # no fuel term: with fuel 1 the policy held at ~800 m (0 % success at 6M steps)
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
  eval_env_id: prox_env/ProxOps-v1   # randomised selection episodes ...
  eval_freq: 200000
  eval_episodes: 10
  eval_seed: 1000000                 # ... seeds 1,000,000-1,000,009 (the leaderboard: 0-99)
  eval_reward: training
  checkpoint_freq: 500000
  torch_threads: 1
  seed: 7000000                      # training episodes: generators seeded 7,000,000+ (disjoint from any evaluation)
