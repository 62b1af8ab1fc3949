"""Sweeps with Optuna: controller gains and agent hyperparameters, locally or on Ray Tune.

    prox-env tune SWEEP.yaml [--backend local|ray] [--address ADDR] [--trials N] [--out DIR]

A sweep file names what to tune (``kind``), a search space, an objective and a budget::

    name: avftc_fuel                  # AVFTC gains: least Δv with >= 95 % success
    kind: controller
    policy: avftc
    task: prox_env/ProxOps-v0
    episodes: 40                      # per trial, seeds seed .. seed + episodes - 1
    seed: 200000                      # held-out from the leaderboard and the tests
    trials: 20
    space:                            # dotted scenario paths (the controllers' gains)
      controllers.avftc.rho: {low: 10.0, high: 200.0, log: true}
      controllers.avftc.l: {low: 0.5, high: 5.0, log: true, broadcast: 6}
    objective: {minimize: delta_v_mps, subject_to: {success_rate: 0.95}}

    name: ppo_lr                      # agent hyperparameters (rl-zoo's tuner, in short)
    kind: agent
    config: ppo_v1                    # the base agent config (a path or a packaged name)
    n_timesteps: 200000               # training budget per trial
    episodes: 10                      # evaluation episodes (the config's selection seeds)
    trials: 12
    space:
      learning_rate: {low: 1.0e-5, high: 1.0e-3, log: true}
      gamma: {choices: [0.99, 0.995, 0.999]}
    objective: {maximize: return_mean}

A space entry is a float range (``low``, ``high``, optional ``log``), an integer range
(``int: true``) or a list of ``choices``; ``broadcast: n`` repeats the value n times (a
diagonal gain). The objective is a summary key of ``prox-env evaluate`` (``delta_v_mps``,
``pos_err_m``, ``return_mean``, ``success_rate``, ...) to minimise or maximise;
``subject_to`` lower bounds turn a trial that misses them into a penalised one (its
objective is the worst value seen, plus the shortfall).

Every field is checked when the file loads, before any folder is made or trial runs
(:func:`check_sweep`), each refusal one line naming the field and its range: the space
entries (numbers, ``low < high``, ``log`` needs ``low > 0``, integer bounds for ``int``,
distinct ``choices``), the objective's metric and bounds (summary keys of
:data:`SUMMARY_KEYS`), the task and policy, and the values themselves: every bound and
choice is applied to the scenario (controllers) or the agent config (agents) and
validated there, so a gain or hyperparameter out of its range never reaches a trial.

The study is saved (local: ``study.db``, an Optuna SQLite storage; ray: Ray Tune's
results folder ``ray/``), and every trial in ``trials.csv``. The best configuration is
written as a file the other commands accept: for controllers ``best_scenario.yaml`` (a
scenario overlay; ``prox-env campaign`` and ``evaluate --env-kwargs`` take it) and
``best_campaign.yaml``; for agents ``best_config.yaml`` (``prox-env train --config``).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from prox_env.scenario.validation import ConfigError

KINDS = ("controller", "agent")
#: The summary keys an objective may name (prox-env evaluate's summary).
SUMMARY_KEYS = ("return_mean", "return_std", "success_rate", "collisions", "pos_err_m",
                "att_err_deg", "vel_err_mps", "angvel_err_radps", "delta_v_mps",
                "torque_impulse_Nms", "sign_flip_rate", "mean_abs_delta_u", "min_separation_m")
#: The keys of one space entry.
SPACE_KEYS = ("low", "high", "log", "int", "choices", "broadcast")
#: Bounds of a sweep file.
MAX_PARAMETERS = 64
MAX_CHOICES = 1000
MAX_BROADCAST = 1000
MAX_TRIALS = 10_000
MAX_EPISODES = 100_000
MAX_TIMESTEPS = 10**10
#: What a sweep writes in its folder (name patterns): ``--force`` clears a folder of an
#: earlier version (no run marker) only if it holds nothing else.
OUTPUT_NAMES = ("study.db", "trials.csv", "best.json", "best_scenario.yaml",
                "best_campaign.yaml", "best_config.yaml", "trials", "ray")


@dataclass(frozen=True)
class Sweep:
    """A validated sweep (module docstring)."""

    name: str
    kind: str
    space: dict
    objective: dict
    trials: int = 20
    episodes: int = 20
    seed: int = 200_000
    task: str = "prox_env/ProxOps-v0"
    policy: str = "avftc"
    scenario: str = "paper_tf600"
    config: str | None = None
    n_timesteps: int = 100_000
    sampler_seed: int = 0

    def __post_init__(self):
        from prox_env.files import InputError, check_plain_name, shown
        from prox_env.scenario.validation import choice, integer
        try:
            check_plain_name("name", self.name, "results/sweeps")
        except InputError as exc:
            raise ConfigError(str(exc)) from None
        choice("kind", self.kind, KINDS)
        if not isinstance(self.space, dict) or not self.space:
            raise ConfigError(f"space must be a non-empty mapping of parameter -> range, got "
                              f"{shown(self.space)}")
        if len(self.space) > MAX_PARAMETERS:
            raise ConfigError(f"space has {len(self.space)} parameters, more than "
                              f"{MAX_PARAMETERS}")
        for name, spec in self.space.items():
            _check_space_entry(f"space.{name}", spec)
        if not isinstance(self.objective, dict):
            raise ConfigError(f"objective must be a mapping ({{minimize: KEY}} or {{maximize: "
                              f"KEY}}, optionally subject_to), got {shown(self.objective)}")
        keys = set(self.objective) - {"minimize", "maximize", "subject_to"}
        if keys or len({"minimize", "maximize"} & set(self.objective)) != 1:
            raise ConfigError(f"objective must have one of minimize / maximize (and optionally "
                              f"subject_to), got {shown(self.objective)}")
        metric = self.objective.get("minimize") or self.objective.get("maximize")
        choice(f"objective.{self.direction}", metric, SUMMARY_KEYS)
        bounds = self.objective.get("subject_to") or {}
        if not isinstance(bounds, dict):
            raise ConfigError(f"objective.subject_to must be a mapping of summary key -> lower "
                              f"bound, got {shown(bounds)}")
        from prox_env.scenario.validation import real
        for key, bound in bounds.items():
            choice("objective.subject_to key", key, SUMMARY_KEYS)
            real(f"objective.subject_to.{key}", bound)
        integer("trials", self.trials, 1, MAX_TRIALS)
        integer("episodes", self.episodes, 1, MAX_EPISODES)
        integer("n_timesteps", self.n_timesteps, 1, MAX_TIMESTEPS)
        integer("seed", self.seed, 0, 2**32 - 1 - self.episodes)
        integer("sampler_seed", self.sampler_seed, 0, 2**32 - 1)
        for key in ("task", "policy", "scenario"):
            if not isinstance(getattr(self, key), str) or not getattr(self, key):
                raise ConfigError(f"{key} must be a non-empty string, got "
                                  f"{shown(getattr(self, key))}")
        if self.kind == "agent" and not self.config:
            raise ConfigError("config: kind agent needs config, the base agent config (a path "
                              "or a packaged name)")
        if self.config is not None and (not isinstance(self.config, str) or not self.config):
            raise ConfigError(f"config must name an agent config, got {shown(self.config)}")

    @property
    def metric(self) -> str:
        """The summary key the objective minimises or maximises."""
        return self.objective.get("minimize") or self.objective["maximize"]

    @property
    def direction(self) -> str:
        """``"minimize"`` or ``"maximize"``."""
        return "minimize" if "minimize" in self.objective else "maximize"


def _check_space_entry(path: str, spec) -> None:
    """One space entry: a float range, an integer range or a list of choices (module
    docstring), every value of the right type."""
    from prox_env.files import shown
    from prox_env.scenario.validation import boolean, integer, real
    if not isinstance(spec, dict):
        raise ConfigError(f"{path} must be a mapping ({{low, high}} or {{choices}}), got "
                          f"{shown(spec)}")
    unknown = [k for k in spec if k not in SPACE_KEYS]
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {unknown}; allowed: {', '.join(SPACE_KEYS)}")
    for flag in ("log", "int"):
        if flag in spec:
            boolean(f"{path}.{flag}", spec[flag])
    if "broadcast" in spec:
        integer(f"{path}.broadcast", spec["broadcast"], 1, MAX_BROADCAST)
    if "choices" in spec:
        if {"low", "high", "log", "int"} & set(spec):
            raise ConfigError(f"{path}: choices cannot go with low / high / log / int")
        values = spec["choices"]
        if not isinstance(values, list) or not 0 < len(values) <= MAX_CHOICES:
            raise ConfigError(f"{path}.choices must be a list of 1 to {MAX_CHOICES} values, got "
                              f"{shown(values)}")
        for i, v in enumerate(values):
            if not isinstance(v, (bool, int, float, str)) or (isinstance(v, float)
                                                               and not math.isfinite(v)):
                raise ConfigError(f"{path}.choices[{i}] must be a number, string or bool, got "
                                  f"{shown(v)}")
        if len({json.dumps(v) for v in values}) != len(values):
            raise ConfigError(f"{path}.choices lists a value more than once")
        return
    if not {"low", "high"} <= set(spec):
        raise ConfigError(f"{path} must have low and high, or choices, got {shown(spec)}")
    if spec.get("int"):
        low = integer(f"{path}.low", spec["low"])
        high = integer(f"{path}.high", spec["high"])
    else:
        low, high = real(f"{path}.low", spec["low"]), real(f"{path}.high", spec["high"])
    if not low < high:
        raise ConfigError(f"{path}: low must be < high, got low {low:g}, high {high:g}")
    if spec.get("log") and not low > 0:
        raise ConfigError(f"{path}: a log range needs low > 0, got {low:g}")


def space_values(spec: dict) -> list:
    """The values of a space entry that bound it (low and high, or every choice)."""
    return list(spec["choices"]) if "choices" in spec else [spec["low"], spec["high"]]


def check_sweep(sweep: Sweep) -> None:
    """Everything a sweep's trials will need, checked before any work: the task, the
    policy or base config, and every bound and choice of the space applied to the scenario
    (controllers: :func:`prox_env.baselines.check_scenario`) or to the agent config (agents:
    :class:`~prox_env.agents.config.AgentConfig`), so a bad value fails here naming its
    field (``space.<parameter>``)."""
    import dataclasses

    from prox_env.files import shown

    from .envs import check_task_id
    check_task_id(sweep.task, "task")
    if sweep.kind == "controller":
        from prox_env import baselines
        from prox_env.scenario.config import apply_overrides, load_scenario, parse_overrides
        if sweep.policy not in baselines.controller_names():
            raise ConfigError(f"policy must be a registered controller "
                              f"({', '.join(baselines.controller_names())}) for kind controller, "
                              f"got {shown(sweep.policy)}")
        try:
            base = load_scenario(sweep.scenario)
        except ConfigError as exc:
            raise ConfigError(f"scenario: {exc}") from None
        for name, spec in sweep.space.items():
            try:
                parse_overrides({name: 0})
            except ConfigError as exc:
                raise ConfigError(f"space.{name}: {exc}") from None
            for value in space_values(spec):
                overrides = expand(sweep.space, {name: value})
                try:
                    baselines.check_scenario(apply_overrides(base, overrides))
                except ConfigError as exc:
                    raise ConfigError(f"space.{name} = {shown(value)}: {exc}") from None
        return
    from .config import load_agent_config
    try:
        cfg = load_agent_config(sweep.config)
    except ConfigError as exc:
        raise ConfigError(f"config: {exc}") from None
    own_fields = {f.name for f in dataclasses.fields(cfg)}
    for name, spec in sweep.space.items():
        for value in space_values(spec):
            try:
                _trial_config(cfg, sweep, expand(sweep.space, {name: value}))
            except (ConfigError, TypeError) as exc:
                what = "an agent config field" if name in own_fields else "a hyperparameter"
                raise ConfigError(f"space.{name} ({what}) = {shown(value)}: {exc}") from None


def _trial_config(cfg, sweep: Sweep, values: dict):
    """The agent config of a trial with ``values`` (own fields and hyperparameters)."""
    import dataclasses
    hyper = {k: v for k, v in values.items() if k in cfg.hyperparams or k not in
             {f.name for f in dataclasses.fields(cfg)}}
    own = {k: v for k, v in values.items() if k not in hyper}
    return dataclasses.replace(cfg, **own, n_timesteps=sweep.n_timesteps,
                               hyperparams={**cfg.hyperparams, **hyper},
                               eval_freq=max(sweep.n_timesteps, 1))


def load_sweep(path) -> Sweep:
    """A :class:`Sweep` from a YAML file or a packaged name (``configs/sweeps/``), every
    field checked (:func:`check_sweep`) before any work; errors name the file and field."""
    from prox_env.scenario.config import load_yaml_file
    from prox_env.files import shown
    path = Path(path)
    if not path.is_file():
        from importlib import resources
        packaged = Path(str(resources.files("prox_env.configs") / "sweeps" / f"{path.stem}.yaml"))
        if "/" not in str(path) and packaged.is_file():
            path = packaged
        else:
            raise ConfigError(f"sweep file not found: {shown(str(path))}")
    data = load_yaml_file(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a sweep file must hold a mapping")
    data.setdefault("name", path.stem)
    unknown = sorted(set(map(str, data)) - set(Sweep.__dataclass_fields__))
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {unknown}; allowed: "
                          f"{', '.join(sorted(Sweep.__dataclass_fields__))}")
    missing = [k for k in ("kind", "space", "objective") if k not in data]
    if missing:
        raise ConfigError(f"{path}: missing key(s) {missing} (a sweep needs kind, space and "
                          f"objective)")
    try:
        sweep = Sweep(**data)
        check_sweep(sweep)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return sweep


def suggest(trial, space: dict) -> dict:
    """Values for one trial from an Optuna ``trial`` (broadcast entries repeated)."""
    params = {}
    for name, spec in space.items():
        if "choices" in spec:
            value = trial.suggest_categorical(name, list(spec["choices"]))
        elif spec.get("int"):
            value = trial.suggest_int(name, int(spec["low"]), int(spec["high"]),
                                      log=bool(spec.get("log")))
        else:
            value = trial.suggest_float(name, float(spec["low"]), float(spec["high"]),
                                        log=bool(spec.get("log")))
        params[name] = value
    return params


def expand(space: dict, params: dict) -> dict:
    """Trial values with ``broadcast`` entries repeated (what the scenario or config takes)."""
    return {k: ([v] * int(space[k]["broadcast"]) if space[k].get("broadcast") else v)
            for k, v in params.items()}


def controller_trial(sweep: Sweep, params: dict, policy=None) -> dict:
    """Evaluate the controller (``policy``, a :class:`~.policies.Policy`; default the
    sweep's spec parsed) with the trial's gains on the sweep's episodes; returns the
    evaluate summary."""
    from .evaluate import evaluate
    from .policies import Policy
    policy = Policy.parse(sweep.policy if policy is None else policy)
    overrides = expand(sweep.space, params)
    summaries, _ = evaluate([policy], env_id=sweep.task, episodes=sweep.episodes,
                            seed=sweep.seed, env_kwargs={"scenario": sweep.scenario,
                                                         "scenario_overrides": overrides})
    return summaries[policy.name]


def agent_trial(sweep: Sweep, params: dict, out: Path) -> dict:
    """Train the base config with the trial's hyperparameters for ``n_timesteps``, then
    evaluate the final model on the config's selection seeds; returns the summary."""
    from .config import load_agent_config
    from .evaluate import evaluate
    from .train import train
    cfg = _trial_config(load_agent_config(sweep.config), sweep, expand(sweep.space, params))
    train(cfg, out, progress_bar=False)
    from .policies import Policy
    policy = Policy.parse(f"{cfg.algo}:{out}")  # the trained run, its files and interface
    summaries, _ = evaluate([policy], env_id=cfg.eval_env_id, episodes=sweep.episodes,
                            seed=cfg.eval_seed)
    return summaries[policy.name]


def _score(sweep: Sweep, summary: dict, worst: float | None) -> float:
    """The trial's objective; a missed ``subject_to`` bound gives a penalised value."""
    value = float(summary[sweep.metric])
    shortfall = sum(max(0.0, float(bound) - float(summary[key]))
                    for key, bound in (sweep.objective.get("subject_to") or {}).items())
    if shortfall > 0.0:
        base = worst if worst is not None and math.isfinite(worst) else value
        sign = 1.0 if sweep.direction == "minimize" else -1.0
        return (max(base, value) if sign > 0 else min(base, value)) + sign * (1.0 + shortfall) * \
            max(1.0, abs(base))
    return value


def run_sweep(sweep: Sweep, out_dir, *, backend: str = "local", address: str | None = None,
              trials: int | None = None, imports=()) -> dict:
    """Run ``sweep`` (``trials`` overrides its count); returns ``{"best_params",
    "best_value", "trials": [...], "files": {...}}``. ``imports``: plugin modules
    (``--import``) imported here and by every Ray Tune trial. A controller sweep's policy
    is parsed once, before any trial."""
    from prox_env.baselines.plugins import import_plugins

    from .policies import Policy
    imports = import_plugins(imports)
    policy = Policy.parse(sweep.policy) if sweep.kind == "controller" else None
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n = trials or sweep.trials
    records: list[dict] = []

    def objective(params: dict, number: int) -> float:
        summary = (controller_trial(sweep, params, policy) if sweep.kind == "controller"
                   else agent_trial(sweep, params, out / "trials" / f"trial_{number:03d}"))
        feasible = [r["value"] for r in records if r["feasible"]]
        worst = (max(feasible) if sweep.direction == "minimize" else min(feasible)) if feasible \
            else None
        value = _score(sweep, summary, worst)
        feasible_now = value == float(summary[sweep.metric])
        records.append({"number": number, **{f"param_{k}": v for k, v in params.items()},
                        "value": value, "feasible": feasible_now,
                        **{k: summary[k] for k in ("success_rate", "delta_v_mps", "pos_err_m",
                                                   "att_err_deg", "return_mean")}})
        return value

    from prox_env.extras import require
    optuna = require("optuna", "prox-env tune")
    if backend == "local":
        storage = f"sqlite:///{(out / 'study.db').resolve()}"
        study = optuna.create_study(study_name=sweep.name, storage=storage, load_if_exists=True,
                                    direction=sweep.direction,
                                    sampler=optuna.samplers.TPESampler(seed=sweep.sampler_seed))
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        study.optimize(lambda t: objective(suggest(t, sweep.space), t.number), n_trials=n)
        best_params, best_value = study.best_params, study.best_value
        files = {"study": str(out / "study.db")}
    elif backend == "ray":
        best_params, best_value, records[:] = _run_ray_tune(sweep, out, n, address, policy,
                                                             imports)
        files = {"study": str(out / "ray")}
    else:
        raise ConfigError(f"--backend must be local or ray, got {backend!r}")
    _write_trials(out / "trials.csv", records)
    files["trials"] = str(out / "trials.csv")
    files["best"] = str(_write_best(sweep, best_params, out))
    from prox_env.baselines.report import write_json
    write_json(out / "best.json", {"best_params": best_params, "best_value": best_value,
                                   "metric": sweep.metric, "direction": sweep.direction})
    return {"best_params": best_params, "best_value": best_value, "trials": records,
            "files": files}


def _run_ray_tune(sweep: Sweep, out: Path, n: int, address, policy=None, imports=()):
    """Ray Tune with Optuna's sampler; the trials run in Ray workers (each imports the
    plugin modules ``imports`` first, then flies ``policy``, the sweep's parsed policy)."""
    from prox_env.extras import require
    ray = require("ray", "--backend ray")
    from ray import tune
    from ray.tune.search.optuna import OptunaSearch

    space = {}
    for name, spec in sweep.space.items():
        if "choices" in spec:
            space[name] = tune.choice(list(spec["choices"]))
        elif spec.get("int"):
            space[name] = tune.randint(int(spec["low"]), int(spec["high"]) + 1)
        elif spec.get("log"):
            space[name] = tune.loguniform(float(spec["low"]), float(spec["high"]))
        else:
            space[name] = tune.uniform(float(spec["low"]), float(spec["high"]))
    sweep_dict = {k: getattr(sweep, k) for k in Sweep.__dataclass_fields__}

    def trainable(config):
        import os
        os.environ.setdefault("NUMBA_NUM_THREADS", "1")
        import prox_env  # noqa: F401
        from prox_env.baselines.plugins import import_plugins
        import_plugins(imports)
        s = Sweep(**sweep_dict)
        summary = (controller_trial(s, config, policy) if s.kind == "controller"
                   else agent_trial(s, config, Path(tune.get_context().get_trial_dir()) / "run"))
        tune.report({"objective": float(summary[s.metric]),
                     **{k: float(summary[k]) for k in ("success_rate", "delta_v_mps",
                                                       "pos_err_m", "return_mean")}})

    from .campaign import check_ray_address
    check_ray_address(address)
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, include_dashboard=False, log_to_driver=False,
                 runtime_env={"env_vars": {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}})
    try:
        tuner = tune.Tuner(
            tune.with_resources(trainable, {"cpu": 1}), param_space=space,
            tune_config=tune.TuneConfig(
                search_alg=OptunaSearch(seed=sweep.sampler_seed), num_samples=n,
                metric="objective", mode="min" if sweep.direction == "minimize" else "max"),
            run_config=tune.RunConfig(name=sweep.name, storage_path=str((out / "ray").resolve())))
        results = tuner.fit()
    finally:
        if started:
            ray.shutdown()
    records = []
    for i, r in enumerate(results):
        summary = {k: r.metrics[k] for k in ("success_rate", "delta_v_mps", "pos_err_m",
                                             "return_mean")}
        summary[sweep.metric] = r.metrics["objective"]
        feasible = [x["value"] for x in records if x["feasible"]]
        worst = (max(feasible) if sweep.direction == "minimize" else min(feasible)) \
            if feasible else None
        value = _score(sweep, summary, worst)
        records.append({"number": i, **{f"param_{k}": r.config[k] for k in sweep.space},
                        "value": value, "feasible": value == summary[sweep.metric], **summary})
    pick = min if sweep.direction == "minimize" else max
    best = pick(records, key=lambda x: x["value"])
    best_params = {k: best[f"param_{k}"] for k in sweep.space}
    return best_params, best["value"], records


def _write_trials(path: Path, records: list[dict]) -> None:
    from prox_env.files import atomic_write
    keys = sorted({k for r in records for k in r}, key=lambda k: (k != "number", k))
    with atomic_write(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(records)


def _write_best(sweep: Sweep, params: dict, out: Path) -> Path:
    """The best configuration, as a file ``campaign`` / ``train`` take."""
    import yaml

    from prox_env.files import write_text
    values = expand(sweep.space, params)
    if sweep.kind == "controller":
        scenario = {"base": sweep.scenario, "name": f"{sweep.name}_best"}
        for path, value in values.items():
            node = scenario
            *parents, leaf = path.split(".")
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = value
        best = out / "best_scenario.yaml"
        write_text(best, f"# the best of sweep {sweep.name} ({sweep.metric}, {sweep.direction})\n"
                   + yaml.safe_dump(scenario, sort_keys=False))
        campaign = {"name": f"{sweep.name}_best", "task": sweep.task,
                    "env_kwargs": {"scenario": str(best.resolve())},
                    "policies": [sweep.policy], "grid": {}, "episodes": 100,
                    "seed": sweep.seed + 10_000}
        write_text(out / "best_campaign.yaml", yaml.safe_dump(campaign, sort_keys=False))
        return best
    import dataclasses

    from .config import load_agent_config
    cfg = load_agent_config(sweep.config)
    own = {k: v for k, v in values.items() if k in {f.name for f in dataclasses.fields(cfg)}
           and k not in cfg.hyperparams}
    hyper = {k: v for k, v in values.items() if k not in own}
    cfg = dataclasses.replace(cfg, **own, hyperparams={**cfg.hyperparams, **hyper})
    best = out / "best_config.yaml"
    write_text(best, f"# the best of sweep {sweep.name} ({sweep.metric}, {sweep.direction})\n"
               + yaml.safe_dump(cfg.to_zoo(), sort_keys=False))
    return best
