# The leader does not rotate at t = 0; the follower then starts at Table 2's relative rate [D8].
title: "leader at rest, Ω⁰(0) = 0 [D8]"
cites: >-
  Table 2 "Relative angular velocity (rad/s) [3.105 1.397 1.891] × 10⁻³" (relative to the
  leader; its own rate is not given)
contradicts: >-
  "The leader is assumed to behave a tumbling body"
overrides:
  leader.angular_velocity: [0.0, 0.0, 0.0]
