"""prox_env: spacecraft proximity operations on SE(3).

Importing the package registers the Gymnasium environments (the env modules
themselves load on first ``gymnasium.make``):

* ``prox_env/ProxOps-v0``: randomised episodes around the paper case;
* ``prox_env/ProxOpsPaper-v0``: the paper's fixed case (docs/model.md §6);
* ``prox_env/ProxOps-v1``, ``prox_env/ProxOpsPaper-v1``: the same with a low-pass
  filtered action path whose state is observed;
* ``prox_env/ProxOps-v2``, ``prox_env/ProxOpsPaper-v2``: v0's task at the
  accuracy-budgeted integration step, with a lean step info;
* ``prox_env/ProxOpsResidual-v1``, ``prox_env/ProxOpsResidualPaper-v1``: residual
  control on AVFTC (:mod:`prox_env.baselines.residual`);
* ``prox_env/ProxOpsGuidance-v1``, ``prox_env/ProxOpsGuidancePaper-v1``: the policy flies
  the approach's force, AVFTC the attitude and the capture
  (:mod:`prox_env.baselines.guidance`).

Both have a native vector implementation (``gymnasium.make_vec``). In a process
that has not imported prox_env (e.g. a subprocess worker), use the id
``"prox_env:prox_env/ProxOps-v0"``: ``gymnasium.make`` then imports it first.
"""

import warnings
from importlib import metadata as _metadata
from collections.abc import Mapping
from types import MappingProxyType

from gymnasium.envs.registration import register

from . import _aliases
from ._jit_cache import ensure_fresh_cache, tolerate_full_disk

_aliases.install()  # the flat module paths of 0.2 (prox_env.kernel, ...) keep importing
ensure_fresh_cache()  # before any compiled kernel is loaded from the on-disk cache
tolerate_full_disk()  # a full disk fails a run at its results, not at numba's cache

#: Fallback of :data:`__version__` when the package metadata is missing (the sources run
#: without ``pip install``): a PEP 440 version that says so and sorts below any release.
UNKNOWN_VERSION = "0+unknown"


def _installed_version() -> str:
    """The installed distribution's version (pyproject.toml's), or UNKNOWN_VERSION."""
    try:
        return _metadata.version("prox_env")
    except _metadata.PackageNotFoundError:
        return UNKNOWN_VERSION


#: The version of the installed prox_env distribution (``importlib.metadata``).
__version__ = _installed_version()

#: What every registered id sets on top of its scenario (read-only): the benchmark's
#: control period, the action held for 1 s (10 RK4 steps of the paper's 0.1 s; 600 steps
#: per 600 s episode), a scenario override (``EnvOptions.control_period``). An env class
#: constructed directly flies its scenario's own timing: ``ProxOpsEnv(**REGISTERED_TIMING)``
#: is the registered task's.
REGISTERED_TIMING = MappingProxyType({"control_period": 1.0})
#: What a ``...Paper-vN`` id sets on top of its randomised twin: the paper's fixed case.
_PAPER_CASE = {"scenario": "paper_tf600", "randomization": None}
_ENV = ("prox_env.envs.env:ProxOpsEnv", "prox_env.envs.vector_env:ProxOpsVectorEnv")


#: The make options (``EnvSpec`` fields) of the ids whose ``gym.make`` returns the env
#: itself, without Gymnasium's OrderEnforcing and PassiveEnvChecker wrappers (v2: ~0.4 us
#: of a ~5.5 us step, ``tools/step_profile.py``). The env keeps what they guard: it refuses
#: step() and render() before reset() (and step() after the episode ended) itself, and it
#: passes ``gymnasium.utils.env_checker.check_env`` (tests/test_env.py checks both on every
#: such id). ``gym.make(id, disable_env_checker=False)`` still adds the checker.
_UNWRAPPED_MAKE = MappingProxyType({"order_enforce": False, "disable_env_checker": True})


def _register_pair(name: str, version: str, entry_points: tuple[str, str],
                   kwargs: dict | None = None, make: Mapping | None = None) -> None:
    """Register ``prox_env/{name}-{version}`` (randomised episodes) and
    ``prox_env/{name}Paper-{version}`` (the paper case), both with ``kwargs`` (the env's
    arguments) and ``make`` (``EnvSpec`` fields: what ``gym.make`` wraps it in)."""
    entry_point, vector_entry_point = entry_points
    for suffix, case in (("", {}), ("Paper", _PAPER_CASE)):
        register(id=f"prox_env/{name}{suffix}-{version}", entry_point=entry_point,
                 vector_entry_point=vector_entry_point,
                 kwargs={**REGISTERED_TIMING, **case, **(kwargs or {})}, **(make or {}))


_register_pair("ProxOps", "v0", _ENV)
# v1: the action path is low-pass filtered (time constant 3 s) and the observation adds
# the filter state f (19 entries); the task, physics and benchmark reward are v0's.
_register_pair("ProxOps", "v1", _ENV, {"observation": "v1", "action_filter_s": 3.0})
# v2: v0's task, observation and action at the accuracy-budgeted step (integration.stepping:
# budgeted: 1 mm / 1e-6 rad over t_f against DOP853, docs/model.md §3) with the lean step
# info (status and t while running, the full info on the step that ends the episode).
# gym.make returns the v2 env itself (_UNWRAPPED_MAKE).
_register_pair("ProxOps", "v2", _ENV, {"stepping": "budgeted", "info": "lean"}, _UNWRAPPED_MAKE)
# Residual control on AVFTC (the controller's command + 0.2 x the filtered action, the
# observation adding the base law's next command: 25 entries). The class composes a
# baseline's compiled law with the env; its module is in prox_env.baselines (this
# catalogue names it, the env library imports nothing from there).
_register_pair("ProxOpsResidual", "v1", ("prox_env.baselines.residual:ResidualProxOpsEnv",
                                         "prox_env.baselines.residual:ResidualProxOpsVectorEnv"))
# Guidance on AVFTC: the policy flies the approach's force, AVFTC the attitude throughout
# and the capture (the residual law once ||a|| < 5 m and ||nu|| < 0.1 m/s, or from
# t_f - 150 s); the observation adds phase, time left, t_f and the leader's rate (31).
_register_pair("ProxOpsGuidance", "v1", ("prox_env.baselines.guidance:GuidanceProxOpsEnv",
                                         "prox_env.baselines.guidance:GuidanceProxOpsVectorEnv"))

# v0, v1 and v2 are all maintained (v1 is not a fix of v0 but a different action path and
# observation, v2 v0's task at another integration step): gymnasium's "v0 is out of date"
# notice would only mislead.
warnings.filterwarnings("ignore", message=r".*The environment prox_env/ProxOps\w*-v[01] is out "
                        r"of date", category=DeprecationWarning)
