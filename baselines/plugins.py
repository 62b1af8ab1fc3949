"""Plugins: controllers that live in a user's own module or package.

Two routes bring a controller into the registry (:mod:`prox_env.baselines.registry`) of
every process that needs it, the command line's and a campaign's workers alike:

* ``--import MODULE`` (repeatable; rl-zoo's ``--gym-packages`` is the precedent) on the
  commands that fly policies: :func:`import_plugins` imports each module, whose
  ``register_controller`` calls run at import. ``prox-env campaign`` forwards the list to
  its worker processes and Ray tasks and records it in ``campaign.json``, so that
  ``--resume`` imports the same modules; ``prox-env tune --backend ray`` forwards it to
  its trials.
* An installed distribution declaring an entry point in the group
  :data:`ENTRY_POINT_GROUP` (``prox_env.controllers``)::

      [project.entry-points."prox_env.controllers"]
      pd = "pd_controller_plugin"            # a module: importing it registers "pd"
      # or "package.module:register"         # a function, called with no arguments

  The entry point's name is the controller's name. Entry points are loaded lazily: the
  first time a name is asked for that no registration has made (``--policy pd``, a
  scenario's ``controllers.pd`` section), in whatever process asks, so an installed
  plugin needs no ``--import`` anywhere, a broken or slow plugin costs nothing until it
  is used, ``import prox_env.baselines`` stays as light as before, and the default
  leaderboard (the registered controllers) does not change when a plugin is installed.

A plugin that fails says so in one line naming the module (or entry point) and the
error; a plugin may not reuse a built-in controller's name.
"""

from __future__ import annotations

import importlib
import re
import sys
from collections.abc import Iterable

#: The entry-point group that declares controllers (``name = "module"`` or
#: ``name = "module:function"``).
ENTRY_POINT_GROUP = "prox_env.controllers"

#: What ``--import`` takes: a dotted module name (never a file path: nothing is executed
#: from a path a configuration names).
_MODULE_NAME = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


class PluginError(ValueError):
    """A plugin module or entry point that cannot be used; the message names it."""


def import_plugins(modules: Iterable[str], flag: str = "--import") -> tuple[str, ...]:
    """Import each of ``modules`` (dotted module names), in order, so that their
    ``register_controller`` calls run; returns them as a tuple. A module already imported
    is not imported again. A name that is not a module name, a module that is not found,
    or one whose import raises gives one :class:`PluginError` line naming it (``flag``
    is the option named in the message)."""
    names = tuple(modules)
    for name in names:
        if not isinstance(name, str) or not _MODULE_NAME.match(name):
            raise PluginError(f"{flag} {name!r}: not a module name (a dotted Python name "
                              f"such as my_package.controllers, importable from sys.path)")
        if name in sys.modules:
            continue
        try:
            importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name is not None and (name == exc.name or name.startswith(exc.name + ".")):
                raise PluginError(f"{flag} {name}: no module named {exc.name!r} (is it "
                                  f"installed, or on PYTHONPATH?)") from None
            raise PluginError(f"{flag} {name}: importing it failed: {_one_line(exc)}") from exc
        except PluginError as exc:
            raise PluginError(f"{flag} {name}: {exc}") from exc
        except Exception as exc:  # noqa: BLE001 (a plugin may raise anything: one line)
            raise PluginError(f"{flag} {name}: importing it raised {_one_line(exc)}") from exc
    return names


def entry_points() -> dict:
    """{name: importlib.metadata.EntryPoint} of the group :data:`ENTRY_POINT_GROUP` in the
    installed distributions (metadata only: nothing is imported). Two distributions
    declaring the same name give a :class:`PluginError`."""
    from importlib.metadata import entry_points as installed
    found: dict = {}
    for ep in installed(group=ENTRY_POINT_GROUP):
        if ep.name in found and found[ep.name].value != ep.value:
            raise PluginError(f"entry point {ep.name!r} of group {ENTRY_POINT_GROUP} is declared "
                              f"twice ({describe(found[ep.name])} and {describe(ep)}); uninstall one")
        found[ep.name] = ep
    return found


def load_entry_point(ep) -> None:
    """Load one entry point: import its module and, if it names a function, call it with
    no arguments. Any failure is one :class:`PluginError` line naming the entry point."""
    try:
        obj = ep.load()
        if ep.attr is not None:
            if not callable(obj):
                raise PluginError(f"{ep.value} is not a function")
            obj()
    except PluginError as exc:
        raise PluginError(f"entry point {describe(ep)}: {exc}") from exc
    except Exception as exc:  # noqa: BLE001 (a plugin may raise anything: one line)
        raise PluginError(f"entry point {describe(ep)}: loading it raised "
                          f"{_one_line(exc)}") from exc


def describe(ep) -> str:
    """``name = 'value' (distribution D)``: an entry point, for messages."""
    dist = getattr(getattr(ep, "dist", None), "name", None)
    return f"{ep.name} = {ep.value!r}" + (f" (distribution {dist})" if dist else "")


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
