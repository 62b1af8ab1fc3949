# The torque limit of the discussion of Fig. 5 instead of Section 5's 0.01 N·m [D9].
title: torque limit 0.1 N·m (Fig. 5 discussion)
cites: >-
  "the AVFTC law uses the bounded control torque and force components 0.1 Nm and 5.67 N"
contradicts: >-
  "maximum force and torque components are |τ_ci| ≤ τ_cmax = 0.01 Nm"
overrides:
  actuators.torque_max: 0.1
