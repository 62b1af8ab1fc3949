"""Train a small PPO agent, then score it against AVFTC on the paper case.

The agent trains on randomised episodes (``ProxOps-v0``) with the packaged PPO
configuration (configs/agents/ppo.yaml, rl-baselines3-zoo format), shrunk to a short
budget; ``evaluate`` then flies both policies through the same env and scores them with
the same reward and metrics as the leaderboard (``prox-env compare``).

    python examples/train_ppo_vs_avftc.py [OUT_DIR]

The default budget is 200k steps (about a minute on an idle two-core machine, going by
the shipped PPO's 4,300 steps/s); the shipped PPO took 4M steps to pass AVFTC on the
paper case (``prox-env evaluate --policy ppo``), so expect AVFTC to win here.
PROX_ENV_EXAMPLE_BUDGET=tiny trains 256 steps on 20 s episodes (what CI runs).
"""

import dataclasses
import os
import sys
import tempfile
from pathlib import Path

from prox_env.agents.config import load_agent_config
from prox_env.agents.evaluate import evaluate, markdown_table
from prox_env.agents.train import train

TINY = os.environ.get("PROX_ENV_EXAMPLE_BUDGET") == "tiny"


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()) / "ppo_small"

    cfg = load_agent_config(algo="ppo")  # the packaged configs/agents/ppo.yaml
    if TINY:
        cfg = dataclasses.replace(
            cfg, n_timesteps=256, n_envs=2, eval_freq=128, checkpoint_freq=128,
            hyperparams={**cfg.hyperparams, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
            policy_kwargs={**cfg.policy_kwargs, "net_arch": [16, 16]},
            env_kwargs={**cfg.env_kwargs, "tf": 20.0})
    else:
        cfg = dataclasses.replace(cfg, n_timesteps=200_000, eval_freq=50_000,
                                  checkpoint_freq=100_000)
    train(cfg, out, progress_bar=False)  # model.zip, vecnormalize.pkl, config.yaml, ... in out

    # both policies on the paper case; "ppo:DIR" loads the run with its normalisation
    summaries, _ = evaluate(["avftc", f"ppo:{out}"], env_id="prox_env/ProxOpsPaper-v0",
                            episodes=1, env_kwargs={"tf": 20.0} if TINY else None)
    print(markdown_table(summaries, title="Paper case (ProxOpsPaper-v0)"))
    print(f"\nthe run is in {out}; score it again with "
          f"`prox-env evaluate --policy avftc --policy ppo:{out}`")


if __name__ == "__main__":
    main()
