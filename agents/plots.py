"""Figures of the agents: training curves, paper-case histories, index box plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from prox_env.files import save_figure
from prox_env.task.scoring import METRIC_KEYS, METRIC_LABELS


def _pyplot():
    from prox_env.extras import require
    matplotlib = require("matplotlib", "the plots (or pass --no-plots)")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_training_curve(evaluations_npz, out_png, title: str = "") -> bool:
    """Mean evaluation return vs timesteps from EvalCallback's evaluations.npz."""
    path = Path(evaluations_npz)
    if not path.is_file():
        return False
    data = np.load(path)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=120)
    ax.plot(data["timesteps"], data["results"].mean(axis=1), marker=".")
    ax.set_xlabel("timesteps")
    ax.set_ylabel("evaluation return\n(training reward, incl. shaping)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out_png)
    plt.close(fig)
    return True


def plot_histories(raw_paper: dict, out_png, title: str = "Paper case (ProxOpsPaper-v0)") -> None:
    """‖a‖, ‖Θ̃‖ and control effort of each policy's first episode, overlaid."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), dpi=120, sharex=True)
    panels = (("pos_err_m", "‖a‖ (m)", True), ("att_err_deg", "‖Θ̃‖ (deg)", True),
              ("force_norm", "‖φ_c‖ applied (N)", False),
              ("torque_norm", "‖τ_c‖ applied (N·m)", False))
    for ax, (key, label, log) in zip(axes.ravel(), panels):
        for name, results in raw_paper.items():
            h = results[0].history
            ax.plot(h["t"], h[key], label=name, lw=1)
        ax.set_ylabel(label)
        if log:
            ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, out_png)
    plt.close(fig)


def plot_box(raw_random: dict, out_png) -> None:
    """Box plots of the six indices over the randomised episodes, one box per policy."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), dpi=120)
    names = list(raw_random)
    for ax, key in zip(axes.ravel(), METRIC_KEYS):
        data = [[r.metrics[key] for r in raw_random[n]] for n in names]
        ax.boxplot(data, tick_labels=names, showfliers=True)
        ax.set_title(f"{METRIC_LABELS[key][1]} ({METRIC_LABELS[key][2]})", fontsize=10)
        if key in ("att_err_deg", "pos_err_m", "vel_err_mps", "angvel_err_radps"):
            ax.set_yscale("log")
        ax.tick_params(axis="x", labelrotation=30, labelsize=8)
        ax.grid(alpha=0.3, axis="y")
    n_ep = len(next(iter(raw_random.values()))) if raw_random else 0
    fig.suptitle(f"Randomised episodes ({n_ep} fixed seeds)")
    fig.tight_layout()
    save_figure(fig, out_png)
    plt.close(fig)


#: Markers of the dominance plot's policies, one per ten (matplotlib's ten colours repeat).
DOMINANCE_MARKERS = ("D", "s", "^", "v")


def plot_dominance(raw: dict, out_png, reference: str = "avftc",
                   title: str = "Final position error against Δv (randomised episodes)") -> bool:
    """Every policy as a cloud of episodes (Δv, final ‖a‖) with its median marked, and
    the region that dominates ``reference`` (less Δv AND a smaller error than its
    medians) shaded: a point there beats the classical controller on both at once.
    With the yardstick (the episodes' ``fuel``, :mod:`.yardstick`), the optimum: each
    episode's Δv* (a feasible plan's Δv, an upper bound of the optimum) as a tick on the
    Δv axis, their median as a solid line and the median relaxation bound Δv_lower as a
    dotted one, so the headroom left of every cloud shows at a glance."""
    if reference not in raw:
        return False
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10.0, 5.0), dpi=120)
    ref = raw[reference]
    ref_dv = float(np.median([r.metrics["delta_v_mps"] for r in ref]))
    ref_pos = float(np.median([r.metrics["pos_err_m"] for r in ref]))
    lowest = ref_pos
    for i, (name, results) in enumerate(raw.items()):
        dv = np.array([r.metrics["delta_v_mps"] for r in results])
        pos = np.array([r.metrics["pos_err_m"] for r in results])
        if np.isfinite(pos).any():
            lowest = min(lowest, float(np.nanmin(pos)))
        # ten colours, then the next ten policies with the same colours and another marker
        colour, marker = f"C{i % 10}", DOMINANCE_MARKERS[(i // 10) % len(DOMINANCE_MARKERS)]
        ax.scatter(dv, pos, s=8, alpha=0.35, color=colour)
        ax.scatter([np.median(dv)], [np.median(pos)], s=90, marker=marker, color=colour,
                   edgecolor="k", zorder=5, label=f"{name} (median)")
    ax.set_yscale("log")
    ax.fill_between([0.0, ref_dv], [1e-6, 1e-6], [ref_pos, ref_pos], color="tab:green",
                    alpha=0.12, label=f"dominates {reference}: less Δv and a smaller error")
    ax.axvline(ref_dv, color="tab:green", lw=0.8, ls="--")
    ax.axhline(ref_pos, color="tab:green", lw=0.8, ls="--")
    _draw_optimum(ax, ref)
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=max(lowest / 3.0, 1e-6))
    ax.set_xlabel("Δv (m/s)")
    ax.set_ylabel("final position error ‖a(t_f)‖ (m)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside: no cloud hidden
    fig.tight_layout()
    save_figure(fig, out_png)
    plt.close(fig)
    return True


def _draw_optimum(ax, results) -> bool:
    """The yardstick of ``results``' episodes on the dominance plot (:func:`plot_dominance`);
    False (nothing drawn) when the episodes have none."""
    star = np.array([r.fuel.get("delta_v_star_mps", np.nan) for r in results], dtype=float)
    lower = np.array([r.fuel.get("delta_v_lower_mps", np.nan) for r in results], dtype=float)
    star, lower = star[np.isfinite(star)], lower[np.isfinite(lower)]
    if not star.size:
        return False
    ax.scatter(star, np.full(star.size, 0.02), transform=ax.get_xaxis_transform(), marker="|",
               s=120, color="k", alpha=0.5, clip_on=False,
               label=f"optimum: each episode's Δv* ({star.size}, a feasible plan)")
    ax.axvline(float(np.median(star)), color="k", lw=1.4,
               label=f"median Δv* = {np.median(star):.2f} m/s (upper bound of the optimum)")
    if lower.size:
        ax.axvline(float(np.median(lower)), color="k", lw=1.0, ls=":",
                   label=f"median Δv_lower = {np.median(lower):.2f} m/s (relaxation bound)")
    return True
