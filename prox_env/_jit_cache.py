"""Keep numba's on-disk cache consistent with the sources.

numba keys each cached kernel on its own source file only: a kernel that calls a
function from another module (``env.transition`` -> ``dynamics.rk4_step`` ->
``lie``...) keeps its stale machine code when only the callee's file changes. On
import, a stamp of every source file of the compiled packages is compared with the
one recorded beside the cache; when it differs, all cached kernels of those
packages are dropped and recompiled on first use. Cheap: one ``stat`` per file.

With ``NUMBA_CACHE_DIR`` set the cache lives elsewhere and this check is skipped.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

#: Packages whose kernels are cached (they call each other's compiled functions).
COMPILED_PACKAGES = ("prox_env", "baselines")
STAMP_NAME = "jit_sources.stamp"


def _package_dirs() -> list[Path]:
    here = Path(__file__).resolve().parent
    dirs = [here.parent / name for name in COMPILED_PACKAGES]
    return [d for d in dirs if d.is_dir()]


def sources_stamp(dirs) -> str:
    h = hashlib.sha256()
    for d in dirs:
        for f in sorted(d.glob("*.py")):
            st = f.stat()
            h.update(f"{d.name}/{f.name}:{st.st_size}:{st.st_mtime_ns};".encode())
    return h.hexdigest()


def ensure_fresh_cache() -> bool:
    """Drop the cached kernels if any source changed; returns True if it purged."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    dirs = _package_dirs()
    stamp_file = dirs[0] / "__pycache__" / STAMP_NAME
    stamp = sources_stamp(dirs)
    try:
        if stamp_file.is_file() and stamp_file.read_text() == stamp:
            return False
        for d in dirs:
            for pattern in ("*.nbi", "*.nbc"):
                for f in (d / "__pycache__").glob(pattern):
                    f.unlink(missing_ok=True)
        stamp_file.parent.mkdir(exist_ok=True)
        stamp_file.write_text(stamp)
    except OSError:  # read-only install: numba then uses its own user cache directory
        return False
    return True
