"""``prox-env train``, ``prox-env evaluate`` and ``prox-env compare``."""

from __future__ import annotations

import json
import sys

from prox_env.agents.config import ALGOS

DEFAULT_EVALUATE_OUT = "results/evaluate"
NON_FINITE = "non_finite"
DEFAULT_COMPARE_OUT = "results/leaderboard"
DEFAULT_ROBUSTNESS_OUT = "results/robustness"
#: Most episodes one ``evaluate`` / ``compare`` / ``robustness`` runs per policy (and
#: variant): they run one after another in this process and every result is kept for the
#: summary; at ~0.1-0.3 s an episode 100,000 take hours (a campaign scales further).
MAX_EPISODES = 100_000
#: What evaluate / compare / robustness write in their folder (name patterns): ``--force``
#: clears a folder of an earlier version (no run marker) only if it holds nothing else.
REPORT_OUTPUTS = ("results.json", "results.csv", "*.png", "robustness.md")
#: Longest --env-kwargs JSON (characters).
MAX_ENV_KWARGS = 100_000


def _trust(args) -> None:
    """``--trust-pickle``: let this process (and the workers it starts) unpickle model
    files (:mod:`prox_env.agents.serialization`)."""
    if getattr(args, "trust_pickle", False):
        from prox_env.agents.serialization import allow_pickle
        allow_pickle()


def _check_seeds(args, what: str = "--seed") -> None:
    """The last episode's seed (``--seed`` + ``--episodes`` - 1) must be a valid seed too."""
    from . import MAX_SEED
    last = args.seed + args.episodes - 1
    if last > MAX_SEED:
        raise ValueError(f"{what} {args.seed} with --episodes {args.episodes}: the last "
                         f"episode's seed {last} is beyond {MAX_SEED}")


def cmd_train(args) -> int:
    """``prox-env train``: train an agent into a run directory (exit 130 after Ctrl-C, with its
    state saved)."""
    from prox_env.agents.train import TrainingInterrupted, train_from_cli

    from prox_env.agents.signals import exit_status
    _trust(args)
    try:
        out = train_from_cli(args.algo, config=args.config, timesteps=args.timesteps,
                             seed=args.seed, n_envs=args.n_envs, out=args.out,
                             resume=args.resume, progress_bar=not args.no_progress,
                             force=args.force, save_replay_buffer=args.save_replay_buffer)
    except TrainingInterrupted as exc:
        if args.debug:
            raise
        print(f"prox-env train: {exc}", file=sys.stderr)  # the state is saved: one line
        return exit_status(exc)
    print(f"trained {args.algo.upper()}; model, statistics and logs in {out}")
    return 0


def env_kwargs_from_args(args) -> dict:
    """The env keyword arguments of ``--env-kwargs JSON``, ``--set`` and
    ``--control-period`` (the last two win over the first)."""
    kwargs = {}
    if args.env_kwargs:
        from prox_env.files import InputError, loads_json
        try:
            kwargs = loads_json(args.env_kwargs, "--env-kwargs", max_bytes=MAX_ENV_KWARGS)
        except InputError as exc:
            raise ValueError(f"{exc} (a JSON object, e.g. "
                             f"'{{\"randomization\": {{\"mass_factor\": [0.8, 1.2]}}}}')") \
                from None
        if not isinstance(kwargs, dict):
            raise ValueError(f"--env-kwargs must be a JSON object, got {type(kwargs).__name__}")
    if args.set:
        overrides = kwargs.get("scenario_overrides") or {}
        from prox_env.scenario.config import parse_overrides
        kwargs["scenario_overrides"] = {**parse_overrides(overrides), **parse_overrides(args.set)}
    if args.control_period is not None:
        kwargs["control_period"] = args.control_period
    return kwargs


def _parsed_policies(specs):
    """Every ``--policy`` spec parsed (:meth:`~prox_env.agents.policies.Policy.parse`: its
    files located, not loaded) before a command makes its folder: a bad one is refused
    first, leaving nothing behind."""
    from prox_env.agents.policies import Policy
    return [Policy.parse(spec) for spec in specs]


def yardstick_choice(args, command: str, *, say: bool = True) -> bool:
    """Whether ``command`` computes each episode's Δv* and the fuel ratio: not with
    ``--no-yardstick``; not without the ``[control]`` extra, which one line on stderr says
    (the rest of the command runs). ``say`` False: no line now — the command calls
    :func:`say_yardstick_missing` once its work has succeeded, so that a failure stays one
    line."""
    if getattr(args, "no_yardstick", False):
        return False
    from prox_env.agents.yardstick import unavailable_reason
    reason = unavailable_reason()
    if reason is not None:
        if say:
            say_yardstick_missing(args, command)
        return False
    return True


def say_yardstick_missing(args, command: str) -> None:
    """The one stderr line saying why ``command``'s tables have no fuel-ratio columns (the
    ``[control]`` extra is missing); nothing with ``--no-yardstick`` or with the extra."""
    if getattr(args, "no_yardstick", False):
        return
    from prox_env.agents.yardstick import unavailable_reason
    reason = unavailable_reason()
    if reason is not None:
        print(f"prox-env {command}: no fuel_ratio / delta_v_star_mps columns: {reason} "
              f"(--no-yardstick silences this)", file=sys.stderr)


def cmd_evaluate(args) -> int:
    """``prox-env evaluate``: score policies on one env; results.json, results.csv and plots in
    ``--out``."""
    from prox_env.agents.evaluate import evaluate, markdown_table, write_results
    from prox_env.baselines.report import prepare_output_dir
    _check_seeds(args)
    _trust(args)
    env_kwargs = env_kwargs_from_args(args)  # a bad value fails before the folder is made
    specs = _parsed_policies(args.policy or ["avftc"])  # so does a bad policy spec
    out = prepare_output_dir(args.out or DEFAULT_EVALUATE_OUT, force=args.force,
                             default=args.out is None, command="evaluate", known=REPORT_OUTPUTS)
    plots = not (args.no_plots or args.json)
    if plots:  # a missing extra fails before any episode runs
        from prox_env.agents.plots import plot_box, plot_histories
    summaries, raw = evaluate(specs, env_id=args.env, episodes=args.episodes, seed=args.seed,
                              env_kwargs=env_kwargs, record=plots,
                              yardstick=yardstick_choice(args, "evaluate", say=False))
    say_yardstick_missing(args, "evaluate")
    write_results(out, {args.env: summaries})
    if plots:
        plot_histories(raw, out / "histories.png", title=f"{args.env}, seed {args.seed}")
        if args.episodes > 1:
            plot_box(raw, out / "boxplots.png")
    print(f"results.json, results.csv{' and plots' if plots else ''} in {out}", file=sys.stderr)
    if args.json:
        from prox_env.baselines.report import dumps_json
        print(dumps_json(summaries))
    else:
        print(markdown_table(summaries, title=f"{args.env}, {args.episodes} episode(s), "
                                              f"seeds {args.seed}..{args.seed + args.episodes - 1}"))
    broken = {name: s["statuses"][NON_FINITE] for name, s in summaries.items()
              if s["statuses"].get(NON_FINITE)}
    if broken:
        from . import RunFailed
        raise RunFailed(f"episodes ended with a non-finite state: {broken} (results written "
                        f"to {out})")
    return 0


def cmd_compare(args) -> int:
    """``prox-env compare``: the leaderboard, paper case and randomised episodes."""
    from prox_env.agents.evaluate import compare, leaderboard, markdown_table
    from prox_env.baselines.report import prepare_output_dir
    _check_seeds(args)
    _trust(args)
    _parsed_policies(args.policy or ())  # a bad spec is refused before the folder is made
    out = prepare_output_dir(args.out or DEFAULT_COMPARE_OUT, force=args.force,
                             default=args.out is None, command="compare", known=REPORT_OUTPUTS)
    sections = compare(out, episodes=args.episodes, seed=args.seed,
                       policies=tuple(args.policy or leaderboard()), plots=not args.no_plots,
                       yardstick=yardstick_choice(args, "compare", say=False))
    say_yardstick_missing(args, "compare")
    print(markdown_table(sections["paper"], title="Paper case (ProxOpsPaper-v0)"))
    print()
    print(markdown_table(sections["randomised"],
                         title=f"Randomised (ProxOps-v0), {args.episodes} episodes, medians"))
    print(f"\nresults.json, results.csv{'' if args.no_plots else ' and plots'} in {out}",
          file=sys.stderr)
    return 0


def cmd_robustness(args) -> int:
    """``prox-env robustness``: every policy on held-out variants of the randomised task."""
    from prox_env.agents.evaluate import robustness, robustness_table, write_results
    from prox_env.agents.evaluate import ROBUSTNESS_VARIANTS  # checked before any output
    unknown = [v for v in args.variant or () if v not in ROBUSTNESS_VARIANTS]
    if unknown:
        raise ValueError(f"--variant {unknown[0]!r} is not a robustness variant; allowed: "
                         + ", ".join(repr(v) for v in ROBUSTNESS_VARIANTS))
    variants = ({name: ROBUSTNESS_VARIANTS[name] for name in args.variant} if args.variant
                else None)
    from prox_env.baselines.report import prepare_output_dir
    _check_seeds(args)
    _trust(args)
    _parsed_policies(args.policy or ())  # a bad spec is refused before the folder is made
    out = prepare_output_dir(args.out or DEFAULT_ROBUSTNESS_OUT, force=args.force,
                             default=args.out is None, command="robustness",
                             known=REPORT_OUTPUTS)
    results = robustness(tuple(args.policy) if args.policy else None, episodes=args.episodes,
                          seed=args.seed, variants=variants,
                          yardstick=yardstick_choice(args, "robustness", say=False))
    say_yardstick_missing(args, "robustness")
    write_results(out, results)
    table = robustness_table(results)
    from prox_env.agents.evaluate import has_fuel_ratio
    from prox_env.agents.yardstick import TABLE_NOTE
    from prox_env.files import write_text
    fuel = bool(results) and all(has_fuel_ratio(s) for s in results.values())
    write_text(out / "robustness.md",
        f"Success (collisions), median ||a(t_f)||, median Δv"
        f"{', median Δv/Δv*' if fuel else ''} over {args.episodes} randomised "
        f"episodes per variant, seeds {args.seed}..{args.seed + args.episodes - 1}.\n\n"
        + table + "\n" + (f"\n{TABLE_NOTE}\n" if fuel else ""))
    print(table)
    print(f"results.json, results.csv, robustness.md in {out}", file=sys.stderr)
    return 0


def cmd_campaign(args) -> int:
    """``prox-env campaign``: a Monte-Carlo campaign, local or on Ray (``--resume`` runs only
    its missing chunks)."""
    from prox_env.agents.campaign import (OUTPUT_NAMES, CampaignInterrupted, check_ray_address,
                                          load_campaign, run_campaign)
    from prox_env.agents.signals import exit_status
    from prox_env.baselines.report import prepare_output_dir

    imports = tuple(args.imports)  # imported by main(); a campaign folder never names them
    if args.resume and args.out:  # the plugins the campaign ran with, before its file is checked
        from prox_env.agents.campaign import check_resume_imports
        check_resume_imports(args.out, imports)
    campaign = load_campaign(args.campaign)
    _trust(args)
    if args.backend == "ray":
        check_ray_address(args.address)  # before any folder is made
    elif args.address:
        raise ValueError("--address needs --backend ray")
    if args.resume:
        if not args.out:
            raise ValueError("--resume needs --out DIR, the folder of the campaign to continue")
        if args.force:
            raise ValueError("--resume continues the campaign in --out; --force would first "
                             "delete it: give one of them")
        out = args.out
    else:
        out = prepare_output_dir(args.out or f"results/campaigns/{campaign.name}",
                                 force=args.force, default=args.out is None,
                                 command="campaign", known=OUTPUT_NAMES)
    try:
        if campaign.yardstick and not yardstick_choice(args, "campaign"):
            import dataclasses
            campaign = dataclasses.replace(campaign, yardstick=False)
        result = run_campaign(campaign, out, backend=args.backend, address=args.address,
                              workers=args.workers, resume=args.resume,
                              progress=not args.no_progress, plots=not args.no_plots,
                              imports=imports)
    except CampaignInterrupted as exc:
        if args.debug:
            raise
        print(f"prox-env campaign: {exc}", file=sys.stderr)
        return exit_status(exc)
    from prox_env.agents.campaign import summary_markdown
    print(summary_markdown(result["summary"], campaign))
    print(f"{result['episodes_run']} episodes in {result['wall_time_s']:.1f} s "
          f"({result['episodes_per_s']:.0f} episodes/s, backend {args.backend}); "
          f"{', '.join(result['files'].values())}", file=sys.stderr)
    return 0


def cmd_demos(args) -> int:
    """``prox-env demos``: record a policy's episodes as a Minari dataset under ``--out``."""
    from prox_env.agents.demos import record_demos
    r = record_demos(args.policy, args.episodes, args.out, env_id=args.env,
                     env_kwargs=env_kwargs_from_args(args), seed=args.seed, name=args.name,
                     progress=not args.no_progress, expert=args.expert,
                     expert_fraction=args.expert_fraction)
    print(f"recorded {r.episodes} episodes ({r.steps:,} steps, {r.successes} successes) of "
          f"{args.policy} on {args.env} as {r.dataset_id} in {r.path}; load it with "
          f"MINARI_DATASETS_PATH={args.out} and minari.load_dataset({r.dataset_id!r})")
    return 0


def cmd_tune(args) -> int:
    """``prox-env tune``: an Optuna sweep, local or on Ray Tune; prints the best value and
    parameters."""
    from prox_env.agents.tune import load_sweep, run_sweep
    from prox_env.baselines.report import prepare_output_dir
    from prox_env.agents.tune import OUTPUT_NAMES
    sweep = load_sweep(args.sweep)  # every field checked: a bad sweep leaves nothing behind
    if args.backend == "ray":
        from prox_env.agents.campaign import check_ray_address
        check_ray_address(args.address)
    elif args.address:
        raise ValueError("--address needs --backend ray")
    out = prepare_output_dir(args.out or f"results/sweeps/{sweep.name}", force=args.force,
                             default=args.out is None, command="tune", known=OUTPUT_NAMES)
    result = run_sweep(sweep, out, backend=args.backend, address=args.address, trials=args.trials,
                       imports=args.imports)
    print(f"best {sweep.metric} ({sweep.direction}) = {result['best_value']:.6g} with "
          f"{json.dumps(result['best_params'])}")
    print(f"{len(result['trials'])} trials; {', '.join(result['files'].values())}",
          file=sys.stderr)
    return 0


def add_subcommands(add) -> None:
    """Add train / evaluate / compare; ``add(name, help=...)`` makes a subparser."""
    from argparse import BooleanOptionalAction

    from . import MAX_SEED, add_import_flag, bounded_int, path_text, positive_int, seed_int
    episodes_int = bounded_int(1, MAX_EPISODES)
    force_help = ("replace the results in --out (only a folder prox-env made: its "
                  ".prox-env-run.json marker)")
    trust_help = ("load model files that hold Python pickles (an SB3 zip whose entries cannot "
                  "be rebuilt from plain data, a .pkl): loading them RUNS CODE they contain; "
                  "only for files you made or trust (README: 'Model files')")

    train = add("train", help="train an agent (PPO, SAC, TQC or CrossQ)")
    train.add_argument("--algo", required=True, choices=ALGOS)
    train.add_argument("--config", type=path_text, help="agent YAML (default: the packaged "
                                        "configs/agents/<algo>.yaml; with --resume: the run's "
                                        "config.yaml)")
    train.add_argument("--timesteps", type=positive_int,
                       help="override n_timesteps (with --resume: the steps to add; default "
                            "the steps left to the config's n_timesteps)")
    train.add_argument("--seed", type=seed_int, help=f"override the seed (0 to {MAX_SEED})")
    train.add_argument("--n-envs", type=positive_int, help="override the number of parallel envs")
    train.add_argument("--out", type=path_text,
                       help="run directory, new or empty (default: a new runs/<algo>_<N>; "
                                     "with --resume: the resumed run's directory)")
    train.add_argument("--force", action="store_true",
                       help="delete the contents of a non-empty --out first")
    train.add_argument("--resume", metavar="DIR_OR_ZIP", type=path_text,
                       help="continue a run: its directory (its newest checkpoint or model.zip) "
                            "or a checkpoint .zip, with the statistics saved with it")
    train.add_argument("--save-replay-buffer", action=BooleanOptionalAction,
                       default=None,
                       help="save SAC's replay buffer with the checkpoints and the model, so "
                            "that a resume continues it (default: as the resumed run did)")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.add_argument("--trust-pickle", action="store_true", help=trust_help)
    train.set_defaults(func=cmd_train)

    ev = add("evaluate", help="evaluate policies on the same env and metrics")
    ev.add_argument("--policy", action="append",
                    help="zero|random|tsmc|avftc|ppo|sac|ppo:PATH|sac:PATH, or a plugin's "
                         "controller (--import) (repeatable; default avftc)")
    ev.add_argument("--episodes", type=episodes_int, default=1,
                    help=f"episodes per policy (at most {MAX_EPISODES:,})")
    ev.add_argument("--seed", type=seed_int, default=0,
                    help="seed of the first episode (0 to 2**32 - 1; episode i: seed + i)")
    ev.add_argument("--env", default="prox_env/ProxOpsPaper-v0",
                    help="env id (default: the paper case, prox_env/ProxOpsPaper-v0; "
                         "randomised episodes: prox_env/ProxOps-v0)")
    ev.add_argument("--control-period", type=float,
                    help="env control period in s (default: the env's, 1 s)")
    ev.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a scenario field, e.g. --set disturbance.scale=3 (repeatable)")
    ev.add_argument("--env-kwargs", metavar="JSON",
                    help="env keyword arguments as a JSON object, e.g. "
                         "'{\"randomization\": {\"inertia_factor\": [1.3, 1.6]}}'")
    ev.add_argument("--out", type=path_text,
                    help="folder for results.json, results.csv and the plots "
                                  f"(default {DEFAULT_EVALUATE_OUT}; taken: -2, -3, ...)")
    ev.add_argument("--force", action="store_true", help=force_help)
    ev.add_argument("--json", action="store_true",
                    help="print one JSON object keyed by policy (no plots)")
    ev.add_argument("--no-plots", action="store_true", help="write no plots (no matplotlib needed)")
    ev.add_argument("--trust-pickle", action="store_true", help=trust_help)
    ev.add_argument("--no-yardstick", action="store_true",
                    help="skip each episode's minimum-fuel plan: no fuel_ratio, delta_v_star_mps "
                         "or delta_v_lower_mps")
    add_import_flag(ev)
    ev.set_defaults(func=cmd_evaluate)

    cmp_ = add("compare", help="the whole leaderboard, paper case + randomised")
    cmp_.add_argument("--episodes", type=episodes_int, default=100)
    cmp_.add_argument("--seed", type=seed_int, default=0)
    cmp_.add_argument("--policy", action="append",
                      help="policies to compare (repeatable; default: the whole leaderboard)")
    cmp_.add_argument("--out", type=path_text,
                      help=f"output folder (default {DEFAULT_COMPARE_OUT}; taken: "
                                    f"-2, -3, ...)")
    cmp_.add_argument("--force", action="store_true", help=force_help)
    cmp_.add_argument("--no-plots", action="store_true", help="write no plots")
    cmp_.add_argument("--trust-pickle", action="store_true", help=trust_help)
    cmp_.add_argument("--no-yardstick", action="store_true",
                    help="skip each episode's minimum-fuel plan: no fuel_ratio, delta_v_star_mps "
                         "or delta_v_lower_mps")
    add_import_flag(cmp_)
    cmp_.set_defaults(func=cmd_compare)

    rob = add("robustness", help="every policy on variants of the randomised task "
                                  "(disturbance x3, inertia outside the training range, "
                                   "control periods, weaker actuators, navigation errors x1 "
                                   "and x3, on-off thrusters)")
    rob.add_argument("--episodes", type=episodes_int, default=100)
    rob.add_argument("--seed", type=seed_int, default=100_000,
                     help="first held-out seed (default 100000: disjoint from training, "
                          "selection and the leaderboard)")
    rob.add_argument("--policy", action="append", help="policies (default: the leaderboard)")
    rob.add_argument("--variant", action="append",
                     help="a variant by name, e.g. 'navigation x1' (repeatable; default: all of "
                          "them, prox_env.agents.evaluate.ROBUSTNESS_VARIANTS)")
    rob.add_argument("--out", type=path_text,
                     help=f"output folder (default {DEFAULT_ROBUSTNESS_OUT})")
    rob.add_argument("--force", action="store_true", help=force_help)
    rob.add_argument("--trust-pickle", action="store_true", help=trust_help)
    rob.add_argument("--no-yardstick", action="store_true",
                    help="skip each episode's minimum-fuel plan: no fuel_ratio, delta_v_star_mps "
                         "or delta_v_lower_mps")
    add_import_flag(rob)
    rob.set_defaults(func=cmd_robustness)

    camp = add("campaign", help="a Monte-Carlo campaign: policies x a grid of scenario "
                                "variants x episodes, local or on Ray")
    camp.add_argument("campaign", type=path_text,
                      help="campaign YAML (or a packaged name, e.g. robustness_grid)")
    camp.add_argument("--backend", choices=("local", "ray"), default="local",
                      help="local: the batched vector env on this machine; ray: Ray tasks")
    camp.add_argument("--address", help="join this Ray cluster (default: a local Ray)")
    camp.add_argument("--workers", type=positive_int,
                      help="local: N worker processes, one thread each (default: this "
                           "process, the vector env's threads on the cores); ray: the "
                           "workers of a local Ray (default: the cores)")
    camp.add_argument("--out", type=path_text,
                      help="campaign folder (default results/campaigns/<name>)")
    camp.add_argument("--resume", action="store_true",
                      help="continue the campaign in --out: run only the missing chunks")
    camp.add_argument("--force", action="store_true", help=force_help)
    camp.add_argument("--no-progress", action="store_true", help="no progress bar")
    camp.add_argument("--no-plots", action="store_true", help="write no plots")
    camp.add_argument("--trust-pickle", action="store_true", help=trust_help)
    camp.add_argument("--no-yardstick", action="store_true",
                    help="skip each episode's minimum-fuel plan: no fuel_ratio, delta_v_star_mps "
                         "or delta_v_lower_mps (the campaign file's yardstick: false)")
    add_import_flag(camp)
    camp.set_defaults(func=cmd_campaign)

    dem = add("demos", help="record episodes of a policy as a Minari dataset (demonstrations)")
    dem.add_argument("--policy", required=True, help="a controller, a shipped agent or ALGO:PATH")
    dem.add_argument("--episodes", type=episodes_int, required=True)
    dem.add_argument("--env", default="prox_env/ProxOps-v0",
                     help="env id whose action space the episodes are recorded in (default "
                          "prox_env/ProxOps-v0)")
    dem.add_argument("--seed", type=seed_int, default=7_000_000,
                     help="first seed (default 7000000: training seeds, never evaluation ones)")
    dem.add_argument("--env-kwargs", metavar="JSON",
                     help="env keyword arguments as a JSON object (e.g. a training reward: "
                          "'{\"reward_weights\": {\"fuel\": 3}}')")
    dem.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario field (repeatable)")
    dem.set_defaults(control_period=None)
    dem.add_argument("--out", required=True, type=path_text,
                     help="datasets root (MINARI_DATASETS_PATH)")
    dem.add_argument("--name", help="dataset name (default: the policy spec)")
    dem.add_argument("--expert", metavar="CONTROLLER",
                     help="label every state the policy visits with this controller's action "
                          "(DAgger; the info expert_action)")
    dem.add_argument("--expert-fraction", type=float, default=0.0, metavar="BETA",
                     help="with --expert: fly each step by the expert's label with "
                          "probability BETA in [0, 1] (beta-mixture DAgger; default 0)")
    dem.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_import_flag(dem)
    dem.set_defaults(func=cmd_demos)

    tun = add("tune", help="an Optuna sweep of controller gains or agent hyperparameters, "
                           "local or on Ray Tune")
    tun.add_argument("sweep", type=path_text,
                     help="sweep YAML (or a packaged name, e.g. avftc_fuel)")
    tun.add_argument("--backend", choices=("local", "ray"), default="local")
    tun.add_argument("--address", help="join this Ray cluster (default: a local Ray)")
    tun.add_argument("--trials", type=positive_int, help="override the sweep's trial count")
    tun.add_argument("--out", type=path_text, help="sweep folder (default results/sweeps/<name>)")
    tun.add_argument("--force", action="store_true", help=force_help)
    add_import_flag(tun)
    tun.set_defaults(func=cmd_tune)
