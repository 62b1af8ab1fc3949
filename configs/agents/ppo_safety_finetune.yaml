# The shipped pure-RL PPO (agents/models/ppo, ProxOps-v1) fine-tuned under the safety
# filter (issue 18 item 1; docs/model.md §12): the same settings as ppo_v1_finetune.yaml
# with `safety_filter: true` in the training env, 300k more steps from the shipped model.
# Compared on held-out episodes with the same agent filtered only at evaluation. Measured
# (README, Run-time assurance): 50k of the 300k steps ran on the shared machine (~40
# steps/s; interrupted and resumed, `--resume DIR --timesteps N`), 80 % against the shipped
# agent's 76 % on 200 held-out episodes under the filter, not significant (p ~ 0.26).
#   prox-env train --algo ppo --config ppo_safety_finetune --resume agents/models/ppo \
#       --timesteps 300000 --out runs/ppo_safety
prox_env/ProxOps-v1:
  n_timesteps: 300000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0
    safety_filter: true              # every training step flies under the run-time-assurance filter
    action_filter_s: 1.0             # a 1 s filter: the v0 policy it starts from acts every second
    reward_weights:                  # training-only terms; evaluation scores the benchmark reward
      progress: 100.0                # potential-based progress term (scoring.progress_potential)
      progress_translation_gain: 10.0
      action_rate: 2.0               # L1 cost of the filtered action's change per step (smoothness)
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
  eval_env_id: prox_env/ProxOps-v1   # randomised selection episodes (under the filter: the training env's kwargs) ...
  eval_freq: 50000
  eval_episodes: 10
  eval_seed: 1000000                 # ... seeds 1,000,000-1,000,009 (the leaderboard: 0-99)
  eval_reward: training
  checkpoint_freq: 100000
  torch_threads: 1
  seed: 7000000                      # training episodes: generators seeded 7,000,000+ (disjoint from any evaluation)
