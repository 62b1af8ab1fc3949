"""The run-time-assurance filter (prox_env.task.safety, docs/model.md §12): the exact QP
against cvxpy, the hold's threshold against brute force, the bounds of the truth model's
terms against the truth model's own functions, the settings' validation."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prox_env.physics import dynamics
from prox_env.task import safety
from prox_env.task.safety import (SafetyFilter, _hold_is_safe, barrier,
                                  project_box_halfspaces, required_acceleration, speed_limit)
from prox_env.scenario.validation import ConfigError

SETTINGS = settings(max_examples=200, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


# ------------------------------------------------------------------ the exact QP
def _cvxpy_projection(t, G, g, m, lim):
    cp = pytest.importorskip("cvxpy")
    z = cp.Variable(3)
    cons = [z <= lim, z >= -lim] + [G[i] @ z >= g[i] for i in range(m)]
    prob = cp.Problem(cp.Minimize(cp.sum_squares(z - t)), cons)
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    if prob.status in ("infeasible", "infeasible_inaccurate"):
        return None
    assert prob.status == "optimal", prob.status
    return np.asarray(z.value)


def _random_instance(rng):
    m = int(rng.integers(0, 3))
    lim = rng.uniform(0.2, 6.0, 3)
    t = rng.normal(0.0, 4.0, 3)
    if rng.random() < 0.3:  # a command inside the box, as the filter sees it
        t = np.clip(t, -lim, lim)
    G = rng.normal(size=(2, 3))
    if rng.random() < 0.2:  # nearly parallel or opposite normals
        G[1] = rng.choice([-1.0, 1.0]) * G[0] + 1e-3 * rng.normal(size=3)
    if rng.random() < 0.2:  # axis-aligned normals: degenerate vertices of the box
        G[0] = np.eye(3)[rng.integers(3)]
    G /= np.linalg.norm(G, axis=1)[:, None]
    g = rng.normal(0.0, 2.0, 2)
    return t, G, g, m, lim


def test_projection_matches_cvxpy_on_random_instances():
    rng = np.random.default_rng(20260)
    infeasible = solved = 0
    for _ in range(400):
        t, G, g, m, lim = _random_instance(rng)
        x = np.full(3, np.nan)
        found = project_box_halfspaces(t, G, g, m, lim, x)
        ref = _cvxpy_projection(t, G, g, m, lim)
        if ref is None:
            assert not found
            infeasible += 1
            continue
        assert found
        solved += 1
        # feasible, and as close to t as the interior-point optimum (to its accuracy)
        assert np.all(np.abs(x) <= lim)
        assert np.all(G[:m] @ x >= g[:m] - 1e-9)
        assert np.linalg.norm(x - t) <= np.linalg.norm(ref - t) + 1e-7
        np.testing.assert_allclose(x, ref, atol=1e-5)
    assert infeasible > 10 and solved > 300  # both kinds were exercised


def test_projection_kkt_conditions():
    """Independent of any solver: x is feasible and t - x is in the cone of the active
    constraint normals (non-negative least-squares multipliers, residual ~ 0)."""
    from scipy.optimize import nnls
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(500):
        t, G, g, m, lim = _random_instance(rng)
        x = np.zeros(3)
        if not project_box_halfspaces(t, G, g, m, lim, x):
            continue
        rows = [G[i] for i in range(m) if abs(G[i] @ x - g[i]) < 1e-8]
        rows += [e for j, e in enumerate(np.eye(3)) if abs(x[j] + lim[j]) < 1e-12]
        rows += [-e for j, e in enumerate(np.eye(3)) if abs(x[j] - lim[j]) < 1e-12]
        grad = x - t  # = A_active^T lambda, lambda >= 0
        if rows:
            lam, resid = nnls(np.array(rows).T, grad)
        else:
            resid = np.linalg.norm(grad)
        assert resid < 1e-7 * (1.0 + np.linalg.norm(grad))
        checked += 1
    assert checked > 300


def test_projection_keeps_a_feasible_target():
    t = np.array([0.5, -0.2, 0.1])
    G = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    x = np.zeros(3)
    assert project_box_halfspaces(t, G, np.array([0.0, -1.0]), 2, np.ones(3), x)
    np.testing.assert_array_equal(x, t)


def test_projection_single_halfspace_closed_form():
    """One half-space inside the box: the projection onto the plane."""
    n = np.array([1.0, 2.0, 2.0]) / 3.0
    t = np.zeros(3)
    x = np.zeros(3)
    assert project_box_halfspaces(t, n[None, :].repeat(2, 0), np.array([0.3, 0.0]), 1,
                                  np.ones(3), x)
    np.testing.assert_allclose(x, 0.3 * n, atol=1e-15)


# ------------------------------------------------------------------ one hold's threshold
def _brute_safe(s0, v0, c, a, T, n=4001):
    tau = np.linspace(0.0, T, n)
    s = s0 + v0 * tau + 0.5 * c * tau ** 2
    return bool(s.min() >= -1e-12 and barrier(s[-1], v0 + c * T, 0.0, a) >= -1e-12)


@SETTINGS
@given(st.floats(0.0, 50.0), st.floats(-5.0, 5.0), st.floats(0.01, 0.2),
       st.sampled_from([0.1, 0.5, 1.0, 2.0]))
def test_required_acceleration_is_the_threshold(s0, v0, a, T):
    if barrier(s0, v0, 0.0, a) < 0.0:
        v0 = -math.sqrt(2.0 * a * s0) * 0.999  # inside the safe set
    c = required_acceleration(s0, v0, a, T, -1.0, 1.0)
    assert c <= a + 1e-15  # feasibility: braking at a is always enough (docs/model.md §12.3)
    if c == -np.inf:
        assert _hold_is_safe(s0, v0, -1.0, a, T)
        return
    assert _hold_is_safe(s0, v0, c, a, T)
    assert _brute_safe(s0, v0, c, a, T)
    lower = c - 1e-9 * (1.0 + abs(c))
    if lower > -1.0:
        assert not _hold_is_safe(s0, v0, lower, a, T)


def test_braking_at_a_keeps_the_barrier_constant():
    """On the braking curve, constant deceleration a leaves h = 0 (the invariant)."""
    a, r_s = 0.05, 1.0
    rho = 20.0
    v = -math.sqrt(2 * a * (rho - r_s))
    for tau in np.linspace(0, -v / a, 11):
        s = rho + v * tau + 0.5 * a * tau ** 2
        assert abs(barrier(s, v + a * tau, r_s, a)) < 1e-12


def test_speed_limit_profile():
    v0, k, a2 = 0.2, 0.05, 0.027
    rho = np.linspace(0.0, 2000.0, 20001)
    V = np.array([speed_limit(r, v0, k, a2)[0] for r in rho])
    dV = np.array([speed_limit(r, v0, k, a2)[1] for r in rho])
    assert V[0] == v0
    # C^1: dV is the derivative (central differences; the second derivative jumps at the
    # join, where their error is h |V''| / 4 ~ 3e-3 relative)
    np.testing.assert_allclose(np.gradient(V, rho)[1:-1], dV[1:-1], rtol=5e-3)
    join = (a2 / k - v0) / k
    left, right = speed_limit(join - 1e-9, v0, k, a2), speed_limit(join + 1e-9, v0, k, a2)
    assert abs(left[0] - right[0]) < 1e-9 and abs(left[1] - right[1]) < 1e-9
    assert np.all(V * dV <= a2 * (1 + 1e-12))  # the deceleration it demands stays <= a2
    near = rho <= (a2 / k - v0) / k
    np.testing.assert_allclose(V[near], v0 + k * rho[near], rtol=1e-14)


# ------------------------------------------------------------------ bounds of the truth model
@pytest.mark.slow  # 16 s: dense sampling of the Eq. 69 disturbance over the run
def test_disturbance_bounds_hold_and_are_tight():
    t = np.linspace(0.0, 2000.0, 400_001)  # 2000 s = a common period of the four terms
    d = np.array([dynamics.disturbance(ti) for ti in t])
    force = np.linalg.norm(d[:, 3:], axis=1)
    torque = np.linalg.norm(d[:, :3], axis=1)
    assert force.max() <= safety.disturbance_force_bound(1.0)
    assert torque.max() <= safety.disturbance_torque_bound(1.0)
    # each peak is nearly reached (the two sines never peak together exactly)
    for j, peak in enumerate(safety.DISTURBANCE_FORCE_PEAKS):
        assert np.abs(d[:, 3 + j]).max() / dynamics.DISTURBANCE_FORCE_SCALE > 0.99 * peak
    for j, peak in enumerate(safety.DISTURBANCE_TORQUE_PEAKS):
        assert np.abs(d[:, j]).max() / dynamics.DISTURBANCE_TORQUE_SCALE > 0.99 * peak


def test_j2_gradient_bound():
    """||d a_J2 / d b|| <= 12 mu J2 R^2 / r^5, by central differences of the kernel's
    a_J2 at random points (the bound is reached at the poles)."""
    rng = np.random.default_rng(3)
    mu, j2, re = 3.986004418e14, 1.08263e-3, 6378e3
    worst = 0.0
    points = [np.array([0.0, 0.0, 7e6])] + [rng.normal(size=3) for _ in range(300)]
    for b in points:
        b = b / np.linalg.norm(b) * rng.uniform(6.6e6, 4.7e7)
        r = np.linalg.norm(b)
        h = 1e-3 * r * 1e-3
        H = np.empty((3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            H[:, j] = (np.array(dynamics.j2_acceleration(*(b + e), mu, j2, re))
                       - np.array(dynamics.j2_acceleration(*(b - e), mu, j2, re))) / (2 * h)
        worst = max(worst, np.linalg.norm(H, 2) * r ** 5 / (mu * j2 * re ** 2))
    assert worst <= safety.J2_GRADIENT_FACTOR * (1 + 1e-6)
    assert worst > 0.99 * safety.J2_GRADIENT_FACTOR


def test_gravity_gradient_force_bound():
    rng = np.random.default_rng(4)
    mu = 3.986004418e14
    for _ in range(200):
        A = rng.normal(size=(3, 3))
        J = A @ A.T + np.eye(3) * rng.uniform(0.1, 5)
        p = rng.normal(size=3) * 7e6
        r = np.linalg.norm(p)
        full = np.array(dynamics.gravity_wrench(*p, J.ravel(), 50.0, mu, True)[3:])
        point = np.array(dynamics.gravity_wrench(*p, J.ravel(), 50.0, mu, False)[3:])
        lam = np.linalg.eigvalsh(J)[2]
        assert np.linalg.norm(full - point) <= \
            safety.GRAVITY_GRADIENT_FORCE_FACTOR * mu * lam / r ** 4


# ------------------------------------------------------------------ settings
def test_settings_from_option():
    assert SafetyFilter.from_option(None) is None
    assert SafetyFilter.from_option(False) is None
    assert SafetyFilter.from_option(True) == SafetyFilter()
    s = SafetyFilter.from_option({"margin_m": 0.5, "speed_limit": False})
    assert s.margin_m == 0.5 and s.speed_limit is False


@pytest.mark.parametrize("value, field", [
    ({"margin_m": -1}, "safety_filter.margin_m"),
    ({"braking_fraction": 1.0}, "safety_filter.braking_fraction"),
    ({"speed_braking_fraction": 0.0}, "safety_filter.speed_braking_fraction"),
    ({"speed_limit": 1}, "safety_filter.speed_limit"),
    ({"mass_factor_range": [1.2, 1.0]}, "safety_filter.mass_factor_range"),
    ({"unknown": 1}, "safety_filter.unknown"),
    ("yes", "safety_filter"),
    (1, "safety_filter"),
])
def test_bad_settings_name_the_field(value, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")) as info:
        SafetyFilter.from_option(value)
    assert "\n" not in str(info.value)
