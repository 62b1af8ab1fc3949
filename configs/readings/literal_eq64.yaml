# Eq. 64 switching on ||s|| > ε with the inner branch γ s / ε [D5].
title: "Eq. 64 as printed: switch on ‖s‖ ≤ ε, inner branch γ s/ε [D5]"
cites: >-
  Eq. 64 "u_sτ(t) = ρ ĉ₁ k̂₁ ‖ψ_τ‖ s_τ(t)/‖s_τ(t)‖, if ‖s_τ(t)‖ > ε; u_sτ(t) = ρ² ĉ₁²
  k̂₁³ ‖ψ_τ‖ s_τ(t)/ε, if ‖s_τ(t)‖ ≤ ε": the switching condition as printed
contradicts: >-
  the squares of the printed inner branch, "ρ² ĉ₁² k̂₁³ ‖ψ_τ‖ s_τ(t)/ε" (γ²-like, as in the
  default Corless-Leitmann form), which the inner branch γ s/ε drops; the default departs
  from the printed condition instead (docs/model.md [D5])
overrides:
  controllers.avftc.boundary_layer: literal
