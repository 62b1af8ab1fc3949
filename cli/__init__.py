"""The ``prox-env`` command line.

    prox-env simulate --scenario configs/paper_tf600.yaml --controller none --out run.npz [--json]
    prox-env bench [--json]
    prox-env reproduce [--out results] [--no-progress] [--no-figures]
    prox-env train --algo ppo|sac [--config ...] [--timesteps N] [--seed S] [--n-envs K] [--out DIR]
    prox-env evaluate --policy zero|random|tsmc|avftc|ppo[:PATH]|sac[:PATH] [...] [--episodes N]
    prox-env compare
"""

from __future__ import annotations

import argparse
import json
import sys

#: ``--controller none`` is zero control (kept as an alias of ``zero``).
NO_CONTROLLER = "none"


def _format_metrics(metrics: dict) -> str:
    from prox_env.scoring import METRIC_KEYS, METRIC_LABELS
    lines = [f"  {METRIC_LABELS[k][0]:<16} {metrics[k]:>12.6g} {METRIC_LABELS[k][2]}"
             for k in METRIC_KEYS]
    return "\n".join(lines)


def make_controller(name: str, scenario, seed: int | None = None):
    """The controller named on the command line (``none`` gives zero control)."""
    from prox_env.baselines import make_controller as make_baseline
    return make_baseline("zero" if name == NO_CONTROLLER else name, scenario, seed=seed)


def cmd_simulate(args) -> int:
    from prox_env.baselines import check_scenario
    from prox_env.config import load_scenario
    from prox_env.sim import simulate

    scenario = check_scenario(load_scenario(args.scenario, args.set))
    controller = make_controller(args.controller, scenario, seed=args.seed)
    progress = None
    if args.progress:
        from tqdm import tqdm
        bar = tqdm(total=scenario.integration.n_control_steps + 1, unit="step",
                   file=sys.stderr)
        progress = lambda k, n: bar.update(1)  # noqa: E731
    traj = simulate(scenario, controller, progress=progress)
    if args.out:
        traj.save(args.out)
    if args.json:
        print(json.dumps(traj.metrics))
    else:
        print(f"scenario {scenario.name}, controller {args.controller}, "
              f"t_f = {scenario.integration.tf:g} s, {len(traj.t)} control steps")
        print(_format_metrics(traj.metrics))
        if args.out:
            print(f"time histories written to {args.out}")
    return 0


def cmd_bench(args) -> int:
    from .bench import BENCH_UNITS, run_benchmarks

    figures = run_benchmarks(args.scenario)
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"  {key:<24} {value:>12.4g}   {BENCH_UNITS.get(key, '')}")
    return 0


def cmd_reproduce(args) -> int:
    """Tables 3-4 and Figs. 2-6 of the paper (baselines.reproduce); exit 1 if a run diverged."""
    from prox_env.baselines.reproduce import format_tables, reproduce

    results = reproduce(args.out, progress=not args.no_progress, figures=not args.no_figures)
    print(format_tables(results, "text"))
    print()
    for rec in results["runs"]:
        bl = rec["boundary_layer"]
        entry = "never" if bl["first_entry_s"] is None else f"{bl['first_entry_s']:g} s"
        status = rec["status"] if rec["error"] is None else f"{rec['status']}: {rec['error']}"
        print(f"  {rec['run']:<13} {status:<4}  simulate {rec['wall_time_s']:6.2f} s   "
              f"boundary layer (||s_tau||, ||s_phi|| <= {bl['epsilon']:g}) entered at {entry}")
    acc = results["acceptance"]
    print(f"acceptance (AVFTC beats TSMC on tracking at 600 s, AVFTC within x"
          f"{acc['factor']:g} of Table 3): {'passed' if acc['passed'] else 'FAILED'}")
    files = results["files"]
    print("wrote " + ", ".join([files["json"], files["csv"], files["tables_md"]]
                               + files["figures"]))
    w = results["wall_time_s"]
    print(f"wall time {w['total']:.1f} s (simulate {w['simulate']:.1f} s, "
          f"figures {w['figures']:.1f} s)")
    return 0 if all(rec["status"] == "ok" for rec in results["runs"]) else 1


def build_parser() -> argparse.ArgumentParser:
    from prox_env.baselines import controller_names
    parser = argparse.ArgumentParser(prog="prox-env", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="simulate one scenario with one controller")
    sim.add_argument("--scenario", default="paper_tf600",
                     help="scenario YAML path or packaged name (default paper_tf600)")
    sim.add_argument("--controller", default=NO_CONTROLLER,
                     choices=(NO_CONTROLLER, *controller_names()),
                     help="controller of the registry (none = zero control)")
    sim.add_argument("--out", help="write the time histories to this .npz file")
    sim.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    sim.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario field, e.g. --set tf=300 (repeatable)")
    sim.add_argument("--seed", type=int, default=0, help="seed of the random controller")
    sim.add_argument("--progress", action="store_true", help="show a progress bar")
    sim.set_defaults(func=cmd_simulate)

    bench = sub.add_parser("bench", help="print speed figures")
    bench.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    bench.add_argument("--scenario", default="paper_tf600")
    bench.set_defaults(func=cmd_bench)

    rep = sub.add_parser("reproduce",
                         help="reproduce the paper's Tables 3-4 and Figs. 2-6")
    rep.add_argument("--out", default="results",
                     help="output folder for results.json/.csv, tables.md and the PNGs "
                          "(default results)")
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")
    rep.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    rep.set_defaults(func=cmd_reproduce)

    from .agents import add_subcommands  # train / evaluate / compare (SB3 imported lazily)
    add_subcommands(sub)
    return parser


def main(argv=None) -> int:
    from prox_env.config import ConfigError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"prox-env: invalid configuration: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
