# TSMC's switching term K_H sgn(s) as printed in Eq. 37, instead of the sat(s, ε) of Remark 2.
title: TSMC with sgn(s) as printed in Eq. 37
cites: >-
  Eq. 37 "u_c = −(u_g + ad*_ξ I ξ + I(ad_ξ Ad_h⁻¹ ξ⁰ − Ad_h⁻¹ ξ̇⁰ + K G(η̃) ξ̃) + K_H sgn(s))"
overrides:
  controllers.tsmc.switching: sgn
