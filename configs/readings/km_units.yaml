# The authors' code working in kilometres: both controllers' sliding surfaces see β̃ and ν̃
# in km, and their forces are converted back to N (docs/reproduction.md §5).
title: sliding surfaces in kilometres (length_unit_m = 1000)
cites: >-
  "μ is the gravitational constant of the Earth (398,600.44 km³ s⁻²)"; Table 1 "Semi-major
  axis (km) 26628"; "R = 6378 km is the Earth's equatorial radius"
overrides:
  controllers.avftc.length_unit_m: 1000.0
  controllers.tsmc.length_unit_m: 1000.0
