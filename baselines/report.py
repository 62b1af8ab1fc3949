"""One writer for the tables and files of every report (``reproduce``, ``evaluate``,
``compare``, campaigns): markdown tables, CSV and strict JSON.

Strict JSON: non-finite floats become ``null`` (never the non-standard ``NaN``), numpy
scalars become Python numbers, so every results file parses with any JSON reader. Every
file is written atomically (:func:`prox_env.files.atomic_write`): a reader sees the old
file or the new one, never a part of one.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from prox_env import files


def json_safe(obj: Any) -> Any:
    """``obj`` with non-finite floats replaced by None and numpy scalars / arrays made
    plain, recursively (dict keys become strings)."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def dumps_json(obj: Any, indent: int | None = None) -> str:
    """Strict JSON text of ``obj`` (:func:`json_safe` first)."""
    return json.dumps(json_safe(obj), indent=indent, allow_nan=False, ensure_ascii=False)


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as strict, indented JSON (UTF-8, trailing newline) to ``path``."""
    return files.write_text(path, dumps_json(obj, indent=2) + "\n")


def write_csv(path: str | Path, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> Path:
    """Write ``rows`` under ``header`` as CSV; floats in full precision (``repr``),
    None (and non-finite floats) as empty cells."""
    path = Path(path)
    with files.atomic_write(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in rows:
            writer.writerow(["" if (v is None or (isinstance(v, float) and not math.isfinite(v)))
                             else repr(float(v)) if isinstance(v, (float, np.floating))
                             else v for v in row])
    return path


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]], *,
                   align: Sequence[str] | None = None, title: str = "",
                   pad: bool = False) -> str:
    """A pipe table. ``align``: one of "l", "r", "c" or "" per column (default: none);
    ``title``: a bold line above it; ``pad``: pad the cells to a common width (for
    files read as text)."""
    cols = len(header)
    align = list(align) if align is not None else [""] * cols
    cells = [list(map(str, header))] + [list(map(str, r)) for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(cols)] if pad else [0] * cols

    def line(r):
        out = []
        for i, (c, w) in enumerate(zip(r, widths)):
            out.append(c.rjust(w) if align[i] == "r" else c.ljust(w))
        return "| " + " | ".join(out) + " |"

    def rule(i, w):
        w = max(w, 1)
        return {"l": ":" + "-" * (w + 1), "r": "-" * (w + 1) + ":",
                "c": ":" + "-" * w + ":"}.get(align[i], "-" * (w + 2) if pad else "---")

    lines = [f"**{title}**", ""] if title else []
    lines += [line(cells[0]), "|" + "|".join(rule(i, w) for i, w in enumerate(widths)) + "|"]
    lines += [line(r) for r in cells[1:]]
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# Output locations: checked before the work starts, never overwritten silently
# --------------------------------------------------------------------------------------


def _check_writable(folder: Path, what: str) -> None:
    probe = folder / f".prox_env_write_test_{id(folder)}"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise OSError(f"{what} {folder} cannot be written ({exc.strerror})") from None


def _has_results(path: Path) -> bool:
    """Whether folder ``path`` holds anything but prox-env's run marker (a folder a refused
    or failed run left with its marker alone holds no results: it is used again)."""
    return path.is_dir() and any(p.name != files.RUN_MARKER for p in path.iterdir())


def _check_path_text(path, what: str) -> Path:
    if not str(path).strip():
        raise ValueError(f"{what} must name a folder or file, got an empty string")
    return Path(path)


def prepare_output_dir(path: str | Path, *, force: bool = False, default: bool = False,
                       what: str = "--out", command: str | None = None,
                       known: Sequence[str] = ()) -> Path:
    """The output directory of a command, made and checked for writing BEFORE the work.

    A directory that already holds results is never written over silently: when ``path``
    is the command's default it becomes the first free ``<path>-2``, ``<path>-3``, ...;
    an explicitly given one is refused unless ``force``, which clears it first, and only
    if it is a prox-env run folder (:func:`prox_env.files.clear_run_folder`; ``known``:
    the name patterns the command writes, for folders of earlier versions, which carry no
    marker). ``command``: mark the folder as that command's run
    (:func:`prox_env.files.mark_run`). Returns the directory to use."""
    path = _check_path_text(path, what)
    if path.exists() and not path.is_dir():
        raise FileExistsError(f"{what} {path} is a file, not a directory")
    if _has_results(path):
        if not force and not default:
            marker = files.read_marker(path)
            state = f" (an unfinished {marker['command']} run: {marker['state']})" \
                if marker and marker.get("state") != "complete" else ""
            raise FileExistsError(f"{what} {path} already holds results{state}; choose another "
                                  f"directory or pass --force to replace them")
        if force:
            files.clear_run_folder(path, what=what, known=known)
        else:
            n = 2
            while _has_results(path.with_name(f"{path.name}-{n}")):
                n += 1
            path = path.with_name(f"{path.name}-{n}")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OSError(f"{what} {path} cannot be created ({exc.strerror})") from None
    _check_writable(path, what)
    if command is not None:
        files.mark_run(path, command)
    return path


def prepare_output_file(path: str | Path, suffix: str, *, force: bool = False,
                        what: str = "--out") -> Path:
    """The output file of a command (``suffix`` appended if missing, as numpy does for
    ``.npz``), checked BEFORE the work: not a directory, its folder writable, and an
    existing file refused unless ``force``. Returns the path that will be written."""
    path = _check_path_text(path, what)
    if path.is_dir():
        raise IsADirectoryError(f"{what} {path} is a directory; give a file name, e.g. "
                                f"{path / ('run' + suffix)}")
    if path.suffix != suffix:
        path = path.with_name(path.name + suffix)
    if path.exists() and not force:
        raise FileExistsError(f"{what} {path} exists; choose another name or pass --force "
                              f"to write over it")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"{what} {path}: the folder {folder} does not exist")
    _check_writable(folder, what)
    return path
