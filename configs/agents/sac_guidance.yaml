# SAC from scratch on the guidance env: the baseline of rlpd_approach's learning curve (same
# env and action path, the capture phase as one option step flown by the shipped residual
# agent, same reward, steps, networks, gamma, gradient steps per transition, evaluations;
# no demonstrations, no actor start, SB3's critics and its uniformly random first
# learning_starts steps).
#   prox-env train --algo sac --config sac_guidance --out runs/sac_guidance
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
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2)"
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto
prox_env:
  algo: sac
  vec_env: dummy
  capture_option: residual
  eval_env_id: prox_env/ProxOpsGuidance-v1
  eval_freq: 5000
  eval_episodes: 10
  eval_seed: 1000000
  eval_reward: training
  checkpoint_freq: 5000
  torch_threads: 1
  seed: 7000000
  save_replay_buffer: true
