"""Reproduce the paper's Tables 3-4 and Figs. 2-6 on the paper scenario (docs/model.md §6-7).

    prox-env reproduce --out results          # command line
    results = reproduce("results")            # Python; returns the results dict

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
``estimate_limit`` stops with :class:`prox_env.control.ControllerDiverged`; the
run is then recorded with ``status = "diverged"``, the message, no metrics, and
``escaped = True`` (never NaN in the outputs).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prox_env.config import load_scenario
from prox_env.report import json_safe, markdown_table, write_csv, write_json
from prox_env.control import ControllerDiverged
from prox_env.scoring import METRIC_KEYS
from prox_env.sim import simulate

from . import make_controller
from .paper import INDEX_LABELS, PAPER_DOI, PAPER_REFERENCE, published

__all__ = ["RunSpec", "RUNS", "TRACKING_KEYS", "ACCEPTANCE_FACTOR", "reproduce",
           "run_paper_cases", "boundary_layer_times", "format_table", "format_tables",
           "ratio"]

#: The four tracking indices (the last two rows of the tables are control effort).
TRACKING_KEYS = METRIC_KEYS[:4]
#: The issue's acceptance band: AVFTC at 600 s within this factor of every Table 3 index.
ACCEPTANCE_FACTOR = 4.0
#: Diagnostics names of the AVFTC adaptive estimates (Eq. 55).
ESTIMATE_KEYS = ("k1_hat", "k2_hat", "c1_hat", "c2_hat")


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


def run_paper_cases(progress: bool = True, runs=RUNS):
    """Simulate ``runs``; returns ([run records], {run id: Trajectory}, {run id: Scenario}).

    With ``progress``, one tqdm bar (stderr) counts the control steps of all runs.
    """
    scenarios = {spec.run: load_scenario(spec.scenario) for spec in runs}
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
         "files": {"json", "csv", "tables_md", "figures": [...]},
         "wall_time_s": {"simulate", "figures", "total"}}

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

    _write_csv(out / "results.csv", records)
    (out / "tables.md").write_text(_tables_markdown(results), encoding="utf-8")
    results["wall_time_s"] = {"simulate": t_sim, "figures": t_fig,
                              "total": time.perf_counter() - t_start}
    results = json_safe(results)
    write_json(out / "results.json", results)
    return results
