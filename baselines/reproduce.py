"""Reproduce the paper's Tables 3-4 and Figs. 2-6 on the paper scenario (docs/model.md §6-7),
the effort bounds, and the paper cases under alternative readings (docs/reproduction.md).

    prox-env reproduce --out results          # command line
    results = reproduce("results")            # Python; returns the results dict
    prox-env reproduce --readings [NAME ...] [--combine]   # reproduce_readings()

Four closed-loop runs, each from a packaged scenario (the [D11] Γ schedule is
applied by the controllers' ``from_scenario``):

===============  ================  ==========  ==========================
run id           scenario          controller  published column
===============  ================  ==========  ==========================
``tsmc_tf600``   ``paper_tf600``   TSMC        Table 3, TSMC
``avftc_tf600``  ``paper_tf600``   AVFTC       Table 3, AVFTC (= Table 4, 600 s)
``avftc_tf300``  ``paper_tf300``   AVFTC       Table 4, 300 s
``avftc_tf1800`` ``paper_tf1800``  AVFTC       Table 4, 1800 s
===============  ================  ==========  ==========================

Files written to ``out_dir``:

* ``results.json``: everything (see :func:`reproduce`);
* ``results.csv``: one row per (run, index): run, controller, tf, index, published,
  reproduced, ratio (= reproduced / published);
* ``tables.md``: Tables 3 and 4 as markdown (published | reproduced | ratio per column);
* ``fig2_translational_errors.png`` ... ``fig6_relative_trajectory.png``
  (:mod:`baselines.figures`).

``results["bounds"]`` (and a table in ``tables.md``) holds, for each t_f, the physical lower
bounds on ∫‖τ_c‖dt and Δv of :mod:`baselines.bounds` beside the published and reproduced
effort (:func:`paper_bounds`).

:func:`reproduce_readings` runs the paper cases under each reading of
:mod:`baselines.readings` (and each pair), scores them against Tables 3-4
(:func:`closeness`, :func:`ordering`), sweeps the sensitivities of the defaults
(:func:`sensitivity_sweep`) and writes ``readings.md``, ``readings.csv``, ``readings.json``
and ``sensitivity.csv``.

**Boundary-layer entry time.** For each run, with ε the controller's ``epsilon``
(0.98 for both laws in the paper scenario) and s = [s_τ; s_φ] the sliding
variable (Eq. 35, scheduled Γ) that the controller computed at control step
t_k = k · control_period:

* ``first_entry_s`` = the first t_k with ‖s_τ(t_k)‖ ≤ ε **and** ‖s_φ(t_k)‖ ≤ ε;
* ``settled_s`` = the first t_k from which that holds at every later control step
  up to t_f inclusive.

Either is ``None`` when it never happens. This is one yardstick for both laws on
the Euclidean norms of the two halves; it is neither TSMC's per-component switch
(|s_i| ≤ ε, Eq. 42) nor AVFTC's Corless-Leitmann switch (γ_j ‖s_j‖ ≤ ε, Eq. 64 [D5]).
It is sampled at the control period, so it is exact to 0.1 s.

**Escaped estimates.** An AVFTC run whose estimate becomes non-finite or exceeds
``estimate_limit`` stops with :class:`prox_env.task.control.ControllerDiverged`; the
run is then recorded with ``status = "diverged"``, the message, no metrics, and
``escaped = True`` (never NaN in the outputs).
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prox_env.scenario.config import apply_overrides, load_scenario
from prox_env.files import write_text
from prox_env.baselines.report import json_safe, markdown_table, write_csv, write_json
from prox_env.task.control import ControllerDiverged
from prox_env.task.scoring import METRIC_KEYS
from prox_env.task.sim import simulate
from prox_env.scenario.validation import to_plain

from . import check_scenario, make_controller
from .bounds import BoundSettings, effort_bounds, run_check
from .paper import INDEX_LABELS, PAPER_DOI, PAPER_REFERENCE, PUBLISHED_TABLE3, published
from .readings import (PAPER_READING, SENSITIVITY_PARAMETERS, TABLE3_RUNS, TABLE4_RUNS,
                       SensitivitySettings, apply_reading, combine, conflicts, load_reading,
                       log_sensitivity, packaged_readings, scaled_overrides)

__all__ = ["RunSpec", "RUNS", "TRACKING_KEYS", "ACCEPTANCE_FACTOR", "reproduce",
           "reproduce_readings", "run_paper_cases", "boundary_layer_times", "format_table",
           "format_tables", "ratio", "closeness", "ordering", "paper_bounds"]

#: The four tracking indices (the last two rows of the tables are control effort).
TRACKING_KEYS = METRIC_KEYS[:4]
#: The issue's acceptance band: AVFTC at 600 s within this factor of every Table 3 index.
ACCEPTANCE_FACTOR = 4.0
#: Diagnostics names of the AVFTC adaptive estimates (Eq. 55).
ESTIMATE_KEYS = ("k1_hat", "k2_hat", "c1_hat", "c2_hat")

#: What ``prox-env reproduce`` writes in its folder (name patterns): ``--force`` clears a
#: folder of an earlier version (no run marker) only if it holds nothing else.
OUTPUT_NAMES = ("results.json", "results.csv", "tables.md", "fig[0-9]_*.png", "readings.md",
                "readings.csv", "readings.json", "sensitivity.csv")


@dataclass(frozen=True)
class RunSpec:
    """One reproduction run: an id, a packaged scenario name and a controller name."""

    run: str
    scenario: str
    controller: str


RUNS = (
    RunSpec("tsmc_tf600", "paper_tf600", "tsmc"),
    RunSpec("avftc_tf600", "paper_tf600", "avftc"),
    RunSpec("avftc_tf300", "paper_tf300", "avftc"),
    RunSpec("avftc_tf1800", "paper_tf1800", "avftc"),
)

CONTROLLER_TITLES = {"avftc": "AVFTC", "tsmc": "TSMC"}


# --------------------------------------------------------------------------------------
# Numbers
# --------------------------------------------------------------------------------------


def ratio(reproduced, published_value):
    """reproduced / published, or None where either is missing or published is 0."""
    if reproduced is None or published_value is None or published_value == 0:
        return None
    return float(reproduced) / float(published_value)


def boundary_layer_times(t, s_tau_norm, s_phi_norm, epsilon):
    """(first_entry_s, settled_s) of ‖s_τ‖ ≤ ε and ‖s_φ‖ ≤ ε (module docstring).

    ``t``, ``s_tau_norm``, ``s_phi_norm``: (n,) arrays sampled at the control steps.
    Non-finite samples count as outside. Returns floats or None.
    """
    t = np.asarray(t, dtype=float)
    inside = (np.asarray(s_tau_norm, float) <= epsilon) & (np.asarray(s_phi_norm, float) <= epsilon)
    if not inside.any():
        return None, None
    first = float(t[np.argmax(inside)])
    if not inside[-1]:
        return round(first, 9), None
    outside = np.flatnonzero(~inside)
    settled = float(t[0]) if outside.size == 0 else float(t[outside[-1] + 1])
    return round(first, 9), round(settled, 9)  # k * period without the round-off digits


def _estimate_summary(traj, limit):
    """Initial / max / final of each adaptive estimate and whether any escaped."""
    summary, escaped = {}, False
    for key in ESTIMATE_KEYS:
        v = np.asarray(traj.diagnostics[key], dtype=float)
        finite = v[np.isfinite(v)]
        bad = bool((~np.isfinite(v)).any() or (np.abs(finite) > limit).any())
        escaped |= bad
        summary[key] = {"initial": float(v[0]), "max": float(finite.max()) if finite.size else None,
                        "final": float(v[-1]) if np.isfinite(v[-1]) else None, "escaped": bad}
    return summary, escaped


def _run_record(spec: RunSpec, scenario, gains, traj, error, wall_s) -> dict:
    """The JSON record of one run (``traj`` None when the controller diverged);
    ``gains``: the controller's (scheduled) gains."""
    tf = float(scenario.integration.tf)
    pub = published(spec.controller, tf)
    record = {
        "run": spec.run, "scenario": scenario.name, "controller": spec.controller, "tf_s": tf,
        "status": "ok" if error is None else "diverged", "error": error,
        "gamma": [float(g) for g in gains.gamma],
        "metrics": None if traj is None else {k: float(traj.metrics[k]) for k in METRIC_KEYS},
        "published": None if pub is None else dict(pub),
    }
    metrics = record["metrics"] or {}
    record["ratio"] = {k: ratio(metrics.get(k), (pub or {}).get(k)) for k in METRIC_KEYS}

    if spec.controller == "avftc":
        if traj is None:
            record["estimates"], record["estimates_escaped"] = None, True
        else:
            record["estimates"], record["estimates_escaped"] = _estimate_summary(
                traj, gains.estimate_limit)
    else:
        record["estimates"], record["estimates_escaped"] = None, False

    first = settled = None
    if traj is not None and "s_tau_norm" in traj.diagnostics:
        first, settled = boundary_layer_times(traj.t, traj.diagnostics["s_tau_norm"],
                                              traj.diagnostics["s_phi_norm"], gains.epsilon)
    record["boundary_layer"] = {
        "epsilon": float(gains.epsilon), "first_entry_s": first, "settled_s": settled,
        "definition": "first control time t_k with ||s_tau(t_k)|| <= eps and "
                      "||s_phi(t_k)|| <= eps (settled: from which it holds up to t_f)"}
    record["wall_time_s"] = float(wall_s)
    return record


def run_paper_cases(progress: bool = True, runs=RUNS, prepare=None):
    """Simulate ``runs``; returns ([run records], {run id: Trajectory}, {run id: Scenario}).

    With ``progress``, one tqdm bar (stderr) counts the control steps of all runs.
    ``prepare``: an optional ``Scenario -> Scenario`` applied to each packaged scenario
    (a reading, :func:`baselines.readings.apply_reading`).
    """
    scenarios = {spec.run: load_scenario(spec.scenario) for spec in runs}
    if prepare is not None:
        scenarios = {r: prepare(s) for r, s in scenarios.items()}
    steps = {r: s.integration.n_control_steps + 1 for r, s in scenarios.items()}
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=sum(steps.values()), unit="step", file=sys.stderr,
                   desc="reproduce", dynamic_ncols=True)
    records, trajs = [], {}
    try:
        for spec in runs:
            scenario = scenarios[spec.run]
            controller = make_controller(spec.controller, scenario)
            done = [0]

            def tick(k, n, done=done):
                done[0] = k
                bar.update(1)

            if bar is not None:
                bar.set_postfix_str(spec.run)
            error, traj = None, None
            t0 = time.perf_counter()
            try:
                traj = simulate(scenario, controller, progress=tick if bar is not None else None)
            except ControllerDiverged as exc:
                error = str(exc)
                if bar is not None:
                    bar.update(steps[spec.run] - done[0])
            wall = time.perf_counter() - t0
            if traj is not None:
                trajs[spec.run] = traj
            records.append(_run_record(spec, scenario, controller.gains, traj, error, wall))
    finally:
        if bar is not None:
            bar.close()
    return records, trajs, scenarios


def _acceptance(by_run: dict) -> dict:
    """The issue's acceptance criteria, evaluated on the 600 s runs."""
    avftc, tsmc = by_run.get("avftc_tf600"), by_run.get("tsmc_tf600")
    out = {"factor": ACCEPTANCE_FACTOR}
    if avftc and tsmc and avftc["metrics"] and tsmc["metrics"]:
        beats = {k: avftc["metrics"][k] < tsmc["metrics"][k] for k in TRACKING_KEYS}
        out["avftc_beats_tsmc"] = beats
    else:
        out["avftc_beats_tsmc"] = None
    if avftc and avftc["metrics"]:
        within = {k: (r is not None and 1 / ACCEPTANCE_FACTOR <= r <= ACCEPTANCE_FACTOR)
                  for k, r in avftc["ratio"].items()}
        out["avftc_within_factor_of_table3"] = within
    else:
        out["avftc_within_factor_of_table3"] = None
    out["passed"] = bool(out["avftc_beats_tsmc"] and all(out["avftc_beats_tsmc"].values())
                         and out["avftc_within_factor_of_table3"]
                         and all(out["avftc_within_factor_of_table3"].values()))
    return out


# --------------------------------------------------------------------------------------
# Tables
# --------------------------------------------------------------------------------------


def _fmt(value, spec: str, missing: str) -> str:
    return missing if value is None else format(value, spec)


def format_table(title: str, columns, style: str = "text") -> str:
    """Tables 3/4 layout: rows = the six indices, three columns per controller/t_f.

    ``columns``: sequence of ``(heading, published, reproduced)`` with ``published``
    and ``reproduced`` dicts keyed by METRIC_KEYS (or None: shown as "n/a" / "—"). Each gives
    the sub-columns "published", "reproduced" and "ratio" (reproduced / published).
    ``style``: "text" (fixed-width, two header lines, ASCII labels) or "markdown"
    (a pipe table, one header line "<heading> published | ...", Unicode labels).
    """
    if style not in ("text", "markdown"):
        raise ValueError(f"style must be 'text' or 'markdown', got {style!r}")
    missing = "n/a" if style == "text" else "—"
    body = []
    for key in METRIC_KEYS:
        ascii_label, uni_label, unit = INDEX_LABELS[key]
        if style == "text":
            cells = [ascii_label, unit.replace("·", " ")]
        else:
            cells = [uni_label, unit]
        for _, pub, rep in columns:
            p = None if pub is None else pub.get(key)
            v = None if rep is None else rep.get(key)
            cells += [_fmt(p, ".5g", missing), _fmt(v, ".4g", missing),
                      _fmt(ratio(v, p), ".2f", missing)]
        body.append(cells)
    sub = ("published", "reproduced", "ratio")
    if style == "markdown":
        header = ["index", "unit"] + [f"{h} {s}" for h, _, _ in columns for s in sub]
        return markdown_table(header, body, align=["l", "l"] + ["r"] * (len(header) - 2),
                              title=title, pad=True)

    header = ["index", "unit"] + [s for _ in columns for s in sub]
    widths = [max(len(r[i]) for r in [header] + body) for i in range(len(header))]
    gap = "  "
    # Widen each group so its heading fits over its three sub-columns.
    for g, (heading, _, _) in enumerate(columns):
        idx = [2 + 3 * g + j for j in range(3)]
        span = sum(widths[i] for i in idx) + 2 * len(gap)
        if len(heading) > span:
            widths[idx[0]] += len(heading) - span
    sep = " | "

    def row(cells):
        left = gap.join(c.ljust(w) for c, w in zip(cells[:2], widths[:2]))
        groups = [gap.join(cells[i].rjust(widths[i]) for i in range(2 + 3 * g, 5 + 3 * g))
                  for g in range(len(columns))]
        return sep.join([left] + groups)

    left_w = widths[0] + len(gap) + widths[1]
    group_w = [sum(widths[2 + 3 * g:5 + 3 * g]) + 2 * len(gap) for g in range(len(columns))]
    top = sep.join([" " * left_w] + [h.center(w) for (h, _, _), w in zip(columns, group_w)])
    rule = "-+-".join(["-" * left_w] + ["-" * w for w in group_w])
    lines = [title, top.rstrip(), row(header), rule] + [row(r) for r in body]
    return "\n".join(lines)


def _columns_table3(by_run: dict):
    cols = []
    for name in ("avftc", "tsmc"):
        rec = by_run.get(f"{name}_tf600")
        cols.append((f"{CONTROLLER_TITLES[name]}",
                     published(name, 600.0), rec["metrics"] if rec else None))
    return cols


def _columns_table4(by_run: dict):
    cols = []
    for tf in (300.0, 600.0, 1800.0):
        rec = by_run.get(f"avftc_tf{tf:g}")
        cols.append((f"t_f = {tf:g} s", published("avftc", tf), rec["metrics"] if rec else None))
    return cols


TABLE3_TITLE = "Table 3. TSMC vs AVFTC at t_f = 600 s"
TABLE4_TITLE = "Table 4. AVFTC at t_f = 300, 600, 1800 s ([D11]: Γ ∝ 600 s / t_f)"


def format_tables(results: dict, style: str = "text") -> str:
    """Both tables of a :func:`reproduce` results dict, in ``style`` (see format_table)."""
    by_run = {r["run"]: r for r in results["runs"]}
    t4 = TABLE4_TITLE if style == "markdown" else TABLE4_TITLE.replace("Γ ∝", "Gamma ~")
    return "\n\n".join([format_table(TABLE3_TITLE, _columns_table3(by_run), style),
                        format_table(t4, _columns_table4(by_run), style)])


# --------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------


CSV_FIELDS = ("run", "controller", "tf", "index", "published", "reproduced", "ratio")


def _write_csv(path: Path, records) -> None:
    rows = [[rec["run"], rec["controller"], f"{rec['tf_s']:g}", key,
             (rec["published"] or {}).get(key), (rec["metrics"] or {}).get(key),
             rec["ratio"][key]] for rec in records for key in METRIC_KEYS]
    write_csv(path, CSV_FIELDS, rows)


def _tables_markdown(results: dict) -> str:
    acc = results["acceptance"]
    lines = [
        "<!-- written by `prox-env reproduce`; do not edit by hand -->",
        "",
        f"Paper: {PAPER_REFERENCE}, doi:{PAPER_DOI}. Paper scenario (docs/model.md §6); "
        "ratio = reproduced / published.",
        "",
        format_tables(results, "markdown"),
        "",
        f"Acceptance (t_f = 600 s): AVFTC beats TSMC on the four tracking indices and is "
        f"within a factor {ACCEPTANCE_FACTOR:g} of every Table 3 index: "
        f"**{'passed' if acc['passed'] else 'FAILED'}**.",
        "",
    ]
    if results.get("bounds"):
        lines += [format_bounds(results["bounds"], "markdown"), ""]
    return "\n".join(lines)


def reproduce(out_dir="results", progress: bool = True, figures: bool = True) -> dict:
    """Run the four paper cases, write tables, results and figures to ``out_dir``.

    Returns the results dict (also written as ``out_dir/results.json``)::

        {"paper": {"reference", "doi"},
         "runs": [{"run", "scenario", "controller", "tf_s", "status", "error", "gamma",
                   "metrics": {METRIC_KEYS}, "published": {...} | None,
                   "ratio": {key: reproduced / published | None},
                   "estimates": {"k1_hat": {"initial", "max", "final", "escaped"}, ...} | None,
                   "estimates_escaped": bool,
                   "boundary_layer": {"epsilon", "first_entry_s", "settled_s", "definition"},
                   "wall_time_s"}, ...],           # RUNS order
         "acceptance": {"factor", "avftc_beats_tsmc": {key: bool},
                        "avftc_within_factor_of_table3": {key: bool}, "passed": bool},
         "bounds": paper_bounds(...),   # effort bounds per t_f (docs/reproduction.md §3)
         "files": {"json", "csv", "tables_md", "figures": [...]},
         "wall_time_s": {"simulate", "figures", "bounds", "total"}}

    ``progress``: one tqdm bar on stderr over all control steps. ``figures``: False
    skips the PNGs (matplotlib is then not imported).
    """
    if figures:  # fail before the runs, not after
        from prox_env.extras import require
        require("matplotlib", "the figures (or pass figures=False, --no-figures)")
    t_start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    records, trajs, scenarios = run_paper_cases(progress=progress)
    t_sim = time.perf_counter() - t_start
    by_run = {r["run"]: r for r in records}

    results = {
        "paper": {"reference": PAPER_REFERENCE, "doi": PAPER_DOI},
        "runs": records,
        "acceptance": _acceptance(by_run),
        "files": {"json": str(out / "results.json"), "csv": str(out / "results.csv"),
                  "tables_md": str(out / "tables.md"), "figures": []},
    }

    t_fig = 0.0
    if figures:
        from .figures import make_figures
        t0 = time.perf_counter()
        results["files"]["figures"] = [str(p) for p in make_figures(
            out, trajs, scenarios["avftc_tf600"])]
        t_fig = time.perf_counter() - t0

    t0 = time.perf_counter()
    results["bounds"] = paper_bounds(trajs, scenarios)
    t_bounds = time.perf_counter() - t0

    _write_csv(out / "results.csv", records)
    write_text(out / "tables.md", _tables_markdown(results))
    results["wall_time_s"] = {"simulate": t_sim, "figures": t_fig, "bounds": t_bounds,
                              "total": time.perf_counter() - t_start}
    results = json_safe(results)
    write_json(out / "results.json", results)
    return results


# --------------------------------------------------------------------------------------
# Effort bounds (docs/reproduction.md §3)
# --------------------------------------------------------------------------------------


def paper_bounds(trajs: dict, scenarios: dict, settings: BoundSettings | None = None) -> list:
    """The effort bounds at each flight time of ``scenarios`` (run id -> Scenario), beside
    the published effort and each run of ``trajs`` (run id -> Trajectory) checked against
    them (:func:`baselines.bounds.run_check`). One entry per t_f, ascending::

        {"tf_s", "bounds": EffortBounds.to_dict(),
         "published": {controller: {"delta_v_mps", "torque_impulse_Nms",
                                    "hold_start_s"}},   # earliest t₁ with T(t₁) <= published
         "runs": {run id: run_check(...)}}
    """
    by_tf: dict[float, list[str]] = {}
    for run, scen in scenarios.items():
        by_tf.setdefault(float(scen.integration.tf), []).append(run)
    out = []
    for tf in sorted(by_tf):
        runs = by_tf[tf]
        b = effort_bounds(scenarios[runs[0]], settings)
        pub = {}
        for name in ("avftc", "tsmc"):
            p = published(name, tf)
            if p is not None:
                pub[name] = {"delta_v_mps": p["delta_v_mps"],
                             "torque_impulse_Nms": p["torque_impulse_Nms"],
                             "hold_start_s": b.hold_start_for(p["torque_impulse_Nms"])}
        checks = {run: run_check(b, trajs[run]) for run in runs if run in trajs}
        out.append({"tf_s": tf, "bounds": b.to_dict(), "published": pub, "runs": checks})
    return out


def _g(v, spec=".4g", missing="—"):
    return missing if v is None else format(v, spec)


def format_bounds(entries: list, style: str = "markdown") -> str:
    """The bounds table: per t_f, the lower bounds beside the published and reproduced effort."""
    header = ["t_f (s)", "B_τ hold 0→t_f (N·m·s)", "C_τ perfect hold (N·m·s)",
              "‖∫τ_d dt‖ body (N·m·s)", "published ∫‖τ‖ (N·m·s)", "published: earliest hold start t₁* (s)",
              "reproduced ∫‖τ‖ (N·m·s)", "Δv bound (m/s)", "published Δv (m/s)",
              "reproduced Δv (m/s)"]
    rows = []
    for e in entries:
        b = e["bounds"]
        for run, chk in e["runs"].items() or [(None, None)]:
            ctrl = run.split("_")[0] if run else None
            pub = e["published"].get(ctrl, {}) if ctrl else {}
            rows.append([f"{e['tf_s']:g}" + (f" ({ctrl.upper()})" if ctrl else ""),
                         _g(b["torque_hold_bound_Nms"]), _g(b["torque_hold_cost_Nms"]),
                         _g(b["disturbance_torque_impulse_Nms"]),
                         _g(pub.get("torque_impulse_Nms")),
                         _g(pub.get("hold_start_s"), "g", "never" if pub else "—"),
                         _g(chk["torque_total_Nms"] if chk else None),
                         _g(b["delta_v_bound_mps"]), _g(pub.get("delta_v_mps")),
                         _g(chk["delta_v_mps"] if chk else None)])
    if style == "markdown":
        table = markdown_table(header, rows, align=["l"] + ["r"] * (len(header) - 1),
                               title="Effort bounds (docs/reproduction.md §3)")
        curve = [[f"{e['tf_s']:g}", f"{c['t1_s']:g}", _g(c["hold_bound_Nms"]),
                  _g(c["slew_bound_Nms"], missing="∞"), _g(c["total_bound_Nms"], missing="∞"),
                  _g(c["hold_cost_Nms"]),
                  f"{math.degrees(c['turn_angle_rad']):.1f}"]
                 for e in entries for c in e["bounds"]["torque_curve"]]
        return table + "\n\n" + markdown_table(
            ["t_f (s)", "hold from t₁ (s)", "B_τ(t₁)", "B_s(t₁)", "T(t₁) = B_s + B_τ",
             "C_τ(t₁)", "φ(t₁) (deg)"], curve, align=["r"] * 7,
            title="Torque bounds of a run that holds the target from t₁ on (N·m·s; ∞: it "
                  "starts 120° away, so it cannot hold from t = 0)")
    ascii_header = ["tf (s)", "B_tau hold", "C_tau hold", "|int tau_d|", "pub int|tau|",
                    "pub t1*", "rep int|tau|", "dv bound", "pub dv", "rep dv"]
    widths = [max(len(r[i]) for r in [ascii_header] + rows) for i in range(len(ascii_header))]
    lines = ["Effort bounds (N m s, m/s): hold bound B_tau over [0, tf], perfect-hold cost, "
             "|int tau_d dt|; t1* = earliest hold start the published torque allows"]
    for r in [ascii_header] + rows:
        lines.append("  ".join(c.rjust(w) for c, w in zip(r, widths)))
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# Readings (docs/reproduction.md §2) and the sensitivity sweep (§4)
# --------------------------------------------------------------------------------------


def closeness(by_run: dict) -> dict:
    """Geometric-mean factor exp(mean |log ratio|) of the reproduced over the published
    indices: ``overall`` (Table 3 and Table 4, 24 cells, Table 4's 600 s column counted once
    as Table 3's AVFTC), ``table3`` (12 cells), ``table4`` (18 cells). 1 is a perfect match.
    None for a table with a missing or diverged run."""
    def gm(runs):
        logs = []
        for run in runs:
            rec = by_run.get(run)
            if rec is None or rec["metrics"] is None:
                return None
            logs += [abs(math.log(rec["ratio"][k])) for k in METRIC_KEYS]
        return math.exp(sum(logs) / len(logs))

    return {"overall": gm(tuple(dict.fromkeys(TABLE3_RUNS + TABLE4_RUNS))),
            "table3": gm(TABLE3_RUNS), "table4": gm(TABLE4_RUNS)}


def ordering(by_run: dict) -> dict | None:
    """Per index, whether AVFTC ends below TSMC at 600 s (``avftc_below_tsmc``), the paper's
    ordering, and how many of the six match it; None without both 600 s runs."""
    a, t = by_run.get("avftc_tf600"), by_run.get("tsmc_tf600")
    if not (a and t and a["metrics"] and t["metrics"]):
        return None
    below = {k: a["metrics"][k] < t["metrics"][k] for k in METRIC_KEYS}
    paper = {k: PUBLISHED_TABLE3["avftc"][k] < PUBLISHED_TABLE3["tsmc"][k] for k in METRIC_KEYS}
    return {"avftc_below_tsmc": below, "paper": paper,
            "matches": sum(below[k] == paper[k] for k in METRIC_KEYS)}


class RunCache:
    """Closed-loop runs keyed by what they depend on: the scenario (its name aside), the
    controller and its settings after the [D11] schedule. A reading that changes only TSMC
    reuses AVFTC's runs of the defaults, and so on; ``hits`` and ``misses`` count."""

    def __init__(self):
        self._runs: dict[str, tuple] = {}
        self.hits = self.misses = 0

    @staticmethod
    def key(spec: RunSpec, scenario, controller) -> str:
        """What decides a run's result: the scenario (less its name and controllers), the
        controller and its resolved settings."""
        d = scenario.to_dict()
        d.pop("name", None)
        d.pop("controllers", None)
        return json.dumps({"scenario": d, "controller": spec.controller,
                           "gains": to_plain(controller.gains)}, sort_keys=True, default=str)

    def run(self, spec: RunSpec, scenario) -> tuple[dict, object]:
        """(record, trajectory or None) of ``spec`` on ``scenario``."""
        controller = make_controller(spec.controller, scenario)
        key = self.key(spec, scenario, controller)
        if key in self._runs:
            self.hits += 1
            record, traj = self._runs[key]
            return {**record, "scenario": scenario.name, "cached": True}, traj
        self.misses += 1
        error, traj = None, None
        t0 = time.perf_counter()
        try:
            traj = simulate(scenario, controller)
        except ControllerDiverged as exc:
            error = str(exc)
        record = _run_record(spec, scenario, controller.gains, traj, error,
                             time.perf_counter() - t0)
        record["cached"] = False
        self._runs[key] = (record, traj)
        return record, traj


def _reading_record(reading, records) -> dict:
    by_run = {r["run"]: r for r in records}
    return {"name": reading.name, "title": reading.title, "cites": reading.cites,
            "contradicts": reading.contradicts, "consistent": reading.consistent,
            "overrides": {k: v for k, v in reading.overrides},
            "runs": [{k: r[k] for k in ("run", "controller", "tf_s", "status", "error",
                                        "metrics", "published", "ratio", "boundary_layer",
                                        "cached")} for r in records],
            "diverged": [r["run"] for r in records if r["status"] != "ok"],
            "closeness": closeness(by_run), "ordering": ordering(by_run)}


def _eligible(rec: dict, paper: dict) -> bool:
    """A reading that contradicts nothing printed, has no diverged run, and lowers the
    closeness factor of the whole and of both tables below the defaults'."""
    c, p = rec["closeness"], paper["closeness"]
    return bool(rec["consistent"] and not rec["diverged"] and rec["name"] != "paper"
                and all(c[k] is not None and p[k] is not None and c[k] < p[k]
                        for k in ("overall", "table3", "table4")))


def sensitivity_sweep(settings: SensitivitySettings | None = None, runs=RUNS, cache=None,
                      progress=None) -> list:
    """Logarithmic sensitivities of every index of ``runs`` (module docstring of
    :class:`baselines.readings.SensitivitySettings`). One row per (parameter, run, index)::

        {"parameter", "run", "index", "minus", "plus", "p_minus", "p_plus", "sensitivity"}

    ``p_*`` is the parameter's relative value (1 ± h), or for ``reaching_time`` the measured
    reaching times (s) of the two runs.
    """
    settings = settings or SensitivitySettings()
    cache = cache or RunCache()
    rows = []
    for spec in runs:
        base = load_scenario(spec.scenario)
        for name, (step_field, _) in SENSITIVITY_PARAMETERS.items():
            h = getattr(settings, step_field)
            results = []
            for f in (1.0 - h, 1.0 + h):
                scen = check_scenario(apply_overrides(base, scaled_overrides(base, name, f)))
                rec, _ = cache.run(spec, scen)
                results.append(rec)
                if progress is not None:
                    progress()
            lo, hi = results
            if name == "reaching_time":
                p_lo = lo["boundary_layer"]["first_entry_s"]
                p_hi = hi["boundary_layer"]["first_entry_s"]
            else:
                p_lo, p_hi = 1.0 - h, 1.0 + h
            for k in METRIC_KEYS:
                m_lo = (lo["metrics"] or {}).get(k)
                m_hi = (hi["metrics"] or {}).get(k)
                rows.append({"parameter": name, "run": spec.run, "index": k,
                             "minus": m_lo, "plus": m_hi, "p_minus": p_lo, "p_plus": p_hi,
                             "sensitivity": log_sensitivity(m_lo, m_hi, p_lo, p_hi)})
    return rows


def _readings_list(names, combine_pairs: bool):
    singles = [load_reading(n) for n in (names or packaged_readings())]
    seen, uniq = set(), []
    for r in singles:
        if r.name not in seen:
            seen.add(r.name)
            uniq.append(r)
    readings, skipped = [PAPER_READING] + uniq, []
    if combine_pairs:
        for i, a in enumerate(uniq):
            for b in uniq[i + 1:]:
                clash = conflicts(a, b)
                if clash:
                    skipped.append({"pair": f"{a.name}+{b.name}", "conflict": clash})
                else:
                    readings.append(combine(a, b))
    return readings, skipped


def reproduce_readings(out_dir="results", names=None, *, combine_pairs: bool = False,
                       sensitivity: bool = True, progress: bool = True, runs=RUNS,
                       sensitivity_settings: SensitivitySettings | None = None,
                       bounds: bool = True) -> dict:
    """The paper cases under each reading (docs/reproduction.md §2), written to ``out_dir``
    as ``readings.json``, ``readings.csv`` and ``readings.md`` (and ``sensitivity.csv``).

    ``names``: packaged reading names or ``.yaml`` paths (None or empty: every packaged
    reading); the defaults (``paper``) always come first. ``combine_pairs``: also every pair
    of them that does not set the same field. ``sensitivity``: the sweep of
    :func:`sensitivity_sweep` on the defaults. ``runs``: the paper cases (default all four).
    ``bounds``: the effort bounds of the defaults (:func:`paper_bounds`).
    Returns the results dict (also ``readings.json``)::

        {"paper", "readings": [{"name", "title", "cites", "contradicts", "consistent",
                                "overrides", "runs": [...], "diverged": [run ids],
                                "closeness": {"overall", "table3", "table4"},
                                "ordering": {...} | None, "eligible_default": bool}, ...],
         "skipped_pairs": [{"pair", "conflict"}], "eligible_default": [names],
         "sensitivity": [rows] | None, "bounds": [...] | None,
         "cache": {"runs", "reused"}, "files": {...},
         "wall_time_s": {"readings", "sensitivity", "bounds", "total"}}
    """
    t_start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    readings, skipped = _readings_list(names, combine_pairs)
    settings = sensitivity_settings or SensitivitySettings()
    n_sweep = 2 * len(SENSITIVITY_PARAMETERS) * len(runs) if sensitivity else 0
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(readings) * len(runs) + n_sweep, unit="run", file=sys.stderr,
                   desc="readings", dynamic_ncols=True)
    cache = RunCache()
    base = {spec.run: load_scenario(spec.scenario) for spec in runs}
    recs, default_trajs = [], {}
    try:
        for reading in readings:
            if bar is not None:
                bar.set_postfix_str(reading.name[:40])
            records = []
            for spec in runs:
                scen = apply_reading(base[spec.run], reading) if reading.overrides else base[spec.run]
                rec, traj = cache.run(spec, scen)
                records.append(rec)
                if reading is PAPER_READING and traj is not None:
                    default_trajs[spec.run] = traj
                if bar is not None:
                    bar.update(1)
            recs.append(_reading_record(reading, records))
        t_read = time.perf_counter() - t_start
        t0 = time.perf_counter()
        sweep = (sensitivity_sweep(settings, runs, cache,
                                   progress=(lambda: bar.update(1)) if bar else None)
                 if sensitivity else None)
        t_sens = time.perf_counter() - t0
    finally:
        if bar is not None:
            bar.close()
    t0 = time.perf_counter()
    bound_entries = paper_bounds(default_trajs, base) if bounds else None
    t_bounds = time.perf_counter() - t0
    paper = recs[0]
    for rec in recs:
        rec["eligible_default"] = _eligible(rec, paper)
    results = {
        "paper": {"reference": PAPER_REFERENCE, "doi": PAPER_DOI},
        "readings": recs, "skipped_pairs": skipped,
        "eligible_default": [r["name"] for r in recs if r["eligible_default"]],
        "sensitivity": sweep,
        "sensitivity_settings": dataclasses.asdict(settings),
        "bounds": bound_entries,
        "cache": {"runs": cache.misses, "reused": cache.hits},
        "files": {"json": str(out / "readings.json"), "csv": str(out / "readings.csv"),
                  "md": str(out / "readings.md")},
    }
    if sweep is not None:
        results["files"]["sensitivity_csv"] = str(out / "sensitivity.csv")
    results["wall_time_s"] = {"readings": t_read, "sensitivity": t_sens, "bounds": t_bounds,
                              "total": time.perf_counter() - t_start}
    results = json_safe(results)
    _write_readings_files(out, results)
    return results


READINGS_CSV_FIELDS = ("reading", "consistent", "run", "controller", "tf", "index",
                       "published", "reproduced", "ratio")
SENSITIVITY_CSV_FIELDS = ("parameter", "run", "index", "minus", "plus", "p_minus", "p_plus",
                          "sensitivity")


def _write_readings_files(out: Path, results: dict) -> None:
    rows = []
    for rec in results["readings"]:
        for run in rec["runs"]:
            for k in METRIC_KEYS:
                rows.append([rec["name"], rec["consistent"], run["run"], run["controller"],
                             f"{run['tf_s']:g}", k, (run["published"] or {}).get(k),
                             (run["metrics"] or {}).get(k), run["ratio"][k]])
    write_csv(out / "readings.csv", READINGS_CSV_FIELDS, rows)
    if results["sensitivity"] is not None:
        write_csv(out / "sensitivity.csv", SENSITIVITY_CSV_FIELDS,
                  [[r[f] for f in SENSITIVITY_CSV_FIELDS] for r in results["sensitivity"]])
    write_text(out / "readings.md", format_readings(results))
    write_json(out / "readings.json", results)


_SHORT = {"att_err_deg": "‖Θ̃‖", "pos_err_m": "‖a‖", "vel_err_mps": "‖t‖",
          "angvel_err_radps": "‖ω‖", "delta_v_mps": "Δv", "torque_impulse_Nms": "∫‖τ‖"}


def format_readings(results: dict) -> str:
    """readings.md: the summary, the ratios per reading and run, the orderings, the
    sensitivities and the bounds."""
    recs = results["readings"]
    lines = ["<!-- written by `prox-env reproduce --readings`; do not edit by hand -->", "",
             f"Paper: {PAPER_REFERENCE}, doi:{PAPER_DOI}. Each reading is a scenario overlay "
             "of configs/readings/ applied to the paper cases (docs/reproduction.md). "
             "Closeness = exp(mean |log(reproduced / published)|) over the cells of a table "
             "(1 = exact); order = how many of the six Table 3 indices keep the paper's "
             "AVFTC < TSMC.", ""]
    summary = []
    for r in recs:
        c, o = r["closeness"], r["ordering"]
        summary.append([r["name"], "yes" if r["consistent"] else "no",
                        _g(c["overall"], ".3f"), _g(c["table3"], ".3f"), _g(c["table4"], ".3f"),
                        "—" if o is None else f"{o['matches']}/6",
                        ", ".join(r["diverged"]) or "—",
                        "**yes**" if r["eligible_default"] else ""])
    lines += [markdown_table(["reading", "consistent with the text", "closeness (all)",
                              "Table 3", "Table 4", "order", "diverged", "eligible default"],
                             summary, align=["l", "c", "r", "r", "r", "r", "l", "c"],
                             title="Summary"), ""]
    ratio_rows = []
    for r in recs:
        for run in r["runs"]:
            ratio_rows.append([r["name"], run["run"]] + [_g(run["ratio"][k], ".2f")
                                                         for k in METRIC_KEYS])
    lines += [markdown_table(["reading", "run"] + [_SHORT[k] for k in METRIC_KEYS], ratio_rows,
                             align=["l", "l"] + ["r"] * 6,
                             title="Ratio reproduced / published, per index"), ""]
    val_rows = []
    for r in recs:
        for run in r["runs"]:
            val_rows.append([r["name"], run["run"]] + [_g((run["metrics"] or {}).get(k))
                                                       for k in METRIC_KEYS])
    lines += [markdown_table(["reading", "run"] + [_SHORT[k] for k in METRIC_KEYS], val_rows,
                             align=["l", "l"] + ["r"] * 6, title="Reproduced values"), ""]
    ord_rows = []
    for r in recs:
        o = r["ordering"]
        if o is not None:
            ord_rows.append([r["name"]] + ["A<T" if o["avftc_below_tsmc"][k] else "T<A"
                                           for k in METRIC_KEYS])
    if ord_rows:
        paper_row = ["(published)"] + ["A<T" if PUBLISHED_TABLE3["avftc"][k]
                                       < PUBLISHED_TABLE3["tsmc"][k] else "T<A"
                                       for k in METRIC_KEYS]
        lines += [markdown_table(["reading"] + [_SHORT[k] for k in METRIC_KEYS],
                                 [paper_row] + ord_rows, align=["l"] + ["c"] * 6,
                                 title="AVFTC vs TSMC at t_f = 600 s, per index"), ""]
    if results["skipped_pairs"]:
        lines += ["Pairs not combined (both set the same field): "
                  + "; ".join(f"{p['pair']} ({', '.join(p['conflict'])})"
                              for p in results["skipped_pairs"]) + ".", ""]
    if results["sensitivity"]:
        params = list(dict.fromkeys(r["parameter"] for r in results["sensitivity"]))
        table: dict[tuple, dict] = {}
        for row in results["sensitivity"]:
            table.setdefault((row["run"], row["index"]), {})[row["parameter"]] = row["sensitivity"]
        sens_rows = [[run, _SHORT[k]] + [_g(v.get(p), "+.2f") for p in params]
                     for (run, k), v in table.items()]
        labels = [SENSITIVITY_PARAMETERS[p][1] for p in params]
        lines += [markdown_table(["run", "index"] + labels, sens_rows,
                                 align=["l", "l"] + ["r"] * len(params),
                                 title="Logarithmic sensitivities d log(index) / d log(parameter) "
                                       "of the defaults"), ""]
    if results["bounds"]:
        lines += [format_bounds(results["bounds"], "markdown"), ""]
    elig = results["eligible_default"]
    lines += [f"Readings eligible to become the default (consistent with the text, no run "
              f"diverged, closer on the whole and on both tables): "
              f"{', '.join(elig) if elig else 'none'}.", ""]
    return "\n".join(lines)
