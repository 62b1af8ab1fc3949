# The guidance agent by behaviour cloning with DAgger over flight times and leader rates
# (issue 17 item 1; agents/models/README.md, "guidance"): guidance_dagger.yaml's 48 MPC +
# 8 x 24 DAgger episodes (t_f = 600 s, the nominal leader rate) and DAgger rounds gr<r>
# flown by the previous clone at six (t_f, leader-rate factor) pairs, t_f 450-1500 s,
# factor 0.5-2.5 (chunk c0..c5, 4 episodes each; the commands are in agents/models/README.md),
# labelled by the same MPC (arrival at t_f - 150 s). Dataset folders relative to the
# working directory (a demos/ folder there):
#   python -m prox_env.agents.warmstart --config guidance_dagger_range --out runs/bcg12  (bcg10: gr1 only, bcg11: gr1-gr2)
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
    reward_weights:
      fuel: 1.0
  policy_kwargs: dict(net_arch=[256, 256], n_critics=2, critic_layer_norm=True)
  learning_rate: 0.0003
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto_0.01
  target_entropy: -12.0
  demo_datasets:
  - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c0-v0
  - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c1-v0
  - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c2-v0
  - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c3-v0
  - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c4-v0
  - demos/prox_env/ProxOpsGuidance-v1/mpc_g1_c5-v0
  demo_ratio: 0.5
  offline_steps: 5000
  actor_delay_steps: 10000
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
    - demos/prox_env/ProxOpsGuidance-v1/dag1_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag1_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag1_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag2_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag2_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag2_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag3_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag3_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag3_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag4_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag4_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag4_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag5_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag5_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag5_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag6_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag6_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag6_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag7_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag7_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag7_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag8_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag8_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/dag8_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr1_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr1_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr1_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr1_c3-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr1_c4-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr1_c5-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr2_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr2_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr2_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr2_c3-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr2_c4-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr2_c5-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr3_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr3_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr3_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr3_c3-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr3_c4-v0
    - demos/prox_env/ProxOpsGuidance-v1/gr3_c5-v0
    epochs: 40
    batch_size: 1024
    learning_rate: 0.001
    log_std: -3.0
  eval_env_id: prox_env/ProxOpsGuidance-v1
  eval_freq: 10000
  eval_episodes: 10
  eval_seed: 1000000
  eval_reward: training
  checkpoint_freq: 10000
  torch_threads: 1
  seed: 7000000
  save_replay_buffer: true
