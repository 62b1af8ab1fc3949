# The README's campaign: 3 policies x a 4 x 4 grid x 210 episodes = 10,080 episodes.
#   prox-env campaign robustness_grid [--backend ray]
name: robustness_grid
task: prox_env/ProxOps-v0              # randomised episodes around the paper case
policies: [avftc, tsmc, zero]
grid:
  disturbance.scale: [0.0, 1.0, 3.0, 10.0]         # x the Eq. 68-69 disturbance
  follower.inertia_factor: [0.7, 1.0, 1.3, 1.6]    # pins the true-inertia factor of every episode
episodes: 210
seed: 0
