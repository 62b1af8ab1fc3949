"""Episodes per second of one campaign chunk per policy: how each kind of batched policy
(:meth:`prox_env.agents.policies.Policy.batched`) flies the native vector env.

    python tools/bench_policies.py [--episodes N] [POLICY ...]     # default: zero random avftc pd

``pd`` is the example plugin (``examples/pd_controller_plugin``, imported here). Each
figure is the best of two runs of one chunk of N randomised 600 s episodes at a 1 s
control period (after a warm-up chunk), numba on the threads NUMBA_NUM_THREADS allows:
a compiled law runs in the kernel, any other controller as one Python controller per row.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

PLUGIN_DIR = Path(__file__).resolve().parent.parent / "examples" / "pd_controller_plugin"


def episodes_per_s(name: str, episodes: int) -> float:
    """Best of two: ``episodes`` / wall time of one chunk of policy ``name``."""
    from prox_env.agents.campaign import Campaign, Chunk, run_chunk
    run_chunk(Campaign(name="warm", policies=(name,), grid={}, episodes=2, yardstick=False),
              Chunk(0, 0, 0, 2))
    campaign = Campaign(name="bench", policies=(name,), grid={}, episodes=episodes,
                        chunk_episodes=episodes, yardstick=False)  # the episodes alone
    best = float("inf")
    for _ in range(2):
        t0 = time.perf_counter()
        run_chunk(campaign, Chunk(0, 0, 0, episodes))
        best = min(best, time.perf_counter() - t0)
    return episodes / best


def main() -> None:
    """Print one line per policy: its batched kind and episodes per second."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("policies", nargs="*", default=["zero", "random", "avftc", "pd"])
    args = parser.parse_args()
    import numba

    from prox_env.agents.policies import Policy
    from prox_env.baselines import import_plugins
    sys.path.insert(0, str(PLUGIN_DIR))
    import_plugins(["pd_controller_plugin"])
    print(f"{args.episodes} episodes per chunk, {numba.get_num_threads()} numba thread(s)")
    for name in args.policies:
        kind = Policy.parse(name).batched_kind
        print(f"  {name:<10} {kind:<20} {episodes_per_s(name, args.episodes):8.1f} episodes/s",
              flush=True)


if __name__ == "__main__":
    main()
