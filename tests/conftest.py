"""Session-wide test settings: the fuel yardstick's disk cache (agents/yardstick.py) goes
to a temporary folder, never the user's ~/.cache, for this process and the CLI
subprocesses it starts."""

import os
import tempfile


def pytest_configure(config):
    """Point ``PROX_ENV_YARDSTICK_CACHE`` at a fresh temporary folder (unless set)."""
    os.environ.setdefault("PROX_ENV_YARDSTICK_CACHE",
                          tempfile.mkdtemp(prefix="prox_env_yardstick_test_"))
