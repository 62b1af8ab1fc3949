# Γ scaled as sqrt(600 s / t_f) [D11].
title: "Γ schedule: ∝ 1/√t_f"
cites: >-
  "larger control effort ... are used to achieve the desired relative configuration as the
  scheduled flight time decreases"
overrides:
  controllers.gamma_schedule.mode: inverse_sqrt_tf
