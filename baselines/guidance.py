"""Guidance on a sliding-mode law: ``prox_env/ProxOpsGuidance-v1``.

The learned policy decides how the approach is flown, the sliding-mode law keeps the
attitude and does the capture (issue 17). With f the policy's action after the low-pass
filter of time constant ``action_filter_s``:

* approach (phase 0): force φ = f_φ · φ_max (full authority: the policy's force alone),
  torque τ = sat(τ_law) + ``approach_torque_scale`` · f_τ · τ_max;
* capture (phase 1, for good once ‖a‖ < ``capture_radius_m`` and ‖ν̃‖ <
  ``capture_speed_mps``, or at the latest at t_f − ``capture_lead_s``): the residual law of
  ``ProxOpsResidual-v1``, u = sat(u_law) + ``action_scale`` · f · limits.

Every hand-over rule and bound is a field of :class:`prox_env.envs.env_setup.GuidanceOptions`.
The base law (AVFTC by default) runs throughout, so its adaptive estimates evolve from
t = 0 as in AVFTC's own flight, although its force is not applied before capture. The
observation ("v1" with guidance, 31 entries) adds to the residual env's 25 the phase, the
time left and t_f in seconds (/1000) and the leader's body rate, so one policy can fly
several flight times and leader rates. Same physics, task, randomisation and benchmark
reward as ``ProxOps-v0``: a guidance policy scores on the same leaderboard.
"""

from __future__ import annotations

from typing import Any

from prox_env.envs.env import ProxOpsEnv
from prox_env.envs.vector_env import ProxOpsVectorEnv

from .residual import DEFAULT_BASE_CONTROLLER, RESIDUAL_DEFAULTS, residual_options

#: The guidance env's defaults (each an env option, overridable): the residual env's,
#: with the guidance path on (``GuidanceOptions`` defaults).
GUIDANCE_DEFAULTS = {**RESIDUAL_DEFAULTS, "guidance": {}}


def guidance_options(base_controller: str, options: dict[str, Any]) -> dict[str, Any]:
    """The env options of a guidance env: the defaults, ``options`` over them, and the
    base law compiled from the scenario the env runs."""
    return residual_options(base_controller, {**GUIDANCE_DEFAULTS, **options})


class GuidanceProxOpsEnv(ProxOpsEnv):
    """:class:`~prox_env.envs.env.ProxOpsEnv` on the guidance action path (module docstring).
    Arguments: ``base_controller`` ("avftc" | "tsmc") and the env options (defaults
    :data:`GUIDANCE_DEFAULTS`)."""

    @staticmethod
    def env_options(kwargs: dict[str, Any]) -> dict[str, Any]:
        """The env options (``EnvOptions``' arguments) these constructor arguments give,
        as ``__init__`` builds them (what a config check validates)."""
        options = {k: v for k, v in kwargs.items() if k not in ("base_controller", "render_mode")}
        return guidance_options(kwargs.get("base_controller", DEFAULT_BASE_CONTROLLER), options)

    def __init__(self, *, base_controller: str = DEFAULT_BASE_CONTROLLER,
                 render_mode: str | None = None, **options: Any):
        super().__init__(render_mode=render_mode, **guidance_options(base_controller, options))
        self.base_controller = base_controller
        # pickles with its own arguments (the compiled law is rebuilt from the scenario)
        self._ezpickle_kwargs = {"base_controller": base_controller, "render_mode": render_mode,
                                 **options}


class GuidanceProxOpsVectorEnv(ProxOpsVectorEnv):
    """The native vector form of :class:`GuidanceProxOpsEnv`."""

    def __init__(self, num_envs: int = 1, *, base_controller: str = DEFAULT_BASE_CONTROLLER,
                 **kwargs: Any):
        vector_args = {k: kwargs.pop(k) for k in ("autoreset_mode", "parallel", "render_mode")
                       if k in kwargs}
        super().__init__(num_envs, **vector_args, **guidance_options(base_controller, kwargs))
        self.base_controller = base_controller
