"""Keep numba's on-disk cache consistent with the sources.

numba keys each cached kernel on its own source file only: a kernel that calls a
function from another module (``kernel.transition`` -> ``dynamics.truth_step`` ->
``lie``...) keeps its stale machine code when only the callee's file changes. On
import, each compiled package compares a stamp of its own sources *and of the packages
its kernels call into* with the one recorded beside its cache; when it differs, the
package's cached kernels are dropped and recompiled on first use. Cheap: one ``stat``
per file. A package's sources are every ``*.py`` under its folder, subfolders included
(the env library's ``physics/``, ``scenario/``, ``task/``, ``envs/``), and its cache is
every ``__pycache__`` among them. The env library calls :func:`ensure_fresh_cache` for
itself; a package above it (``prox_env.baselines``) calls it with ``depends_on`` naming
the env library, so no package names a layer above its own.

With ``NUMBA_CACHE_DIR`` set the cache lives elsewhere and this check is skipped.

The cache is an optimisation: :func:`tolerate_full_disk` makes a cache file that cannot be
written because the disk (or a file-size limit) is full a one-line warning instead of the
run's failure -- the kernel runs from memory and compiles again next time, and the run
goes on to fail, if it must, at its own result file, naming it.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Sequence
from pathlib import Path

STAMP_NAME = "jit_sources.stamp"
#: The env library's own directory (what packages above it name in ``depends_on``).
PACKAGE_DIR = Path(__file__).resolve().parent


def _sources(folder: Path) -> list[Path]:
    """Every ``*.py`` file under ``folder``, subfolders included, in a fixed order."""
    return sorted(f for f in Path(folder).rglob("*.py") if "__pycache__" not in f.parts)


def sources_stamp(dirs: Sequence[Path]) -> str:
    """A digest of the path, size and mtime of every ``*.py`` file under ``dirs``."""
    h = hashlib.sha256()
    for d in map(Path, dirs):
        for f in _sources(d):
            st = f.stat()
            name = f"{d.name}/{f.relative_to(d).as_posix()}"
            h.update(f"{name}:{st.st_size}:{st.st_mtime_ns};".encode())
    return h.hexdigest()


_TOLERATING = False


def tolerate_full_disk() -> None:
    """Let numba's cache writes fail on a full disk without failing the run (module
    docstring): :meth:`numba.core.caching.Cache.save_overload` warns once on stderr and
    goes on. Any other error is raised as before. Idempotent."""
    global _TOLERATING
    if _TOLERATING:
        return
    import sys

    from numba.core.caching import Cache

    from .files import FULL_ERRNOS
    save = Cache.save_overload
    warned = []

    def save_overload(self, sig, data):
        try:
            save(self, sig, data)
        except OSError as exc:
            if exc.errno not in FULL_ERRNOS:
                raise
            if not warned:
                warned.append(True)
                print(f"prox-env: warning: numba's cache of compiled kernels cannot be written "
                      f"({exc.strerror}): they run from memory and compile again next time",
                      file=sys.stderr)

    Cache.save_overload = save_overload
    _TOLERATING = True


def ensure_fresh_cache(package_dir: Path = PACKAGE_DIR, depends_on: Sequence[Path] = ()) -> bool:
    """Drop the cached kernels of ``package_dir`` if its sources or those of
    ``depends_on`` changed since the last check; returns True if it purged."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    package_dir = Path(package_dir)
    cache = package_dir / "__pycache__"
    stamp_file = cache / STAMP_NAME
    stamp = sources_stamp([package_dir, *map(Path, depends_on)])
    try:
        if stamp_file.is_file() and stamp_file.read_text() == stamp:
            return False
        for folder in sorted({f.parent for f in _sources(package_dir)} | {package_dir}):
            for pattern in ("*.nbi", "*.nbc"):
                for f in (folder / "__pycache__").glob(pattern):
                    f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp_file.write_text(stamp)
    except OSError:  # read-only install: numba then uses its own user cache directory
        return False
    return True
