"""Evaluate any set of policies on the same env, reward and metrics.

    prox-env evaluate --policy avftc --policy ppo [--episodes N] [--seed S] [--env ID]
    prox-env compare                       # the whole leaderboard

Every policy runs through ``env.step``; the return is the env's reward and the
indices are ``info["metrics"]`` at episode end (both from :mod:`prox_env.task.scoring`).
On the fixed paper env the indices are exact values of the single episode; on
randomised episodes they are summarised by the median and the 90th percentile.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import prox_env  # noqa: F401
from prox_env.task.control import ControllerDiverged
from prox_env.baselines.report import markdown_table as markdown_table_
from prox_env.baselines.report import write_csv, write_json
from prox_env.task.safety import SAFETY_KEYS
from prox_env.task.scoring import METRIC_KEYS, METRIC_LABELS, SmoothnessTracker

from .envs import make_checked_task_env
from .policies import Policy, shipped_agents

PAPER_ENV = "prox_env/ProxOpsPaper-v0"
RANDOM_ENV = "prox_env/ProxOps-v0"


def leaderboard() -> tuple[str, ...]:
    """Every policy of the leaderboard: the registered controllers, then the shipped
    agents."""
    from prox_env.baselines import controller_names
    return (*controller_names(), *shipped_agents())


HISTORY_KEYS = ("pos_err_m", "att_err_deg")


def make_policy_env(policy: "Policy | str", env_id: str, env_kwargs: dict | None = None):
    """The env ``policy`` is scored on for the task ``env_id``: :meth:`Policy.make_env`."""
    return Policy.parse(policy).make_env(env_id, env_kwargs)


def make_env(env_id: str, env_kwargs: dict | None = None, policy_env_id: str | None = None,
             interface: dict | None = None):
    """The prox_env environment of task ``env_id``, or a ValueError naming the id or the
    bad argument (:func:`.envs.make_checked_task_env`)."""
    return make_checked_task_env(env_id, env_kwargs, policy_env_id, interface)


@dataclass
class EpisodeResult:
    """One episode of one policy: its return, success, final status, indices and (when recorded)
    per-step histories."""

    episode_return: float
    success: bool
    status: str
    metrics: dict
    history: dict = field(default_factory=dict)  # per-step arrays when recorded
    #: The fuel yardstick of the episode (:data:`.yardstick.EPISODE_KEYS`), when computed.
    fuel: dict = field(default_factory=dict)


def run_episode(env, policy, seed: int, record: bool = False) -> EpisodeResult:
    """One episode of ``policy`` on ``env`` from ``reset(seed=seed)``.

    ``metrics`` holds the Table 3 indices (``METRIC_KEYS``) and the smoothness / safety
    indices (``SMOOTHNESS_KEYS``: sign-flip rate, mean |Δu|, minimum separation) and the
    safety filter's figures (``safety.SAFETY_KEYS``, 0 without the filter). A
    controller whose adaptive estimates escape (:class:`ControllerDiverged`) ends its
    episode with status ``"controller_diverged"``, no success, and the indices of the
    state it had reached.
    """
    obs, info = env.reset(seed=seed)
    base = env.unwrapped
    tracker = SmoothnessTracker(1, base.limits, base.control_period, base.scenario.integration.tf)
    total, start = 0.0, True
    hist = {k: [] for k in ("t", *HISTORY_KEYS, "torque_norm", "force_norm")} if record else {}
    status = None
    while True:
        try:
            action, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
        except ControllerDiverged:
            last = info if "pos_err_m" in info else base.step_info()
            metrics = {k: float(last[k]) for k in METRIC_KEYS}
            status = "controller_diverged"
            break
        start = False
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        full = info if "u_applied" in info else base.step_info()  # the lean info of v2
        tracker.update(np.asarray(full["u_applied"])[None, :])
        if record:
            hist["t"].append(full["t"])
            for k in HISTORY_KEYS:
                hist[k].append(full[k])
            u = np.asarray(full["u_applied"])
            hist["torque_norm"].append(float(np.linalg.norm(u[:3])))
            hist["force_norm"].append(float(np.linalg.norm(u[3:])))
        if terminated or truncated:
            metrics = dict(info["metrics"])
            status = info["status"]
            break
    final = info if "min_separation_m" in info else base.step_info()
    metrics.update(tracker.result(0), min_separation_m=float(final["min_separation_m"]))
    metrics.update({k: float(final[k]) for k in SAFETY_KEYS})
    history = {k: np.asarray(v) for k, v in hist.items()}
    success = status != "controller_diverged" and bool(info.get("is_success", False))
    return EpisodeResult(total, success, status, metrics, history)


#: summary key -> (how it aggregates the episodes, the per-episode key)
SUMMARY_OF_SMOOTHNESS = {"sign_flip_rate": "median", "mean_abs_delta_u": "median",
                         "min_separation_m": "min", "safety_interventions": "mean",
                         "safety_delta_u": "mean", "safety_relaxed": "mean",
                         "safety_uncertified": "sum"}
_AGGREGATE = {"median": np.median, "min": np.min, "mean": np.mean, "sum": np.sum}


def summarise(results: list[EpisodeResult]) -> dict:
    """Per-policy summary: returns, success rate, collisions, the Table 3 indices (median
    / p90), the smoothness indices (medians), the minimum separation (over every
    episode) and the safety filter's figures (the mean over the episodes of the
    fraction of steps it acted and of the |Δu| it added; the uncertified steps summed)."""
    returns = np.array([r.episode_return for r in results])
    out = {"episodes": len(results), "return_mean": float(returns.mean()),
           "return_std": float(returns.std()),
           "success_rate": float(np.mean([r.success for r in results])),
           "collisions": int(sum(r.status == "collision" for r in results)),
           "statuses": {s: sum(r.status == s for r in results)
                        for s in sorted({r.status for r in results})}}
    table = np.array([[r.metrics[k] for k in METRIC_KEYS] for r in results])
    for i, key in enumerate(METRIC_KEYS):
        out[key] = float(np.median(table[:, i]))
    out["p90"] = {k: float(np.percentile(table[:, i], 90)) for i, k in enumerate(METRIC_KEYS)}
    for key, how in SUMMARY_OF_SMOOTHNESS.items():
        values = np.array([r.metrics[key] for r in results])
        out[key] = float(_AGGREGATE[how](values))
    if results and all(r.fuel for r in results):
        from .yardstick import summarise as fuel_summary
        out.update(fuel_summary([r.fuel for r in results]))
    return out


def evaluate(policies, *, env_id: str = PAPER_ENV, episodes: int = 1, seed: int = 0,
             env_kwargs: dict | None = None, record: bool = False,
             yardstick: "bool | str | None" = "auto"):
    """{policy spec: summary}, and the raw episode results, for ``policies``
    (:class:`~.policies.Policy` objects, or specs parsed into them) on ``env_id``.

    Episode i of every policy starts from ``reset(seed=seed + i)``: all policies
    face the same initial conditions. ``yardstick`` (:func:`.yardstick.resolve`): each
    episode's Δv* and ``fuel_ratio`` (cached, :mod:`.yardstick`); ``"auto"`` computes them
    when the ``[control]`` extra is installed.
    """
    from . import yardstick as fuel
    use_yardstick = fuel.resolve(yardstick)
    runners = []  # every env and policy first: a bad spec or a missing extra fails at once
    for policy in map(Policy.parse, policies):
        env = policy.make_env(env_id, env_kwargs)
        runners.append((policy.name, env, policy.single(env, seed=seed)))
    summaries, raw = {}, {}
    for name, env, predictor in runners:
        results = [run_episode(env, predictor, seed + i, record=record) for i in range(episodes)]
        if use_yardstick:
            for i, r in enumerate(results):
                r.fuel = fuel.env_episode_fuel(env, seed + i, r.metrics["delta_v_mps"])
        env.close()
        summaries[name], raw[name] = summarise(results), results
    return summaries, raw


def has_fuel_ratio(summaries: dict) -> bool:
    """Whether the summaries carry the yardstick's keys (computed, not skipped)."""
    return bool(summaries) and all("fuel_ratio" in s for s in summaries.values())


def markdown_table(summaries: dict, title: str = "") -> str:
    """One row per policy: return, success, collisions, the Table 3 indices, the
    smoothness indices (median sign-flip rate and mean |Δu|; the minimum separation over
    every episode), the safety filter's (the mean fraction of steps it changed the force,
    the mean ‖Δφ/φ_max‖ it added; 0 without it) and, with the yardstick, the median fuel
    ratio Δv/Δv* (Δv* a feasible plan's: :data:`.yardstick.TABLE_NOTE`, printed under the
    table)."""
    from .yardstick import TABLE_NOTE, ratio_text
    fuel = has_fuel_ratio(summaries)
    heads = ["policy", "return (mean ± std)", "success", "collisions",
             *(f"{METRIC_LABELS[k][1]} {METRIC_LABELS[k][2]}" for k in METRIC_KEYS),
             *(["Δv/Δv*"] if fuel else []),
             "sign flips", "mean abs Δu", "min sep. m (worst)", "filter acted",
             "filter Δu"]
    rows = [[name, f"{s['return_mean']:.2f} ± {s['return_std']:.2f}",
             f"{100 * s['success_rate']:.0f} %", str(s.get("collisions", 0)),
             *(f"{s[k]:.4g}" for k in METRIC_KEYS),
             *([ratio_text(s["fuel_ratio"])] if fuel else []),
             f"{s['sign_flip_rate']:.3f}", f"{s['mean_abs_delta_u']:.3g}",
             f"{s['min_separation_m']:.3g}",
             f"{100 * s.get('safety_interventions', 0.0):.2g} %",
             f"{s.get('safety_delta_u', 0.0):.2g}"]
            for name, s in summaries.items()]
    table = markdown_table_(heads, rows, title=title)
    return f"{table}\n\n{TABLE_NOTE}" if fuel else table


CSV_HEADER = ("section", "policy", "statistic", *METRIC_KEYS, "return_mean", "return_std",
              "success_rate", "collisions", *SUMMARY_OF_SMOOTHNESS)
#: Columns results.csv adds when every summary has the yardstick (medians; "" otherwise).
CSV_FUEL_HEADER = ("fuel_ratio", "delta_v_star_mps", "delta_v_lower_mps")


def write_results(out_dir, sections: dict) -> None:
    """``sections``: {section name: {policy: summary}} -> results.json / results.csv
    (with :data:`CSV_FUEL_HEADER` when every section has the yardstick)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "results.json", sections)
    fuel = bool(sections) and all(has_fuel_ratio(s) for s in sections.values())
    rows = []
    for section, summaries in sections.items():
        for name, s in summaries.items():
            common = [s["return_mean"], s["return_std"], s["success_rate"], s["collisions"],
                      *(s[k] for k in SUMMARY_OF_SMOOTHNESS),
                      *((s[k] for k in CSV_FUEL_HEADER) if fuel else ())]
            rows.append([section, name, "median", *[s[k] for k in METRIC_KEYS], *common])
            rows.append([section, name, "p90", *[s["p90"][k] for k in METRIC_KEYS], *common])
    write_csv(out / "results.csv", (*CSV_HEADER, *(CSV_FUEL_HEADER if fuel else ())), rows)


def compare(out_dir="results/leaderboard", *, episodes: int = 100, seed: int = 0,
            policies=None, progress: bool = True, plots: bool = True,
            yardstick: "bool | str | None" = "auto") -> dict:
    """The leaderboard: every policy (:class:`~.policies.Policy` objects or specs; default
    :func:`leaderboard`) on the paper case and on ``episodes`` randomised episodes (fixed
    seeds); tables, results files and (``plots``) plots in ``out_dir``. ``yardstick``: each
    episode's Δv* and the fuel ratio (:func:`evaluate`)."""
    from .yardstick import resolve
    yardstick = resolve(yardstick)
    policies = tuple(map(Policy.parse, leaderboard() if policies is None else policies))
    if plots:
        from .plots import plot_box, plot_dominance, plot_histories
    for policy in policies:  # every policy loads before any episode runs
        env = policy.make_env(PAPER_ENV)
        policy.single(env, seed=seed)
        env.close()
    sections, raw_paper, raw_random = {}, {}, {}
    iterator = policies
    if progress:
        from tqdm import tqdm
        iterator = tqdm(policies, desc="leaderboard", unit="policy")
    for policy in iterator:
        paper, rp = evaluate([policy], env_id=PAPER_ENV, episodes=1, seed=seed, record=plots,
                             yardstick=yardstick)
        rand, rr = evaluate([policy], env_id=RANDOM_ENV, episodes=episodes, seed=seed,
                            yardstick=yardstick)
        sections.setdefault("paper", {}).update(paper)
        sections.setdefault("randomised", {}).update(rand)
        raw_paper.update(rp)
        raw_random.update(rr)
    write_results(out_dir, sections)
    if plots:
        plot_histories(raw_paper, Path(out_dir) / "paper_histories.png")
        plot_box(raw_random, Path(out_dir) / "randomised_boxplots.png")
        plot_dominance(raw_random, Path(out_dir) / "dominance.png")
    return sections


# --------------------------------------------------------------------------------------
# Robustness: every policy on variants of the randomised task it was not trained on
# --------------------------------------------------------------------------------------

#: The held-out evaluation seeds of the robustness table and the README's tables:
#: disjoint from training (7,000,000+), model selection (1,000,000+) and the leaderboard
#: (0-99).
HELD_OUT_SEED = 100_000
#: variant name -> env keyword arguments on top of the randomised task (ProxOps-v0).
ROBUSTNESS_VARIANTS = {
    "nominal": {},
    "disturbance x3": {"scenario_overrides": {"disturbance.scale": 3.0}},
    "inertia U[1.3, 1.6]": {"randomization": {"inertia_factor": (1.3, 1.6)}},
    "control period 0.5 s": {"control_period": 0.5},
    "control period 2 s": {"control_period": 2.0},
    "actuators 50 %": {"scenario_overrides": {"actuators.torque_max": 0.005,
                                              "actuators.force_max": 2.835}},
    # issue 18: what every policy reads with relative-navigation errors (scenario section
    # navigation, docs/model.md §13) at the cited accuracies and three times them, and the
    # force delivered by pulse-width modulated on-off thrusters (actuators.mode, §14)
    "navigation x1": {"scenario_overrides": {"navigation.scale": 1.0}},
    "navigation x3": {"scenario_overrides": {"navigation.scale": 3.0}},
    "on-off thrusters": {"scenario_overrides": {"actuators.mode": "on_off"}},
    "safety filter": {"safety_filter": True},
}


def robustness(policies=None, *, episodes: int = 100, seed: int = HELD_OUT_SEED,
               variants: dict | None = None, progress: bool = True,
               yardstick: "bool | str | None" = "auto") -> dict:
    """{variant: {policy: summary}} over ``episodes`` randomised episodes per variant
    (seeds ``seed`` ... ``seed + episodes - 1``, the same for every policy); ``policies``:
    :class:`~.policies.Policy` objects or specs (default :func:`leaderboard`);
    ``yardstick``: each episode's Δv* (of its variant) and the fuel ratio (:func:`evaluate`)."""
    from .yardstick import resolve
    yardstick = resolve(yardstick)
    policies = tuple(map(Policy.parse, leaderboard() if policies is None else policies))
    variants = ROBUSTNESS_VARIANTS if variants is None else variants
    out = {}
    items = list(variants.items())
    if progress:
        from tqdm import tqdm
        items = tqdm(items, desc="robustness", unit="variant")
    for name, kwargs in items:
        out[name], _ = evaluate(policies, env_id=RANDOM_ENV, episodes=episodes, seed=seed,
                                env_kwargs=dict(kwargs), yardstick=yardstick)
    return out


def robustness_table(results: dict) -> str:
    """Rows: policies; columns: variants; cells: success (collisions), median ‖a‖, Δv,
    where the safety filter acted, the mean fraction of steps it did, and with the
    yardstick the median fuel ratio (``×Δv*``: Δv/Δv*, Δv* a feasible plan's, an upper
    bound of the optimum)."""
    from .yardstick import ratio_text
    variants = list(results)
    policies = list(next(iter(results.values()))) if results else []
    fuel = bool(results) and all(has_fuel_ratio(s) for s in results.values())
    heads = ["policy", *variants]
    rows = []
    for p in policies:
        cells = [p]
        for v in variants:
            s = results[v][p]
            cells.append(f"{100 * s['success_rate']:.0f} % ({s['collisions']}), "
                         f"{s['pos_err_m']:.3g} m, {s['delta_v_mps']:.3g} m/s"
                         + (f", filter {100 * s['safety_interventions']:.2g} %"
                            if s.get("safety_interventions") else "")
                         + (f", {ratio_text(s['fuel_ratio'])} ×Δv*" if fuel else ""))
        rows.append(cells)
    return markdown_table_(heads, rows)
