# The leader tumbles at Table 2's rate, Ω⁰(0) = +Q ω̃(0); the follower at twice it [D8].
title: "leader tumbling at +Table 2 rate, Ω⁰(0) = Q ω̃(0) [D8]"
cites: >-
  "The leader is assumed to behave a tumbling body"; Table 2 "Relative angular velocity
  (rad/s) [3.105 1.397 1.891] × 10⁻³"
overrides:
  leader.angular_velocity: [3.105e-3, 1.397e-3, 1.891e-3]
