"""Baseline controllers: TSMC (Eq. 37), AVFTC (Eq. 53-55, 64) and trivial references.

Every controller has ``reset()`` and ``__call__(snapshot) -> u_cmd`` (the
interface of :mod:`prox_env.task.control`), so the simulation loop and the
environment's policy adaptor drive them all the same way.
"""

from __future__ import annotations

from pathlib import Path

from prox_env._jit_cache import PACKAGE_DIR as _ENV_LIBRARY_DIR
from prox_env._jit_cache import ensure_fresh_cache

# before any kernel of this package loads from the cache: they call the env library's
ensure_fresh_cache(Path(__file__).resolve().parent, depends_on=[_ENV_LIBRARY_DIR])

from .avftc import AVFTC, AVFTCGains
from .plugins import ENTRY_POINT_GROUP, PluginError, import_plugins
from .registry import (CompiledLaw, ControllerEntry, check_scenario, compiled_controller_names,
                       controller_entry, controller_names, find_controller, kernel_law,
                       make_controller, plugin_names, register_controller,
                       resolved_scenario_dict, resolved_settings)
from .schedule import GammaSchedule
from .sliding import sliding_variable
from .trivial import RandomController, ZeroController
from .tsmc import TSMC, TSMCGains

__all__ = ["AVFTC", "AVFTCGains", "TSMC", "TSMCGains", "GammaSchedule", "RandomController",
           "ZeroController", "ControllerEntry", "register_controller", "controller_names",
           "controller_entry", "make_controller", "check_scenario", "resolved_settings",
           "resolved_scenario_dict", "sliding_variable", "kernel_law", "KERNEL_LAWS",
           "CompiledLaw", "compiled_controller_names", "find_controller", "plugin_names",
           "import_plugins", "PluginError", "ENTRY_POINT_GROUP"]


def __getattr__(name: str):
    """``KERNEL_LAWS``: the registered controllers with a compiled form, read from the
    registry when asked (a plugin registered later is in it)."""
    if name == "KERNEL_LAWS":
        return compiled_controller_names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
