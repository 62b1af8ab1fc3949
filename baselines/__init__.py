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

from prox_env.actuators import wrench_limits
from prox_env.config import Scenario

from .avftc import AVFTC
from .sliding import sliding_variable
from .trivial import RandomController, ZeroController
from .tsmc import TSMC

CONTROLLERS = ("zero", "random", "tsmc", "avftc")

__all__ = ["AVFTC", "TSMC", "RandomController", "ZeroController", "CONTROLLERS",
           "make_controller", "sliding_variable"]


def make_controller(name: str, scenario: Scenario, seed: int | None = None):
    """The baseline ``name`` configured from ``scenario`` (gains, model, limits)."""
    if name == "zero":
        return ZeroController()
    if name == "random":
        a = scenario.actuators
        return RandomController(wrench_limits(a.torque_max, a.force_max), seed=seed)
    if name == "tsmc":
        return TSMC.from_scenario(scenario)
    if name == "avftc":
        return AVFTC.from_scenario(scenario)
    raise ValueError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
