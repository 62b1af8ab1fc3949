"""Files that are never left half-written, run folders the tool marks as its own, and
bounded reading of what a user gives.

* :func:`atomic_write` is THE way every command writes a file (results, tables, plots,
  time histories, model files, checkpoints, campaign chunks): the bytes go to a hidden
  temporary file beside the target (``.NAME.<pid>.tmp``), are flushed and ``fsync``-ed,
  and the temporary file is renamed over the target (``os.replace``, atomic on POSIX),
  then the folder is ``fsync``-ed so the rename survives a crash. A reader therefore sees
  the old file or the new one, never a part. A failed write (disk full, quota, a file
  size limit) removes the temporary file and raises :class:`WriteFailed`, whose message
  names the file: the CLI prints it as one line and exits 1 (the run failed; the input
  was fine).
* :func:`mark_run` writes the marker file :data:`RUN_MARKER` into an output folder when a
  run starts (with its command and state: running, then complete, failed or
  interrupted). ``--force`` clears a folder only if the tool marked it
  (:func:`clear_run_folder`); a folder without the marker is cleared only when every
  entry in it is a name the command itself writes (folders of earlier versions), never a
  folder holding anything else.
* :func:`read_bounded` reads a user's file up to a stated size (:data:`MAX_INPUT_BYTES`),
  :func:`loads_json` parses JSON with a nesting bound (:data:`MAX_NESTING`); both raise
  :class:`InputError` (a ``ValueError``: exit 2) naming the file.

This module imports nothing else of prox_env (every layer may use it).
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import fnmatch
import json
import os
import shutil
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

#: The file that marks a folder as a prox-env run's output (written when the run starts).
RUN_MARKER = ".prox-env-run.json"
#: Largest input file (scenario, campaign, sweep, agent config, model record) read, bytes:
#: the largest packaged one is ~6 kB; 1 MiB leaves room for any hand-written file while a
#: 48 MB file is refused at once instead of parsed for minutes.
MAX_INPUT_BYTES = 1 << 20
#: Deepest nesting of lists/mappings accepted in a YAML or JSON input (the deepest the
#: schemas use is 4: ``controllers.avftc.l[0]``, a 3x3 inertia matrix).
MAX_NESTING = 32
#: Longest value shown in a message (characters): the rest is elided.
MAX_SHOWN = 120
#: errno values that mean "the disk (or a limit) is full", not a bad input.
FULL_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG})
#: The states of a marked run.
RUN_STATES = ("running", "complete", "failed", "interrupted")


class WriteFailed(RuntimeError):
    """Writing an output file failed (disk full, quota, file size limit, I/O error); the
    message names the file. Nothing half-written is left under the file's name."""

    def __init__(self, path, error: OSError):
        self.path, self.error = Path(path), error
        reason = error.strerror or str(error)
        super().__init__(f"cannot write {self.path}: {reason} (nothing was left half-written "
                         f"under that name)")


class InputError(ValueError):
    """An input file (or value) that is too large, too deep or unreadable; the message
    names it."""


def shown(value: Any, limit: int = MAX_SHOWN) -> str:
    """``repr(value)`` cut to ``limit`` characters (the messages' form of a value): a
    bounded walk (``reprlib``), so a huge or shared-reference value costs nothing."""
    import reprlib
    r = reprlib.Repr()
    r.maxlevel, r.maxlist, r.maxtuple, r.maxdict, r.maxset = 3, 8, 8, 6, 6
    r.maxstring, r.maxother, r.maxlong = limit, limit, 40
    text = r.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def fsync_dir(folder) -> None:
    """``fsync`` a folder (so that a rename in it is on disk); a no-op where the platform
    cannot open folders."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _temp_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def _file_mode(path: Path) -> int:
    """The mode a replaced file keeps, or a new file's default (0o666 less the umask): a
    library that creates its temporary file private (0o600) must not make the result so."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path, *, fsync: bool = True) -> Iterator[Path]:
    """A temporary path beside ``path`` for a library that writes by file name; on a
    clean exit it is ``fsync``-ed and renamed to ``path`` (module docstring). The library
    must write exactly the name it is given (numpy's ``savez`` appends ``.npz`` to a name
    without it: give it a file object from :func:`atomic_write` instead)."""
    path = Path(path)
    tmp = _temp_name(path)
    try:
        yield tmp
        if fsync:
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
        os.chmod(tmp, _file_mode(path))
        os.replace(tmp, path)
        if fsync:
            fsync_dir(path.parent if str(path.parent) else ".")
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise WriteFailed(path, exc) from exc
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def atomic_write(path, mode: str = "wb", *, fsync: bool = True, encoding: str | None = None,
                 newline: str | None = None) -> Iterator[Any]:
    """An open file whose content replaces ``path`` only when the block ends without an
    error (module docstring). ``mode``: "wb" or "w" (text, UTF-8 unless ``encoding``)."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write: mode must be 'w' or 'wb', got {mode!r}")
    if mode == "w" and encoding is None:
        encoding = "utf-8"
    with atomic_path(path, fsync=False) as tmp:
        with open(tmp, mode, encoding=encoding, newline=newline) as fh:
            yield fh
            fh.flush()
            if fsync:
                os.fsync(fh.fileno())
    if fsync:
        fsync_dir(Path(path).parent if str(Path(path).parent) else ".")


def write_text(path, text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_write(path, "w", encoding=encoding) as fh:
        fh.write(text)
    return Path(path)


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_write(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def write_json(path, obj: Any, *, indent: int | None = 2) -> Path:
    """Write ``obj`` as strict JSON (no NaN) to ``path`` atomically."""
    return write_text(path, json.dumps(obj, indent=indent, allow_nan=False) + "\n")


def copy_file(src, dst) -> Path:
    """Copy ``src`` to ``dst`` atomically (the copy appears whole or not at all)."""
    with atomic_path(dst) as tmp:
        shutil.copy2(src, tmp)
    return Path(dst)


# --------------------------------------------------------------------------------------
# Bounded input
# --------------------------------------------------------------------------------------


def read_bounded(path, what: str | None = None, max_bytes: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of a user's file, refused (:class:`InputError` naming it) above
    ``max_bytes`` before it is read."""
    path = Path(path)
    name = what or str(path)
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise InputError(f"{name}: {size:,} bytes, larger than the {max_bytes:,} bytes an "
                             f"input file may have")
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise InputError(f"{name}: cannot be read ({exc.strerror or exc})") from None
    if len(data) > max_bytes:  # grew while read, or not a regular file
        raise InputError(f"{name}: larger than the {max_bytes:,} bytes an input file may have")
    return data


def read_text_bounded(path, what: str | None = None, max_bytes: int = MAX_INPUT_BYTES) -> str:
    """:func:`read_bounded` decoded as UTF-8 (an :class:`InputError` names the file and
    the byte where decoding failed)."""
    data = read_bounded(path, what, max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{what or path}: not a UTF-8 text file ({exc.reason} at byte "
                         f"{exc.start})") from None


def nesting_depth(value: Any, limit: int = MAX_NESTING) -> int:
    """The nesting depth of lists/tuples/mappings in ``value``, counted without
    recursion; stops counting (returns ``limit + 1``) past ``limit``."""
    deepest, stack = 0, [(value, 1)]
    seen: set[int] = set()
    while stack:
        item, depth = stack.pop()
        if isinstance(item, (dict, list, tuple)):
            if depth > limit:
                return limit + 1
            deepest = max(deepest, depth)
            if id(item) in seen:
                continue
            seen.add(id(item))
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, depth + 1) for child in children)
    return deepest


def loads_json(text: str | bytes, what: str, *, max_bytes: int = MAX_INPUT_BYTES,
               max_depth: int = MAX_NESTING) -> Any:
    """JSON text parsed with bounds: at most ``max_bytes`` and ``max_depth`` levels of
    nesting (checked on the text before parsing, so a deep document never reaches the
    recursive parser); an :class:`InputError` names ``what``."""
    if len(text) > max_bytes:
        raise InputError(f"{what}: {len(text):,} characters, more than the {max_bytes:,} "
                         f"allowed")
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise InputError(f"{what}: not UTF-8 text ({exc.reason} at byte {exc.start})") \
                from None
    depth = level = 0
    in_string = escaped = False
    for ch in text:  # bracket depth outside strings
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            level += 1
            if level > max_depth:
                raise InputError(f"{what}: nested more than {max_depth} levels deep")
            depth = max(depth, level)
        elif ch in "]}":
            level -= 1
    try:
        return json.loads(text)
    except ValueError as exc:
        message = getattr(exc, "msg", str(exc))
        where = f" at line {exc.lineno} column {exc.colno}" if hasattr(exc, "lineno") else ""
        raise InputError(f"{what}: not valid JSON ({message}{where})") from None


def read_json(path, what: str | None = None, **bounds: Any) -> Any:
    """A JSON file parsed with :func:`loads_json`'s bounds; errors name the file."""
    name = what or str(path)
    return loads_json(read_bounded(path, name, bounds.pop("max_bytes", MAX_INPUT_BYTES)), name,
                      **bounds)


# --------------------------------------------------------------------------------------
# Run folders
# --------------------------------------------------------------------------------------

#: Folders marked by this process and not yet finished: the CLI records how each ended.
_OPEN_RUNS: dict[Path, str] = {}


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def read_marker(folder) -> dict | None:
    """The marker of a run folder (its command and state), or None if it has none (or
    an unreadable one)."""
    path = Path(folder) / RUN_MARKER
    if not path.is_file():
        return None
    try:
        data = loads_json(read_bounded(path, max_bytes=64 * 1024), str(path))
    except InputError:
        return None
    return data if isinstance(data, dict) and data.get("tool") == "prox-env" else None


def mark_run(folder, command: str) -> Path:
    """Mark ``folder`` as the output of a prox-env ``command`` run that starts now (state
    ``running``); :func:`finish_runs` records how it ended."""
    folder = Path(folder)
    record = {"tool": "prox-env", "command": command, "state": "running", "started": _now(),
              "pid": os.getpid()}
    write_json(folder / RUN_MARKER, record)
    _OPEN_RUNS[folder.resolve()] = command
    return folder / RUN_MARKER


def finish_run(folder, state: str) -> None:
    """Record in ``folder``'s marker that its run ended in ``state`` (one of
    :data:`RUN_STATES`); a folder without a marker is left alone."""
    if state not in RUN_STATES:
        raise ValueError(f"state must be one of {RUN_STATES}, got {state!r}")
    folder = Path(folder)
    _OPEN_RUNS.pop(folder.resolve(), None)
    record = read_marker(folder)
    if record is None:
        return
    record.update(state=state, ended=_now())
    with contextlib.suppress(WriteFailed):  # a full disk: the marker says "running"
        write_json(folder / RUN_MARKER, record)


def finish_runs(state: str) -> None:
    """:func:`finish_run` for every folder this process marked and did not finish."""
    for folder in list(_OPEN_RUNS):
        finish_run(folder, state)


def _matches(name: str, patterns: Iterable[str]) -> bool:
    return any(fnmatch.fnmatchcase(name, p) for p in patterns)


def clear_run_folder(folder, *, what: str = "--out", known: Iterable[str] = ()) -> None:
    """Delete the contents of ``folder`` for ``--force``: only a folder the tool marked
    as a run (:data:`RUN_MARKER`), or one whose every entry matches a name pattern of
    ``known`` (what the command writes: folders of versions before the marker); anything
    else is refused with a ``ValueError`` naming what would be lost. Never the folder
    holding the working directory."""
    folder = Path(folder)
    if not folder.is_dir():
        return
    here = Path.cwd().resolve()
    if here == folder.resolve() or folder.resolve() in here.parents:
        raise InputError(f"--force would delete {folder}, which holds the working directory")
    entries = sorted(folder.iterdir(), key=lambda p: p.name)
    if read_marker(folder) is None:
        known = (*known, ".prox_env_write_test_*", ".*.tmp")
        foreign = [p.name for p in entries if not _matches(p.name, known)]
        if foreign:
            listed = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
            raise InputError(
                f"{what} {folder} is not a prox-env run folder (no {RUN_MARKER}) and holds "
                f"{listed}: --force deletes only what prox-env wrote; choose another folder "
                f"or empty it yourself")
    for child in entries:
        if child.is_dir() and not child.is_symlink():
            shutil.rmtree(child)
        else:
            child.unlink()


def save_figure(fig, path, **kwargs: Any) -> Path:
    """``fig.savefig`` (matplotlib) into ``path`` atomically; the format from the suffix
    unless ``format=`` is given."""
    path = Path(path)
    fmt = kwargs.pop("format", None) or path.suffix.lstrip(".") or "png"
    with atomic_write(path) as fh:
        fig.savefig(fh, format=fmt, **kwargs)
    return path


#: A name that becomes a folder (a campaign's or a sweep's ``name``): letters, digits,
#: '.', '_' and '-', starting with a letter or digit, at most 100 characters.
PLAIN_NAME = r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}"


def check_plain_name(field: str, value: Any, folder: str) -> str:
    """``value`` must be a :data:`PLAIN_NAME` without '..' (it names ``folder``/<name>, and
    must not lead out of it); an :class:`InputError` names ``field`` otherwise."""
    import re
    if not isinstance(value, str) or not re.fullmatch(PLAIN_NAME, value) or ".." in value:
        raise InputError(f"{field} must be a plain name (letters, digits, '.', '_', '-'; at "
                         f"most 100 characters; no '..'): it names the folder {folder}/<name>; "
                         f"got {shown(value)}")
    return value


def cut(text: str, limit: int = MAX_SHOWN) -> str:
    """``text`` cut to ``limit`` characters (with "..."), for a message quoting a long one."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."
