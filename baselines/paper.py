"""The published numbers: Tables 3 and 4 of the paper (docs/model.md §7).

D. Lee, G. Vukovich, H. Gui, *Adaptive variable-structure finite-time mode control
for spacecraft proximity operations with actuator saturation*, Advances in Space
Research, 2017, doi:10.1016/j.asr.2017.02.029 (Section 5).

Both tables are keyed by :data:`prox_env.task.scoring.METRIC_KEYS`, so a published row
and a ``Trajectory.metrics`` dict compare key by key. Values are as printed, with
the paper's number of digits (e.g. ``vel_err_mps`` 0.002 has one significant digit,
so a reproduced/published ratio on that row is only good to about ±25 %).

* :data:`PUBLISHED_TABLE3`: t_f = 600 s, ``{"avftc": {...}, "tsmc": {...}}``.
* :data:`PUBLISHED_TABLE4`: AVFTC only, keyed by the scheduled flight time t_f (s),
  ``{300.0: {...}, 600.0: {...}, 1800.0: {...}}``. Its 600 s column is Table 3's
  AVFTC column.
* :data:`INDEX_LABELS`: row label and unit of each index, as in the paper's layout.
"""

from __future__ import annotations

from prox_env.task.scoring import METRIC_KEYS, METRIC_LABELS

__all__ = ["PAPER_REFERENCE", "PAPER_DOI", "PUBLISHED_TABLE3", "PUBLISHED_TABLE4",
           "INDEX_LABELS", "published"]

PAPER_REFERENCE = ("D. Lee, G. Vukovich, H. Gui, Adaptive variable-structure finite-time "
                   "mode control for spacecraft proximity operations with actuator "
                   "saturation, Advances in Space Research, 2017")
PAPER_DOI = "10.1016/j.asr.2017.02.029"


def _row(att_err_deg, pos_err_m, vel_err_mps, angvel_err_radps, delta_v_mps,
         torque_impulse_Nms):
    """One table column as a dict in METRIC_KEYS order."""
    values = (att_err_deg, pos_err_m, vel_err_mps, angvel_err_radps, delta_v_mps,
              torque_impulse_Nms)
    return dict(zip(METRIC_KEYS, map(float, values)))


#: Table 3: TSMC vs AVFTC, t_f = 600 s.
PUBLISHED_TABLE3 = {
    "avftc": _row(0.069, 0.030, 0.002, 7.13e-6, 18.841, 0.5214),
    "tsmc": _row(0.115, 0.065, 0.003, 1.32e-5, 20.514, 0.6724),
}

#: Table 4: AVFTC at the scheduled flight times t_f = 300, 600, 1800 s.
PUBLISHED_TABLE4 = {
    300.0: _row(0.012, 0.011, 0.003, 2.03e-6, 24.94, 0.4538),
    600.0: _row(0.069, 0.030, 0.002, 7.13e-6, 18.841, 0.5214),
    1800.0: _row(0.077, 0.08, 0.002, 6.57e-6, 8.5607, 0.1339),
}

#: key -> (ASCII label, Unicode label, unit), in the paper's row order.
INDEX_LABELS = METRIC_LABELS


def published(controller: str, tf: float):
    """The published column for ``controller`` ("avftc" | "tsmc") at ``tf`` (s), or None.

    TSMC is only published at 600 s (Table 3); AVFTC at 300, 600 and 1800 s (Table 4).
    """
    tf = float(tf)
    if controller == "tsmc":
        return PUBLISHED_TABLE3["tsmc"] if tf == 600.0 else None
    if controller == "avftc":
        return PUBLISHED_TABLE4.get(tf)
    return None
