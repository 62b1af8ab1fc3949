# The twin of safety_filter.yaml: the same 1,000 held-out episodes (same base seed, one
# cell) without the filter, for the comparison of success and collisions, for the policies
# the filter acts on in most episodes. An episode in which the filter never changed the
# force is the same episode without it, bit for bit (tests/test_safety_invariance.py), so
# the other policies need no second run: their unfiltered figures differ only on the
# episodes where the filter acted.
#   prox-env campaign configs/campaigns/safety_filter_off.yaml
name: safety_filter_off
task: prox_env/ProxOps-v0
env_kwargs: {safety_filter: false}
policies: [ppo, ppo_v0, sac]
grid: {}
episodes: 1000
seed: 3000000
