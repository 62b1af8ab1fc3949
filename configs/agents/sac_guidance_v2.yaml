# SAC from scratch on the v2 guidance env: the baseline of rlpd_approach_v2's learning curve
# (same env, variants, capture option flown by the shipped residual agent, reward, steps,
# networks, gamma, gradient steps per transition, evaluations; no demonstrations, no actor
# start, SB3's critics, its automatic entropy coefficient and its uniformly random first
# learning_starts steps).
#   prox-env train --algo sac --config sac_guidance_v2 --out runs/sac_guidance_v2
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
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2)"
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto
prox_env:
  algo: sac
  vec_env: dummy
  capture_option: residual
  env_variants:                      # 8 rows: 2 nominal (t_f 600 s, the leader's rate) and
    - {}                             # the six (t_f, leader-rate factor) pairs of the clone's
    - {}                             # range DAgger rounds gr1-gr3 (guidance_dagger_range.yaml)
    - {tf: 450.0, scenario_overrides: {initial_relative.angular_velocity: [0.0015525, 0.0006985, 0.0009455]}}
    - {tf: 800.0, scenario_overrides: {initial_relative.angular_velocity: [0.0046575, 0.0020955, 0.0028365]}}
    - {tf: 1100.0, scenario_overrides: {initial_relative.angular_velocity: [0.00621, 0.002794, 0.003782]}}
    - {tf: 1500.0, scenario_overrides: {initial_relative.angular_velocity: [0.003105, 0.001397, 0.001891]}}
    - {tf: 600.0, scenario_overrides: {initial_relative.angular_velocity: [0.0077625, 0.0034925, 0.0047275]}}
    - {tf: 1000.0, scenario_overrides: {initial_relative.angular_velocity: [0.00232875, 0.00104775, 0.00141825]}}
  eval_env_id: prox_env/ProxOpsGuidance-v2
  eval_freq: 5000
  eval_episodes: 30
  eval_seed: 1000000
  eval_reward: training
  checkpoint_freq: 5000
  torch_threads: 1
  seed: 8350000                      # training episodes: 8,350,000+ (the RLPD run: 8,300,000+)
  save_replay_buffer: true
