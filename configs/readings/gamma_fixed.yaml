# Γ as configured at every flight time [D11].
title: "Γ schedule: fixed"
cites: >-
  "larger control effort of Δv ... and ∫‖τ_c‖dt are used to achieve the desired relative
  configuration as the scheduled flight time decreases"; the gains are printed once,
  "Γ = P = 0.016 I₆"
overrides:
  controllers.gamma_schedule.mode: fixed
