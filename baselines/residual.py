"""Residual control on a sliding-mode law: ``prox_env/ProxOpsResidual-v1``.

The follower's command is the base controller's (compiled, stepped by the kernel with
the dynamics; AVFTC's adaptive estimates evolve as usual) plus a bounded, smooth
correction from the policy (Johannink et al. 2019, Silver et al. 2018):

    u_cmd = sat(u_law(η̃, ξ̃)) + action_scale · f · limits,   f = α f + (1 − α) action

with ``action_scale`` the residual's authority (a fraction of the limits) and f the
action after the low-pass filter of time constant ``action_filter_s``; the base law's
command is clipped to the limits first (``clip_base_law``), so that the residual corrects
what the actuators would apply: AVFTC saturates its approach, where a correction added to
the raw command would be clipped away. The observation
("v1") adds the filter state f and the base law's next command to the 13 entries of v0.
Same physics, task, randomisation and benchmark reward as ``ProxOps-v0``: a residual
policy scores on the same leaderboard.
"""

from __future__ import annotations

from typing import Any

from prox_env.envs.env import ProxOpsEnv
from prox_env.envs.env_setup import EnvOptions, make_setup
from prox_env.envs.vector_env import ProxOpsVectorEnv

from .registry import kernel_law

#: The residual env's defaults (each an env option, overridable).
RESIDUAL_DEFAULTS = {"observation": "v1", "action_scale": 0.2, "action_filter_s": 3.0}
#: The default base controller.
DEFAULT_BASE_CONTROLLER = "avftc"


#: The options that make the scenario an env runs (the file, its overrides, the timing):
#: once resolved, the run scenario replaces them.
SCENARIO_OPTIONS = ("scenario", "scenario_overrides", "control_period", "tf", "dt")


def base_law_options(controller: str, options: dict[str, Any]) -> dict[str, Any]:
    """``options`` (env options) with ``base_law`` set to the compiled law of the
    registered ``controller`` (:func:`~prox_env.baselines.registry.kernel_law`), packed
    from the scenario the env runs (its control period included). The scenario is loaded
    and validated once, here: the options returned carry it as the
    :class:`~prox_env.scenario.config.Scenario` it resolved to (the env takes a Scenario
    as is), so the env does not read the files again. Options with a ``base_law``
    already are returned unchanged."""
    if options.get("base_law") is not None:
        return dict(options)
    # the scenario alone (guidance needs a base law: it is checked with the law, below)
    run = make_setup(EnvOptions.from_kwargs({**options, "base_law": None,
                                             "guidance": None})).scenario
    rest = {k: v for k, v in options.items() if k not in SCENARIO_OPTIONS}
    return {**rest, "scenario": run, "base_law": kernel_law(controller, run)}


def residual_options(base_controller: str, options: dict[str, Any]) -> dict[str, Any]:
    """The env options of a residual env: the defaults, ``options`` over them, and the
    base law compiled from the scenario the env runs (:func:`base_law_options`)."""
    return base_law_options(base_controller, {**RESIDUAL_DEFAULTS, **options})


class ResidualProxOpsEnv(ProxOpsEnv):
    """:class:`~prox_env.envs.env.ProxOpsEnv` with a base controller (module docstring).
    Arguments: ``base_controller`` (a registered controller with a compiled form:
    "avftc", "tsmc", or a plugin's) and the env options (defaults
    :data:`RESIDUAL_DEFAULTS`)."""

    @staticmethod
    def env_options(kwargs: dict[str, Any]) -> dict[str, Any]:
        """The env options (``EnvOptions``' arguments) these constructor arguments give,
        as ``__init__`` builds them (what a config check validates)."""
        options = {k: v for k, v in kwargs.items() if k not in ("base_controller", "render_mode")}
        return residual_options(kwargs.get("base_controller", DEFAULT_BASE_CONTROLLER), options)

    def __init__(self, *, base_controller: str = DEFAULT_BASE_CONTROLLER,
                 render_mode: str | None = None, **options: Any):
        super().__init__(render_mode=render_mode, **residual_options(base_controller, options))
        self.base_controller = base_controller
        # pickles with its own arguments (the compiled law is rebuilt from the scenario)
        self._ezpickle_kwargs = {"base_controller": base_controller, "render_mode": render_mode,
                                 **options}


class ResidualProxOpsVectorEnv(ProxOpsVectorEnv):
    """The native vector form of :class:`ResidualProxOpsEnv`."""

    def __init__(self, num_envs: int = 1, *, base_controller: str = DEFAULT_BASE_CONTROLLER,
                 **kwargs: Any):
        vector_args = {k: kwargs.pop(k) for k in ("autoreset_mode", "parallel", "render_mode")
                       if k in kwargs}
        super().__init__(num_envs, **vector_args, **residual_options(base_controller, kwargs))
        self.base_controller = base_controller
