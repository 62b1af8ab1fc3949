"""A controller's settings from a scenario's ``controllers`` section.

The scenario file carries the values (``controllers.tsmc.*``, ``controllers.avftc.*``,
``controllers.gamma_schedule.*``); each controller owns its schema (a frozen gains
dataclass of :mod:`prox_env.scenario.validation` sections, whose defaults are the paper's). A
missing section or key takes the controller's default; a bad one raises
:class:`~prox_env.scenario.validation.ConfigError` naming ``controllers.<name>.<key>``.
"""

from __future__ import annotations

import dataclasses

from prox_env.scenario.config import Scenario
from prox_env.scenario.validation import build_section

from .schedule import GammaSchedule

#: The scenario key of the Γ schedule shared by the sliding-mode controllers [D11].
GAMMA_SCHEDULE_KEY = "gamma_schedule"


def controller_section(scenario: Scenario, name: str, cls: type):
    """``scenario.controllers[name]`` validated into the section dataclass ``cls``."""
    return build_section(cls, scenario.controllers.get(name, {}), f"controllers.{name}")


def gamma_schedule(scenario: Scenario) -> GammaSchedule:
    """The scenario's Γ schedule (``controllers.gamma_schedule``) [D11]."""
    return controller_section(scenario, GAMMA_SCHEDULE_KEY, GammaSchedule)


def scheduled_gains(scenario: Scenario, name: str, cls: type):
    """Controller ``name``'s gains (dataclass ``cls`` with a ``gamma`` field) for
    ``scenario``, Γ scheduled for its t_f by :func:`gamma_schedule` [D11]."""
    gains = controller_section(scenario, name, cls)
    gamma = gamma_schedule(scenario).scheduled(gains.gamma, scenario.integration.tf)
    return dataclasses.replace(gains, gamma=tuple(gamma))
