"""``prox-env train``, ``prox-env evaluate`` and ``prox-env compare``."""

from __future__ import annotations

import json
import sys

from prox_env.agents.config import ALGOS


def cmd_train(args) -> int:
    from prox_env.agents.train import train_from_cli
    out = train_from_cli(args.algo, config=args.config, timesteps=args.timesteps, seed=args.seed,
                         n_envs=args.n_envs, out=args.out, resume=args.resume,
                         progress_bar=not args.no_progress)
    print(f"trained {args.algo.upper()}; model, statistics and logs in {out}")
    return 0


def cmd_evaluate(args) -> int:
    from pathlib import Path

    from prox_env.agents.evaluate import evaluate, markdown_table, write_results
    from prox_env.agents.plots import plot_box, plot_histories
    specs = args.policy or ["avftc"]
    env_kwargs = {} if args.control_period is None else {"control_period": args.control_period}
    summaries, raw = evaluate(specs, env_id=args.env, episodes=args.episodes, seed=args.seed,
                              env_kwargs=env_kwargs, record=True)
    out = Path(args.out)
    write_results(out, {args.env: summaries})
    plot_histories(raw, out / "histories.png", title=f"{args.env}, seed {args.seed}")
    if args.episodes > 1:
        plot_box(raw, out / "boxplots.png")
    print(f"results.json, results.csv and plots in {out}", file=sys.stderr)
    if args.json:
        print(json.dumps(summaries))
    else:
        print(markdown_table(summaries, title=f"{args.env}, {args.episodes} episode(s), "
                                              f"seeds {args.seed}..{args.seed + args.episodes - 1}"))
    return 0


def cmd_compare(args) -> int:
    from prox_env.agents.evaluate import compare, markdown_table
    sections = compare(args.out, episodes=args.episodes, seed=args.seed)
    print(markdown_table(sections["paper"], title="Paper case (ProxOpsPaper-v0)"))
    print()
    print(markdown_table(sections["randomised"],
                         title=f"Randomised (ProxOps-v0), {args.episodes} episodes, medians"))
    print(f"\nresults.json, results.csv and plots in {args.out}", file=sys.stderr)
    return 0


def add_subcommands(sub) -> None:
    train = sub.add_parser("train", help="train a PPO or SAC agent")
    train.add_argument("--algo", required=True, choices=ALGOS)
    train.add_argument("--config", help="agent YAML (default configs/agents/<algo>.yaml)")
    train.add_argument("--timesteps", type=int, help="override n_timesteps")
    train.add_argument("--seed", type=int, help="override the seed")
    train.add_argument("--n-envs", type=int, help="override the number of parallel envs")
    train.add_argument("--out", help="run directory (default runs/<algo>_seed<S>)")
    train.add_argument("--resume", help="continue from a run directory or checkpoint .zip")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.set_defaults(func=cmd_train)

    ev = sub.add_parser("evaluate", help="evaluate policies on the same env and metrics")
    ev.add_argument("--policy", action="append",
                    help="zero|random|tsmc|avftc|ppo|sac|ppo:PATH|sac:PATH (repeatable)")
    ev.add_argument("--episodes", type=int, default=1)
    ev.add_argument("--seed", type=int, default=0)
    ev.add_argument("--env", default="prox_env/ProxOpsPaper-v0")
    ev.add_argument("--control-period", type=float,
                    help="env control period in s (default: the env's, 1 s)")
    ev.add_argument("--out", default="results/evaluate",
                    help="folder for results.json, results.csv and the plots")
    ev.add_argument("--json", action="store_true", help="print one JSON object keyed by policy")
    ev.set_defaults(func=cmd_evaluate)

    cmp_ = sub.add_parser("compare", help="the whole leaderboard, paper case + randomised")
    cmp_.add_argument("--episodes", type=int, default=100)
    cmp_.add_argument("--seed", type=int, default=0)
    cmp_.add_argument("--out", default="results/leaderboard")
    cmp_.set_defaults(func=cmd_compare)
