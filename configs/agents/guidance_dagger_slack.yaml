# The guidance agent by behaviour cloning with DAgger from a teacher with slack (issue 17
# item 1, session guide4; agents/models/README.md, "guidance"): guidance_dagger_range.yaml's
# 312 episodes (labelled by the MPC arriving at t_f - 150 s) and DAgger rounds g4d<r>
# flown by the previous clone (g4d1: bcg12) at eight (t_f, leader-rate factor) pairs,
# t_f 400-2400 s, factor 0.3-4 (chunks c0..c7, 4 episodes each, two of them the nominal
# (600, 1)), labelled by the MPC arriving at t_f - 250 s that keeps flying a late state
# (controllers.mpc.min_horizon_s 40). Dataset folders relative to the working directory:
#   python -m prox_env.agents.warmstart --config guidance_dagger_slack --out runs/g4c2  (g4c1: without g4d2)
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
    - demos/prox_env/ProxOpsGuidance-v1/g4d1_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d1_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d1_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d1_c3-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d1_c4-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d1_c5-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d1_c6-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d1_c7-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d2_c0-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d2_c1-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d2_c2-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d2_c3-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d2_c4-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d2_c5-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d2_c6-v0
    - demos/prox_env/ProxOpsGuidance-v1/g4d2_c7-v0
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
  seed: 8100000
  save_replay_buffer: true
