# Rotational Γ₁ fixed, translational Γ₂ scaled as 600 s / t_f [D11].
title: "Γ schedule: rotation fixed, translation ∝ 1/t_f"
cites: >-
  "larger control effort of Δv ... are used to achieve the desired relative configuration as
  the scheduled flight time decreases"
overrides:
  controllers.gamma_schedule.mode: translation_inverse_tf
