"""The truth model is accurate for every action sequence the actuator limits allow:
over a 600 s episode at the default 0.1 s step (the control held 1 s), the follower's
position within 1 cm and its attitude within 1e-6 rad of a converged, independent
reference: scipy's DOP853 at rtol 1e-12 on the paper-form literal derivative of
prox_env.physics.reference (body-frame velocity, R as 9 free entries), control period by control
period. Measured (tools/integrator_accuracy.py cases): 7e-8 m / 1e-14 rad (zero control),
2.7e-6 m / 2.4e-9 rad (full-torque spin-up to 0.9 rad/s), 3.9e-6 m / 2.4e-9 rad (full
torque and force), 6e-8 m / 1e-12 rad (period-2 bang-bang); the scheme before (RK4 on
R and the body-frame velocity) was 1.08 m / 5.2e-5 rad off in the spin-up cases.

Also: orbital energy over 10 orbits of zero control, and ||R^T R - I||."""

import math

import numpy as np
import pytest

pytest.importorskip("scipy")

from prox_env.physics import dynamics  # noqa: E402
from prox_env.scenario.config import load_scenario  # noqa: E402
from prox_env.task.episode import episode_arrays  # noqa: E402
from prox_env.physics.layout import (FOLLOWER, LEADER, P_J2, P_MU, P_RE, S_B,  # noqa: E402
                                     S_OMEGA, S_R, S_V)

pytestmark = pytest.mark.slow  # every test integrates 600 s or 10 orbits against scipy's DOP853

H, PERIOD, TF = 0.1, 1.0, 600.0
POS_TOL_M, ATT_TOL_RAD = 0.01, 1e-6
#: The cases (conftest.DOP853_CASES: zero control, full-torque spin-up, full torque + full
#: force, period-2 bang-bang); their DOP853 references are solved once per session
#: (conftest's ``dop853`` fixture) and shared with tests/test_dynamics.py.
CASES = ("zero control", "full-torque spin-up", "full torque + full force",
         "period-2 bang-bang")


def rotation_angle(Ra, Rb):
    c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
    return math.acos(min(1.0, max(-1.0, c)))


@pytest.fixture(scope="module")
def paper():
    return episode_arrays(load_scenario("paper_tf600"))


@pytest.mark.parametrize("case", CASES)
@pytest.mark.xdist_group("dop853")  # one worker solves the shared references (conftest)
def test_600_s_within_1_cm_and_1e_6_rad_of_dop853(paper, case, dop853):
    x0, p = paper
    control = dop853.cases[case]
    x = x0.copy()
    n_sub = int(round(PERIOD / H))
    n_periods = int(round(TF / PERIOD))
    for k in range(n_periods):
        dynamics.propagate(x, k * PERIOD, H, n_sub, control(k), p)
    y = dop853("paper_tf600", case, n_periods, PERIOD)[-1]  # DOP853 period by period
    for off, name in ((FOLLOWER, "follower"), (LEADER, "leader")):
        pos = np.linalg.norm(x[off + S_B:off + S_B + 3] - y[off + S_B:off + S_B + 3])
        Ry = y[off + S_R:off + S_R + 9].reshape(3, 3)
        U, _, Vt = np.linalg.svd(Ry)  # the reference's R is not projected: its polar factor
        att = rotation_angle(x[off + S_R:off + S_R + 9].reshape(3, 3), U @ Vt)
        assert pos < POS_TOL_M, (case, name, pos)
        assert att < ATT_TOL_RAD, (case, name, att)
    if "spin-up" in case or "full torque" in case:  # the regime the old scheme failed in
        assert np.linalg.norm(x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3]) > 0.85


def orbital_energy(x, off, p):
    """Specific orbital energy with the J2 potential, v²/2 − μ/r + μ J2 R⊕² (3z²/r² − 1)/(2r³)
    (J/kg), conserved by the point-mass + J2 motion (the gravity-gradient coupling to the
    attitude is ~1e-12 of it)."""
    b, v = x[off + S_B:off + S_B + 3], x[off + S_V:off + S_V + 3]
    r = np.linalg.norm(b)
    mu = p[P_MU]
    return 0.5 * v @ v - mu / r + mu * p[P_J2] * p[P_RE] ** 2 * (3 * b[2] ** 2 / r ** 2 - 1) / (2 * r ** 3)


def test_ten_orbits_of_zero_control_conserve_the_leader_energy_and_so3(paper):
    """10 Molniya orbits (4.3M steps), the disturbance torque spinning the follower to
    ~4.6 rad/s: the leader's orbital energy (no disturbance acts on it) is conserved to
    1e-10 relative (measured 7e-14), the follower stays bound and both attitudes stay in
    SO(3) to 1e-12. Before the fix the follower 'left' at 1.8e7 m/s."""
    x0, p = paper
    scenario = load_scenario("paper_tf600")
    o = scenario.leader.orbit
    period = 2 * math.pi * math.sqrt(o.a ** 3 / scenario.constants.mu)
    steps = int(round(10 * period / H))
    x = x0.copy()
    e0 = orbital_energy(x0, LEADER, p)
    dynamics.propagate(x, 0.0, H, steps, np.zeros(6), p)
    e1 = orbital_energy(x, LEADER, p)
    assert abs(e1 - e0) / abs(e0) < 1e-10
    # the follower's energy changes only by the work of the disturbance force (~1e-5)
    f0, f1 = orbital_energy(x0, FOLLOWER, p), orbital_energy(x, FOLLOWER, p)
    assert f1 < 0.0 and abs(f1 - f0) / abs(f0) < 1e-4
    assert np.linalg.norm(x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3]) > 1.0  # spun up
    for off in (LEADER, FOLLOWER):
        R = x[off + S_R:off + S_R + 9].reshape(3, 3)
        assert np.abs(R.T @ R - np.eye(3)).max() < 1e-12
    assert dynamics.state_health(x, p) == dynamics.HEALTH_OK
