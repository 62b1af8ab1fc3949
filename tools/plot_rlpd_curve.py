"""The learning curve of issue 17 item 2: RLPD from the behaviour clone beside SAC from
scratch on the same env (the guidance env with the capture phase as one option step),
from the runs' ``eval/evaluations.npz`` (selection seeds 1,000,000-1,000,009) and, for the
wall-time axis, the time stamps of their TensorBoard ``eval/mean_reward`` scalars.

    python tools/plot_rlpd_curve.py --run RLPD=runs/rlpd_approach --run SAC=runs/sac_guidance \
        --out agents/models/rlpd/learning_curve.png

    python tools/plot_rlpd_curve.py --run RLPD=runs/rlpd_v2 --run SAC=runs/sac_guidance_v2 \
        --level "the clone (bcg12)=-1081.4,1.0" --title "..." --out learning_curve.png

Prints each run's evaluations (steps, wall minutes, mean return, successes) as it plots
them. A run without evaluations is reported and left out. ``--level LABEL=RETURN[,SUCCESS]``
draws a horizontal reference (e.g. the starting clone's selection return and success
fraction) on the return and success panels.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def evaluations(run: Path) -> dict | None:
    """timesteps, mean return, success fraction (NaN without is_success) of a run's
    evaluations, and wall minutes since its first logged scalar (NaN if unknown)."""
    path = run / "eval" / "evaluations.npz"
    if not path.is_file():
        return None
    with np.load(path) as data:
        steps = np.asarray(data["timesteps"], dtype=np.int64)
        ret = np.asarray(data["results"], dtype=np.float64).mean(axis=1)
        succ = (np.asarray(data["successes"], dtype=np.float64).mean(axis=1)
                if "successes" in data.files and data["successes"].size else
                np.full(len(steps), np.nan))
    return {"steps": steps, "return": ret, "success": succ, "wall_min": _wall_minutes(run, steps)}


def _wall_minutes(run: Path, steps: np.ndarray) -> np.ndarray:
    """Minutes from the run's first TensorBoard event to each evaluation (by its step)."""
    out = np.full(len(steps), np.nan)
    try:
        from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    except ImportError:
        return out
    stamps, start = {}, None
    for events in sorted((run / "tb").glob("*/events.out.tfevents.*")):
        acc = EventAccumulator(str(events), size_guidance={"scalars": 0})
        acc.Reload()
        tags = acc.Tags().get("scalars", [])
        for tag in tags:
            for ev in acc.Scalars(tag):
                start = ev.wall_time if start is None else min(start, ev.wall_time)
        if "eval/mean_reward" in tags:
            for ev in acc.Scalars("eval/mean_reward"):
                stamps[int(ev.step)] = ev.wall_time
    for i, s in enumerate(steps):
        if int(s) in stamps and start is not None:
            out[i] = (stamps[int(s)] - start) / 60.0
    return out


def main(argv=None) -> int:
    """Plot the runs named by --run LABEL=DIR into --out."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="append", required=True, metavar="LABEL=DIR")
    parser.add_argument("--out", required=True, type=Path)
    parser.add_argument("--title", default="ProxOpsGuidance-v1, capture as one option step; "
                                           "selection seeds 1,000,000-1,000,009")
    parser.add_argument("--level", action="append", default=[],
                        metavar="LABEL=RETURN[,SUCCESS]",
                        help="a horizontal reference line (return, success fraction in [0, 1])")
    args = parser.parse_args(argv)
    levels = []
    for item in args.level:
        label, sep, values = item.partition("=")
        try:
            nums = [float(v) for v in values.split(",")]
        except ValueError:
            nums = []
        if not sep or not label or not 1 <= len(nums) <= 2 or not all(np.isfinite(nums)) \
                or (len(nums) == 2 and not 0.0 <= nums[1] <= 1.0):
            print(f"--level must be LABEL=RETURN[,SUCCESS] (success in [0, 1]), got {item!r}",
                  file=sys.stderr)
            return 2
        levels.append((label, nums))
    runs = []
    for item in args.run:
        label, sep, folder = item.partition("=")
        if not sep or not label or not folder:
            print(f"--run must be LABEL=DIR, got {item!r}", file=sys.stderr)
            return 2
        ev = evaluations(Path(folder))
        if ev is None:
            print(f"{label}: no evaluations in {folder}/eval/evaluations.npz (left out)")
            continue
        print(f"{label} ({folder}):")
        for s, w, r, p in zip(ev["steps"], ev["wall_min"], ev["return"], ev["success"]):
            print(f"  {s:>8,} steps  {w:6.1f} min  return {r:10.1f}  success {p:4.0%}")
        runs.append((label, ev))
    if not runs:
        print("no run has evaluations", file=sys.stderr)
        return 1
    from prox_env.agents.plots import _pyplot
    from prox_env.files import save_figure
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), dpi=120)
    for label, ev in runs:
        axes[0].plot(ev["steps"], ev["return"], marker=".", label=label)
        axes[1].plot(ev["steps"], 100 * ev["success"], marker=".", label=label)
        axes[2].plot(ev["wall_min"], ev["return"], marker=".", label=label)
    for label, nums in levels:
        axes[0].axhline(nums[0], color="grey", linestyle="--", linewidth=1, label=label)
        if len(nums) == 2:
            axes[1].axhline(100 * nums[1], color="grey", linestyle="--", linewidth=1,
                            label=label)
    axes[0].set_ylabel("selection return (training reward)")
    axes[1].set_ylabel("selection success (%)")
    axes[2].set_ylabel("selection return (training reward)")
    for ax, xl in zip(axes, ("environment steps (approach decisions)",
                             "environment steps (approach decisions)",
                             "wall time (min, shared 2-core machine)")):
        ax.set_xlabel(xl)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(args.title, fontsize=10)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, args.out)
    plt.close(fig)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
