"""Stable-Baselines3 on the native vector env: :class:`SB3VecEnv`.

    from prox_env.envs.sb3 import make_sb3_vec_env
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    venv = VecMonitor(make_sb3_vec_env("prox_env/ProxOps-v0", num_envs=16, seed=0))
    PPO("MlpPolicy", venv).learn(100_000)

This module imports stable_baselines3 (``import prox_env`` does not import it).
SB3's ``VecEnv`` conventions, from Gymnasium's SAME_STEP autoreset: ``dones =
terminated | truncated``; a finished row's ``info`` holds its last step's info
(``status``, ``metrics``, ``is_success``, errors, reward terms, ...) plus
``terminal_observation`` and ``TimeLimit.truncated`` (truncated and not terminated),
while the returned observation is already the next episode's; the other rows' infos
are empty dicts (no per-row dicts to build on every step). Rewards are float32.
Wrap in ``VecMonitor`` for episode returns / lengths in the logs.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from ..extras import require

require("stable_baselines3", "prox_env.sb3")
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices  # noqa: E402

from .vector_env import ProxOpsVectorEnv


def unbatch_info(infos: dict[str, Any], i: int) -> dict[str, Any]:
    """Row i of a Gymnasium vector ``infos`` dict as a single-env info dict (keys whose
    ``_key`` mask is set for row i; nested dicts recursively)."""
    out: dict[str, Any] = {}
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get(f"_{key}")
        if mask is not None and not mask[i]:
            continue
        if isinstance(value, dict):
            out[key] = unbatch_info(value, i)
        else:
            item = value[i]
            out[key] = item.item() if isinstance(item, np.generic) else item
    return out


class SB3VecEnv(VecEnv):
    """A :class:`~prox_env.envs.vector_env.ProxOpsVectorEnv` (SAME_STEP autoreset) as an SB3
    ``VecEnv``. Attribute access (``get_attr`` / ``set_attr`` / ``env_method``) goes to
    the vector env itself, the same for every index: its rows have no separate objects."""

    def __init__(self, venv: ProxOpsVectorEnv) -> None:
        venv_base = getattr(venv, "unwrapped", venv)
        if not isinstance(venv_base, ProxOpsVectorEnv):
            raise ValueError(f"venv must be a ProxOpsVectorEnv, got {type(venv_base).__name__}")
        if venv_base.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError(f"venv.autoreset_mode must be SAME_STEP for SB3, got "
                             f"{venv_base.autoreset_mode}")
        self.venv = venv
        self._actions: np.ndarray | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    def reset(self):
        """Reset every row (with the seeds and options given through ``seed()`` /
        ``set_options()``); returns the observations."""
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._options[0] if self._options else {}
        if any(o != options for o in self._options):
            raise ValueError("SB3VecEnv: per-env reset options must be the same for every env")
        obs, infos = self.venv.reset(seed=seeds, options=options or None)
        self.reset_infos = [unbatch_info(infos, i) for i in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Keep ``actions`` for the next :meth:`step_wait`."""
        self._actions = actions

    def step_wait(self):
        """Step every row: ``(observations, rewards, dones, infos)`` in SB3's conventions
        (module docstring)."""
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if dones.any():
            final_info, final_obs = infos["final_info"], infos["final_obs"]
            for i in np.flatnonzero(dones):
                info = unbatch_info(final_info, int(i))
                info["terminal_observation"] = final_obs[i]
                info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                out[i] = info
                self.reset_infos[i] = unbatch_info(infos, int(i))
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        """Close the vector env."""
        self.venv.close()

    def _count(self, indices: VecEnvIndices) -> int:
        if indices is None:
            return self.num_envs
        if isinstance(indices, int):
            return 1
        return len(list(indices) if isinstance(indices, Iterable) else [indices])

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The vector env's attribute, once per requested index."""
        return [getattr(self.venv, attr_name)] * self._count(indices)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set the vector env's attribute (one for every row)."""
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None,
                   **method_kwargs) -> list[Any]:
        """Call the vector env's method once; its result, once per requested index."""
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result] * self._count(indices)

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:
        """False for every index: the rows are not separate wrapped envs."""
        return [False] * self._count(indices)

    def get_images(self):
        """Not supported: the vector env does not render."""
        raise NotImplementedError("the vector env does not render")


def make_sb3_vec_env(env_id: str = "prox_env/ProxOps-v0", num_envs: int = 8,
                     seed: int | None = None, **kwargs: Any) -> SB3VecEnv:
    """``gym.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point",
    autoreset_mode=SAME_STEP, **kwargs)`` as an :class:`SB3VecEnv`, seeded with ``seed``
    (row i gets seed + i at its first reset)."""
    import prox_env  # noqa: F401  (registers the ids)

    venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    sb3 = SB3VecEnv(venv)
    if seed is not None:
        sb3.seed(seed)
    return sb3
