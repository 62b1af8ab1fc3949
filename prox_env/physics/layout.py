"""Flat array layouts shared by the compiled kernels and the Python API.

The integrator works on one flat ``float64`` state vector holding both bodies in
absolute (ECI) form, and reads every physical parameter from one flat parameter
vector. Keeping both flat lets the same numba kernels serve the single env, the
batched vector env and the simulation loop without Python objects in between.

Every flat array of the env library (these two, and the kernel's configuration,
record and accumulator, the reward weights and the compiled laws' parameters) is
declared once, with :class:`Layout`: an ordered list of named fields, one line each::

    PARAM_LAYOUT = Layout("parameter vector", "P_")
    P_MU = PARAM_LAYOUT.add("mu", 1, "gravitational parameter (m^3/s^2)")
    P_LEADER_J = PARAM_LAYOUT.add("leader_j", (3, 3), "leader inertia, row-major (kg m^2)")
    PARAM_SIZE = PARAM_LAYOUT.close(globals())

:meth:`Layout.add` returns the field's offset, a plain ``int`` bound to a module-level
name, which numba freezes into the compiled code as a constant (a compiled kernel reads
``p[P_MU]`` as ``p[0]``; ``tests/test_layouts.py`` checks it in the typed IR). The
offsets follow from the order of the lines, so a new field is one new line, and
:meth:`Layout.close` checks that every field has its constant, named ``prefix +
NAME`` (``P_MU`` for ``mu``). :meth:`Layout.pack` builds an array from keyword values
(every field, nothing else, each of its shape), :meth:`Layout.unpack` reads one back
into a dict, and :meth:`Layout.table` is the docs' table of the layout.

State vector (``STATE_SIZE = 36``), one 18-block per body, leader first::

    [ R (9, row-major, body -> ECI) | b (3, ECI position, m)
      | Omega (3, body rate, rad/s) | v (3, ECI velocity db/dt, m/s) ]

The twist of each body is ``xi = [Omega; nu]`` with the body-frame velocity
``nu = R^T v``: angular part first, as in the paper (docs/model.md §1). The state holds the
ECI velocity rather than nu so that the integrator does not have to follow a
~km/s vector rotating with the body (:mod:`prox_env.physics.dynamics`); read the twist with
:func:`prox_env.physics.relative.body_pose`.

Parameter vector (``PARAM_SIZE``): see the ``P_*`` offsets below.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

#: numpy dtype kinds a packed value may have: real floats, integers and booleans (codes
#: and switches are stored as floats); strings, complex numbers and objects are refused.
_REAL_KINDS = frozenset("fiub")


@dataclass(frozen=True)
class Field:
    """One named block of a flat float64 array: ``array[offset:offset + size]``."""

    #: The field's name: its keyword in :meth:`Layout.pack`, its key in :meth:`Layout.unpack`.
    name: str
    #: Index of its first entry.
    offset: int
    #: Its shape: ``()`` a scalar, ``(n,)`` a vector, ``(3, 3)`` a row-major matrix.
    shape: tuple[int, ...]
    #: What it holds (units included): the docs table's text.
    doc: str
    #: A nested layout of this block (e.g. the reward weights in the kernel
    #: configuration), or None.
    layout: "Layout | None" = None
    #: What readers call it (e.g. the ``info`` key of a record entry): a string, or one
    #: string per entry of a vector; None: not read by name.
    key: str | tuple[str, ...] | None = None
    #: Which readers take it (free text interpreted by the layout's user, e.g. the
    #: transition record's ``"every"`` / ``"step"`` infos); None: none.
    tag: str | None = None

    @property
    def size(self) -> int:
        """Number of entries."""
        return math.prod(self.shape)

    @property
    def stop(self) -> int:
        """Index one past its last entry."""
        return self.offset + self.size

    @property
    def slice(self) -> slice:
        """``slice(offset, stop)``."""
        return slice(self.offset, self.stop)


class Layout:
    """An ordered declaration of the fields of one flat float64 array.

    ``title`` names the array (in messages and the docs), ``prefix`` starts the
    module-level constant of each field (``prefix + name.upper()``), ``doc`` says what
    the array is. Fields are added in order (:meth:`add`); :meth:`close` ends the
    declaration. ``fields`` may declare them at once, as ``(name, size, doc)`` tuples.
    """

    def __init__(self, title: str, prefix: str, doc: str = "",
                 fields: Iterable[tuple[str, int | tuple[int, ...], str]] = ()):
        self.title = title
        self.prefix = prefix
        self.doc = doc
        self._fields: list[Field] = []
        self._by_name: dict[str, Field] = {}
        self._size = 0
        self._closed = False
        for name, size, field_doc in fields:
            self.add(name, size, field_doc)

    # ------------------------------------------------------------------ declaring
    def add(self, name: str, size: "int | tuple[int, ...] | Layout", doc: str, *,
            key: str | Iterable[str] | None = None, tag: str | None = None) -> int:
        """Append field ``name`` and return its offset.

        ``size``: 1 (a scalar), n > 1 (a vector of n), a shape tuple (a row-major
        block, e.g. ``(3, 3)``), or a :class:`Layout` (its block, packed and unpacked
        through it). ``key`` / ``tag``: what readers call the field and which take it
        (:class:`Field`); an iterable ``key`` names each entry of a vector."""
        if self._closed:
            raise RuntimeError(f"{self.title}: field {name!r} added after close()")
        if not name.isidentifier() or name in self._by_name:
            raise ValueError(f"{self.title}: field name {name!r} is not a new identifier")
        layout = size if isinstance(size, Layout) else None
        if layout is not None:
            if not layout._closed:
                raise ValueError(f"{self.title}: nested layout {layout.title!r} not closed")
            shape: tuple[int, ...] = (layout.size,)
        elif isinstance(size, tuple):
            shape = tuple(int(n) for n in size)
        else:
            shape = () if size == 1 else (int(size),)
        if any(n < 1 for n in shape) or (len(shape) == 1 and shape[0] == 1 and layout is None):
            raise ValueError(f"{self.title}: field {name!r} has a bad size {size!r}")
        if key is not None and not isinstance(key, str):
            key = tuple(key)
            if len(key) != math.prod(shape):
                raise ValueError(f"{self.title}: field {name!r} has {math.prod(shape)} entries "
                                 f"but {len(key)} keys")
        f = Field(name, self._size, shape, doc, layout, key, tag)
        self._fields.append(f)
        self._by_name[name] = f
        self._size = f.stop
        return f.offset

    def close(self, namespace: Mapping[str, object] | None = None) -> int:
        """End the declaration and return the size. With ``namespace`` (the declaring
        module's ``globals()``), check that each field has its constant there,
        ``prefix + name.upper()``, equal to its offset (a stale or swapped constant
        fails at import)."""
        if not self._fields:
            raise ValueError(f"{self.title}: a layout needs at least one field")
        self._closed = True
        if namespace is not None:
            for f in self._fields:
                const = self.constant(f.name)
                if namespace.get(const) != f.offset or type(namespace.get(const)) is not int:
                    raise ValueError(f"{self.title}: constant {const} must be the int "
                                     f"{f.offset} (field {f.name!r}), got "
                                     f"{namespace.get(const)!r}")
        return self._size

    # ------------------------------------------------------------------ reading the declaration
    @property
    def size(self) -> int:
        """Number of entries of the whole array."""
        return self._size

    @property
    def fields(self) -> tuple[Field, ...]:
        """The fields, in order."""
        return tuple(self._fields)

    @property
    def names(self) -> tuple[str, ...]:
        """The field names, in order."""
        return tuple(self._by_name)

    def __getitem__(self, name: str) -> Field:
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"{self.title} has no field {name!r}; fields: "
                           f"{', '.join(self._by_name)}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def __repr__(self) -> str:
        return f"Layout({self.title!r}, {self._size} entries, {len(self._fields)} fields)"

    def offset(self, name: str) -> int:
        """Offset of field ``name``."""
        return self[name].offset

    def constant(self, name: str) -> str:
        """The module-level constant of field ``name``: ``prefix + name.upper()``."""
        return self.prefix + name.upper()

    def columns(self, tag: str) -> tuple[tuple[str, int], ...]:
        """``(key, index)`` of every scalar entry that readers tagged ``tag`` take: the
        scalar fields with a key, and each entry of a vector with one key per entry,
        in array order."""
        out: list[tuple[str, int]] = []
        for f in self._fields:
            if f.tag != tag or f.key is None:
                continue
            if isinstance(f.key, str):
                if f.shape == ():
                    out.append((f.key, f.offset))
            else:
                out.extend(zip(f.key, range(f.offset, f.stop)))
        return tuple(out)

    def vectors(self, tag: str) -> tuple[tuple[str, slice], ...]:
        """``(key, slice)`` of every vector field with one key that readers tagged
        ``tag`` take, in array order."""
        return tuple((f.key, f.slice) for f in self._fields
                     if f.tag == tag and isinstance(f.key, str) and f.shape != ())

    # ------------------------------------------------------------------ packing
    def pack(self, **values) -> np.ndarray:
        """A new float64 array of :attr:`size` from a value for every field (keyword =
        field name): a real number for a scalar; for a block an array of its shape or
        flat of its size (row-major); for a nested layout that, or a mapping packed by
        it. A missing, unknown or ill-shaped value raises ``ValueError`` naming it."""
        out = np.empty(self._size)
        self.pack_into(out, values)
        return out

    def pack_into(self, out: np.ndarray, values: Mapping[str, object]) -> np.ndarray:
        """:meth:`pack` into ``out`` (shape ``(size,)``); returns it."""
        if values.keys() != self._by_name.keys():
            missing = [n for n in self._by_name if n not in values]
            unknown = sorted(set(values) - set(self._by_name))
            raise ValueError(f"{self.title}: " + "; ".join(
                part for part in (f"missing {', '.join(missing)}" if missing else "",
                                  f"unknown {', '.join(unknown)}" if unknown else "") if part)
                + f" (fields: {', '.join(self._by_name)})")
        for f in self._fields:
            v = values[f.name]
            if f.shape == ():
                if isinstance(v, numbers.Real):
                    out[f.offset] = v
                    continue
                arr = np.asarray(v)
                if arr.ndim != 0 or arr.dtype.kind not in _REAL_KINDS:
                    raise ValueError(f"{self.title}: {f.name} must be a real number, got {v!r}")
                out[f.offset] = arr
                continue
            if f.layout is not None and isinstance(v, Mapping):
                f.layout.pack_into(out[f.slice], v)
                continue
            arr = np.asarray(v)
            if arr.dtype.kind not in _REAL_KINDS:
                raise ValueError(f"{self.title}: {f.name} must be real numbers, got dtype "
                                 f"{arr.dtype}")
            if arr.shape != f.shape and arr.shape != (f.size,):
                raise ValueError(f"{self.title}: {f.name} must have shape {f.shape}, got "
                                 f"{arr.shape}")
            out[f.slice] = arr.reshape(-1)
        return out

    def pack_rows(self, out: np.ndarray, values: Mapping[str, object]) -> np.ndarray:
        """:meth:`pack_into` for many rows at once: ``out`` (n, size); each value is the
        field's value for every row (its shape, or flat; broadcast) or one per row
        (``(n,) + shape`` or ``(n, size)``); a nested layout takes a mapping packed the
        same way. Returns ``out``. The same fields and checks as :meth:`pack`."""
        if out.ndim != 2 or out.shape[1] != self._size:
            raise ValueError(f"{self.title}: pack_rows needs an (n, {self._size}) array, "
                             f"got shape {out.shape}")
        if values.keys() != self._by_name.keys():
            self.pack_into(np.empty(self._size), values)  # raises, naming the fields
        n = out.shape[0]
        for f in self._fields:
            v = values[f.name]
            if f.layout is not None and isinstance(v, Mapping):
                f.layout.pack_rows(out[:, f.slice], v)
                continue
            arr = np.asarray(v)
            if arr.dtype.kind not in _REAL_KINDS:
                raise ValueError(f"{self.title}: {f.name} must be real numbers, got dtype "
                                 f"{arr.dtype}")
            if arr.shape in (f.shape, (f.size,)):
                out[:, f.slice] = arr.reshape(1, -1)
            elif arr.shape in ((n,) + f.shape, (n, f.size)):
                out[:, f.slice] = arr.reshape(n, -1)
            else:
                raise ValueError(f"{self.title}: {f.name} must have shape {f.shape} or "
                                 f"{(n,) + f.shape}, got {arr.shape}")
        return out

    def unpack(self, array) -> dict:
        """The fields of ``array`` (shape ``(..., size)``: leading axes are kept) by
        name: a scalar field as a float (an array over the leading axes), a block as
        an array of its shape, a nested layout's block as its dict. The inverse of
        :meth:`pack`: ``unpack(pack(**v))`` equals ``v``."""
        a = np.asarray(array, dtype=float)
        if a.ndim == 0 or a.shape[-1] != self._size:
            raise ValueError(f"{self.title}: expected an array of {self._size} entries (last "
                             f"axis), got shape {a.shape}")
        lead = a.shape[:-1]
        out: dict = {}
        for f in self._fields:
            if f.shape == ():
                v = a[..., f.offset]
                out[f.name] = float(v) if not lead else v.copy()
            elif f.layout is not None:
                out[f.name] = f.layout.unpack(a[..., f.slice])
            else:
                out[f.name] = a[..., f.slice].reshape(lead + f.shape).copy()
        return out

    # ------------------------------------------------------------------ docs
    def table(self) -> str:
        """The markdown table of the layout: offset, constant, size, meaning."""
        rows = ["| Offset | Constant | Size | Meaning |", "|---|---|---|---|"]
        for f in self._fields:
            size = "×".join(map(str, f.shape)) if f.shape else "1"
            doc = f.doc + (f" ({f.layout.title})" if f.layout is not None else "")
            if f.key is not None:
                keys = [f.key] if isinstance(f.key, str) else f.key
                doc += "; read as " + ", ".join(f"`{k}`" for k in keys)
            rows.append(f"| {f.offset} | `{self.constant(f.name)}` | {size} | {doc} |")
        return "\n".join(rows)


# --- state vector --------------------------------------------------------
BODY_LAYOUT = Layout("body block", "S_", "one body of the state vector (ECI form)")
S_R = BODY_LAYOUT.add("R", (3, 3), "rotation matrix body -> ECI, row-major")
S_B = BODY_LAYOUT.add("b", 3, "ECI position of the centre of mass (m)")
S_OMEGA = BODY_LAYOUT.add("Omega", 3, "angular velocity in body axes (rad/s)")
S_V = BODY_LAYOUT.add("v", 3, "velocity of the centre of mass in ECI, v = R nu (m/s)")
BODY_SIZE = BODY_LAYOUT.close(globals())

STATE_LAYOUT = Layout("state vector", "", "the two-body state the integrator advances")
LEADER = STATE_LAYOUT.add("leader", BODY_LAYOUT, "the leader's block")
FOLLOWER = STATE_LAYOUT.add("follower", BODY_LAYOUT, "the follower's block")
STATE_SIZE = STATE_LAYOUT.close(globals())

# --- parameter vector ----------------------------------------------------
PARAM_LAYOUT = Layout("parameter vector", "P_", "the plant's physical parameters")
P_MU = PARAM_LAYOUT.add("mu", 1, "gravitational parameter (m^3/s^2)")
P_J2 = PARAM_LAYOUT.add("j2", 1, "J2 coefficient (-)")
P_RE = PARAM_LAYOUT.add("re", 1, "Earth equatorial radius (m)")
P_J2_ON = PARAM_LAYOUT.add("j2_on", 1, "1.0: J2 acceleration on, 0.0: off")
P_GG_ON = PARAM_LAYOUT.add("gg_on", 1, "1.0: second-order gravity (gradient moment + "
                           "J-dependent force), 0.0: point mass")
P_DIST_SCALE = PARAM_LAYOUT.add("dist_scale", 1, "multiplier of the Eq. 68-69 disturbance on "
                                "the follower (0 disables it)")
P_DIST_PHASE = PARAM_LAYOUT.add("dist_phase", 1, "time shift of the disturbance (s): "
                                "d(t + phase)")
P_LEADER_M = PARAM_LAYOUT.add("leader_m", 1, "leader mass (kg)")
P_LEADER_J = PARAM_LAYOUT.add("leader_j", (3, 3), "leader inertia, row-major (kg m^2)")
P_LEADER_JINV = PARAM_LAYOUT.add("leader_jinv", (3, 3), "its inverse")
P_FOLLOWER_M = PARAM_LAYOUT.add("follower_m", 1, "follower TRUE mass (kg)")
P_FOLLOWER_J = PARAM_LAYOUT.add("follower_j", (3, 3), "follower TRUE inertia, row-major")
P_FOLLOWER_JINV = PARAM_LAYOUT.add("follower_jinv", (3, 3), "its inverse")
P_DIST_TORQUE_SCALE = PARAM_LAYOUT.add("dist_torque_scale", 1, "extra multiplier of the "
                                       "Eq. 68 torque only (on top of P_DIST_SCALE)")
P_DIST_FORCE_SCALE = PARAM_LAYOUT.add("dist_force_scale", 1, "extra multiplier of the Eq. 69 "
                                      "force only (on top of P_DIST_SCALE)")
P_DIST_PERIOD_FAST = PARAM_LAYOUT.add("dist_period_fast", 1, "period T1 (s) of the Eq. 68-69 "
                                      "terms sin(pi t / T1), cos(pi t / T1)")
P_DIST_PERIOD_SLOW = PARAM_LAYOUT.add("dist_period_slow", 1, "period T2 (s) of the terms "
                                      "sin(pi t / T2), cos(pi t / T2)")
P_NAV_KEY = PARAM_LAYOUT.add("nav_key", 1, "the episode's navigation-error key, an integer < "
                              "2^53 (prox_env.task.navigation; unused while navigation is off)")
PARAM_SIZE = PARAM_LAYOUT.close(globals())
