"""Relative state along simulated trajectories: the kinematics of Eq. 25 and the
relative acceleration of Eq. 28 against finite differences of the truth model."""

import numpy as np
import pytest

from prox_env.physics import lie
from prox_env.scenario.config import load_scenario
from prox_env.task.episode import episode_arrays
from prox_env.physics.relative import (control_snapshot, relative_acceleration, relative_pose,
                                       relative_state)
from prox_env.task.sim import simulate

U_CONST = np.array([0.005, -0.003, 0.002, 2.0, -1.0, 1.5])


class ConstantController:
    name = "constant"

    def reset(self):
        pass

    def __call__(self, snapshot):
        return U_CONST


@pytest.fixture(scope="module")
def trajectory():
    return simulate(load_scenario("paper_tf600", ["tf=60"]), ConstantController())


def test_initial_relative_state_is_table2():
    scenario = load_scenario("paper_tf600")
    x = episode_arrays(scenario)[0]
    Q, X = relative_pose(x)
    np.testing.assert_allclose(X, [500.0, 500.0, 300.0], atol=1e-8)
    axis_angle = lie.log_so3(Q)
    np.testing.assert_allclose(axis_angle, np.radians(120) * np.ones(3) / np.sqrt(3), atol=1e-12)
    snap = control_snapshot(x, 0.0, episode_arrays(scenario)[1], np.array([0.0, 5.0, 0.0]))
    np.testing.assert_allclose(Q @ snap.xi_rel[3:], [3.17, 1.39, 1.89], atol=1e-9)
    np.testing.assert_allclose(Q @ snap.xi_rel[:3], [3.105e-3, 1.397e-3, 1.891e-3], atol=1e-15)
    np.testing.assert_allclose(snap.xi[:3], 0.0, atol=1e-15)  # [D8]: follower starts non-rotating
    # the relative position derivative is Q nu_tilde: finite difference of X
    np.testing.assert_allclose(np.linalg.norm(snap.xi0[:3]), np.linalg.norm(
        [3.105e-3, 1.397e-3, 1.891e-3]), rtol=1e-12)


def test_exponential_coordinates_kinematics_along_a_trajectory(trajectory):
    """d eta_tilde / dt = G(eta_tilde) xi_rel  (Eq. 25), fourth-order central differences."""
    t, eta, xi_rel = trajectory.t, trajectory.eta, trajectory.xi_rel
    h = t[1] - t[0]
    for k in range(5, len(t) - 2, 50):
        fd = (-eta[k + 2] + 8 * eta[k + 1] - 8 * eta[k - 1] + eta[k - 2]) / (12 * h)
        predicted = lie.G(eta[k]) @ xi_rel[k]
        np.testing.assert_allclose(fd, predicted, rtol=1e-7, atol=1e-9 * np.abs(predicted).max())


def test_position_derivative_is_q_nu_tilde(trajectory):
    """dX/dt = Q nu_tilde, with X recovered from the recorded ECI states."""
    tr = trajectory
    h = tr.t[1] - tr.t[0]
    X = np.einsum("nji,nj->ni", tr.leader_R, tr.follower_b - tr.leader_b)
    Q = np.einsum("nji,njk->nik", tr.leader_R, tr.follower_R)
    for k in range(5, len(tr.t) - 1, 50):
        fd = (X[k + 1] - X[k - 1]) / (2 * h)
        np.testing.assert_allclose(fd, Q[k] @ tr.xi_rel[k, 3:], rtol=1e-6)


def test_relative_acceleration_eq28_matches_finite_difference():
    scenario = load_scenario("paper_tf600")
    p = episode_arrays(scenario)[1]
    p_f = np.array(scenario.target.position)
    from prox_env.physics.dynamics import propagate
    x = episode_arrays(scenario)[0]
    propagate(x, 0.0, 0.1, 500, U_CONST, p)  # somewhere along the way, t = 50 s
    t, h = 50.0, 0.01
    xp, xm = x.copy(), x.copy()
    propagate(xp, t, h, 1, U_CONST, p)
    # backwards step: negative step size integrates back in time
    propagate(xm, t, -h, 1, U_CONST, p)
    fd = (relative_state(xp, p_f)[1] - relative_state(xm, p_f)[1]) / (2 * h)
    acc = relative_acceleration(x, t, U_CONST, p)
    np.testing.assert_allclose(acc, fd, rtol=1e-6, atol=1e-12)
    assert np.abs(acc[3:]).max() > 1e-2  # the control force makes it a real test


def _random_state(rng, angle=None):
    """A two-body state with random attitudes (relative angle ``angle`` if given, e.g. a
    half-turn or a tiny one), positions, rates and velocities."""
    scenario = load_scenario("paper_tf600")
    x = episode_arrays(scenario)[0]
    R0 = lie.exp_so3(rng.normal(size=3))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    rel = lie.exp_so3(axis * (rng.uniform(0, np.pi) if angle is None else angle))
    for off, R in ((0, R0), (18, R0 @ rel)):
        x[off:off + 9] = R.ravel()
        x[off + 12:off + 15] = rng.normal(scale=0.1, size=3)
        x[off + 15:off + 18] += rng.normal(scale=3.0, size=3)
    x[18 + 9:18 + 12] = x[9:12] + rng.normal(scale=300.0, size=3)
    return x


@pytest.mark.parametrize("angle", [None, None, None, 0.0, 1e-9, 1e-3, np.pi - 1e-9, np.pi])
def test_allocation_free_relative_state_is_bit_identical(angle):
    """The kernel's relative_state_into and tracking_errors_into repeat the arithmetic of
    relative_state and tracking_errors operation for operation: equal to the last bit
    (bytes compared, so -0.0 and 0.0 differ), over random states and the log's edge cases."""
    from prox_env.physics.relative import RELATIVE_WORK_SIZE, relative_state_into
    from prox_env.task.scoring import tracking_errors, tracking_errors_into
    rng = np.random.default_rng(2_000_017 if angle is None else int(1e6 * angle) + 3)
    p_f = np.array([0.0, 5.0, 0.0])
    for _ in range(50):
        x = _random_state(rng, angle)
        eta, xi_rel = relative_state(x, p_f)
        e2, x2, w = np.empty(6), np.empty(6), np.full(RELATIVE_WORK_SIZE, np.nan)
        relative_state_into(x, p_f, e2, x2, w)
        assert eta.tobytes() == e2.tobytes() and xi_rel.tobytes() == x2.tobytes()
        a = np.array(tracking_errors(eta, xi_rel))
        b = np.array(tracking_errors_into(e2, x2, w))
        assert a.tobytes() == b.tobytes()
