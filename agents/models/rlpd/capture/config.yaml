prox_env/ProxOpsResidual-v1:
  n_timesteps: 6002368
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0
    reward_weights:
      action_rate: 2.0
      fuel: 10.0
  policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-1.0)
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
prox_env:
  algo: ppo
  vec_env: native
  eval_env_id: prox_env/ProxOpsResidual-v1
  eval_freq: 100000
  eval_episodes: 10
  eval_seed: 1000000
  eval_reward: training
  checkpoint_freq: 500000
  torch_threads: 1
  seed: 7000000
  save_replay_buffer: null
