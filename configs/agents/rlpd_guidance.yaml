# Off-policy learning from demonstrations on the guidance env (rl-baselines3-zoo's format,
# agents/config.py): RLPD (Ball et al. 2023) on SB3's SAC, agents/rlpd.py, on
# prox_env/ProxOpsGuidance-v1 (the policy flies the approach's force, AVFTC the attitude and
# the capture). Each batch is half demonstrations, half online data; LayerNorm critics; the
# actor behaviour-cloned first. The demonstrations: the MPC flying the guidance action path
# (its force / phi_max until capture, zero after), planned to arrive at t_f - 150 s, the
# env's forced hand-over (controllers.mpc.arrival_lead_s = guidance.capture_lead_s).
#   prox-env demos --policy mpc --env prox_env/ProxOpsGuidance-v1 ... (the datasets below:
#   agents/models/README.md has the commands)
#   prox-env train --algo rlpd --config rlpd_guidance
prox_env/ProxOpsGuidance-v1:
  n_timesteps: 40000
  policy: MlpPolicy
  n_envs: 4
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0
    reward_weights:                  # the benchmark reward + a fuel term (training only);
      fuel: 1.0                      # no progress shaping: the demonstrations carry the signal
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2, critic_layer_norm=True)"
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.995                       # a 200 s horizon (0.99: 100 s, shorter than the transfer)
  train_freq: 1                      # every vector step (4 transitions) ...
  gradient_steps: 2                  # ... 2 gradient steps (one per 2 transitions: CPU bound)
  ent_coef: auto_0.01
  target_entropy: -12.0              # about the cloned policy's (log std -3): explore near it
  demo_datasets:
    - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c3-v0
    - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c4-v0
    - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c5-v0
  demo_ratio: 0.5                    # RLPD's symmetric sampling
  offline_steps: 5000                # critic updates on the demonstrations before the first step
  actor_delay_steps: 10000           # the cloned actor is evaluated before it is improved
  bc_weight: 0.0
prox_env:
  algo: rlpd
  vec_env: native
  env_parallel: false
  warm_start:
    datasets:
      - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c0-v0
      - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c1-v0
      - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c2-v0
      - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c3-v0
      - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c4-v0
      - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c5-v0
    epochs: 100
    batch_size: 1024
    learning_rate: 1.0e-3
    log_std: -3.0
  eval_env_id: prox_env/ProxOpsGuidance-v1   # randomised selection episodes ...
  eval_freq: 10000
  eval_episodes: 10
  eval_seed: 1000000                 # ... seeds 1,000,000-1,000,009 (the leaderboard: 0-99)
  eval_reward: training
  checkpoint_freq: 10000
  torch_threads: 1
  seed: 7000000                      # training episodes: generators seeded 7,000,000+
  save_replay_buffer: true           # a resumed run continues with its buffer (the demos: re-read from demo_datasets)
