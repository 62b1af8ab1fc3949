"""A controller of :mod:`prox_env.task.control` as a Stable-Baselines3 ``PolicyPredictor``.

    env = gym.make("prox_env/ProxOpsPaper-v0", control_period=0.1)
    policy = ControllerPolicy(make_controller("avftc", env.unwrapped.scenario), env)
    obs, _ = env.reset()
    action, _ = policy.predict(obs)            # what stable_baselines3 evaluate_policy calls

The controller reads the privileged :class:`~prox_env.physics.relative.ControlSnapshot` that
the env itself computes (``env.unwrapped.control_snapshot()``), never a copy of the
physics; the observation passed to :meth:`ControllerPolicy.predict` only fixes the
output's batch shape. The action is the commanded wrench as a fraction of the limits,
``u_cmd / limits`` in float64, not clipped: the env's actuator saturation (Eq. 44) is
the only clamp. Then an env step does exactly what :func:`prox_env.task.sim.simulate` does
between two snapshots, so a controller scores the same through either path (up to
the rounding of ``(u / limits) * limits``, ~1 ulp of the command).

A non-finite command raises ``ValueError`` (via :func:`prox_env.task.control.check_wrench`).
:class:`~prox_env.task.control.ControllerDiverged` raised by the controller propagates to
the caller (an evaluation harness records it as status ``"controller_diverged"``):
the env itself never sees it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..task.control import Controller, check_wrench


def _unwrap_env(env):
    """The :class:`~prox_env.envs.env.ProxOpsEnv` behind ``env`` (a gym wrapper stack, or an
    SB3 ``DummyVecEnv`` with one env)."""
    envs = getattr(env, "envs", None)  # SB3 DummyVecEnv / gymnasium SyncVectorEnv
    if envs is not None:
        if len(envs) != 1:
            raise ValueError(f"ControllerPolicy drives one env; got a vector env of {len(envs)}")
        env = envs[0]
    base = getattr(env, "unwrapped", env)
    if not hasattr(base, "control_snapshot") or not hasattr(base, "limits"):
        raise ValueError(f"env must be a prox_env ProxOpsEnv (or wrap one), got {type(base).__name__}")
    return base


class ControllerPolicy:
    """``predict(observation, state=None, episode_start=None, deterministic=True) ->
    (action, None)`` for a controller (``reset()``, ``__call__(snapshot) -> u_cmd``).

    The controller is reset when ``episode_start`` is true, or, when ``episode_start``
    is None, whenever the env is at the first control step of an episode (so a
    plain ``reset(); predict(obs)`` loop works too).
    """

    def __init__(self, controller: Controller, env) -> None:
        self.controller = controller
        self.env = _unwrap_env(env)
        self.name = getattr(controller, "name", type(controller).__name__)
        self._limits = self.env.limits

    def reset(self) -> None:
        """Reset the controller (start of an episode)."""
        self.controller.reset()

    def predict(self, observation: np.ndarray, state: Any = None,
                episode_start: np.ndarray | bool | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, None]:
        """``(action, None)``: the controller's command for the env's current state, as a
        fraction of the limits; ``observation`` only fixes the batch shape (the class docstring
        says when the controller is reset)."""
        obs = np.asarray(observation)
        batched = obs.ndim == 2
        if batched and obs.shape[0] != 1:
            raise ValueError(f"observation: ControllerPolicy drives one env, got a batch of "
                             f"{obs.shape[0]}")
        if episode_start is None:
            start = self.env.control_step == 0
        else:
            start = bool(np.any(episode_start))
        if start:
            self.controller.reset()
        u_cmd = check_wrench(self.controller(self.env.control_snapshot()), self.name)
        action = u_cmd / self._limits
        return (action[None, :] if batched else action), None
