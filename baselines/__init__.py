"""Baseline controllers: TSMC (Eq. 37), AVFTC (Eq. 53-55, 64) and trivial references.

Every controller has ``reset()`` and ``__call__(snapshot) -> u_cmd`` (the
interface of :mod:`prox_env.control`), so the simulation loop and the
environment's policy adaptor drive them all the same way.
"""

from __future__ import annotations

from pathlib import Path

from prox_env._jit_cache import PACKAGE_DIR as _ENV_LIBRARY_DIR
from prox_env._jit_cache import ensure_fresh_cache

# before any kernel of this package loads from the cache: they call the env library's
ensure_fresh_cache(Path(__file__).resolve().parent, depends_on=[_ENV_LIBRARY_DIR])

from .avftc import AVFTC, AVFTCGains
from .registry import (ControllerEntry, check_scenario, controller_entry, controller_names,
                       make_controller, register_controller, resolved_scenario_dict,
                       resolved_settings)
from .kernel_laws import KERNEL_LAWS, kernel_law
from .schedule import GammaSchedule
from .sliding import sliding_variable
from .trivial import RandomController, ZeroController
from .tsmc import TSMC, TSMCGains

__all__ = ["AVFTC", "AVFTCGains", "TSMC", "TSMCGains", "GammaSchedule", "RandomController",
           "ZeroController", "ControllerEntry", "register_controller", "controller_names",
           "controller_entry", "make_controller", "check_scenario", "resolved_settings",
           "resolved_scenario_dict", "sliding_variable", "kernel_law", "KERNEL_LAWS"]
