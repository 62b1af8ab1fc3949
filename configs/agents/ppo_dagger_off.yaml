# Smooth, safe pure RL on ProxOps-v1, route (b) of issue 17 item 3, the control run: PPO
# without the CAPS terms (λ_T = λ_S = 0: SB3's PPO loss) fine-tuning a DAgger clone of the MPC
# (configs/agents/ppo_dagger.yaml; agents/models/README.md has the commands). The
# hyperparameters and the training reward (the benchmark reward + a fuel term) are the
# clone's (ppo_smooth.yaml), so that its value head, fitted to the demonstrations' returns
# on this reward, is valid at the start; --resume takes the learning rate and the CAPS terms
# from here (CAPSPPO.RESUME_FROM_CONFIG). No controller inside the policy.
#   prox-env train --algo ppo_caps --config ppo_dagger_off --resume runs/CLONE \
#       --timesteps 200000 --out runs/dagger_off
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
  caps_temporal: 0.0                 # λ_T ‖μ(s_t) − μ(s_t+1)‖
  caps_spatial: 0.0                  # λ_S ‖μ(s) − μ(s̃)‖
  caps_sigma: 0.05                   # s̃ ~ N(s, σ²), normalised observation units
prox_env:
  algo: ppo_caps
  vec_env: native
  env_parallel: false                # one numba thread (measured 8x faster on the shared machine)
  eval_env_id: prox_env/ProxOps-v1   # randomised selection episodes ...
  eval_freq: 25000
  eval_episodes: 10
  eval_seed: 1000000                 # ... seeds 1,000,000-1,000,009 (the leaderboard: 0-99)
  eval_reward: training
  checkpoint_freq: 25000
  torch_threads: 1
  seed: 8200000                      # training episodes: generators seeded 8,200,000+ (caps2's block)
