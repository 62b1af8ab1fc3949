"""Named alternative readings of the paper: scenario overlays (docs/reproduction.md §2).

A reading is one way the paper's printed text can be read where it is ambiguous, garbled or
silent. Each is a small YAML file in ``configs/readings/`` (installed as
``prox_env.configs/readings``)::

    title: sliding surfaces in kilometres (length_unit_m = 1000)
    cites: >-            # the paper text the reading rests on (required)
      "μ is the gravitational constant of the Earth (398,600.44 km³ s⁻²)"; ...
    contradicts: >-      # the printed text it departs from (only when it does)
      ...
    overrides:           # dotted scenario paths -> values (prox_env.scenario.config.apply_overrides)
      controllers.avftc.length_unit_m: 1000.0

A reading is applied on top of any scenario (the paper's three): :func:`apply_reading`
runs the overrides through :func:`prox_env.scenario.config.apply_overrides` and the controllers'
settings through :func:`prox_env.baselines.check_scenario`, so a bad value fails at load
with one line naming the file and the field. :func:`combine` merges two readings (refused
when both set the same field).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar

from prox_env.scenario.config import (ConfigError, Scenario, apply_overrides, default_scenario,
                             parse_overrides, load_yaml_file)

from prox_env.scenario.validation import Section, real

from .registry import check_scenario

__all__ = ["Reading", "READING_KEYS", "PAPER_READING", "packaged_readings", "load_reading",
           "apply_reading", "combine", "conflicts", "SensitivitySettings",
           "SENSITIVITY_PARAMETERS", "scaled_overrides", "log_sensitivity"]

#: The keys of a reading file: required ``cites`` and ``overrides``; optional ``title``
#: and ``contradicts``.
READING_KEYS = ("title", "cites", "contradicts", "overrides")
#: Folder of the packaged readings inside ``prox_env.configs``.
READINGS_FOLDER = "readings"


@dataclass(frozen=True)
class Reading:
    """One alternative reading: a name, the quotations and the scenario overrides."""

    #: File stem (``km_units``), or ``a+b`` for a combination.
    name: str
    #: One line for tables.
    title: str
    #: The paper text the reading rests on.
    cites: str
    #: The printed text it departs from, or None when it contradicts nothing printed.
    contradicts: str | None
    #: Dotted scenario path -> value, as a tuple of pairs (hashable).
    overrides: tuple[tuple[str, Any], ...]

    @property
    def override_dict(self) -> dict[str, Any]:
        """The overrides as a dict (dotted path -> value)."""
        return dict(self.overrides)

    @property
    def consistent(self) -> bool:
        """True when the reading contradicts nothing printed."""
        return self.contradicts is None


def packaged_readings() -> list[str]:
    """Names of the packaged readings (``configs/readings/*.yaml``), sorted."""
    root = resources.files("prox_env.configs") / READINGS_FOLDER
    return sorted(p.name[:-len(".yaml")] for p in root.iterdir()
                  if p.name.endswith(".yaml") and p.is_file())


def _read(name_or_path) -> tuple[str, Path, str]:
    """(name, file, source) of a reading file path or packaged name."""
    path = Path(name_or_path)
    if path.suffix == ".yaml" and path.is_file():
        return path.stem, path, str(path)
    name = os.fspath(name_or_path)
    packaged = resources.files("prox_env.configs") / READINGS_FOLDER / f"{name}.yaml"
    if "/" not in name and packaged.is_file():
        return name, Path(str(packaged)), f"configs/readings/{name}.yaml"
    raise ConfigError(f"reading {name!r} not found: no such .yaml file, and not a packaged "
                      f"reading (packaged: {', '.join(packaged_readings())})")


def _text(source: str, data: Mapping, key: str, required: bool) -> str | None:
    value = data.get(key)
    if value is None and not required:
        return None
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(f"{source}: '{key}' must be a non-empty string"
                          f"{'' if required else ' when given'}, got {value!r}")
    return " ".join(value.split())


def load_reading(name_or_path) -> Reading:
    """A reading from a packaged name (``km_units``) or a ``.yaml`` path, validated: its
    overrides are applied to the default scenario and checked (:func:`apply_reading`)."""
    name, file, source = _read(name_or_path)
    data = load_yaml_file(file, source)
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: a reading file must hold a mapping")
    unknown = [k for k in data if k not in READING_KEYS]
    if unknown:
        raise ConfigError(f"{source}: unknown key '{unknown[0]}' (allowed: "
                          f"{', '.join(READING_KEYS)})")
    overrides = data.get("overrides")
    if not isinstance(overrides, Mapping) or not overrides:
        raise ConfigError(f"{source}: 'overrides' must be a non-empty mapping of dotted "
                          f"scenario paths to values")
    try:
        parsed = parse_overrides(dict(overrides))
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    reading = Reading(name=name, title=_text(source, data, "title", False) or name,
                      cites=_text(source, data, "cites", True),
                      contradicts=_text(source, data, "contradicts", False),
                      overrides=tuple((k, _freeze(v)) for k, v in parsed.items()))
    try:
        apply_reading(default_scenario(), reading)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    return reading


def _freeze(value):
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    return value


def _thaw(value):
    if isinstance(value, tuple):
        return [_thaw(v) for v in value]
    return value


def apply_reading(scenario: Scenario, reading: Reading) -> Scenario:
    """``scenario`` with the reading's overrides, validated (the controllers' settings
    included). The scenario's name gets ``+<reading>`` appended."""
    overrides = {k: _thaw(v) for k, v in reading.overrides}
    overrides.setdefault("name", f"{scenario.name}+{reading.name}")
    return check_scenario(apply_overrides(scenario, overrides))


def conflicts(a: Reading, b: Reading) -> list[str]:
    """The override paths ``a`` and ``b`` both set (or one sets a section of the other's)."""
    out = []
    for pa, _ in a.overrides:
        for pb, _ in b.overrides:
            if pa == pb or pa.startswith(pb + ".") or pb.startswith(pa + "."):
                out.append(pa if len(pa) >= len(pb) else pb)
    return sorted(set(out))


def combine(a: Reading, b: Reading) -> Reading:
    """The reading ``a+b`` (both overlays); ConfigError when they set the same field."""
    clash = conflicts(a, b)
    if clash:
        raise ConfigError(f"readings {a.name} and {b.name} both set {', '.join(clash)}")
    contradicts = [f"{r.name}: {r.contradicts}" for r in (a, b) if r.contradicts]
    return Reading(name=f"{a.name}+{b.name}", title=f"{a.title} + {b.title}",
                   cites=f"{a.name}: {a.cites} | {b.name}: {b.cites}",
                   contradicts=" | ".join(contradicts) or None,
                   overrides=a.overrides + b.overrides)


# --------------------------------------------------------------------------------------
# The study: the paper cases under each reading, closeness scores, sensitivities
# --------------------------------------------------------------------------------------

#: The reference row of every readings table: the defaults of docs/model.md, no overlay.
PAPER_READING = Reading(name="paper", title="the defaults of docs/model.md",
                        cites="docs/model.md §5-§6 and its [D1]-[D12]", contradicts=None,
                        overrides=())

#: Runs of each table in the closeness scores (Table 4's 600 s column is Table 3's AVFTC).
TABLE3_RUNS = ("avftc_tf600", "tsmc_tf600")
TABLE4_RUNS = ("avftc_tf300", "avftc_tf600", "avftc_tf1800")


@dataclass(frozen=True)
class SensitivitySettings(Section):
    """The sensitivity sweep of ``prox-env reproduce --readings`` (docs/reproduction.md §4).

    Each parameter p is scaled by (1 − h) and (1 + h) around the paper defaults, and the
    logarithmic sensitivity of index I is the central difference
    S = (log I₊ − log I₋) / (log p₊ − log p₋). For the reaching time, the initial range
    ‖X(0)‖ is scaled (``initial_relative.position`` · (1 ± h)) and the denominator is the
    measured change of the reaching time t_reach (the boundary-layer entry ``first_entry_s``
    of :mod:`baselines.reproduce`): S = Δ log I / Δ log t_reach.
    """

    _PATH: ClassVar[str] = "sensitivity"

    #: Relative step h of Γ (both controllers' ``gamma``, all six entries, before the
    #: [D11] schedule), in (0, 0.5].
    gamma_step: float = 0.1
    #: Relative step h of the exponent r (both controllers), in (0, 0.05] (r stays < 1).
    r_step: float = 0.01
    #: Relative step h of ``disturbance.scale`` (the whole Eq. 68-69 wrench), in (0, 0.5].
    disturbance_step: float = 0.1
    #: Relative step h of ``disturbance.torque_scale`` (Eq. 68 only), in (0, 0.5].
    torque_disturbance_step: float = 0.1
    #: Relative step h of the initial range (``initial_relative.position``), in (0, 0.5].
    range_step: float = 0.1

    def __post_init__(self) -> None:
        for name, hi in (("gamma_step", 0.5), ("r_step", 0.05), ("disturbance_step", 0.5),
                         ("torque_disturbance_step", 0.5), ("range_step", 0.5)):
            self._norm(name, real, (">", 0.0), ("<=", hi))


#: The swept parameters: name -> (step field, label).
SENSITIVITY_PARAMETERS = {
    "gamma": ("gamma_step", "Γ (both controllers)"),
    "r": ("r_step", "r (both controllers)"),
    "disturbance": ("disturbance_step", "disturbance.scale"),
    "torque_disturbance": ("torque_disturbance_step", "disturbance.torque_scale"),
    "range": ("range_step", "initial range ‖X(0)‖"),
    "reaching_time": ("range_step", "reaching time (via ‖X(0)‖)"),
}


def scaled_overrides(scenario: Scenario, name: str, factor: float) -> dict[str, Any]:
    """Overrides that scale parameter ``name`` of ``scenario`` by ``factor``."""
    from .avftc import AVFTCGains
    from .settings import controller_section
    from .tsmc import TSMCGains

    if name in ("gamma", "r"):
        out = {}
        for ctrl, cls in (("avftc", AVFTCGains), ("tsmc", TSMCGains)):
            value = getattr(controller_section(scenario, ctrl, cls), name)
            out[f"controllers.{ctrl}.{name}"] = (
                [v * factor for v in value] if name == "gamma" else value * factor)
        return out
    if name == "disturbance":
        return {"disturbance.scale": scenario.disturbance.scale * factor}
    if name == "torque_disturbance":
        return {"disturbance.torque_scale": scenario.disturbance.torque_scale * factor}
    if name in ("range", "reaching_time"):
        return {"initial_relative.position": [v * factor for v in scenario.initial_relative.position]}
    raise ValueError(f"unknown sensitivity parameter {name!r}")


def log_sensitivity(minus, plus, p_minus, p_plus):
    """(log plus − log minus) / (log p_plus − log p_minus), or None where a value is
    missing, not positive, or the denominator is 0."""
    vals = (minus, plus, p_minus, p_plus)
    if any(v is None or not v > 0 for v in vals) or p_plus == p_minus:
        return None
    return (math.log(plus) - math.log(minus)) / (math.log(p_plus) - math.log(p_minus))
