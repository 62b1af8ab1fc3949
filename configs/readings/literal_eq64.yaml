# Eq. 64 switching on ||s|| > ε with the inner branch γ s / ε [D5].
title: "Eq. 64 as printed: switch on ‖s‖ ≤ ε, inner branch γ s/ε [D5]"
cites: >-
  Eq. 64 "u_sτ(t) = ρ ĉ₁ k̂₁ ‖ψ_τ‖ s_τ(t)/‖s_τ(t)‖, if ‖s_τ(t)‖ > ε; u_sτ(t) = ρ² ĉ₁²
  k̂₁³ ‖ψ_τ‖ s_τ(t)/ε, if ‖s_τ(t)‖ ≤ ε" (the exponents garbled; read as ρ ĉ₁ k̂₁ ‖ψ_τ‖ s_τ/ε)
overrides:
  controllers.avftc.boundary_layer: literal
