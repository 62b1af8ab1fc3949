# RLPD fine-tuning of the v2 guidance agent's approach network (issue 17 item 2): RLPD
# (Ball et al. 2023, agents/rlpd.py) on prox_env/ProxOpsGuidance-v2 (v1 + the brake hand-over),
# the capture phase one option step flown by the shipped `residual` agent (capture_option,
# CaptureOption), exactly as `--policy rlpd` / `guidance` fly the pair (PhasedPolicy). The
# actor and observation statistics start from the range clone bcg12 (init_actor; the
# approach network of the shipped `guidance`); the 312 demonstration episodes it was cloned
# on (48 MPC + 8 x 24 DAgger at t_f 600 s + 3 x 24 range DAgger, guidance_dagger_range.yaml)
# are replayed with v2's hand-over (demo_handover: training); the training episodes cover the
# clone's flight times and leader rates (env_variants), so RL does not forget them. BC
# weight 1000, lr 1e-4, fixed entropy 0.001: rlpd_approach.yaml's settings (the v1 run).
# Dataset and bcg12 folders are relative to the working directory:
#   prox-env train --algo rlpd --config rlpd_approach_v2 --out runs/rlpd_v2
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
    reward_weights:                  # the benchmark reward + a fuel term (training only)
      fuel: 1.0
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2, critic_layer_norm=True)"
  learning_rate: 1.0e-4
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.995                       # a 200 s horizon; the option step carries the rest
  train_freq: 1                      # every vector step (8 transitions) ...
  gradient_steps: 4                  # ... 4 gradient steps: one per 2 transitions (as the v1 run)
  ent_coef: 0.001                    # fixed (the v1 run's run 1: the auto coefficient rose as the actor collapsed)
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
  demo_ratio: 0.5                    # RLPD's symmetric sampling
  demo_handover: training            # replay the v1 recordings with v2's brake hand-over
  offline_steps: 5000                # critic updates on the demonstrations before the first step
  actor_delay_steps: 10000           # the cloned actor is evaluated (first evaluation) before it moves
  bc_weight: 1000.0                  # the v1 run's: 100 drifted, 0 collapsed
prox_env:
  algo: rlpd
  vec_env: dummy                     # the capture option steps each env alone
  capture_option: residual           # the shipped residual agent flies the capture phase
  init_actor: bcg12                  # the range clone (agents/models/README.md, guidance v2)
  env_variants:                      # 8 rows: 2 nominal (t_f 600 s, the leader's rate) and
    - {}                             # the six (t_f, leader-rate factor) pairs of the clone's
    - {}                             # range DAgger rounds gr1-gr3 (guidance_dagger_range.yaml)
    - {tf: 450.0, scenario_overrides: {initial_relative.angular_velocity: [0.0015525, 0.0006985, 0.0009455]}}
    - {tf: 800.0, scenario_overrides: {initial_relative.angular_velocity: [0.0046575, 0.0020955, 0.0028365]}}
    - {tf: 1100.0, scenario_overrides: {initial_relative.angular_velocity: [0.00621, 0.002794, 0.003782]}}
    - {tf: 1500.0, scenario_overrides: {initial_relative.angular_velocity: [0.003105, 0.001397, 0.001891]}}
    - {tf: 600.0, scenario_overrides: {initial_relative.angular_velocity: [0.0077625, 0.0034925, 0.0047275]}}
    - {tf: 1000.0, scenario_overrides: {initial_relative.angular_velocity: [0.00232875, 0.00104775, 0.00141825]}}
  eval_env_id: prox_env/ProxOpsGuidance-v2   # randomised nominal selection episodes ...
  eval_freq: 5000
  eval_episodes: 30                  # ... 1,000,000-1,000,029 (a 99 % target: 10 cannot judge it)
  eval_seed: 1000000
  eval_reward: training
  checkpoint_freq: 5000
  torch_threads: 1
  seed: 8300000                      # training episodes: generators seeded 8,300,000+
  save_replay_buffer: true
