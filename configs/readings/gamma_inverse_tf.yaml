# The default [D11] schedule, Γ · 600 s / t_f, named so that it can be combined.
title: "Γ schedule: ∝ 1/t_f (the default)"
cites: >-
  "larger control effort ... are used to achieve the desired relative configuration as the
  scheduled flight time decreases"
overrides:
  controllers.gamma_schedule.mode: inverse_tf
