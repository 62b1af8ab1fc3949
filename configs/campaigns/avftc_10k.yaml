# 10,000 randomised AVFTC episodes at the accuracy-budgeted step (ProxOps-v2: 1 s
# integration steps, 1 mm / 1e-6 rad over t_f against DOP853; docs/model.md §3), the
# speed target of issue 21 (<= 20 s end to end on 2 cores):
#   prox-env campaign avftc_10k --workers 2 --no-plots
# The episodes only: the per-episode fuel yardstick (~0.12 s each, far more than the
# episodes) is off here; a campaign that reports Δv/Δv* leaves it on.
name: avftc_10k
task: prox_env/ProxOps-v2
policies: [avftc]
grid: {}
episodes: 10000
seed: 2000000  # the analysis range (not the leaderboard seeds 0-99)
yardstick: false
