# PPO on prox_env, in rl-baselines3-zoo's format (agents/config.py). Both read this file:
#   prox-env train --algo ppo
#   python -m rl_zoo3.train --algo ppo --env prox_env/ProxOps-v0 --gym-packages prox_env -conf <this file>
# The resolved copy is saved as config.yaml beside the model.
prox_env/ProxOps-v0:                 # randomised episodes around the paper case
  n_timesteps: 4000000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false               # measured: with reward normalisation PPO did not improve in 600k steps
    clip_obs: 10.0
  env_kwargs:
    control_period: 1.0              # s, the action is held for 10 RK4 steps
    reward_weights:                  # training-time shaping; evaluation uses the default reward
      progress: 100.0                # potential-based progress term (scoring.progress_potential)
      progress_translation_gain: 10.0  # position was learnt long after attitude with 1
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh, log_std_init=-1.0)"
  learning_rate: 3.0e-4
  n_steps: 256                       # per env: 4096 transitions per update
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
prox_env:                            # prox-env train's own settings (rl-zoo ignores them)
  algo: ppo
  vec_env: native                    # the batched compiled env, one call steps all 16
  eval_env_id: prox_env/ProxOpsPaper-v0
  eval_freq: 100000
  eval_episodes: 1
  checkpoint_freq: 500000
  torch_threads: 1
  seed: 0
