"""The packers of the controllers' compiled form for the kernel: each turns a scenario
into the parameter block of one of the kernel's laws (:mod:`prox_env.task.laws`), configured
exactly as the Python controller is. The controller registry carries them
(:class:`~prox_env.baselines.registry.CompiledLaw`, ``register_controller(..., law=,
pack=)``); :func:`~prox_env.baselines.registry.kernel_law` packs a registered
controller's law into a :class:`prox_env.task.laws.BaseLaw`, which the native vector env
steps for every row in the same call as the dynamics.

The Python controllers (:class:`~prox_env.baselines.AVFTC`, :class:`~prox_env.baselines.TSMC`)
remain the readable reference; the kernel path equals them to 1e-12 over a paper run
(tests/test_kernel_laws.py).
"""

from __future__ import annotations

import numpy as np

from prox_env.scenario.config import Scenario
from prox_env.task.laws import AVFTC_LAYOUT, LAW_PARAMS_SIZE, TSMC_LAYOUT, pack_law

from .avftc import AVFTC, BOUNDARY_CODES, REGRESSOR_CODES
from .tsmc import SWITCHING_CODES, TSMC


def avftc_params(scenario: Scenario) -> np.ndarray:
    """AVFTC's gains, [D11] Γ schedule, control period and initial estimates for
    ``scenario`` in the ``AV_*`` layout of the kernel's AVFTC law."""
    c = AVFTC.from_scenario(scenario)
    g = c.gains
    return pack_law(AVFTC_LAYOUT, dict(k1=g.k1_0, k2=g.k2_0, c1=g.c1_0, c2=g.c2_0),
                    gamma=g.gamma, p=g.p, l=g.l, r=g.r, rho=g.rho, rho1=g.rho1, rho2=g.rho2,
                    eps=g.epsilon, boundary=BOUNDARY_CODES[g.boundary_layer],
                    regressor=REGRESSOR_CODES[g.adaptation_regressor],
                    limit=g.estimate_limit, period=c.control_period, unit=g.length_unit_m)


def tsmc_params(scenario: Scenario) -> np.ndarray:
    """TSMC's gains, [D11] Γ schedule and nominal model for ``scenario`` in the ``TS_*``
    layout of the kernel's TSMC law."""
    c = TSMC.from_scenario(scenario)
    g, k = c.gains, c.constants
    return pack_law(TSMC_LAYOUT, None, gamma=g.gamma, kh=g.k_h, r=g.r, eps=g.epsilon,
                    delta=g.delta, j=np.asarray(c.inertia, dtype=float), m=c.mass, mu=k.mu,
                    j2=k.j2, re=k.r_earth, gg_on=float(c.gravity_gradient), j2_on=float(c.j2),
                    unit=g.length_unit_m, switching=SWITCHING_CODES[g.switching])


def zero_params(scenario: Scenario) -> np.ndarray:
    """The kernel's "none" law (zero command) has no parameters: a block of zeros."""
    return np.zeros(LAW_PARAMS_SIZE)


def __getattr__(name: str):
    """``kernel_law`` and ``KERNEL_LAWS`` of earlier versions, now read from the registry
    (:func:`~prox_env.baselines.registry.kernel_law`,
    :func:`~prox_env.baselines.registry.compiled_controller_names`)."""
    if name in ("kernel_law", "KERNEL_LAWS"):
        from . import registry
        return registry.kernel_law if name == "kernel_law" \
            else registry.compiled_controller_names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
