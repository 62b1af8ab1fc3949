"""The ``prox-env`` command line: the one layer that knows the env library, the
baselines and the agents.

    prox-env simulate --scenario paper_tf600 --controller none --out run.npz [--json]
    prox-env scenario paper_tf600 [--set KEY=VALUE ...]
    prox-env bench [--json]
    prox-env reproduce [--out results] [--no-progress] [--no-figures]
    prox-env reproduce --readings [NAME ...] [--combine] [--no-sensitivity] [--cases RUN ...]
    prox-env train --algo ppo|sac [--config ...] [--timesteps N] [--seed S] [--n-envs K] [--out DIR]
    prox-env evaluate --policy zero|random|tsmc|avftc|ppo[:PATH]|sac[:PATH] [...] [--episodes N]
    prox-env compare [--episodes N]
    prox-env optimal [--scenario NAME_OR_PATH] [--set KEY=VALUE ...] [--seed S] [--json] [--out DIR]

Every failure is one line on stderr and a non-zero exit status (2: a bad argument,
file or configuration; 1: a run that failed, a file that could not be written (disk
full); 130: interrupted by Ctrl-C; 143: stopped by SIGTERM, which is handled as Ctrl-C);
``--debug`` (before or after the command) shows the traceback instead.
"""

from __future__ import annotations

import argparse
import json
import sys

#: ``--controller none`` is zero control (kept as an alias of ``zero``).
NO_CONTROLLER = "none"

EXIT_USAGE = 2  # bad argument, file or configuration
EXIT_FAILED = 1  # the run itself failed (diverged, non-finite state, disk full, internal error)
EXIT_INTERRUPTED = 130  # Ctrl-C (SIGTERM: 143, prox_env.agents.signals)
DEFAULT_REPRODUCE_OUT = "results"
#: Longest error line printed (characters): a message quoting a huge value is cut.
MAX_MESSAGE = 400
#: Seeds (``--seed``) are integers in [0, MAX_SEED]: what numpy's and torch's global
#: generators accept; an episode's seed is the first seed plus its index, so the last one
#: must stay in range too.
MAX_SEED = 2**32 - 1
#: Longest path or name argument (characters), Linux's PATH_MAX.
MAX_PATH_ARG = 4096


class RunFailed(Exception):
    """A run that ended without a usable result; the message says how (exit status 1)."""


def _format_metrics(metrics: dict) -> str:
    from prox_env.task.scoring import METRIC_KEYS, METRIC_LABELS
    lines = [f"  {METRIC_LABELS[k][0]:<16} {metrics[k]:>12.6g} {METRIC_LABELS[k][2]}"
             for k in METRIC_KEYS]
    return "\n".join(lines)


def controller_name(name: str) -> str:
    """The registry name of ``--controller NAME`` (``none`` is ``zero``); a ValueError
    naming the flag and the known controllers if there is none."""
    from prox_env.baselines import find_controller
    from prox_env.baselines.registry import known_names_text
    key = "zero" if name == NO_CONTROLLER else name
    if find_controller(key) is None:
        raise ValueError(f"--controller {name!r}: unknown controller; choose one of "
                         f"{NO_CONTROLLER}, {known_names_text()}")
    return key


def make_controller(name: str, scenario, seed: int | None = None):
    """The controller named on the command line (``none`` gives zero control)."""
    from prox_env.baselines import make_controller as make_baseline
    return make_baseline(controller_name(name), scenario, seed=seed)


def load_checked_scenario(name_or_path, overrides):
    """A scenario with its controller settings checked (the baselines own their schema)."""
    from prox_env.baselines import check_scenario
    from prox_env.scenario.config import load_scenario
    return check_scenario(load_scenario(name_or_path, overrides))


#: A run whose command stays saturated for this fraction of t_f (or more) to the end is
#: flagged: the controller cannot reach its sliding surface within the actuator limits.
SATURATION_WARNING_FRACTION = 0.1


def cmd_simulate(args) -> int:
    """``prox-env simulate``: one run of a scenario with one controller; prints the Table 3
    metrics and writes the time histories (exit 1 if the run ended non-finite)."""
    from prox_env.baselines.report import dumps_json, prepare_output_file
    from prox_env.task.sim import simulate

    controller_name(args.controller)  # a bad name fails before anything is read or written
    scenario = load_checked_scenario(args.scenario, args.set)
    out = prepare_output_file(args.out, ".npz", force=args.force) if args.out else None
    controller = make_controller(args.controller, scenario, seed=args.seed)
    progress = None
    if args.progress:
        from tqdm import tqdm
        bar = tqdm(total=scenario.integration.n_control_steps + 1, unit="step",
                   file=sys.stderr)
        progress = lambda k, n: bar.update(1)  # noqa: E731
    traj = simulate(scenario, controller, progress=progress)
    if out is not None:
        traj.save(out)
    report = {**traj.metrics, "status": traj.status,
              "saturated_fraction": traj.saturation["fraction"],
              "saturated_to_end_s": traj.saturation["saturated_to_end_s"]}
    if args.json:
        print(dumps_json(report))
    else:
        print(f"scenario {scenario.name}, controller {args.controller}, "
              f"t_f = {scenario.integration.tf:g} s, {len(traj.t)} control steps, "
              f"status {traj.status}")
        print(_format_metrics(traj.metrics))
        if out is not None:
            print(f"time histories written to {out}")
    tail = traj.saturation["saturated_to_end_s"]
    if traj.status == "time_limit" and tail >= SATURATION_WARNING_FRACTION * scenario.integration.tf:
        print(f"prox-env simulate: warning: the command saturated the actuators at every "
              f"control step of the last {tail:g} s (saturated {100 * traj.saturation['fraction']:.0f} % "
              f"of the run): {args.controller} cannot reach its sliding surface within the limits",
              file=sys.stderr)
    if traj.status != "time_limit":
        raise RunFailed(f"the run ended with status {traj.status} at t = {traj.t[-1]:g} s "
                        f"(the follower's state is no longer finite; metrics are those of the "
                        f"last finite state)")
    return 0


def _yaml_value(value) -> str:
    import yaml
    text = yaml.safe_dump(value, default_flow_style=True, allow_unicode=True, width=10**6)
    return text.strip().removesuffix("...").strip()


def commented_yaml(data: dict, cls, sections: dict | None = None, indent: int = 0) -> list[str]:
    """YAML lines of ``data`` (a section dataclass ``cls`` as a dict), each field followed
    by its ``#:`` documentation; ``sections`` maps free-form keys to their classes."""
    from prox_env.scenario.validation import field_docs, section_type
    docs = field_docs(cls) if cls is not None else {}
    pad = " " * indent
    lines = []
    for key, value in data.items():
        doc = f"  # {docs[key]}" if docs.get(key) else ""
        if isinstance(value, dict) and value:
            sub = (sections or {}).get(key) if cls is None else section_type(cls, key)
            lines.append(f"{pad}{key}:{doc}")
            lines += commented_yaml(value, sub, sections if cls is None and sub is None else None,
                                    indent + 2)
        else:
            lines.append(f"{pad}{key}: {_yaml_value(value)}{doc}")
    return lines


def cmd_scenario(args) -> int:
    """Print a scenario, every value resolved (the controllers' settings included), each
    field with its documentation: a file to start your own scenario from."""
    from prox_env.baselines import GammaSchedule, controller_entry, resolved_scenario_dict
    from prox_env.baselines.settings import GAMMA_SCHEDULE_KEY
    from prox_env.scenario.config import Scenario
    scenario = load_checked_scenario(args.scenario, args.set)
    data = resolved_scenario_dict(scenario)
    controllers = data.pop("controllers")
    classes = {name: controller_entry(name).settings for name in controllers
               if name != GAMMA_SCHEDULE_KEY}
    classes[GAMMA_SCHEDULE_KEY] = GammaSchedule
    lines = [f"# scenario {scenario.name}: every value resolved (prox-env scenario)"]
    lines += commented_yaml(data, Scenario)
    lines.append("controllers:  # each controller's settings (prox_env.baselines), resolved")
    lines += commented_yaml(controllers, None, classes, indent=2)
    print("\n".join(lines))
    return 0


def cmd_bench(args) -> int:
    """``prox-env bench``: print the speed figures (``--json``: one object)."""
    from .bench import BENCH_UNITS, run_benchmarks

    figures = run_benchmarks(args.scenario, quick=args.quick)
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"  {key:<32} {value:>12.4g}   {BENCH_UNITS.get(key, '')}")
    return 0


def cmd_reproduce(args) -> int:
    """Tables 3-4 and Figs. 2-6 of the paper (baselines.reproduce); exit 1 if a run diverged.
    With ``--readings``, the paper cases under alternative readings instead."""
    from prox_env.baselines.reproduce import format_bounds, format_tables, reproduce

    from prox_env.baselines.report import prepare_output_dir
    if args.readings is None:
        for flag, given in (("--combine", args.combine), ("--no-sensitivity", args.no_sensitivity),
                            ("--cases", args.cases is not None)):
            if given:
                raise ValueError(f"{flag} needs --readings")
    if args.readings is not None:  # a bad reading fails before the folder is made
        from prox_env.baselines.readings import load_reading
        for name in args.readings:
            load_reading(name)
    from prox_env.baselines.reproduce import OUTPUT_NAMES
    out = prepare_output_dir(args.out or DEFAULT_REPRODUCE_OUT, force=args.force,
                             default=args.out is None, command="reproduce", known=OUTPUT_NAMES)
    if args.readings is not None:
        return _reproduce_readings(args, out)
    results = reproduce(out, progress=not args.no_progress, figures=not args.no_figures)
    print(format_tables(results, "text"))
    print()
    print(format_bounds(results["bounds"], "text"))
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
          f"figures {w['figures']:.1f} s, bounds {w['bounds']:.1f} s)")
    return 0 if all(rec["status"] == "ok" for rec in results["runs"]) else EXIT_FAILED


def _reproduce_readings(args, out) -> int:
    """``prox-env reproduce --readings``: the readings study (baselines.reproduce)."""
    from prox_env.baselines.reproduce import RUNS, format_bounds, reproduce_readings

    runs = RUNS if args.cases is None else tuple(r for r in RUNS if r.run in args.cases)
    results = reproduce_readings(out, args.readings, combine_pairs=args.combine,
                                 sensitivity=not args.no_sensitivity,
                                 progress=not args.no_progress, runs=runs)

    def g(v):
        return "   n/a" if v is None else f"{v:6.3f}"

    print(f"{'reading':<44} {'text':<6} {'all':>6} {'T3':>6} {'T4':>6} order  diverged")
    for rec in results["readings"]:
        c, o = rec["closeness"], rec["ordering"]
        print(f"{rec['name'][:44]:<44} {'ok' if rec['consistent'] else 'departs':<6} "
              f"{g(c['overall'])} {g(c['table3'])} {g(c['table4'])} "
              f"{'  -  ' if o is None else str(o['matches']) + '/6  '} "
              f"{', '.join(rec['diverged']) or '-'}")
    print("closeness = exp(mean |log(reproduced/published)|), 1 = exact; order = Table 3 indices "
          "with the paper's AVFTC < TSMC")
    elig = results["eligible_default"]
    print(f"eligible as the default: {', '.join(elig) if elig else 'none'}")
    if results["bounds"]:
        print()
        print(format_bounds(results["bounds"], "text"))
    files = results["files"]
    print("wrote " + ", ".join(files.values()))
    w, cache = results["wall_time_s"], results["cache"]
    print(f"wall time {w['total']:.1f} s (readings {w['readings']:.1f} s, sensitivity "
          f"{w['sensitivity']:.1f} s, bounds {w['bounds']:.1f} s; {cache['runs']} runs, "
          f"{cache['reused']} reused)")
    diverged = [r for r in results["readings"] if r["name"] == "paper" and r["diverged"]]
    return EXIT_FAILED if diverged else 0


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (the usage is one ``-h`` away)."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} -h)\n")


def bounded_int(lo: int, hi: int | None = None):
    """argparse type: an integer in [lo, hi] (a float, a word or an out-of-range value is
    refused with the range)."""
    rng = f">= {lo}" if hi is None else f"in [{lo}, {hi:,}]"

    def parse(text: str) -> int:
        try:
            value = int(text.strip()) if len(text) <= 40 else None
        except ValueError:
            value = None
        if value is None:
            raise argparse.ArgumentTypeError(f"must be an integer {rng}, got "
                                             f"{_shown(text)}")
        if value < lo or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"must be an integer {rng}, got {value:,}")
        return value
    parse.__name__ = "integer"
    return parse


positive_int = bounded_int(1)
seed_int = bounded_int(0, MAX_SEED)


def path_text(text: str) -> str:
    """argparse type: a path or name, never empty (an empty ``--out ''`` must not fall back
    to a default) and at most :data:`MAX_PATH_ARG` characters."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a file or folder, got an empty string")
    if len(text) > MAX_PATH_ARG or "\0" in text:
        raise argparse.ArgumentTypeError(f"must be a path of at most {MAX_PATH_ARG} characters "
                                         f"without NUL, got {_shown(text)}")
    return text


path_text.__name__ = "path"


def _shown(value) -> str:
    from prox_env.files import shown
    return shown(value)


def add_import_flag(parser: argparse.ArgumentParser) -> None:
    """``--import MODULE`` (repeatable) on a command that flies policies: the modules are
    imported before the command runs, so that the controllers they register are known
    (:func:`prox_env.baselines.import_plugins`)."""
    parser.add_argument("--import", action="append", default=[], dest="imports",
                        metavar="MODULE",
                        help="import this module first, e.g. one that registers a controller "
                             "(repeatable; campaign workers and Ray tasks import it too)")


def build_parser() -> argparse.ArgumentParser:
    """The ``prox-env`` argument parser: every subcommand and flag (docs/cli.md is generated
    from it)."""
    from prox_env.baselines import controller_names

    top = argparse.ArgumentParser(add_help=False)
    top.add_argument("--debug", action="store_true",
                     help="show the traceback of a failure instead of one line")
    # the subcommands' own --debug must not reset a --debug given before the command
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the traceback of a failure instead of one line")
    parser = _Parser(prog="prox-env", description=__doc__.splitlines()[0], parents=[top])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def add(name, **kwargs):
        return sub.add_parser(name, parents=[common], **kwargs)

    sim = add("simulate", help="simulate one scenario with one controller")
    sim.add_argument("--scenario", default="paper_tf600", type=path_text,
                     help="scenario YAML path or packaged name (default paper_tf600)")
    sim.add_argument("--controller", default=NO_CONTROLLER,
                     help=f"controller of the registry: {', '.join(controller_names())}, "
                          f"or a plugin's (--import); none = zero control (default)")
    sim.add_argument("--out", type=path_text, help="write the time histories to this .npz file")
    sim.add_argument("--force", action="store_true", help="replace an existing --out file")
    sim.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    sim.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario field, e.g. --set tf=300 (repeatable)")
    sim.add_argument("--seed", type=seed_int, default=0,
                     help=f"seed of the random controller (0 to {MAX_SEED})")
    sim.add_argument("--progress", action="store_true", help="show a progress bar")
    add_import_flag(sim)
    sim.set_defaults(func=cmd_simulate)

    scen = add("scenario", help="print a scenario with every value resolved")
    scen.add_argument("scenario", nargs="?", default="paper_tf600", type=path_text,
                      help="scenario YAML path or packaged name (default paper_tf600)")
    scen.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                      help="override a scenario field (repeatable)")
    add_import_flag(scen)
    scen.set_defaults(func=cmd_scenario)

    bench = add("bench", help="print speed figures")
    bench.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    bench.add_argument("--scenario", default="paper_tf600", type=path_text)
    bench.add_argument("--quick", action="store_true",
                       help="about 20x fewer steps: a smoke run, rougher figures")
    bench.set_defaults(func=cmd_bench)

    rep = add("reproduce", help="reproduce the paper's Tables 3-4 and Figs. 2-6")
    rep.add_argument("--out", type=path_text, help="output folder for results.json/.csv, tables.md and the "
                                   "PNGs (default results; taken: results-2, ...)")
    rep.add_argument("--force", action="store_true",
                     help="replace the results in --out (only a folder prox-env made: its "
                          "marker file)")
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")
    rep.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    rep.add_argument("--readings", nargs="*", metavar="NAME",
                     help="run the paper cases under these alternative readings (packaged names "
                          "of configs/readings/ or .yaml paths; none given: all) and write "
                          "readings.md/.csv/.json and sensitivity.csv instead of the tables")
    rep.add_argument("--combine", action="store_true",
                     help="with --readings: also every pair of the readings")
    rep.add_argument("--no-sensitivity", action="store_true",
                     help="with --readings: skip the sensitivity sweep")
    rep.add_argument("--cases", nargs="+", metavar="RUN",
                     choices=("tsmc_tf600", "avftc_tf600", "avftc_tf300", "avftc_tf1800"),
                     help="with --readings: only these paper cases (default all four)")
    rep.set_defaults(func=cmd_reproduce)

    from .agents import add_subcommands  # train / evaluate / compare (SB3 imported lazily)
    add_subcommands(add)
    from .optimal import add_subcommand as add_optimal  # the fuel yardstick ([control])
    add_optimal(add)
    return parser


def _run_failures() -> tuple[type[BaseException], ...]:
    """Exceptions that mean the run itself failed (exit status 1, no traceback): a diverged
    run, and an output file that could not be written (disk full)."""
    from prox_env.task.control import ControllerDiverged
    from prox_env.files import WriteFailed
    return (RunFailed, ControllerDiverged, WriteFailed)


def _disk_full(exc: BaseException) -> bool:
    """An OSError of a full disk, a quota or a file size limit (not a bad input)."""
    from prox_env.files import FULL_ERRNOS
    return isinstance(exc, OSError) and exc.errno in FULL_ERRNOS


def _user_errors() -> tuple[type[BaseException], ...]:
    """Exceptions that mean a bad argument, file, configuration or a missing extra."""
    from prox_env.extras import MissingExtraError
    return (ValueError, OSError, MissingExtraError)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    if _disk_full(exc) and getattr(exc, "filename", None) and str(exc.filename) not in text:
        text = f"cannot write {exc.filename}: {text}"
    return text if len(text) <= MAX_MESSAGE else text[: MAX_MESSAGE - 5] + " [...]"


def main(argv=None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``); returns the exit status (0,
    1: the run failed, 2: a bad argument, file or configuration, 130: interrupted)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # -h, or a bad argument (argparse printed one line)
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    where = f"prox-env {args.command}"
    from prox_env import files
    from prox_env.agents.signals import exit_status, terminate_as_interrupt
    try:
        with terminate_as_interrupt():  # SIGTERM stops a run as Ctrl-C does
            if getattr(args, "imports", None):
                from prox_env.baselines.plugins import import_plugins
                import_plugins(args.imports)
            status = args.func(args)
        files.finish_runs("complete" if status == 0 else "interrupted"
                          if status in (EXIT_INTERRUPTED, EXIT_INTERRUPTED + 13) else "failed")
        return status
    except KeyboardInterrupt as exc:
        files.finish_runs("interrupted")
        if args.debug:
            raise
        print(f"{where}: {'terminated' if exit_status(exc) != EXIT_INTERRUPTED else 'interrupted'}",
              file=sys.stderr)
        return exit_status(exc)
    except BaseException as exc:
        files.finish_runs("failed")
        if args.debug or not isinstance(exc, Exception):
            raise
        if isinstance(exc, _run_failures()) or _disk_full(exc):
            print(f"{where}: {_one_line(exc)}", file=sys.stderr)
            return EXIT_FAILED
        if isinstance(exc, _user_errors()):
            print(f"{where}: {_one_line(exc)}", file=sys.stderr)
            return EXIT_USAGE
        if isinstance(exc, RecursionError):
            print(f"{where}: an input nested too deeply to be read (run with --debug for the "
                  f"traceback)", file=sys.stderr)
            return EXIT_USAGE
        if isinstance(exc, MemoryError):
            print(f"{where}: out of memory (an input too large for this machine? run with "
                  f"--debug for the traceback)", file=sys.stderr)
            return EXIT_FAILED
        print(f"{where}: internal error: {type(exc).__name__}: {_one_line(exc)} "
              f"(run with --debug for the traceback)", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
