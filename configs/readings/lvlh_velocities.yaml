# The Table 2 velocities read in the LVLH frame of the leader's orbit at t = 0 (x radial,
# z orbit normal), relative to its rotation; the position stays in leader axes [D10].
title: Table 2 velocities in LVLH instead of leader axes
cites: >-
  Table 2 "Relative translational velocity (m/s) [3.17 1.39 1.89]", "Relative angular
  velocity (rad/s) [3.105 1.397 1.891] × 10⁻³"
contradicts: >-
  "The initial relative position, translational velocity and angular velocity in the
  leader's body-fixed frame ... given in Table 2"
overrides:
  initial_relative.frame: lvlh
