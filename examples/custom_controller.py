"""Write a controller of your own and score it on the leaderboard.

A controller is any object with ``reset()`` and ``__call__(snapshot) -> wrench``: it
reads the ``ControlSnapshot`` of the current control step (tracking error η̃ = [Θ̃; β̃],
relative twist ξ̃ = [ω̃; ν̃], and the privileged state) and returns the commanded
wrench [τ; φ] in N·m and N, before saturation. Registered under a name, it is a
``--policy`` like TSMC and AVFTC: ``evaluate``, ``compare``, campaigns and the command
line all find it through the controller registry.

Here: a proportional-derivative law on the nominal model, u = −J(k_Θ Θ̃ + k_ω ω̃) for
the torque and −m(k_β β̃ + k_ν ν̃) for the force, with its gains in the scenario's
``controllers.pd`` section like any baseline's.

    python examples/custom_controller.py

PROX_ENV_EXAMPLE_BUDGET=tiny scores 2 randomised episodes instead of 20 (what CI runs).
"""

import os
from dataclasses import dataclass

import numpy as np

from prox_env.agents.evaluate import evaluate, markdown_table
from prox_env.baselines import register_controller
from prox_env.baselines.settings import controller_section

TINY = os.environ.get("PROX_ENV_EXAMPLE_BUDGET") == "tiny"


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
        pass  # no internal state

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


def main() -> None:
    register_controller("pd", build_pd, settings=PDGains, summary="PD on the nominal model")

    # the paper case, then randomised episodes: every policy faces the same seeds
    paper, _ = evaluate(["pd", "avftc", "tsmc"], env_id="prox_env/ProxOpsPaper-v0")
    print(markdown_table(paper, title="Paper case (ProxOpsPaper-v0)"))
    episodes = 2 if TINY else 20
    randomised, _ = evaluate(["pd", "avftc"], env_id="prox_env/ProxOps-v0", episodes=episodes)
    print()
    print(markdown_table(randomised, title=f"Randomised (ProxOps-v0), {episodes} episodes, "
                                           f"medians"))

    # the gains are scenario fields like any baseline's: a stiffer position loop
    stiffer, _ = evaluate(["pd"], env_id="prox_env/ProxOpsPaper-v0",
                          env_kwargs={"scenario_overrides": {"controllers.pd.k_beta": 2.5e-3,
                                                             "controllers.pd.k_nu": 0.1}})
    print()
    print(markdown_table(stiffer, title="PD with k_beta = 2.5e-3, k_nu = 0.1"))


if __name__ == "__main__":
    main()
