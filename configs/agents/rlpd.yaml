# Off-policy learning from demonstrations on ProxOps-v1 (rl-baselines3-zoo's format,
# agents/config.py): RLPD (Ball et al. 2023) on SB3's SAC, agents/rlpd.py. Each batch is half
# demonstrations (the MPC flying v1's action path, and DAgger's MPC-labelled states of the
# cloned policy), half online data; LayerNorm critics; the actor behaviour-cloned first.
#   prox-env demos --policy mpc --env prox_env/ProxOps-v1 ... (the datasets below:
#   agents/models/README.md has the commands)
#   prox-env train --algo rlpd --config rlpd
prox_env/ProxOps-v1:
  n_timesteps: 300000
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
  learning_starts: 2000
  batch_size: 256
  tau: 0.005
  gamma: 0.995                       # a 200 s horizon (0.99: 100 s, shorter than the transfer)
  train_freq: 1                      # every vector step (4 transitions) ...
  gradient_steps: 4                  # ... 4 gradient steps: one per transition
  ent_coef: auto_0.01
  target_entropy: -12.0              # about the cloned policy's (log std -3): explore near it
  demo_datasets:
    - demos/prox_env/ProxOps-v1/mpc_v1_c0-v0
    - demos/prox_env/ProxOps-v1/mpc_v1_c1-v0
    - demos/prox_env/ProxOps-v1/mpc_v1_c2-v0
    - demos/prox_env/ProxOps-v1/mpc_v1_c3-v0
    - demos/prox_env/ProxOps-v1/mpc_v1_c4-v0
    - demos/prox_env/ProxOps-v1/mpc_v1_c5-v0
    - demos/prox_env/ProxOps-v1/mpc_v1_c6-v0
    - demos/prox_env/ProxOps-v1/mpc_v1_c7-v0
  demo_ratio: 0.5                    # RLPD's symmetric sampling
  offline_steps: 20000               # critic updates on the demonstrations before the first step
  actor_delay_steps: 40000           # the cloned actor is evaluated before it is improved
  bc_weight: 0.0
prox_env:
  algo: rlpd
  vec_env: native
  env_parallel: false
  warm_start:
    datasets:
      - demos/prox_env/ProxOps-v1/mpc_v1_c0-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c1-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c2-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c3-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c4-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c5-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c6-v0
      - demos/prox_env/ProxOps-v1/mpc_v1_c7-v0
    epochs: 100
    batch_size: 1024
    learning_rate: 1.0e-3
    log_std: -3.0
  eval_env_id: prox_env/ProxOps-v1   # randomised selection episodes ...
  eval_freq: 20000
  eval_episodes: 10
  eval_seed: 1000000                 # ... seeds 1,000,000-1,000,009 (the leaderboard: 0-99)
  eval_reward: training
  checkpoint_freq: 20000
  torch_threads: 1
  seed: 7000000                      # training episodes: generators seeded 7,000,000+
  save_replay_buffer: true           # a resumed run continues with its buffer (and demos)
