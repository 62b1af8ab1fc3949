algo: ppo
env_id: prox_env/ProxOps-v0
env_kwargs:
  control_period: 1.0
  reward_weights:
    progress: 100.0
    progress_translation_gain: 10.0
n_timesteps: 4000000
n_envs: 16
vec_env: native
normalize:
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
policy: MlpPolicy
policy_kwargs:
  net_arch:
    pi:
    - 256
    - 256
    vf:
    - 256
    - 256
  activation_fn: tanh
  log_std_init: -1.0
hyperparams:
  learning_rate: 0.0003
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
eval_env_id: prox_env/ProxOpsPaper-v0
eval_freq: 100000
eval_episodes: 1
checkpoint_freq: 500000
torch_threads: 1
seed: 0
