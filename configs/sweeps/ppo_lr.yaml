# PPO hyperparameters on ProxOps-v1: a short budget per trial, scored on the selection seeds.
#   prox-env tune ppo_lr [--backend ray]
name: ppo_lr
kind: agent
config: ppo_v1
n_timesteps: 300000
episodes: 10
trials: 12
space:
  learning_rate: {low: 1.0e-5, high: 1.0e-3, log: true}
  gamma: {choices: [0.99, 0.995, 0.999]}
  ent_coef: {low: 1.0e-8, high: 1.0e-2, log: true}
objective: {maximize: return_mean}
