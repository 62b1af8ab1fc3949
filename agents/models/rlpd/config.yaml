prox_env/ProxOpsGuidance-v2:
  n_timesteps: 60000
  policy: MlpPolicy
  n_envs: 8
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0
    reward_weights:
      fuel: 1.0
  policy_kwargs: dict(net_arch=[256, 256], n_critics=2, critic_layer_norm=True)
  learning_rate: 0.0001
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 4
  ent_coef: 0.001
  demo_datasets:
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
  demo_ratio: 0.5
  demo_handover: training
  offline_steps: 5000
  actor_delay_steps: 10000
  bc_weight: 1000.0
prox_env:
  algo: rlpd
  vec_env: dummy
  eval_env_id: prox_env/ProxOpsGuidance-v2
  eval_freq: 5000
  eval_episodes: 30
  eval_seed: 1000000
  eval_reward: training
  checkpoint_freq: 5000
  torch_threads: 1
  seed: 8300000
  save_replay_buffer: true
  env_variants:
  - {}
  - {}
  - tf: 450.0
    scenario_overrides:
      initial_relative.angular_velocity:
      - 0.0015525
      - 0.0006985
      - 0.0009455
  - tf: 800.0
    scenario_overrides:
      initial_relative.angular_velocity:
      - 0.0046575
      - 0.0020955
      - 0.0028365
  - tf: 1100.0
    scenario_overrides:
      initial_relative.angular_velocity:
      - 0.00621
      - 0.002794
      - 0.003782
  - tf: 1500.0
    scenario_overrides:
      initial_relative.angular_velocity:
      - 0.003105
      - 0.001397
      - 0.001891
  - tf: 600.0
    scenario_overrides:
      initial_relative.angular_velocity:
      - 0.0077625
      - 0.0034925
      - 0.0047275
  - tf: 1000.0
    scenario_overrides:
      initial_relative.angular_velocity:
      - 0.00232875
      - 0.00104775
      - 0.00141825
  capture_option: residual
  init_actor: bcg12
