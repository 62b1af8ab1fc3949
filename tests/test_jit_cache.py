"""The on-disk JIT cache is dropped when a compiled package's source, or the source of
a package its kernels call into, changes."""

import os

from prox_env import _jit_cache


def test_cache_purged_when_a_source_changes(tmp_path, monkeypatch):
    pkg = tmp_path / "prox_env"
    other = tmp_path / "baselines"
    for d in (pkg, other):
        (d / "__pycache__").mkdir(parents=True)
        (d / "mod.py").write_text("x = 1\n")
        (d / "__pycache__" / "mod.f-1.py311.nbi").write_text("index")
        (d / "__pycache__" / "mod.f-1.py311.1.nbc").write_text("code")
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    check_other = lambda: _jit_cache.ensure_fresh_cache(other, depends_on=[pkg])  # noqa: E731
    assert check_other()  # no stamp yet: purge and record
    assert not list(other.glob("__pycache__/*.nb*"))
    assert list(pkg.glob("__pycache__/*.nb*")), "only the package's own cache is purged"
    (other / "__pycache__" / "mod.g-2.py311.nbi").write_text("index")
    assert not check_other()  # nothing changed: cache kept
    assert list(other.glob("__pycache__/*.nbi"))
    (pkg / "mod.py").write_text("x = 22\n")  # a callee's source changes
    os.utime(pkg / "mod.py", ns=(1, 1))
    assert check_other()
    assert not list(other.glob("__pycache__/*.nb*"))
    assert _jit_cache.ensure_fresh_cache(pkg)  # the env library checks itself alone
    assert not list(pkg.glob("__pycache__/*.nb*"))
