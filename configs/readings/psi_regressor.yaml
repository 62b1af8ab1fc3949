# The proof's regressor ||psi|| in the k-hat update laws [D6].
title: "k̂ updates with ‖ψ‖ (Eq. 58) [D6]"
cites: >-
  Eq. 58 of the proof "k̃₁ ρ₁ ‖s_τ(t)‖ ‖ψ_τ‖"
contradicts: >-
  Eq. 55a as printed "k̂̇₁(t) = ρ₁ ‖s_τ(t)‖ ‖ξ_τ‖"
overrides:
  controllers.avftc.adaptation_regressor: psi
