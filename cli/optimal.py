"""``prox-env optimal``: the minimum-fuel plan of a scenario or of a randomised episode
(the fuel yardstick, :mod:`prox_env.baselines.optimal`, docs/model.md §10).

    prox-env optimal [--scenario NAME_OR_PATH] [--set KEY=VALUE ...] [--seed S]
                     [--keep-out-radius M] [--node-spacing S] [--json] [--out DIR] [--force]

Prints ``delta_v_star_mps`` (a feasible plan's Δv: an upper bound of the optimum),
``delta_v_lower_mps`` (the relaxation's lower bound) and the solve time, checks the plan
by flying it open loop through the truth model, and writes ``plan.npz`` and
``plan.json`` into ``--out``.
"""

from __future__ import annotations

import sys

DEFAULT_OPTIMAL_OUT = "results/optimal"
#: The names ``optimal`` writes into its folder (a folder of an earlier version, without
#: the run marker, is cleared by ``--force`` only if it holds nothing else).
OPTIMAL_OUTPUTS = ("plan.npz", "plan.json")
RANDOM_ENV = "prox_env/ProxOps-v0"


def add_subcommand(add) -> None:
    """Add ``optimal``; ``add(name, help=...)`` makes a subparser."""
    from prox_env.baselines.optimal import DEFAULT_KEEP_OUT_RADIUS, PlanSettings

    from . import MAX_SEED, path_text, seed_int

    opt = add("optimal", help="the minimum-fuel plan of a scenario (Δv*, Δv_lower)")
    opt.add_argument("--scenario", default="paper_tf600", type=path_text,
                     help="scenario YAML path or packaged name (default paper_tf600)")
    opt.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario field, e.g. --set tf=300 (repeatable)")
    opt.add_argument("--seed", type=seed_int,
                     help=f"(0 to {MAX_SEED}) plan the episode that {RANDOM_ENV} (with this scenario) starts with "
                          f"reset(seed=SEED) instead of the scenario's own case")
    opt.add_argument("--keep-out-radius", type=float, default=DEFAULT_KEEP_OUT_RADIUS,
                     help=f"radius (m) of the keep-out sphere (default "
                          f"{DEFAULT_KEEP_OUT_RADIUS:g}, the env's)")
    opt.add_argument("--node-spacing", type=float, default=PlanSettings().node_spacing_s,
                     help=f"seconds between the plan's nodes (default "
                          f"{PlanSettings().node_spacing_s:g}; in [0.1, 600])")
    opt.add_argument("--out", type=path_text, help=f"folder for plan.npz and plan.json (default "
                                   f"{DEFAULT_OPTIMAL_OUT}; taken: -2, -3, ...)")
    opt.add_argument("--force", action="store_true", help="write over the results in --out")
    opt.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    opt.set_defaults(func=cmd_optimal)


def cmd_optimal(args) -> int:
    """``prox-env optimal``: plan, check open loop against the truth model, write, print
    (exit 1 when no plan is found)."""
    import dataclasses

    from prox_env.baselines.optimal import PlanSettings, fly_open_loop, plan_min_fuel
    from prox_env.extras import require
    from prox_env.baselines.report import dumps_json, prepare_output_dir

    from . import RunFailed, load_checked_scenario

    require("clarabel", "prox-env optimal")  # a missing extra fails before anything is made
    require("scipy.sparse", "prox-env optimal")
    settings = dataclasses.replace(PlanSettings(), node_spacing_s=args.node_spacing)
    import math
    if not (math.isfinite(args.keep_out_radius) and args.keep_out_radius >= 0.0):
        raise ValueError(f"--keep-out-radius must be a finite number >= 0 m, got "
                         f"{args.keep_out_radius:g}")
    scenario = load_checked_scenario(args.scenario, args.set)
    conditions = None
    if args.seed is not None:
        import gymnasium as gym

        import prox_env  # noqa: F401  (registers the ids)
        from prox_env.baselines.optimal import env_episode_conditions
        env = gym.make(RANDOM_ENV, scenario=scenario, keep_out_radius=args.keep_out_radius)
        conditions = env_episode_conditions(env, args.seed)
        scenario = env.unwrapped.scenario
        env.close()
    out = prepare_output_dir(args.out or DEFAULT_OPTIMAL_OUT, force=args.force,
                             default=args.out is None, command="optimal",
                             known=OPTIMAL_OUTPUTS)
    plan = plan_min_fuel(scenario, conditions, keep_out_radius=args.keep_out_radius,
                         settings=settings)
    summary = {"scenario": scenario.name, "seed": args.seed, **plan.summary()}
    if plan.status == "optimal":
        clean = fly_open_loop(scenario, conditions, plan, disturbance=False)
        disturbed = fly_open_loop(scenario, conditions, plan, disturbance=True)
        summary["open_loop"] = {"pos_err_m": clean["pos_err_m"],
                                "pos_err_disturbed_m": disturbed["pos_err_m"],
                                "min_separation_m": clean["min_separation_m"]}
    plan.save(out, extra={k: v for k, v in summary.items() if k not in plan.summary()})
    if args.json:
        print(dumps_json(summary))
    else:
        tf = scenario.integration.tf
        print(f"scenario {scenario.name}" + (f", episode seed {args.seed}" if args.seed is not None
                                             else "") +
              f", t_f = {tf:g} s, {plan.t.size - 1} intervals of {settings.node_spacing_s:g} s, "
              f"keep-out radius {plan.keep_out_radius_m:g} m, true mass {plan.mass_kg:g} kg")
        print(f"  delta_v_star_mps  {plan.delta_v_star_mps:10.4f} m/s   feasible plan, force "
              f"ball ‖φ‖ ≤ φ_max (any attitude): an upper bound of the optimum")
        print(f"  delta_v_lower_mps {plan.delta_v_lower_mps:10.4f} m/s   relaxation, ball "
              f"√3 φ_max, any control history: a lower bound")
        print(f"  solve_s           {plan.solve_s:10.3f} s     ({plan.keep_out_solves} keep-out "
              f"solve(s), status {plan.status})")
        if "open_loop" in summary:
            ol = summary["open_loop"]
            print(f"  truth model, open loop: {ol['pos_err_m']:.3g} m from the hold point "
                  f"without the Eq. 68-69 disturbance, {ol['pos_err_disturbed_m']:.3g} m with "
                  f"it (unmodelled); closest approach {ol['min_separation_m']:.3g} m")
    if plan.status != "optimal":  # one line: the failure, and where its summary is
        raise RunFailed(f"no plan: status {plan.status} (t_f = {scenario.integration.tf:g} s; "
                        f"the summary is in {out / 'plan.json'})")
    if not args.json:
        print(f"plan.npz and plan.json in {out}", file=sys.stderr)
    return 0
