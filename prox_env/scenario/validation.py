"""One validation toolkit for every user-facing value: scenario sections, env
options, episode (reset) options, reward weights, randomisation ranges, controller
gains and agent configurations.

Each check takes the dotted *path* of the value (what the error message names, e.g.
``follower.mass_nominal`` or ``reward_weights.position``) and the raw value, and
returns the normalised value or raises :class:`ConfigError` (a ``ValueError``) with
one line naming the path and the allowed range::

    real("dt", 0.0, (">", 0.0))   ->  ConfigError: dt must be > 0, got 0.0

:class:`Section` is the mixin of the frozen dataclasses that hold such values: each
knows its own place in its tree (``_PATH``), so a message names the same path whether
the section is built directly, through :func:`dataclasses.replace` or from a dict.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import functools
import typing
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from ..files import shown


class ConfigError(ValueError):
    """An invalid value; the message names its dotted path and the allowed range."""


# --------------------------------------------------------------------------------------
# Validation helpers: one per kind of check. Each takes the dotted path of the field
# and the raw value, and returns the normalised value or raises ConfigError.
# --------------------------------------------------------------------------------------

Bound = tuple[str, float]  # (operator, limit), operator in {">", ">=", "<", "<="}

_OPS = {
    ">": lambda x, b: x > b,
    ">=": lambda x, b: x >= b,
    "<": lambda x, b: x < b,
    "<=": lambda x, b: x <= b,
}


def fmt(x: float) -> str:
    """``x`` in the short ``%g`` form of the messages."""
    return f"{x:g}"


def describe_bounds(bounds: Sequence[Bound]) -> str:
    """Human-readable range: '> 0', 'in (0, 1)', 'in [0, 1)'."""
    if len(bounds) == 2:
        (lo_op, lo), (hi_op, hi) = sorted(bounds, key=lambda b: b[0][0] == "<")
        left = "(" if lo_op == ">" else "["
        right = ")" if hi_op == "<" else "]"
        return f"in {left}{fmt(lo)}, {fmt(hi)}{right}"
    return " and ".join(f"{op} {fmt(b)}" for op, b in bounds)


def type_name(value: Any) -> str:
    """The name of the type of ``value``, for messages."""
    return type(value).__name__


def real(path: str, value: Any, *bounds: Bound) -> float:
    """A finite real number (bool rejected), optionally within ``bounds``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{path} must be a number, got {type_name(value)} {shown(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(f"{path} must be finite, got {x!r}")
    if not all(_OPS[op](x, b) for op, b in bounds):
        raise ConfigError(f"{path} must be {describe_bounds(bounds)}, got {x!r}")
    return x


def positive(path: str, value: Any) -> float:
    """A finite real number > 0."""
    return real(path, value, (">", 0.0))


def integer(path: str, value: Any, lo: int | None = None, hi: int | None = None) -> int:
    """An integer (bool rejected; a float is not an integer) within [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigError(f"{path} must be an integer, got {type_name(value)} {shown(value)}")
    n = int(value)
    if (lo is not None and n < lo) or (hi is not None and n > hi):
        rng = (f">= {lo}" if hi is None else f"<= {hi}" if lo is None else f"in [{lo}, {hi}]")
        raise ConfigError(f"{path} must be an integer {rng}, got {n}")
    return n


def interval(path: str, value: Any, lo_bound: float = -math.inf,
             hi_bound: float = math.inf) -> tuple[float, float]:
    """A ``(low, high)`` pair of finite reals with lo_bound <= low <= high <= hi_bound."""
    if not is_sequence(value) or len(value) != 2:
        raise ConfigError(f"{path} must be a (low, high) pair, got {shown(value)}")
    lo, hi = real(f"{path}[0]", value[0]), real(f"{path}[1]", value[1])
    if not lo_bound <= lo <= hi <= hi_bound:
        raise ConfigError(f"{path} must satisfy {lo_bound:g} <= low <= high <= {hi_bound:g}, "
                          f"got ({lo:g}, {hi:g})")
    return lo, hi


def boolean(path: str, value: Any) -> bool:
    """A bool (numpy's accepted; 0 and 1 are not booleans)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigError(f"{path} must be true or false, got {type_name(value)} {shown(value)}")
    return bool(value)


def text(path: str, value: Any) -> str:
    """A non-empty string."""
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(f"{path} must be a non-empty string, got {type_name(value)} {shown(value)}")
    return value


def choice(path: str, value: Any, choices: Sequence[str]) -> str:
    """One of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        allowed = ", ".join(repr(c) for c in choices)
        raise ConfigError(f"{path} must be one of {allowed}, got {shown(value)}")
    return value


def is_sequence(value: Any) -> bool:
    """Whether ``value`` is a list-like of values (a sequence or an array, not a string)."""
    return isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes))


def vector(path: str, value: Any, n: int, *bounds: Bound) -> tuple[float, ...]:
    """Exactly ``n`` finite reals, each within ``bounds``; returned as a tuple."""
    if not is_sequence(value):
        raise ConfigError(f"{path} must be a list of {n} numbers, got {type_name(value)} {shown(value)}")
    if len(value) != n:
        raise ConfigError(f"{path} must have exactly {n} entries, got {len(value)}")
    return tuple(real(f"{path}[{k}]", v, *bounds) for k, v in enumerate(value))


def nonzero_vector(path: str, value: Any, n: int) -> tuple[float, ...]:
    """Exactly ``n`` finite reals, not all zero; returned as a tuple."""
    vec = vector(path, value, n)
    if not any(vec):
        raise ConfigError(f"{path} must be a nonzero vector, got {list(vec)}")
    return vec


def optional_vector(path: str, value: Any, n: int, none_word: str) -> tuple[float, ...] | None:
    """``None`` (or the string ``none_word``) or a vector of ``n`` reals."""
    if value is None or (isinstance(value, str) and value == none_word):
        return None
    if isinstance(value, str):
        raise ConfigError(f"{path} must be {none_word!r} or a list of {n} numbers, got {shown(value)}")
    return vector(path, value, n)


def matrix3(path: str, value: Any, *bounds: Bound) -> tuple[tuple[float, ...], ...]:
    """A 3x3 matrix of finite reals (nested lists), returned as a tuple of row tuples."""
    if not is_sequence(value) or len(value) != 3 or not all(is_sequence(row) for row in value):
        raise ConfigError(f"{path} must be a 3x3 matrix (3 lists of 3 numbers), got {shown(value)}")
    return tuple(vector(f"{path}[{i}]", row, 3, *bounds) for i, row in enumerate(value))


def inertia_violation(J: np.ndarray, min_moment: float = 0.0) -> str | None:
    """Why the 3x3 matrix ``J`` is not a physical inertia, or None when it is one:
    symmetric, positive definite (every principal moment > ``min_moment``), principal
    moments obeying the triangle inequality (the largest <= the sum of the other two,
    within 1e-12 relative). The one check of every inertia: scenario fields and
    randomised episode draws."""
    J = np.asarray(J, dtype=float)
    absolute = np.abs(J)
    scale = float(absolute.max())
    # np.allclose(J, J.T, rtol=0, atol=1e-12 * scale), whose isclose costs most of a
    # randomised reset: the same test for finite entries
    symmetric = (bool((np.abs(J - J.T) <= 1e-12 * scale).all()) if np.isfinite(scale)
                 else np.allclose(J, J.T, rtol=0.0, atol=1e-12 * scale))
    if not symmetric:
        return f"must be symmetric, got {J.tolist()}"
    eig = np.linalg.eigvalsh(0.5 * (J + J.T))
    if not eig[0] > 0.0:
        return (f"must be positive definite (all principal moments > 0), got principal "
                f"moments {eig.tolist()}")
    if not eig[0] >= min_moment:
        return (f"must have every principal moment >= {min_moment:g} kg·m^2, got principal "
                f"moments {eig.tolist()}")
    if not eig[2] <= (eig[0] + eig[1]) * (1.0 + 1e-12):
        return (f"violates the triangle inequality of principal moments (each must be <= "
                f"the sum of the other two), got principal moments {eig.tolist()}")
    return None


def check_inertia(path: str, matrix: Any, what: str = "", min_moment: float = 0.0) -> None:
    """:func:`inertia_violation` as a ConfigError naming ``path`` (and ``what``)."""
    problem = inertia_violation(np.asarray(matrix, dtype=float), min_moment)
    if problem is not None:
        raise ConfigError(f"{path}{what} {problem}")


def whole_multiple(path: str, value: float, base: float, base_path: str, rtol: float = 1e-9) -> int:
    """``value`` must equal k * base for an integer k >= 1 (relative tolerance rtol)."""
    k = round(value / base)
    if k < 1 or abs(value - k * base) > rtol * abs(value):
        raise ConfigError(
            f"{path} must be a whole multiple (>= 1) of {base_path} = {fmt(base)} "
            f"within {rtol:g} relative, got {fmt(value)} ({value / base:.12g} x {base_path})"
        )
    return int(k)


class Section:
    """Mixin for the config dataclasses: path-aware normalisation of fields."""

    _PATH: ClassVar[str] = ""

    def _path(self, name: str) -> str:
        return f"{self._PATH}.{name}" if self._PATH else name

    def _norm(self, name: str, check: Any, *args: Any) -> None:
        """Replace field ``name`` by ``check(path, value, *args)`` (frozen-safe)."""
        object.__setattr__(self, name, check(self._path(name), getattr(self, name), *args))

    def _norm_sections(self) -> None:
        """Nested section fields must hold an instance of their section class."""
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            cls = section_type(type(self), f.name)
            if cls is not None and not isinstance(getattr(self, f.name), cls):
                value = getattr(self, f.name)
                raise ConfigError(
                    f"{self._path(f.name)} must be a {cls.__name__}, got {type_name(value)} {shown(value)}"
                )


# --------------------------------------------------------------------------------------
# Nested dicts <-> section dataclasses
# --------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def section_type(cls: type, name: str) -> type | None:
    """The section dataclass held by field ``name`` of ``cls``, or None for a leaf."""
    hint = typing.get_type_hints(cls)[name]
    return hint if isinstance(hint, type) and dataclasses.is_dataclass(hint) else None


def allowed_keys(cls: type) -> list[str]:
    """The field names of the section dataclass ``cls``, in order."""
    return [f.name for f in dataclasses.fields(cls)]


def unknown_key_error(cls: type, prefix: str, key: Any) -> ConfigError:
    """The error for ``key`` not being a field of ``cls`` at ``prefix``."""
    where = f"under '{prefix}'" if prefix else "at top level"
    full = f"{prefix}.{key}" if prefix else str(key)
    return ConfigError(f"unknown key '{full}' (allowed keys {where}: {', '.join(allowed_keys(cls))})")


def build_section(cls: type, data: Any, prefix: str, what: str = "") -> Any:
    """An instance of the section dataclass ``cls`` from a (possibly partial) nested
    mapping: missing keys take their defaults, unknown keys, wrong types and bad values
    raise :class:`ConfigError` naming the dotted path under ``prefix``. An instance of
    ``cls`` is returned as is; ``what`` names the whole in messages (default: prefix)."""
    if isinstance(data, cls):
        return data
    if not isinstance(data, Mapping):
        raise ConfigError(f"{prefix or what or 'value'} must be a mapping, "
                          f"got {type_name(data)} {shown(data)}")
    names = set(allowed_keys(cls))
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key not in names:
            raise unknown_key_error(cls, prefix, key)
        path = f"{prefix}.{key}" if prefix else key
        sub = section_type(cls, key)
        kwargs[key] = build_section(sub, value, path) if sub is not None else value
    return cls(**kwargs)


def to_plain(obj: Any) -> Any:
    """Plain nested dicts / lists / scalars of a section dataclass (YAML and JSON can dump
    them). A field whose metadata has ``none_as`` writes that word for None."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out: dict[str, Any] = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if value is None and "none_as" in f.metadata:
                value = f.metadata["none_as"]
            out[f.name] = to_plain(value)
        return out
    if isinstance(obj, Mapping):
        return {k: to_plain(v) for k, v in obj.items()}
    if isinstance(obj, (tuple, list)):
        return [to_plain(v) for v in obj]
    return obj


class Settings(Mapping):
    """An immutable, hashable nested mapping of plain values (str keys; numbers, bools,
    strings, lists and nested mappings): a scenario section whose schema belongs to a
    layer above the env library (the controllers' gains, validated by
    :mod:`prox_env.baselines`). Lists become tuples; equal contents compare equal.
    Pickling and copying rebuild it from its contents (an immutable value: a copy is
    itself)."""

    __slots__ = ("_data", "_hash")

    def __init__(self, data: Mapping[str, Any] | None = None, path: str = "") -> None:
        items = {}
        for key, value in (data or {}).items():
            if not isinstance(key, str) or not key:
                raise ConfigError(f"{path or 'settings'}: keys must be non-empty strings, got {shown(key)}")
            items[key] = _freeze(f"{path}.{key}" if path else key, value)
        object.__setattr__(self, "_data", items)
        object.__setattr__(self, "_hash", None)

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        if self._hash is None:
            object.__setattr__(self, "_hash", hash(tuple(sorted(self._data.items()))))
        return self._hash

    def __eq__(self, other: Any) -> bool:
        return isinstance(other, Mapping) and dict(self.items()) == dict(other.items())

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("Settings is immutable")

    def __reduce__(self):
        return (Settings, (self._data,))

    def __copy__(self) -> "Settings":
        return self

    def __deepcopy__(self, memo) -> "Settings":
        return self

    def __repr__(self) -> str:
        return f"Settings({self._data!r})"


def _freeze(path: str, value: Any) -> Any:
    if isinstance(value, Mapping):
        return value if isinstance(value, Settings) else Settings(value, path)
    if is_sequence(value):
        return tuple(_freeze(f"{path}[{i}]", v) for i, v in enumerate(value))
    if value is None or isinstance(value, (bool, str, numbers.Real)):
        return value
    raise ConfigError(f"{path} must be a number, bool, string, list or mapping, "
                      f"got {type_name(value)} {shown(value)}")


@functools.lru_cache(maxsize=None)
def field_docs(cls: type) -> dict[str, str]:
    """{field name: documentation} of a dataclass, read from the ``#:`` comment lines
    written above each field in its source (the convention of Sphinx's autodoc), so the
    one comment serves the code, the generated tables and the docs site. Fields without
    such a comment map to ""."""
    import inspect

    docs = {f.name: "" for f in dataclasses.fields(cls)}
    try:
        lines = inspect.getsource(cls).splitlines()
    except (OSError, TypeError):  # no source (e.g. a frozen application)
        return docs
    pending: list[str] = []
    for line in lines:
        stripped = line.strip()
        if stripped.startswith("#:"):
            pending.append(stripped[2:].strip())
            continue
        name = stripped.split(":", 1)[0].strip() if ":" in stripped else ""
        if name in docs and pending and not docs[name]:
            docs[name] = " ".join(pending)
        pending = []
    return docs
