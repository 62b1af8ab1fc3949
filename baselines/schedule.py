"""How the scheduled flight time t_f enters the sliding surface's Γ (Table 4) [D11].

The paper varies t_f (Table 4) without saying how it enters the gains; with fixed
gains the 300 s case misses by tens of metres. The schedule is a scenario section,
``controllers.gamma_schedule``, read by both controllers' ``from_scenario``: the
configured Γ applies at t_ref and is scaled for the scenario's t_f. P, L and K_H never
scale.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from prox_env.validation import Section, choice, positive, real

#: The schedules: "inverse_tf" (Γ · t_ref / t_f, the default) or "fixed" (Γ as given).
GAMMA_SCHEDULE_MODES = ("inverse_tf", "fixed")


@dataclass(frozen=True)
class GammaSchedule(Section):
    """How the scheduled flight time t_f enters Γ (Table 4) [D11]."""

    _PATH: ClassVar[str] = "controllers.gamma_schedule"

    #: "inverse_tf": Γ := Γ · t_ref / t_f; "fixed": Γ as given [D11]. P, L, K_H never scale.
    mode: str = "inverse_tf"
    #: Reference flight time t_ref (s) at which the configured Γ applies, > 0.
    t_ref: float = 600.0

    def __post_init__(self) -> None:
        self._norm("mode", choice, GAMMA_SCHEDULE_MODES)
        self._norm("t_ref", real, (">", 0.0), ("<=", 1e7))

    def scale(self, tf: float) -> float:
        """Factor applied to Γ for flight time ``tf`` (s): t_ref / tf ("inverse_tf") or 1
        ("fixed")."""
        tf = positive("tf", tf)
        if self.mode == "fixed":
            return 1.0
        return self.t_ref / tf

    def scheduled(self, gamma: Sequence[float], tf: float) -> np.ndarray:
        """Γ after the schedule: ``np.asarray(gamma) * scale(tf)``, shape (6,).

        With the default "inverse_tf" mode and t_ref = 600 s, t_f = 300 s doubles Γ and
        1800 s divides it by 3.
        """
        return np.asarray(gamma, dtype=float) * self.scale(tf)
