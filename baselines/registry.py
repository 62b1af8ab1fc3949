"""The controller registry: one place that knows every baseline controller.

Each entry names a controller, how to build it from a scenario, the dataclass of its
settings in the scenario's ``controllers`` section (None for controllers without
settings), and optionally its compiled form for the kernel (:class:`CompiledLaw`: which
of the kernel's laws it runs and the packer of that law's parameters). The command
line's ``--controller`` / ``--policy`` names, the leaderboard, the scenario check, the
compiled law table (:func:`kernel_law`) and the batched policies of campaigns all read
this table, so adding a controller is one :func:`register_controller` call::

    from prox_env.baselines import register_controller
    register_controller("pd", lambda scenario, seed: MyPD(scenario), summary="my PD law")

A registration lasts for the process; to reach the command line and the worker
processes of a campaign, the call sits in a module named by ``--import`` or declared
as an entry point (:mod:`prox_env.baselines.plugins`), which is looked up by name the
first time a name is not registered.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from prox_env.physics.actuators import wrench_limits
from prox_env.scenario.config import Scenario
from prox_env.task.laws import LAW_CODES, BaseLaw
from prox_env.scenario.validation import ConfigError

from . import kernel_laws, plugins
from .avftc import AVFTC, AVFTCGains
from .mpc import MPC, MPCSettings
from .settings import GAMMA_SCHEDULE_KEY, controller_section, gamma_schedule
from .trivial import RandomController, ZeroController
from .tsmc import TSMC, TSMCGains


@dataclass(frozen=True)
class CompiledLaw:
    """A controller's compiled form: one of the laws the kernel runs
    (:func:`prox_env.task.laws.law_command` dispatches on its code) and the packer of its
    parameters. The native vector env then steps the law for every row in the same call
    as the dynamics (campaigns; the residual env's base law)."""

    #: The kernel law it runs: a key of :data:`prox_env.task.laws.LAW_CODES`.
    law: str
    #: ``pack(scenario) -> params``: the law's parameter block (``LAW_PARAMS_SIZE`` floats,
    #: the law's layout in :mod:`prox_env.task.laws`) configured from ``scenario`` exactly as
    #: the entry's ``build(scenario, seed)`` configures the Python controller.
    pack: Callable[[Scenario], Sequence[float]]

    def __post_init__(self) -> None:
        if self.law not in LAW_CODES:
            raise ValueError(f"compiled law must be one of the kernel's laws "
                             f"({', '.join(LAW_CODES)}), got {self.law!r}")
        if not callable(self.pack):
            raise ValueError(f"compiled law {self.law}: pack must be a function "
                             f"scenario -> params, got {type(self.pack).__name__}")

    def __call__(self, scenario: Scenario) -> BaseLaw:
        """The packed law for ``scenario`` (what ``EnvOptions.base_law`` takes)."""
        return BaseLaw(self.law, tuple(self.pack(scenario)))


@dataclass(frozen=True)
class ControllerEntry:
    """One registered controller."""

    #: Name used on the command line and in results (``--policy avftc``).
    name: str
    #: ``build(scenario, seed) -> controller`` (``reset()``, ``__call__(snapshot)``).
    build: Callable[[Scenario, int | None], Any]
    #: Settings dataclass read from ``controllers.<name>`` (None: no settings).
    settings: type | None = None
    #: One line for help texts.
    summary: str = ""
    #: The compiled form for the kernel (None: the Python controller only; batched, it
    #: runs as one controller per row of the vector env).
    compiled: CompiledLaw | None = None
    #: The module that registered it (``__main__`` for a script's own registration).
    module: str = ""
    #: Whether it is one of the controllers shipped with prox_env (never replaced).
    builtin: bool = False

    def kernel_law(self, scenario: Scenario) -> BaseLaw:
        """The compiled law configured from ``scenario``; ValueError if it has none."""
        if self.compiled is None:
            raise ValueError(f"controller {self.name!r} has no compiled form; the controllers "
                             f"with one: {', '.join(compiled_controller_names())}")
        return self.compiled(scenario)


_REGISTRY: dict[str, ControllerEntry] = {}


def register_controller(name: str, build: Callable[[Scenario, int | None], Any], *,
                        settings: type | None = None, summary: str = "",
                        law: str | None = None,
                        pack: Callable[[Scenario], Sequence[float]] | None = None,
                        replace: bool = False) -> ControllerEntry:
    """Add controller ``name``; returns its entry. ``law`` and ``pack`` (both or neither)
    give its compiled form (:class:`CompiledLaw`). A built-in name is never replaced;
    another registered name only with ``replace=True``."""
    return _register(name, build, settings=settings, summary=summary, law=law, pack=pack,
                     replace=replace, module=sys._getframe(1).f_globals.get("__name__", ""))


def _register(name, build, *, settings, summary, law, pack, replace, module,
              builtin=False) -> ControllerEntry:
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"controller name must be an identifier, got {name!r}")
    if name == GAMMA_SCHEDULE_KEY:
        raise ValueError(f"controller name {name!r} is reserved for the Γ schedule")
    if not callable(build):
        raise ValueError(f"controller {name!r}: build must be a function (scenario, seed) -> "
                         f"controller, got {type(build).__name__}")
    if (law is None) != (pack is None):
        raise ValueError(f"controller {name!r}: give both law and pack (its compiled form), "
                         f"or neither")
    old = _REGISTRY.get(name)
    if old is not None and old.builtin:
        raise ValueError(f"controller {name!r} is built in; register yours under another name")
    if old is not None and not replace:
        raise ValueError(f"controller {name!r} is already registered (by {old.module or '?'}); "
                         f"pass replace=True to replace it")
    compiled = None if law is None else CompiledLaw(law, pack)
    entry = ControllerEntry(name, build, settings, summary, compiled, module, builtin)
    _REGISTRY[name] = entry
    return entry


def controller_names() -> tuple[str, ...]:
    """The registered controller names, in registration order (the built-in ones, then
    those registered in this process; an entry-point plugin once it has been used)."""
    return tuple(_REGISTRY)


def compiled_controller_names() -> tuple[str, ...]:
    """The registered controllers that have a compiled form, in registration order."""
    return tuple(name for name, e in _REGISTRY.items() if e.compiled is not None)


def plugin_names() -> tuple[str, ...]:
    """The controllers that installed distributions declare as entry points
    (:data:`~prox_env.baselines.plugins.ENTRY_POINT_GROUP`) and that are not registered
    yet (metadata only: nothing is imported)."""
    return tuple(sorted(n for n in _plugin_table() if n not in _REGISTRY))


def _plugin_table() -> dict:
    """The installed entry points by name; one whose name is a built-in controller's is
    refused (it would never be loaded: the built-in wins)."""
    table = plugins.entry_points()
    for name, ep in table.items():
        entry = _REGISTRY.get(name)
        if entry is not None and entry.builtin:
            raise plugins.PluginError(f"entry point {plugins.describe(ep)}: {name!r} is a "
                                      f"built-in controller; the plugin must declare another "
                                      f"name")
    return table


def find_controller(name: str) -> ControllerEntry | None:
    """The entry of controller ``name``, loading the entry-point plugin of that name if
    no registration has made it yet; None if there is neither. A plugin that fails, or
    an entry point that does not register its name, raises
    :class:`~prox_env.baselines.plugins.PluginError`."""
    entry = _REGISTRY.get(name)
    if entry is not None or not isinstance(name, str):
        return entry
    ep = _plugin_table().get(name)
    if ep is None:
        return None
    plugins.load_entry_point(ep)
    entry = _REGISTRY.get(name)
    if entry is None:
        raise plugins.PluginError(f"entry point {name} = {ep.value!r} did not register a "
                                  f"controller named {name!r}")
    return entry


def known_names_text() -> str:
    """The registered names, and the installed plugins not loaded yet, for messages."""
    text = ", ".join(_REGISTRY)
    try:
        more = plugin_names()
    except plugins.PluginError:
        more = ()
    return text + (f" (installed plugins: {', '.join(more)})" if more else "")


def controller_entry(name: str) -> ControllerEntry:
    """The registry entry of controller ``name`` (an entry-point plugin is loaded on first
    use); ValueError naming the known ones if there is none."""
    entry = find_controller(name)
    if entry is None:
        raise ValueError(f"unknown controller {name!r}; choose one of {known_names_text()}")
    return entry


def make_controller(name: str, scenario: Scenario, seed: int | None = None):
    """The registered controller ``name`` configured from ``scenario`` (its settings,
    the nominal model, limits; ``seed`` for stochastic ones)."""
    return controller_entry(name).build(scenario, seed)


def kernel_law(name: str, scenario: Scenario) -> BaseLaw:
    """The compiled form of controller ``name`` configured from ``scenario`` exactly as
    ``make_controller(name, scenario)`` is (gains, [D11] Γ schedule, control period,
    nominal model): its registry entry's :class:`CompiledLaw`."""
    return controller_entry(name).kernel_law(scenario)


def check_scenario(scenario: Scenario) -> Scenario:
    """Validate every section of ``scenario.controllers`` against its controller's
    settings (and the Γ schedule); returns ``scenario``. A section no registered
    controller (nor an installed plugin of that name) owns, or a bad value, raises
    ConfigError naming the path."""
    for key in scenario.controllers:
        if key == GAMMA_SCHEDULE_KEY:
            gamma_schedule(scenario)
            continue
        entry = find_controller(key)
        if entry is not None and entry.settings is not None:
            controller_section(scenario, key, entry.settings)
        else:
            owners = [n for n, e in _REGISTRY.items() if e.settings is not None]
            allowed = ", ".join([*owners, GAMMA_SCHEDULE_KEY])
            raise ConfigError(f"unknown key 'controllers.{key}' (allowed keys under "
                              f"'controllers': {allowed})")
    return scenario


def _random(scenario: Scenario, seed: int | None):
    a = scenario.actuators
    return RandomController(wrench_limits(a.torque_max, a.force_max), seed=seed)


def _builtin(name, build, **kwargs) -> None:
    _register(name, build, replace=False, module=__name__, builtin=True,
              **{"settings": None, "summary": "", "law": None, "pack": None, **kwargs})


_builtin("zero", lambda scenario, seed: ZeroController(), law="none",
         pack=kernel_laws.zero_params, summary="no control: the follower drifts")
_builtin("random", _random, summary="uniform random wrench within the limits")
_builtin("tsmc", lambda scenario, seed: TSMC.from_scenario(scenario), settings=TSMCGains,
         law="tsmc", pack=kernel_laws.tsmc_params,
         summary="terminal sliding mode control (Eq. 37)")
_builtin("avftc", lambda scenario, seed: AVFTC.from_scenario(scenario), settings=AVFTCGains,
         law="avftc", pack=kernel_laws.avftc_params,
         summary="adaptive variable-structure finite-time control (Eq. 53-55, 64)")
_builtin("mpc", lambda scenario, seed: MPC.from_scenario(scenario), settings=MPCSettings,
         summary="minimum-fuel model-predictive control (cone program, AVFTC attitude)")


def resolved_settings(scenario: Scenario) -> dict[str, dict[str, Any]]:
    """Every registered controller's settings for ``scenario`` (its ``controllers``
    values over the controllers' defaults) and the Γ schedule, as plain dicts: what
    the scenario's ``controllers`` section means in full."""
    from prox_env.scenario.validation import to_plain

    check_scenario(scenario)
    out = {name: to_plain(controller_section(scenario, name, e.settings))
           for name, e in _REGISTRY.items() if e.settings is not None}
    out[GAMMA_SCHEDULE_KEY] = to_plain(gamma_schedule(scenario))
    return out


def resolved_scenario_dict(scenario: Scenario) -> dict[str, Any]:
    """``scenario.to_dict()`` with the ``controllers`` section resolved in full
    (:func:`resolved_settings`): every value a run of the scenario uses."""
    return {**scenario.to_dict(), "controllers": resolved_settings(scenario)}
