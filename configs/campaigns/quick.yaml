# A small campaign for a first try: 2 policies x 2 x 2 cells x 8 episodes (a few seconds).
#   prox-env campaign quick
name: quick
task: prox_env/ProxOps-v0
policies: [avftc, zero]
grid:
  actuator_limit_fraction: [0.5, 1.0]            # both actuator limits scaled
  control_period: [1.0, 2.0]
episodes: 8
seed: 0
