"""The compiled batched baselines: the kernel path of AVFTC and TSMC (the base law of
the residual env, the fast path of campaigns) equals the Python controllers flown by
simulate() over a paper run, and the residual env adds the policy's filtered action."""

import numpy as np
import pytest

import prox_env  # noqa: F401
from prox_env.baselines import make_controller
from prox_env.baselines.residual import ResidualProxOpsEnv, ResidualProxOpsVectorEnv
from prox_env.scenario.config import apply_overrides, load_scenario
from prox_env.envs.env import ProxOpsEnv
from prox_env.task.sim import simulate

AT_1S = {"integration.control_period": 1.0}


@pytest.mark.parametrize("name", ["avftc", "tsmc"])
def test_kernel_law_equals_the_python_controller_over_a_paper_run(name, fly_base_law):
    s = apply_overrides(load_scenario("paper_tf600"), AT_1S)
    traj = simulate(s, make_controller(name, s))
    env, info, u = fly_base_law(s, name)
    assert info["status"] == "time_limit"
    for key, value in traj.metrics.items():
        assert info["metrics"][key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    np.testing.assert_allclose(u, traj.u_applied[:-1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(env.state[18 + 9:18 + 12], traj.follower_b[-1], rtol=1e-12)


def test_residual_adds_the_filtered_scaled_action():
    env = ResidualProxOpsEnv(randomization=None, scenario="paper_tf600", control_period=1.0)
    obs, info = env.reset()
    assert obs.shape == (25,) and env.observation_space.contains(obs)
    limits = env.limits
    u_law = obs[19:25].astype(float) * limits  # the law's next command (clipped at 2 x limits)
    a = np.full(6, 0.5)
    _, _, _, _, info = env.step(a)
    alpha = np.exp(-1.0 / 3.0)
    f = (1 - alpha) * a
    law = info["u_cmd"] - 0.2 * f * limits  # the base law's command, clipped to the limits
    inside = np.abs(u_law) < 2 * limits  # where the observation is not clipped
    np.testing.assert_allclose(law[inside], np.clip(u_law, -limits, limits)[inside], rtol=1e-6,
                               atol=1e-9)
    assert np.all(np.abs(law) <= limits * (1 + 1e-12))
    raw = ResidualProxOpsEnv(randomization=None, clip_base_law=False, control_period=1.0)
    o2, _ = raw.reset()
    _, _, _, _, i2 = raw.step(a)
    law2 = i2["u_cmd"] - 0.2 * f * limits
    np.testing.assert_allclose(law2[inside], u_law[inside], rtol=1e-6, atol=1e-9)


def test_residual_vector_env_rows_equal_single_envs():
    vec = ResidualProxOpsVectorEnv(3)
    obs_v, _ = vec.reset(seed=40)
    singles = [ResidualProxOpsEnv() for _ in range(3)]
    obs_s = [e.reset(seed=40 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs_v, np.array(obs_s))
    rng = np.random.default_rng(0)
    for _ in range(5):
        a = rng.uniform(-1, 1, (3, 6))
        ov, rv, *_ = vec.step(a)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(a[i])
            np.testing.assert_array_equal(ov[i], o)
            assert rv[i] == r


def test_v1_observes_the_filter_state_and_v0_is_unchanged():
    v1 = ProxOpsEnv(observation="v1", action_filter_s=3.0, randomization=None,
                    control_period=1.0)
    obs, _ = v1.reset()
    assert obs.shape == (19,) and np.all(obs[13:] == 0.0)
    obs, *_ = v1.step(np.ones(6))
    np.testing.assert_allclose(obs[13:], 1 - np.exp(-1 / 3), rtol=1e-6)
    v0 = ProxOpsEnv(randomization=None)
    assert v0.reset()[0].shape == (13,)


def test_a_diverging_base_law_ends_the_episode_with_a_status():
    s = load_scenario("paper_tf300", {"controllers.avftc.adaptation_regressor": "psi",
                                      "controllers.avftc.estimate_limit": 1e3})
    env = ResidualProxOpsEnv(scenario=s, randomization=None, action_scale=0.0)
    env.reset()
    for _ in range(300):
        _, r, te, tr, info = env.step(np.zeros(6))
        if te or tr:
            break
    assert te and info["status"] == "controller_diverged"
    assert info["reward_terminal"] < 0.0
