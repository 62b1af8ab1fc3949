"""A prox_env plugin: a proportional-derivative controller, registered as ``pd``.

Importing this module registers the controller (one ``register_controller`` call), so
any of these brings it into a process:

* ``prox-env evaluate --import pd_controller_plugin --policy pd`` (the module on
  ``PYTHONPATH``); ``prox-env campaign --import ...`` forwards the import to its worker
  processes and Ray tasks;
* installing this folder (``pip install -e examples/pd_controller_plugin``): its
  ``pyproject.toml`` declares the entry point ``pd`` of group ``prox_env.controllers``,
  which prox_env loads the first time ``pd`` is asked for, in whatever process asks;
* ``import pd_controller_plugin`` in your own code.

The law: u = [−J (k_Θ Θ̃ + k_ω ω̃); −m (k_β β̃ + k_ν ν̃)] with the nominal inertia J and
mass m, its gains in the scenario's ``controllers.pd`` section like any baseline's
(``--set controllers.pd.k_beta=2.5e-3``). It has no compiled form: batched (campaigns),
it runs as one Python controller per row of the vector env.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prox_env.baselines import register_controller
from prox_env.baselines.settings import controller_section


@dataclass(frozen=True)
class PDGains:
    """The ``controllers.pd`` section of a scenario (``--set controllers.pd.k_beta=...``)."""

    k_theta: float = 0.01   # attitude stiffness (1/s²)
    k_omega: float = 0.2    # attitude damping (1/s)
    k_beta: float = 1e-3    # position stiffness (1/s²)
    k_nu: float = 0.06      # position damping (1/s)


class PDController:
    """u = [−J (k_Θ Θ̃ + k_ω ω̃); −m (k_β β̃ + k_ν ν̃)] with the nominal J and m."""

    name = "pd"

    def __init__(self, gains: PDGains, inertia, mass: float):
        self.gains, self.inertia, self.mass = gains, np.asarray(inertia, dtype=float), mass

    def reset(self) -> None:
        """No internal state."""

    def __call__(self, snapshot) -> np.ndarray:
        g = self.gains
        theta, beta = snapshot.eta_tilde[:3], snapshot.eta_tilde[3:]
        omega, nu = snapshot.xi_rel[:3], snapshot.xi_rel[3:]
        torque = -self.inertia @ (g.k_theta * theta + g.k_omega * omega)
        force = -self.mass * (g.k_beta * beta + g.k_nu * nu)
        return np.concatenate([torque, force])


def build_pd(scenario, seed):
    """The registry's builder: a scenario (and a seed, unused) -> a controller."""
    gains = controller_section(scenario, "pd", PDGains)  # defaults + controllers.pd
    return PDController(gains, scenario.follower.inertia_nominal,
                        scenario.follower.mass_nominal)


register_controller("pd", build_pd, settings=PDGains, summary="PD on the nominal model (plugin)")
