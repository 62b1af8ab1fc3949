# AVFTC gains that spend the least Δv while keeping >= 95 % success (Optuna, TPE).
#   prox-env tune avftc_fuel [--backend ray]
name: avftc_fuel
kind: controller
policy: avftc
task: prox_env/ProxOps-v0
episodes: 40                      # per trial: seeds 200000-200039 (held out from the tests)
seed: 200000
trials: 30
space:
  controllers.avftc.rho: {low: 10.0, high: 200.0, log: true}
  controllers.avftc.p: {low: 0.004, high: 0.064, log: true, broadcast: 6}
  controllers.avftc.gamma: {low: 0.008, high: 0.032, log: true, broadcast: 6}
objective: {minimize: delta_v_mps, subject_to: {success_rate: 0.95}}
