# Issue 18 item 1: every shipped policy under the run-time-assurance filter, 1,000 held-out
# randomised episodes each (seeds from the base 3,000,000: not training, model selection
# or the leaderboard). Its twin safety_filter_off.yaml flies the same episodes (same base
# seed, one cell) without the filter.
#   prox-env campaign configs/campaigns/safety_filter.yaml
name: safety_filter
task: prox_env/ProxOps-v0
env_kwargs: {safety_filter: true}
policies: [ppo, ppo_v0, sac, residual, avftc, tsmc, random, zero]
grid: {}
episodes: 1000
seed: 3000000
