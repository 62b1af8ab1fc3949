"""The controller interface shared by every policy that flies the follower.

A controller is any object with ``reset()`` and ``__call__(snapshot) -> u_cmd``:
it reads the :class:`~prox_env.physics.relative.ControlSnapshot` of the current control
step and returns the commanded wrench ``[tau; phi]`` (6,) in N m and N, before
saturation. It may expose ``diagnostics() -> dict[str, float]`` (e.g. adaptive
estimates) which the simulation records at every control step.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from ..physics.relative import ControlSnapshot


class ControllerDiverged(RuntimeError):
    """A controller's internal state left its valid range (overflow, NaN)."""


@runtime_checkable
class Controller(Protocol):
    """What the simulation and the env adaptor require of a controller: ``reset()`` and
    ``__call__(snapshot) -> u_cmd`` (module docstring)."""

    def reset(self) -> None:
        """Start a new run: clear any internal state (adaptive estimates, filters)."""

    def __call__(self, snapshot: ControlSnapshot) -> np.ndarray: ...


class ZeroController:
    """Commands no wrench at all: the free drift of the follower."""

    name = "zero"

    def reset(self) -> None:
        """Nothing to reset: the controller has no state."""
        pass

    def __call__(self, snapshot: ControlSnapshot) -> np.ndarray:
        return np.zeros(6)


def check_wrench(u, source: str) -> np.ndarray:
    """A commanded wrench as a finite float (6,) array, or a ValueError naming the problem."""
    u = np.asarray(u, dtype=float)
    if u.shape != (6,):
        raise ValueError(f"{source}: commanded wrench must have shape (6,), got {u.shape}")
    if not np.all(np.isfinite(u)):
        raise ValueError(f"{source}: commanded wrench is not finite: {u}")
    return u
