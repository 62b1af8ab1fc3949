# Route (b) of issue 17 item 3: a DAgger clone of the MPC on ProxOps-v1 (no controller
# inside the policy), the model and reward of ppo_smooth.yaml. The warm start lists the
# MPC's 80 episodes on v1 (mpc_v1_c0..7) and the DAgger rounds 1-8 (caps2_d<r>: the clone
# dg<r-1> flies, the MPC labels every state through v1's inverted action filter; caps2_m<r>
# from round 4: the same with --expert-fraction 0.5, the MPC's label flown at half the
# steps); earlier clones used the prefix of the list (agents/models/README.md, "Trained,
# not shipped: smooth pure RL", has the commands and the measured rounds). Dataset folders
# are relative to the working directory (a demos/ folder there):
#   python -m prox_env.agents.warmstart --config ppo_dagger --out runs/dg8
# Not shipped: 1 of 10 on the analysis episodes (median 7.5 m at t_f), 0 of 10 on selection.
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
      - demos/prox_env/ProxOps-v1/mpc_v1_c7-v0
      - demos/prox_env/ProxOps-v1/caps2_d1_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_d1_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_d1_c2-v0
      - demos/prox_env/ProxOps-v1/caps2_d2_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_d2_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_d2_c2-v0
      - demos/prox_env/ProxOps-v1/caps2_d3_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_d3_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_d3_c2-v0
      - demos/prox_env/ProxOps-v1/caps2_d4_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_d4_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_m4_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_m4_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_d5_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_d5_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_m5_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_m5_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_d6_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_d6_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_m6_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_m6_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_d7_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_d7_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_m7_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_m7_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_d8_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_d8_c1-v0
      - demos/prox_env/ProxOps-v1/caps2_m8_c0-v0
      - demos/prox_env/ProxOps-v1/caps2_m8_c1-v0
    epochs: 50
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
