"""A Monte-Carlo campaign on Ray: policies x a grid of scenario variants x episodes.

The packaged ``quick`` campaign (configs/campaigns/quick.yaml: AVFTC and zero control on
2 actuator-limit fractions x 2 control periods, 8 episodes a cell) is split into chunks
that run as Ray tasks on a local Ray (or a cluster: ``address="ray://..."``). Each
episode's seed is a function of the cell and the episode alone, so the local backend
gives the very same rows: the example checks it.

    python examples/ray_campaign.py [OUT_DIR]
    prox-env campaign quick --backend ray            # the same from the command line

PROX_ENV_EXAMPLE_BUDGET=tiny runs AVFTC alone, one episode a cell, on one Ray worker
(what CI runs).
"""

import dataclasses
import os
import sys
import tempfile
from pathlib import Path

from prox_env.agents.campaign import load_campaign, run_campaign, summary_markdown

TINY = os.environ.get("PROX_ENV_EXAMPLE_BUDGET") == "tiny"


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp())
    campaign = load_campaign("quick")  # a packaged name, or a path to your own YAML
    if TINY:
        campaign = dataclasses.replace(campaign, episodes=1, policies=("avftc",))

    on_ray = run_campaign(campaign, out / "ray", backend="ray", workers=1 if TINY else 2,
                          progress=False, plots=not TINY)
    print(summary_markdown(on_ray["summary"], campaign))
    print(f"\n{on_ray['episodes_run']} episodes in {on_ray['wall_time_s']:.1f} s on Ray "
          f"(Ray's start-up included); files: {', '.join(on_ray['files'].values())}")

    local = run_campaign(campaign, out / "local", backend="local", progress=False, plots=False)
    key = ("policy", "cell", "episode", "seed", "return", "pos_err_m")
    same = [[r[k] for k in key] for r in on_ray["rows"]] == [[r[k] for k in key]
                                                            for r in local["rows"]]
    print(f"local backend: {local['wall_time_s']:.1f} s, the same rows: {same}")
    if not same:
        raise SystemExit("the Ray and local rows differ")


if __name__ == "__main__":
    main()
