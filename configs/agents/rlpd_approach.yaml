# RLPD fine-tuning of the guidance agent's approach network (issue 17 item 2): RLPD
# (Ball et al. 2023, agents/rlpd.py) on prox_env/ProxOpsGuidance-v1, where the policy flies
# only the approach: from capture on the shipped `residual` agent flies the episode to t_f
# inside the step that reaches capture (capture_option: one option / semi-MDP step whose
# reward is the discounted return of the rest, so the critic learns the value of the
# hand-over state, final-time terms included), exactly as the shipped pair flies it
# (prox_env.agents.phased.PhasedPolicy). The actor starts from the DAgger-8 behaviour clone
# bcg9 (init_actor: its actor and observation statistics); the critics learn first on the
# 240 demonstration episodes alone (offline_steps) while the actor is held (actor_delay_steps),
# then every batch is half demonstrations (replayed through the same option env), half online.
# Dataset and bcg9 folders are relative to the working directory:
#   prox-env train --algo rlpd --config rlpd_approach --out runs/rlpd_approach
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
    reward_weights:                  # the benchmark reward + a fuel term (training only)
      fuel: 1.0
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2, critic_layer_norm=True)"
  learning_rate: 1.0e-4             # run 1 (3e-4, no BC term) collapsed 90 % -> 0 % within 5k steps of the actor's release
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.995                       # a 200 s horizon; the option step carries the rest
  train_freq: 1                      # every vector step (4 transitions) ...
  gradient_steps: 2                  # ... 2 gradient steps (CPU bound)
  ent_coef: 0.001                    # fixed: the auto coefficient rose 0.01 -> 0.03 as the actor collapsed (run 1)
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
  demo_ratio: 0.5                    # RLPD's symmetric sampling
  offline_steps: 5000                # critic updates on the demonstrations before the first step
  actor_delay_steps: 10000           # the cloned actor is evaluated (first evaluation) before it moves
  bc_weight: 1000.0                  # run 2 (100): selection 10/10 at 15k, 8/10 at 20k (drifting); run 1 (0): collapse
prox_env:
  algo: rlpd
  vec_env: dummy                     # the capture option steps each env alone
  capture_option: residual           # the shipped residual agent flies the capture phase
  init_actor: bcg9                   # the DAgger-8 clone (agents/models/README.md, guidance)
  eval_env_id: prox_env/ProxOpsGuidance-v1   # randomised selection episodes ...
  eval_freq: 5000
  eval_episodes: 10
  eval_seed: 1000000                 # ... seeds 1,000,000-1,000,009 (the leaderboard: 0-99)
  eval_reward: training
  checkpoint_freq: 5000
  torch_threads: 1
  seed: 7000000                      # training episodes: generators seeded 7,000,000+
  save_replay_buffer: true
