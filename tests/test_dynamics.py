"""Truth model against first principles: potentials, conservation laws, the
numpy reference and SO(3) preservation."""

import numpy as np
import pytest

from prox_env.physics import dynamics, reference
from prox_env.scenario.config import load_scenario
from prox_env.physics.layout import (FOLLOWER, LEADER, P_DIST_SCALE, P_FOLLOWER_J, P_FOLLOWER_JINV,
                                     P_J2_ON, P_MU, S_B, S_OMEGA, S_R, S_V)
from prox_env.task.episode import episode_arrays

RNG = np.random.default_rng(20170229)


def random_spd_inertia(rng):
    """A physically valid inertia (triangle inequality) with off-diagonal terms."""
    principal = rng.uniform(2.0, 3.0, 3)
    A = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    return A @ np.diag(principal) @ A.T


def maccullagh_potential(p, J, m, mu):
    """U = -mu m / r - mu (r^2 tr J - 3 p^T J p) / (2 r^5)."""
    r = np.linalg.norm(p)
    return -mu * m / r - mu * (r**2 * np.trace(J) - 3 * p @ J @ p) / (2 * r**5)


def so3_exp(w):
    th = np.linalg.norm(w)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / th
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


@pytest.mark.parametrize("case", range(5))
def test_gravity_force_and_moment_are_the_maccullagh_gradient(case):
    # dimensionless scale (mu = 1, r ~ 1) so that the second-order terms are
    # resolvable by finite differences of the full potential; the formulas are scale-free
    rng = np.random.default_rng(case)
    p = rng.normal(size=3)
    p *= rng.uniform(1.0, 3.0) / np.linalg.norm(p)
    J = random_spd_inertia(rng) * 0.05
    m, mu, h = 1.7, 1.0, 1e-5
    wrench = np.array(dynamics.gravity_wrench(p[0], p[1], p[2], J.ravel(), m, mu, True))
    force_fd = np.empty(3)
    moment_fd = np.empty(3)
    for i in range(3):
        e = np.eye(3)[i]
        force_fd[i] = -(maccullagh_potential(p + h * e, J, m, mu)
                        - maccullagh_potential(p - h * e, J, m, mu)) / (2 * h)
        # rotating the body by delta about body axis e maps p -> exp(-delta e^) p;
        # the moment is minus the derivative of U along that rotation
        moment_fd[i] = -(maccullagh_potential(so3_exp(-h * e) @ p, J, m, mu)
                         - maccullagh_potential(so3_exp(h * e) @ p, J, m, mu)) / (2 * h)
    np.testing.assert_allclose(wrench[3:], force_fd, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(wrench[:3], moment_fd, rtol=1e-7, atol=1e-10)


def test_gravity_without_gradient_is_point_mass():
    p = np.array([7e6, -1e6, 2e6])
    J = np.diag([4.0, 5.0, 6.0]).ravel()
    w = dynamics.gravity_wrench(p[0], p[1], p[2], J, 50.0, 3.986e14, False)
    np.testing.assert_allclose(w[3:], -50.0 * 3.986e14 * p / np.linalg.norm(p)**3, rtol=1e-14)
    assert w[:3] == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("case", range(5))
def test_j2_acceleration_is_the_gradient_of_the_j2_potential(case):
    rng = np.random.default_rng(100 + case)
    mu, j2, re = 3.9860044e14, 1.08263e-3, 6378e3
    b = rng.normal(size=3)
    b *= rng.uniform(7e6, 4e7) / np.linalg.norm(b)

    def potential(q):  # J2 term of the geopotential, V = -mu J2 R^2 (3 z^2/r^2 - 1) / (2 r^3)
        r = np.linalg.norm(q)
        return -mu * j2 * re**2 / (2 * r**3) * (3 * q[2] ** 2 / r**2 - 1)

    h = 1.0
    grad = np.array([(potential(b + h * e) - potential(b - h * e)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(dynamics.j2_acceleration(*b, mu, j2, re), grad, rtol=1e-7)


def free_body_state(rng, omega_norm):
    x = np.zeros(36)
    for off in (LEADER, FOLLOWER):
        x[off + S_R:off + S_R + 9] = np.linalg.qr(rng.normal(size=(3, 3)))[0].ravel()
        if np.linalg.det(x[off + S_R:off + S_R + 9].reshape(3, 3)) < 0:
            x[off + S_R:off + S_R + 9] *= -1
        x[off + S_B:off + S_B + 3] = [7e6, 0.0, 0.0]
        w = rng.normal(size=3)
        x[off + S_OMEGA:off + S_OMEGA + 3] = omega_norm * w / np.linalg.norm(w)
        x[off + S_V:off + S_V + 3] = [0.0, 1.0, 0.0]
    return x


def test_torque_free_rigid_body_conserves_energy_and_angular_momentum():
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    p[P_MU] = 0.0  # no gravity, no J2
    p[P_DIST_SCALE] = 0.0
    J = np.array([[3.0, 0.2, -0.1], [0.2, 4.5, 0.3], [-0.1, 0.3, 6.0]])  # asymmetric
    p[P_FOLLOWER_J:P_FOLLOWER_J + 9] = J.ravel()
    p[P_FOLLOWER_JINV:P_FOLLOWER_JINV + 9] = np.linalg.inv(J).ravel()
    x = free_body_state(np.random.default_rng(7), 0.05)

    def invariants(state):
        R = state[FOLLOWER + S_R:FOLLOWER + S_R + 9].reshape(3, 3)
        w = state[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3]
        return 0.5 * w @ J @ w, R @ J @ w

    E0, H0 = invariants(x)
    dynamics.propagate(x, 0.0, 0.1, 6000, np.zeros(6), p)  # 600 s
    E1, H1 = invariants(x)
    assert abs(E1 - E0) / E0 < 1e-10
    assert np.linalg.norm(H1 - H0) / np.linalg.norm(H0) < 1e-10
    # it really tumbled: the body rate direction moved
    assert np.linalg.norm(x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3]
                          - free_body_state(np.random.default_rng(7), 0.05)[
                              FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3]) > 1e-3


#: Span of the implementation check (s): one period of the disturbance's slow harmonic
#: (200 s, so both harmonics go through every phase) at the scenario's step. The check is
#: of the implementation (the same scheme as the literal numpy one, term by term), which a
#: wrong term fails within the first steps; the scheme's accumulated error over a whole
#: episode is the DOP853 tests' (test_integrator_accuracy). It was 600 s (~80 s loaded).
IMPLEMENTATION_SPAN_S = 200.0


@pytest.mark.slow  # a long reproduction (200 s in plain numpy)
def test_fast_path_matches_numpy_reference_over_a_disturbance_period():
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    x_fast = episode_arrays(scenario)[0]
    x_ref = x_fast.copy()
    u = np.array([0.004, -0.003, 0.002, 1.5, -2.0, 0.7])
    h = scenario.integration.dt
    n = int(round(IMPLEMENTATION_SPAN_S / h))
    assert scenario.disturbance.period_slow_s == IMPLEMENTATION_SPAN_S
    dynamics.propagate(x_fast, 0.0, h, n, u, p)
    x_ref = reference.propagate_ref(x_ref, 0.0, h, n, u, p)
    scale = np.maximum(np.abs(x_ref), 1e-3)
    assert np.max(np.abs(x_fast - x_ref) / scale) < 1e-9
    # and the relative motion, which is what the controllers see, agrees too
    rel_fast = x_fast[FOLLOWER + S_B:FOLLOWER + S_B + 3] - x_fast[S_B:S_B + 3]
    rel_ref = x_ref[FOLLOWER + S_B:FOLLOWER + S_B + 3] - x_ref[S_B:S_B + 3]
    assert np.linalg.norm(rel_fast - rel_ref) < 1e-9 * np.linalg.norm(rel_ref)


def test_fast_state_derivative_matches_reference_pointwise():
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    x = episode_arrays(scenario)[0]
    u = np.array([0.004, -0.003, 0.002, 1.5, -2.0, 0.7])
    dx = np.empty(36)
    for t in (0.0, 37.3, 412.9):
        dynamics.state_derivative(x, t, u, p, dx)
        np.testing.assert_allclose(dx, reference.state_derivative_eci_ref(x, t, u, p),
                                   rtol=1e-12, atol=1e-18)


def rotation_angle(Ra, Rb):
    D = Ra.T @ Rb
    w = 0.5 * np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    return np.arctan2(np.linalg.norm(w), 0.5 * (np.trace(D) - 1.0))


def assert_close_to_converged(x_fast, x_ref, pos_tol=1e-2, att_tol=1e-6):
    for off in (LEADER, FOLLOWER):
        db = x_fast[off + S_B:off + S_B + 3] - x_ref[off + S_B:off + S_B + 3]
        assert np.linalg.norm(db) < pos_tol
        U, _, Vt = np.linalg.svd(x_ref[off + S_R:off + S_R + 9].reshape(3, 3))  # DOP853 R drifts
        assert rotation_angle(x_fast[off + S_R:off + S_R + 9].reshape(3, 3), U @ Vt) < att_tol


@pytest.mark.slow  # a long reproduction (600 s against a converged run)
@pytest.mark.xdist_group("dop853")  # one worker solves the shared references (conftest)
def test_full_torque_and_force_600s_matches_converged_solution(dop853):
    """The scheme's ERROR (not its implementation): full torque spins the follower up
    to ~0.9 rad/s in 600 s, here in one 6000-step call; position within 1 cm and attitude
    within 1e-6 rad of DOP853 at rtol 1e-12 on the paper-form literal derivative
    (measured: 4e-6 m, 2.4e-9 rad; the old RK4 on the body velocity was off by 1.1 m and
    5e-5 rad). The reference is solved period by period (the control is constant, so it
    is the same converged solution) and shared with tests/test_integrator_accuracy.py."""
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    x0 = episode_arrays(scenario)[0]
    u = dop853.cases["full torque + full force"](0)
    x = x0.copy()
    dynamics.propagate(x, 0.0, 0.1, 6000, u, p)
    assert np.linalg.norm(x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3]) > 0.8
    assert_close_to_converged(x, dop853("paper_tf600", "full torque + full force", 600)[-1])


@pytest.mark.xdist_group("dop853")
def test_bang_bang_control_matches_converged_solution(dop853):
    """Period-2 bang-bang on every channel (1 s control periods) over 120 s (its DOP853
    reference: the first 120 periods of test_integrator_accuracy's, solved once)."""
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    x = episode_arrays(scenario)[0]
    control = dop853.cases["period-2 bang-bang"]
    for k in range(120):
        dynamics.propagate(x, float(k), 0.1, 10, control(k), p)
    y = dop853("paper_tf600", "period-2 bang-bang", 120)[-1]
    assert_close_to_converged(x, y, pos_tol=1e-4, att_tol=1e-9)


def test_rotation_stays_in_so3_over_1800s():
    scenario = load_scenario("paper_tf1800")
    p = episode_arrays(scenario)[1]
    x = episode_arrays(scenario)[0]
    # a steady 1e-3 N m torque spins the follower up to ~0.3 rad/s by t = 1800 s
    dynamics.propagate(x, 0.0, 0.1, 18000, np.array([1e-3, -1e-3, 1e-3, 0, 0, 0]), p)
    assert np.linalg.norm(x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3]) > 0.2
    for off in (LEADER, FOLLOWER):
        R = x[off + S_R:off + S_R + 9].reshape(3, 3)
        assert np.linalg.norm(R.T @ R - np.eye(3)) < 1e-12
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


def test_batch_propagation_equals_single():
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    x = episode_arrays(scenario)[0]
    rng = np.random.default_rng(3)
    us = rng.uniform(-1, 1, (4, 6)) * np.array([0.01] * 3 + [5.0] * 3)
    xs = np.tile(x, (4, 1))
    ps = np.tile(p, (4, 1))
    ps[2, P_J2_ON] = 0.0
    t0 = np.array([0.0, 10.0, 20.0, 30.0])
    dynamics.propagate_batch(xs, t0, 0.1, 10, us, ps)
    for i in range(4):
        xi = x.copy()
        dynamics.propagate(xi, t0[i], 0.1, 10, us[i], ps[i])
        np.testing.assert_array_equal(xs[i], xi)


def test_state_health_flags_corrupt_escaping_and_overspun_states():
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    x = episode_arrays(scenario)[0]
    assert dynamics.state_health(x, p) == dynamics.HEALTH_OK
    bad = x.copy()
    bad[FOLLOWER + S_R] += 1e-6
    assert dynamics.state_health(bad, p) == dynamics.HEALTH_NOT_ORTHONORMAL
    bad = x.copy()
    bad[FOLLOWER + S_V:FOLLOWER + S_V + 3] *= 3.0  # beyond escape speed
    assert dynamics.state_health(bad, p) == dynamics.HEALTH_UNBOUND_ORBIT
    bad = x.copy()
    bad[FOLLOWER + S_OMEGA] = 1.1 * dynamics.MAX_VALIDATED_RATE
    assert dynamics.state_health(bad, p) == dynamics.HEALTH_RATE
    bad = x.copy()
    bad[FOLLOWER + S_B] = np.nan
    assert dynamics.state_health(bad, p) != dynamics.HEALTH_OK
    # a 600 s full-torque spin-up stays healthy
    dynamics.propagate(x, 0.0, 0.1, 6000, np.array([0.01] * 3 + [5.67] * 3), p)
    assert dynamics.state_health(x, p) == dynamics.HEALTH_OK


def test_substeps_only_above_the_rotation_limit():
    x = episode_arrays(load_scenario("paper_tf600"))[0]
    assert dynamics.substeps(x, 0.1) == 1
    axis = np.array([0.3, -0.5, 0.81]) / np.linalg.norm([0.3, -0.5, 0.81])
    x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3] = 1.9 * axis
    assert dynamics.substeps(x, 0.1) == 1  # what the actuator limits allow in 600 s
    x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3] = 4.6 * axis
    assert dynamics.substeps(x, 0.1) == 3
    assert dynamics.substeps(x, -0.1) == 3
