# Smooth, safe pure RL on ProxOps-v1 (rl-baselines3-zoo's format, agents/config.py): no
# controller inside the policy. Behaviour cloning of the MPC flying v1's action path
# (force from the MPC, torque from AVFTC's law as the MPC flies it), then PPO with the CAPS
# smoothness terms in the actor loss (agents/caps.py), on top of v1's 3 s action filter.
#   prox-env demos --policy mpc --env prox_env/ProxOps-v1 ... (the datasets below:
#   agents/models/README.md has the commands)
#   prox-env train --algo ppo_caps --config ppo_smooth
prox_env/ProxOps-v1:
  n_timesteps: 2000000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0
    reward_weights:                  # the benchmark reward + training-only terms
      fuel: 1.0                      # cost of the applied force's magnitude (Δv)
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh, log_std_init=-3.0)"
  learning_rate: 3.0e-5
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.1
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  caps_temporal: 0.1                 # λ_T ‖μ(s_t) − μ(s_t+1)‖
  caps_spatial: 0.5                  # λ_S ‖μ(s) − μ(s̃)‖
  caps_sigma: 0.05                   # s̃ ~ N(s, σ²), normalised observation units
prox_env:
  algo: ppo_caps
  vec_env: native
  env_parallel: false                # one numba thread (measured 8x faster on the shared machine)
  warm_start:                        # behaviour cloning of the MPC + value fit
    datasets:
      - demos/prox_env/ProxOps-v1/mpc_v1_c0-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c1-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c2-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c3-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c4-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c5-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c6-v0
    epochs: 100
    batch_size: 1024
    learning_rate: 1.0e-3
    value: true
    log_std: -3.0
  eval_env_id: prox_env/ProxOps-v1   # randomised selection episodes ...
  eval_freq: 100000
  eval_episodes: 10
  eval_seed: 1000000                 # ... seeds 1,000,000-1,000,009 (the leaderboard: 0-99)
  eval_reward: training
  checkpoint_freq: 200000
  torch_threads: 1
  seed: 7000000                      # training episodes: generators seeded 7,000,000+
