"""Write a controller of your own, score it on the leaderboard, run it in a campaign.

A controller is any object with ``reset()`` and ``__call__(snapshot) -> wrench``: it
reads the ``ControlSnapshot`` of the current control step (tracking error η̃ = [Θ̃; β̃],
relative twist ξ̃ = [ω̃; ν̃], and the privileged state) and returns the commanded
wrench [τ; φ] in N·m and N, before saturation. Registered under a name (one
``register_controller`` call), it is a ``--policy`` like TSMC and AVFTC: ``evaluate``,
``compare``, campaigns and the command line all find it through the controller registry.

The controller here is the example plugin ``examples/pd_controller_plugin/``: a module
(``pd_controller_plugin.py``, a PD law on the nominal model with its gains in the
scenario's ``controllers.pd`` section) and a ``pyproject.toml`` declaring it as an entry
point. A registration lives in the process that makes it, so the law sits in a module
that every process can import: this script imports it the way ``--import`` does, then
runs a campaign on two worker processes, which import it too. From the shell::

    PYTHONPATH=examples/pd_controller_plugin prox-env evaluate --import pd_controller_plugin --policy pd
    pip install -e examples/pd_controller_plugin && prox-env evaluate --policy pd   # entry point

    python examples/custom_controller.py

PROX_ENV_EXAMPLE_BUDGET=tiny scores 2 randomised episodes instead of 20 and runs a
smaller campaign (what CI runs).
"""

import os
import sys
from pathlib import Path

from prox_env.agents.campaign import Campaign, run_campaign, summary_markdown
from prox_env.agents.evaluate import evaluate, markdown_table
from prox_env.baselines import import_plugins
from prox_env.baselines.report import prepare_output_dir

TINY = os.environ.get("PROX_ENV_EXAMPLE_BUDGET") == "tiny"
PLUGIN = Path(__file__).resolve().parent / "pd_controller_plugin"


def main() -> None:
    sys.path.insert(0, str(PLUGIN))  # what PYTHONPATH=examples/pd_controller_plugin does
    import_plugins(["pd_controller_plugin"])  # what --import pd_controller_plugin does

    # the paper case, then randomised episodes: every policy faces the same seeds
    paper, _ = evaluate(["pd", "avftc", "tsmc"], env_id="prox_env/ProxOpsPaper-v0")
    print(markdown_table(paper, title="Paper case (ProxOpsPaper-v0)"))
    episodes = 2 if TINY else 20
    randomised, _ = evaluate(["pd", "avftc"], env_id="prox_env/ProxOps-v0", episodes=episodes)
    print()
    print(markdown_table(randomised, title=f"Randomised (ProxOps-v0), {episodes} episodes, "
                                           f"medians"))

    # the gains are scenario fields like any baseline's: a stiffer position loop
    stiffer, _ = evaluate(["pd"], env_id="prox_env/ProxOpsPaper-v0",
                          env_kwargs={"scenario_overrides": {"controllers.pd.k_beta": 2.5e-3,
                                                             "controllers.pd.k_nu": 0.1}})
    print()
    print(markdown_table(stiffer, title="PD with k_beta = 2.5e-3, k_nu = 0.1"))

    # a campaign on two worker processes: each imports the plugin before its first chunk
    campaign = Campaign(name="pd_disturbance", policies=("pd", "avftc"),
                        grid={"disturbance.scale": [1.0, 3.0]}, episodes=2 if TINY else 10,
                        env_kwargs={"tf": 120.0} if TINY else {})
    out = prepare_output_dir("campaign_pd", default=True)  # taken: campaign_pd-2, ...
    result = run_campaign(campaign, out, workers=2, imports=["pd_controller_plugin"],
                          progress=False, plots=False)
    print()
    print(summary_markdown(result["summary"], campaign))


if __name__ == "__main__":
    main()
