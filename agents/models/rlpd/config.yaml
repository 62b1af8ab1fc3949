prox_env/ProxOpsGuidance-v1:
  n_timesteps: 200000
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
  learning_rate: 0.0001
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 2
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
  demo_ratio: 0.5
  offline_steps: 5000
  actor_delay_steps: 10000
  bc_weight: 1000.0
prox_env:
  algo: rlpd
  vec_env: dummy
  eval_env_id: prox_env/ProxOpsGuidance-v1
  eval_freq: 5000
  eval_episodes: 10
  eval_seed: 1000000
  eval_reward: training
  checkpoint_freq: 5000
  torch_threads: 1
  seed: 7000000
  save_replay_buffer: true
  capture_option: residual
  init_actor: bcg9
