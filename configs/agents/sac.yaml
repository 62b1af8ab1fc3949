# SAC on prox_env, in rl-baselines3-zoo's format (agents/config.py). Both read this file:
#   prox-env train --algo sac
#   python -m rl_zoo3.train --algo sac --env prox_env/ProxOps-v0 --gym-packages prox_env -conf <this file>
# The resolved copy is saved as config.yaml beside the model.
prox_env/ProxOps-v0:
  n_timesteps: 400000
  policy: MlpPolicy
  n_envs: 8
  normalize:
    norm_obs: true
    norm_reward: false               # SAC's critic copes with raw (bounded) rewards
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0              # s, the action is held for 10 RK4 steps
    reward_weights:                  # training-time shaping; evaluation uses the default reward
      progress: 100.0                # potential-based progress term (scoring.progress_potential)
      progress_translation_gain: 10.0  # position was learnt long after attitude with 1
  # measured: at 100k steps [128, 128] scored -1305 on the paper case against -1599 for
  # [256, 256], at 2x the speed
  policy_kwargs: "dict(net_arch=[128, 128], activation_fn=nn.ReLU)"
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1                      # every vector step (8 transitions) ...
  gradient_steps: 4                  # ... 4 gradient steps
  ent_coef: auto
prox_env:                            # prox-env train's own settings (rl-zoo ignores them)
  algo: sac
  vec_env: native
  eval_env_id: prox_env/ProxOpsPaper-v0
  eval_freq: 100000
  eval_episodes: 1
  checkpoint_freq: 400000
  torch_threads: 1
  seed: 0
  save_replay_buffer: true           # a resumed SAC continues with its replay buffer
