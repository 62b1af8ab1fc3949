# The exponent of Eq. 68 read as 10^-6: the disturbance torque a tenth of the default [D2].
title: "disturbance torque × 10⁻⁶ N·m (Eq. 68 exponent)"
cites: >-
  Eq. 68 "τ_d(t) = [3 + sin(πt/125) + 4 sin(πt/200); ...] 10⁵ Nm" (the extraction drops the
  exponent's minus sign); Table 4 "0.1339" N·m·s at 1800 s, below the 0.145 N·m·s that
  holding attitude over the whole flight takes under 10⁻⁵ (docs/reproduction.md §3)
contradicts: >-
  Eq. 68's exponent as extracted, "10⁵ Nm", read as 10⁻⁵ (docs/model.md [D2])
overrides:
  disturbance.torque_scale: 0.1
