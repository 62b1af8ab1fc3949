"""``python -m prox_env.cli``: the ``prox-env`` command line."""

import sys

from . import main

sys.exit(main())
