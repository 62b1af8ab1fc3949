"""An action space for agents that command the thrusters directly (issue 18 item 3):
{-1, 0, +1} per translational axis (fire the - thruster, none, the + one, for the whole
control period) and a continuous torque (the reaction wheels).

    env = ThrusterActions(gym.make("prox_env/ProxOps-v0",
                                   scenario_overrides={"actuators.mode": "on_off"}))
    env.action_space   # Dict(torque: Box(-1, 1, (3,)), thrusters: MultiDiscrete([3 3 3]))

Gymnasium has no mixed discrete/continuous box, so the mixed action is a ``Dict`` of a
``Box`` and a ``MultiDiscrete`` part (RLlib's PPO/IMPALA take ``Dict`` action spaces).
Stable-Baselines3 takes no ``Dict`` or ``Tuple`` action: with ``torque_levels=n`` (odd,
>= 3) the wrapper exposes one ``MultiDiscrete([n, n, n, 3, 3, 3])`` instead, the torque
on n evenly spaced levels of [-1, 1], which SB3's PPO and A2C take (SAC, TD3 and DDPG need
a ``Box``; they fly the continuous action of the env itself).

Either way the action becomes the env's own ``Box`` action, [torque / tau_max; thruster
sign], so with ``actuators.mode: on_off`` a thruster command fires for the whole period
(on-time = period) and with the continuous actuators it commands +-phi_max; the env's
action path (the v1 filter, a base law) applies to it as to any action.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class ThrusterActions(gym.ActionWrapper):
    """Actions as thruster commands (module docstring): ``Dict(torque=Box(-1, 1, (3,)),
    thrusters=MultiDiscrete([3, 3, 3]))``, or ``MultiDiscrete([n] * 3 + [3] * 3)`` with
    ``torque_levels=n``. Thruster entry j in {0, 1, 2} commands j - 1 on its axis."""

    def __init__(self, env: gym.Env, torque_levels: int | None = None):
        super().__init__(env)
        if not (isinstance(env.action_space, spaces.Box) and env.action_space.shape == (6,)):
            raise ValueError(f"ThrusterActions wraps an env with a Box (6,) action, got "
                             f"{env.action_space}")
        if torque_levels is not None and (
                isinstance(torque_levels, bool) or not isinstance(torque_levels, int)
                or torque_levels < 3 or torque_levels % 2 == 0):
            raise ValueError(f"torque_levels must be an odd integer >= 3 (or None for a "
                             f"continuous torque), got {torque_levels!r}")
        self.torque_levels = torque_levels
        if torque_levels is None:
            self.action_space = spaces.Dict({
                "torque": spaces.Box(-1.0, 1.0, (3,), np.float32),
                "thrusters": spaces.MultiDiscrete([3, 3, 3])})
        else:
            self.action_space = spaces.MultiDiscrete([torque_levels] * 3 + [3] * 3)

    def action(self, action) -> np.ndarray:
        """The env's (6,) action of a thruster command (bad shapes or values raise)."""
        if self.torque_levels is None:
            if not isinstance(action, dict) or set(action) != {"torque", "thrusters"}:
                raise ValueError(f"action must be a dict with keys 'torque' and 'thrusters', "
                                 f"got {action!r}")
            torque = np.asarray(action["torque"], dtype=float)
            thrusters = np.asarray(action["thrusters"])
        else:
            a = np.asarray(action)
            if a.shape != (6,):
                raise ValueError(f"action must have shape (6,), got {a.shape}")
            levels = self._check_integers(a[:3], self.torque_levels, "action[0:3]")
            torque = levels * (2.0 / (self.torque_levels - 1)) - 1.0
            thrusters = a[3:]
        if torque.shape != (3,):
            raise ValueError(f"the torque must have shape (3,), got {torque.shape}")
        force = self._check_integers(thrusters, 3, "the thrusters") - 1.0
        return np.concatenate((torque, force))

    @staticmethod
    def _check_integers(values, n: int, what: str) -> np.ndarray:
        v = np.asarray(values)
        if v.shape != (3,) or not np.all(np.isfinite(v.astype(float))) \
                or np.any(v.astype(float) != np.round(v.astype(float))) \
                or np.any(v < 0) or np.any(v >= n):
            raise ValueError(f"{what} must be 3 integers in [0, {n - 1}], got {v.tolist()}")
        return v.astype(float)
