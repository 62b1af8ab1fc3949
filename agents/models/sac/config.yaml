algo: sac
env_id: prox_env/ProxOps-v0
env_kwargs:
  control_period: 1.0
  reward_weights:
    progress: 100.0
    progress_translation_gain: 10.0
n_timesteps: 400000
n_envs: 8
vec_env: native
normalize:
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 128
  - 128
  activation_fn: relu
hyperparams:
  learning_rate: 0.0003
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto
eval_env_id: prox_env/ProxOpsPaper-v0
eval_freq: 100000
eval_episodes: 1
checkpoint_freq: 400000
torch_threads: 1
seed: 0
