"""Figures 2-6 of the paper, redrawn from :class:`prox_env.task.sim.Trajectory` objects.

    paths = make_figures("results", {"avftc_tf600": traj_a, "tsmc_tf600": traj_t}, scenario)

=================================  ===================================================
file                               content (t_f = 600 s)
=================================  ===================================================
``fig2_translational_errors.png``  ‖a‖ = ‖X − p_f‖ (m), ‖t‖ = ‖ν̃‖ (m/s); TSMC and AVFTC
``fig3_rotational_errors.png``     ‖Θ̃‖ (deg), ‖ω‖ = ‖ω̃‖ (rad/s); TSMC and AVFTC
``fig4_adaptive_estimates.png``    ĉ₁, ĉ₂, k̂₁, k̂₂ of AVFTC (Eq. 55)
``fig5_control.png``               AVFTC applied τ_c, φ_c components with ±τ_max, ±φ_max;
                                   ‖τ_c‖, ‖φ_c‖ of both controllers
``fig6_relative_trajectory.png``   X(t) = R0ᵀ(b − b0) in leader axes, follower body axes
                                   (columns of Q = R0ᵀR) at t = 0, 60, 150, 300, 600 s
=================================  ===================================================

The errors come from :func:`prox_env.task.scoring.tracking_errors`, row by row (the one
source of truth for the metrics). Matplotlib is imported lazily and drives the Agg
canvas directly (no pyplot, no global backend switch). Missing trajectories
(e.g. a run that diverged) are left out of the plots.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from prox_env.envs.render import cube_around
from prox_env.task.scoring import tracking_errors

__all__ = ["FIGURE_FILES", "error_histories", "relative_configuration", "make_figures"]

FIGURE_FILES = ("fig2_translational_errors.png", "fig3_rotational_errors.png",
                "fig4_adaptive_estimates.png", "fig5_control.png",
                "fig6_relative_trajectory.png")
#: Times (s) at which Fig. 6 draws the follower's body axes.
AXES_TIMES = (0.0, 60.0, 150.0, 300.0, 600.0)
DPI = 110
STYLE = {"avftc": dict(color="C0", lw=1.3, ls="-", label="AVFTC"),
         "tsmc": dict(color="C3", lw=1.2, ls="--", label="TSMC")}
AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")
#: Fig. 6 draws the trajectories in grey tones so that the RGB body axes stand out.
FIG6_LINES = {"avftc": dict(color="k"), "tsmc": dict(color="0.55")}


def error_histories(traj) -> dict:
    """Tracking errors at every control step, each (n,): ``att_deg`` ‖Θ̃‖ (deg),
    ``pos_m`` ‖a‖ (m), ``vel_mps`` ‖t‖ (m/s), ``rate_radps`` ‖ω‖ (rad/s)."""
    eta, xi = np.ascontiguousarray(traj.eta, float), np.ascontiguousarray(traj.xi_rel, float)
    out = np.empty((len(eta), 4))
    for k in range(len(eta)):
        out[k] = tracking_errors(eta[k], xi[k])
    return dict(zip(("att_deg", "pos_m", "vel_mps", "rate_radps"), out.T))


def relative_configuration(traj):
    """(X (n, 3) m, Q (n, 3, 3)): follower position and attitude in leader axes,
    X = R0ᵀ(b − b0), Q = R0ᵀ R."""
    R0t = np.swapaxes(traj.leader_R, 1, 2)
    X = np.einsum("nij,nj->ni", R0t, traj.follower_b - traj.leader_b)
    Q = R0t @ traj.follower_R
    return X, Q


def _new_figure(figsize):
    from prox_env.extras import require
    require("matplotlib", "the figures")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path: Path) -> Path:
    from prox_env.files import save_figure
    save_figure(fig, path, dpi=DPI)
    return path


def _positive(y):
    """Zero/negative values masked for a log axis."""
    y = np.asarray(y, dtype=float)
    return np.where(y > 0, y, np.nan)


def _error_figure(path, runs, keys, ylabels, titles, suptitle):
    fig = _new_figure((10.5, 4.0))
    axes = fig.subplots(1, 2)
    for ax, key, ylabel, title in zip(axes, keys, ylabels, titles):
        for name, (traj, err) in runs.items():
            ax.semilogy(traj.t, _positive(err[key]), **STYLE[name])
        ax.set_xlabel("time t (s)")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="major", alpha=0.4)
        ax.grid(True, which="minor", alpha=0.12)
        if runs:
            ax.set_xlim(0, max(traj.t[-1] for traj, _ in runs.values()))
        ax.legend()
    fig.suptitle(suptitle)
    return _save(fig, path)


def _fig4(path, traj):
    fig = _new_figure((10.5, 6.0))
    axes = fig.subplots(2, 2, sharex=True)
    panels = (("c1_hat", r"$\hat c_1$"), ("c2_hat", r"$\hat c_2$"),
              ("k1_hat", r"$\hat k_1$"), ("k2_hat", r"$\hat k_2$"))
    for ax, (key, label) in zip(axes.flat, panels):
        if traj is not None and key in traj.diagnostics:
            ax.plot(traj.t, traj.diagnostics[key], color="C0", lw=1.3)
            ax.set_xlim(0, traj.t[-1])
        ax.set_ylabel(f"{label} (-)")
        ax.set_title(f"{label}, Eq. 55", fontsize=10)
        ax.grid(True, alpha=0.4)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useOffset=False)
    for ax in axes[1]:
        ax.set_xlabel("time t (s)")
    fig.suptitle("Fig. 4. AVFTC adaptive estimates, $t_f$ = 600 s")
    return _save(fig, path)


def _fig5(path, runs, torque_max, force_max):
    fig = _new_figure((11.0, 7.0))
    axes = fig.subplots(2, 2, sharex=True)
    avftc = runs.get("avftc")
    comp = ("x", "y", "z")
    for col, (sl, base, unit, limit) in enumerate(((slice(0, 3), r"\tau", "N·m", torque_max),
                                                   (slice(3, 6), r"\varphi", "N", force_max))):
        sym = f"{base}_c"
        ax = axes[0, col]
        if avftc is not None:
            traj = avftc[0]
            u = traj.u_applied[:-1, sl]
            for i in range(3):
                ax.plot(traj.t[:-1], u[:, i], lw=0.9, color=AXIS_COLOURS[i],
                        label=f"${base}_{{c,{comp[i]}}}$")
        for lim in (limit, -limit):
            ax.axhline(lim, color="k", ls="--", lw=1.0)
        ax.text(0.99, 0.97, f"dashed: ±{limit:g} {unit} (saturation)", transform=ax.transAxes,
                ha="right", va="top", fontsize=8)
        ax.set_ylim(-1.25 * limit, 1.25 * limit)
        ax.set_ylabel(f"${sym}$ ({unit})")
        ax.set_title(f"(a) AVFTC applied ${sym}$ components", fontsize=10)
        ax.grid(True, alpha=0.4)
        ax.legend(loc="lower right", fontsize=8, ncol=3)

        ax = axes[1, col]
        for name, (traj, _) in runs.items():
            norm = np.linalg.norm(traj.u_applied[:-1, sl], axis=1)
            ax.semilogy(traj.t[:-1], _positive(norm), **STYLE[name])
        ax.axhline(np.sqrt(3) * limit, color="k", ls="--", lw=1.0)
        ax.set_ylabel(f"$\\|{sym}\\|$ ({unit})")
        ax.set_title(f"(b) norm of applied ${sym}$ (dashed: $\\sqrt{{3}}$ × limit)",
                     fontsize=10)
        ax.set_xlabel("time t (s)")
        ax.grid(True, which="major", alpha=0.4)
        ax.grid(True, which="minor", alpha=0.12)
        ax.legend(loc="lower left", fontsize=8)
    if runs:
        axes[0, 0].set_xlim(0, max(traj.t[-1] for traj, _ in runs.values()))
    fig.suptitle("Fig. 5. Control torques and forces (applied, after saturation Eq. 44), "
                 "$t_f$ = 600 s")
    return _save(fig, path)


def _fig6(path, runs, p_f):
    import mpl_toolkits.mplot3d  # noqa: F401  (registers the 3-D projection)

    fig = _new_figure((8.0, 7.0))
    ax = fig.add_subplot(projection="3d")
    pts = [np.asarray(p_f, float)[None, :]]
    for name in ("tsmc", "avftc"):
        if name not in runs:
            continue
        traj = runs[name][0]
        X, _ = relative_configuration(traj)
        pts.append(X)
        ax.plot(X[:, 0], X[:, 1], X[:, 2], **{**STYLE[name], **FIG6_LINES[name]})
    pts = np.vstack(pts)
    half = cube_around(ax, pts, margin=1.05)
    arrow = 0.12 * half
    if "avftc" in runs:
        traj = runs["avftc"][0]
        X, Q = relative_configuration(traj)
        labelled = []
        for tk in AXES_TIMES:
            k = int(np.argmin(np.abs(traj.t - tk)))
            if abs(traj.t[k] - tk) > 1e-6:
                continue
            for i in range(3):
                d = Q[k][:, i] * arrow
                ax.quiver(X[k, 0], X[k, 1], X[k, 2], d[0], d[1], d[2],
                          color=AXIS_COLOURS[i], lw=1.6, arrow_length_ratio=0.25)
            # Stack labels of nearby points (300 s and 600 s are both at the target).
            z = X[k, 2] + 1.4 * arrow
            while any(np.linalg.norm(X[k] - p) < arrow and abs(z - pz) < 0.5 * arrow
                      for p, pz in labelled):
                z += 0.9 * arrow
            labelled.append((X[k], z))
            ax.text(X[k, 0], X[k, 1], z, f"{tk:g} s", fontsize=8)
    ax.scatter(*p_f, marker="*", s=140, color="gold", edgecolor="k", zorder=5,
               label=f"target $p_f$ = {tuple(float(v) for v in p_f)} m")
    for i, c in enumerate(AXIS_COLOURS):  # legend entries for the body axes
        ax.plot([], [], color=c, lw=2, label=f"follower body axis {'xyz'[i]} (columns of Q)")
    ax.set_xlabel("X (m), leader x")
    ax.set_ylabel("Y (m), leader y")
    ax.set_zlabel("Z (m), leader z")
    ax.view_init(elev=22, azim=-60)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("Fig. 6. Follower relative to the leader, leader body frame, "
                 "$t_f$ = 600 s\n(body axes at t = "
                 + ", ".join(f"{t:g}" for t in AXES_TIMES) + " s)", fontsize=10)
    return _save(fig, path)


def make_figures(out_dir, trajectories: dict, scenario) -> list[Path]:
    """Write Figs. 2-6 into ``out_dir``; returns the paths (FIGURE_FILES order).

    ``trajectories``: run id -> Trajectory; the t_f = 600 s runs ``"avftc_tf600"`` and
    ``"tsmc_tf600"`` are used (either may be missing). ``scenario``: the 600 s
    scenario (saturation limits, target p_f).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = {}
    for name in ("tsmc", "avftc"):  # TSMC first so that AVFTC is drawn on top
        traj = trajectories.get(f"{name}_tf600")
        if traj is not None:
            runs[name] = (traj, error_histories(traj))
    a = scenario.actuators
    paths = [
        _error_figure(out / FIGURE_FILES[0], runs, ("pos_m", "vel_mps"),
                      (r"$\|a\| = \|X - p_f\|$ (m)", r"$\|t\| = \|\tilde\nu\|$ (m/s)"),
                      ("(a) position error", "(b) translational velocity error"),
                      "Fig. 2. Translational tracking errors, $t_f$ = 600 s"),
        _error_figure(out / FIGURE_FILES[1], runs, ("att_deg", "rate_radps"),
                      (r"$\|\tilde\Theta\|$ (deg)", r"$\|\omega\| = \|\tilde\omega\|$ (rad/s)"),
                      ("(a) attitude error (principal angle)", "(b) angular velocity error"),
                      "Fig. 3. Rotational tracking errors, $t_f$ = 600 s"),
        _fig4(out / FIGURE_FILES[2], runs.get("avftc", (None,))[0]),
        _fig5(out / FIGURE_FILES[3], runs, a.torque_max, a.force_max),
        _fig6(out / FIGURE_FILES[4], runs, scenario.target.position),
    ]
    return paths
