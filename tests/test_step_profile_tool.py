"""tools/step_profile.py (issue 21 item 3's profile) still runs against the kernel it
profiles: it calls the kernel's internal pieces (`_observe_state`, the integration loop)
with their current signatures, which a kernel change can break silently (the navigation
merge did)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_step_profile_runs_and_prints_every_part():
    out = subprocess.run([sys.executable, str(ROOT / "tools" / "step_profile.py"), "--vector",
                          "prox_env/ProxOps-v2"], capture_output=True, text=True, timeout=600,
                         cwd=ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    for part in ("gym.make step", "kernel: transition (compiled loop)",
                 "kernel: integration of the period",
                 "kernel: relative state, errors, observation, law", "python: lean info",
                 "reset of every row", "kernel, threads", "kernel, serial loop",
                 "python side of step"):
        line = next((ln for ln in out.stdout.splitlines() if part in ln), None)
        assert line is not None, part
        assert float(line.split()[-1]) > 0.0, line
