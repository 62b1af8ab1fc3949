"""The one per-step reward (prox_env.task.scoring): bounds, invariances, weights validation."""

import math

import numpy as np
import pytest

from prox_env.task.scoring import (REWARD_TERM_KEYS, SUCCESS_ATT_ERR_DEG, SUCCESS_POS_ERR_M,
                                   RewardWeights, episode_return, error_cost, is_success,
                                   progress_potential, reward_terms, terminal_penalty)

LIMITS = np.array([0.01, 0.01, 0.01, 5.67, 5.67, 5.67])
RW = RewardWeights()
RW_ARR = RW.to_array()


def terms(pos, att, vel, rate, u=np.zeros(6), duration=1.0, rw=RW_ARR):
    return reward_terms(pos, att, vel, rate, np.asarray(u, float), LIMITS, duration, rw)


def test_zero_error_and_no_thrust_is_zero():
    assert terms(0.0, 0.0, 0.0, 0.0) == (0.0,) * 6


def test_every_term_is_bounded_by_its_weight():
    rng = np.random.default_rng(0)
    weights = (RW.position, RW.attitude, RW.velocity, RW.angular_velocity, RW.effort)
    for _ in range(500):
        errs = 10.0 ** rng.uniform(-8, 6, 4)
        u = rng.uniform(-3, 3, 6) * LIMITS  # up to 3x the limit (clamped at 1)
        dt = rng.uniform(0.1, 5.0)
        out = terms(*errs, u=u, duration=dt)
        for r, w in zip(out[1:], weights):
            assert -w * dt / RW.time_scale_s <= r <= 0.0
        assert out[0] == out[1] + out[2] + out[3] + out[4] + out[5]


def test_saturated_errors_and_full_thrust_cost_each_weight():
    out = terms(1e9, math.pi, 1e3, 1.0, u=LIMITS, duration=2.0)
    expected = [-2.0 * w for w in (RW.position, RW.attitude, RW.velocity,
                                   RW.angular_velocity, RW.effort)]
    np.testing.assert_allclose(out[1:], expected, rtol=1e-15)


def test_return_is_invariant_to_the_control_period():
    """Ten 0.1 s steps at a constant error and wrench earn one 1 s step's reward."""
    errs, u = (3.0, 0.2, 0.05, 1e-3), 0.3 * LIMITS
    one = terms(*errs, u=u, duration=1.0)[0]
    ten = sum(terms(*errs, u=u, duration=0.1)[0] for _ in range(10))
    assert ten == pytest.approx(one, rel=1e-14)


def test_cost_is_logarithmic_between_scale_and_saturation():
    s, e_sat = RW.position_scale_m, RW.position_saturation_m
    assert error_cost(s, s, e_sat) == pytest.approx(math.log(2) / math.log1p(e_sat / s))
    costs = [error_cost(e, s, e_sat) for e in (0.0, 0.01, 0.1, 1.0, 10.0, 100.0, 1e3, 1e4)]
    assert all(a < b for a, b in zip(costs[:-2], costs[1:-1])) and costs[-1] == 1.0
    assert error_cost(float("nan"), s, e_sat) == 1.0  # a non-finite state costs the most


def test_terminal_penalty_is_the_worst_remaining_return():
    assert terminal_penalty(RW_ARR, 100.0) == pytest.approx(-RW.total_weight * 100.0)
    assert terminal_penalty(RW_ARR, 0.0) == 0.0
    no_penalty = RewardWeights(terminal=0.0).to_array()
    assert terminal_penalty(no_penalty, 100.0) == 0.0


def test_weights_change_the_terms():
    rw = RewardWeights(position=3.0 * RW.position, effort=0.0, time_scale_s=10.0).to_array()
    base = terms(5.0, 0.1, 0.1, 1e-3, u=LIMITS)
    out = terms(5.0, 0.1, 0.1, 1e-3, u=LIMITS, rw=rw)
    assert out[1] == pytest.approx(3.0 * base[1] / 10.0)
    assert out[5] == 0.0


def test_episode_return_sums_the_steps():
    n = 5
    rng = np.random.default_rng(1)
    eta, xi_rel = rng.normal(size=(n, 6)), rng.normal(size=(n, 6)) * 1e-2
    u = rng.uniform(-1, 1, (n, 6)) * LIMITS
    from prox_env.task.scoring import tracking_errors
    expected = 0.0
    for k in range(n - 1):
        att, pos, vel, rate = tracking_errors(eta[k + 1], xi_rel[k + 1])
        expected += terms(pos, math.radians(att), vel, rate, u=u[k], duration=0.5)[0]
    assert episode_return(eta, xi_rel, u, LIMITS, 0.5) == expected


def test_success_thresholds():
    assert is_success(SUCCESS_POS_ERR_M * 0.99, SUCCESS_ATT_ERR_DEG * 0.99)
    assert not is_success(SUCCESS_POS_ERR_M, 0.0)
    assert not is_success(0.0, SUCCESS_ATT_ERR_DEG)
    assert not is_success(float("nan"), 0.0)


@pytest.mark.parametrize("kwargs, field", [
    ({"position": -1.0}, "position"),
    ({"effort": float("nan")}, "effort"),
    ({"terminal": True}, "terminal"),
    ({"attitude": "1"}, "attitude"),
    ({"velocity_scale_mps": 0.0}, "velocity_scale_mps"),
    ({"position_saturation_m": 1e-3}, "position_saturation_m"),
    ({"time_scale_s": -1.0}, "time_scale_s"),
])
def test_bad_weights_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=f"reward_weights.{field}"):
        RewardWeights(**kwargs)


def test_progress_potential_hand_computed():
    rw = RewardWeights(progress=2.0, progress_horizon_s=10.0)
    eta = np.array([0.1, 0.0, 0.0, 3.0, 0.0, 4.0])
    xi = np.array([-0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
    # sigma_rot = 0.1 - 10 * 0.01 = 0 (on the surface), sigma_trans = ||(3, 0, 4)|| = 5 m
    expected = -2.0 * (0.0 + math.log1p(5.0 / rw.position_scale_m)
                       / math.log1p(rw.position_saturation_m / rw.position_scale_m))
    assert progress_potential(eta, xi, rw.to_array()) == pytest.approx(expected, abs=1e-15)
    assert progress_potential(eta, xi, RW_ARR) == 0.0  # disabled by default


def test_progress_term_telescopes_over_an_episode():
    import gymnasium as gym

    import prox_env  # noqa: F401
    from prox_env.physics.relative import relative_state
    rw = RewardWeights(progress=5.0)
    env = gym.make("prox_env/ProxOpsPaper-v0", reward_weights=rw, tf=60.0)
    env.reset(seed=0)
    p_f = env.unwrapped.setup.p_f
    phi0 = progress_potential(*relative_state(env.unwrapped.state, p_f), rw.to_array())
    rng = np.random.default_rng(0)
    total, done = 0.0, False
    while not done:
        _, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 6))
        total += info["reward_progress"]
        assert reward == sum(info[k] for k in REWARD_TERM_KEYS)
        done = terminated or truncated
    phi1 = progress_potential(*relative_state(env.unwrapped.state, p_f), rw.to_array())
    assert total == pytest.approx(phi1 - phi0, rel=1e-12, abs=1e-12)
    assert abs(total) > 1e-3
