"""Relative-navigation errors (scenario section ``navigation``, docs/model.md §13): the
errors have the statistics their settings name (white + Gauss-Markov bias: mean, std,
correlation time), the measured state is the truth perturbed by exactly those errors,
every policy reads it alike (observation, kernel law, Python controller), the truth and
the scores do not see them, and scale 0 changes nothing."""

import math

import gymnasium as gym
import numpy as np
import pytest

import prox_env  # noqa: F401
from prox_env.baselines import make_controller
from prox_env.physics import lie
from prox_env.physics.layout import FOLLOWER, P_NAV_KEY, S_B
from prox_env.physics.relative import control_snapshot, relative_state
from prox_env.scenario.config import ConfigError, apply_overrides, load_scenario
from prox_env.task.kernel import A_NAV_ERROR, C_NAV_ON
from prox_env.task.navigation import (NAV_CHANNELS, counter_normal, measured_state,
                                      navigation_key, navigation_update)
from prox_env.task.sim import simulate

NAV1 = {"navigation.scale": 1.0}


def _series(key, n, white, bias_std, phi):
    """(errors (n, 12), biases (n, 12)) of control instants 0..n-1."""
    bias, err = np.zeros(NAV_CHANNELS), np.zeros(NAV_CHANNELS)
    errs, biases = np.empty((n, NAV_CHANNELS)), np.empty((n, NAV_CHANNELS))
    for k in range(n):
        navigation_update(float(key), k, white, bias_std, phi, bias, err)
        errs[k], biases[k] = err, bias
    return errs, biases


def test_counter_normals_are_standard_and_independent():
    z = np.array([counter_normal(12345.0, c) for c in range(100_000)])
    assert abs(z.mean()) < 4 / math.sqrt(z.size)
    assert abs(z.std() - 1.0) < 0.01
    assert abs(np.mean(z ** 4) - 3.0) < 0.1  # Gaussian kurtosis
    assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < 4 / math.sqrt(z.size)
    other = np.array([counter_normal(12346.0, c) for c in range(100_000)])
    assert abs(np.corrcoef(z, other)[0, 1]) < 4 / math.sqrt(z.size)
    assert counter_normal(12345.0, 7) == z[7]  # a pure function of (key, counter)


def test_errors_have_the_settings_statistics():
    """Many episodes (keys) of the 12 channels: the bias is stationary with the named std
    and the lag-L autocorrelation exp(-L T / tau) of the named correlation time; the
    white part adds its variance and is uncorrelated from step to step."""
    period, tau = 1.0, 20.0
    phi = math.exp(-period / tau)
    white = np.linspace(1.0, 2.0, NAV_CHANNELS)
    bias_std = np.linspace(3.0, 0.5, NAV_CHANNELS)
    n, episodes = 400, 60
    errs, biases = zip(*(_series(2_000_000 + e, n, white, bias_std, phi)
                         for e in range(episodes)))
    errs, biases = np.array(errs), np.array(biases)  # (episodes, n, 12)
    # stationary from k = 0: the std over episodes at the first instant, and over all
    np.testing.assert_allclose(biases[:, 0].std(axis=0) / bias_std, 1.0, atol=0.3)
    np.testing.assert_allclose(biases.reshape(-1, 12).std(axis=0) / bias_std, 1.0, atol=0.08)
    np.testing.assert_allclose(errs.reshape(-1, 12).std(axis=0),
                               np.hypot(white, bias_std), rtol=0.08)
    assert np.all(np.abs(errs.reshape(-1, 12).mean(axis=0)) < 0.35 * bias_std)
    white_part = errs - biases
    np.testing.assert_allclose(white_part.reshape(-1, 12).std(axis=0), white, rtol=0.03)
    # correlation time: least squares of log rho(L) = -L T / tau over lags 1..20
    lags = np.arange(1, 21)
    rho = np.array([np.mean(biases[:, :-L] * biases[:, L:]) / np.mean(biases ** 2)
                    for L in lags])
    tau_ls = -period * np.sum(lags ** 2) / np.sum(lags * np.log(rho))
    assert tau_ls == pytest.approx(tau, rel=0.15)
    lag1_white = np.mean(white_part[:, :-1] * white_part[:, 1:]) / np.mean(white_part ** 2)
    assert abs(lag1_white) < 0.02


def test_measured_state_is_the_truth_perturbed_by_the_errors():
    env = gym.make("prox_env/ProxOps-v0", scenario_overrides={"navigation.scale": 30.0})
    env.reset(seed=2_000_010)
    u = env.unwrapped
    for _ in range(5):
        env.step(np.zeros(6))
    err = u._acc[A_NAV_ERROR:A_NAV_ERROR + 12].copy()
    assert np.all(err != 0.0)
    m, t = u.control_snapshot(), u.control_snapshot(truth=True)
    np.testing.assert_allclose(m.Q, t.Q @ lie.exp_so3(err[0:3]), atol=1e-14)
    np.testing.assert_allclose(m.X, t.X + err[3:6], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(m.xi_rel, t.xi_rel + err[6:12], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(m.xi0, t.xi0)
    np.testing.assert_array_equal(m.xi0_dot, t.xi0_dot)
    # the snapshot's fields agree with each other: eta and xi_rel are those of (Q, X, xi)
    eta, xi_rel = relative_state(measured_state(u.state, err), u.setup.p_f)
    np.testing.assert_array_equal(m.eta_tilde, eta)
    np.testing.assert_array_equal(m.xi_rel, xi_rel)
    np.testing.assert_allclose(m.eta_tilde, lie.log_se3(lie.se3(m.Q, m.X - u.setup.p_f)),
                               atol=1e-9)


def test_the_observation_encodes_the_measured_state_and_scores_use_the_truth():
    """Same actions with and without errors: the plant, the infos (errors, effort, reward)
    are bit-identical, the observations differ and decode to the measured state."""
    from prox_env.task.observation import encode
    kw = dict(scenario_overrides={"navigation.scale": 3.0})
    on, off = gym.make("prox_env/ProxOps-v0", **kw), gym.make("prox_env/ProxOps-v0")
    rng = np.random.default_rng(2_000_011)
    o1, i1 = on.reset(seed=2_000_012)
    o0, i0 = off.reset(seed=2_000_012)
    assert on.unwrapped.conditions == off.unwrapped.conditions  # no draw disturbed
    for _ in range(30):
        a = rng.uniform(-1, 1, 6)
        o1, r1, te1, tr1, i1 = on.step(a)
        o0, r0, te0, tr0, i0 = off.step(a)
        assert r1 == r0 and (te1, tr1) == (te0, tr0)
        for k in ("pos_err_m", "att_err_deg", "vel_err_mps", "delta_v_mps"):
            assert i1[k] == i0[k]
        np.testing.assert_array_equal(on.unwrapped.state, off.unwrapped.state)
        assert not np.array_equal(o1, o0)
        m = on.unwrapped.control_snapshot()
        t = on.unwrapped.control_snapshot(truth=True)
        np.testing.assert_array_equal(o1, encode(m.eta_tilde, m.xi_rel, o1[12]))
        np.testing.assert_array_equal(o0, encode(t.eta_tilde, t.xi_rel, o0[12]))
    # the next episode's conditions too: the errors draw nothing from np_random
    on.reset()
    off.reset()
    assert on.unwrapped.conditions == off.unwrapped.conditions


def test_scale_zero_is_off_whatever_the_deviations():
    kw = dict(scenario_overrides={"navigation.scale": 0.0, "navigation.position_white_m": 5.0,
                                  "navigation.correlation_time_s": 3.0})
    a, b = gym.make("prox_env/ProxOps-v1", **kw), gym.make("prox_env/ProxOps-v1")
    assert a.unwrapped.setup.cfg[C_NAV_ON] == 0.0
    oa, _ = a.reset(seed=2_000_013)
    ob, _ = b.reset(seed=2_000_013)
    np.testing.assert_array_equal(oa, ob)
    for _ in range(10):
        act = np.full(6, 0.3)
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb


@pytest.mark.parametrize("name", ["avftc", "tsmc"])
def test_kernel_law_and_python_controller_read_the_same_measured_state(name, fly_base_law):
    """simulate() flies the Python controller on the snapshot of the measured state; the
    kernel's base law reads the same measured state: same commands, same run."""
    s = apply_overrides(load_scenario("paper_tf300"), {"integration.control_period": 1.0,
                                                       "navigation.scale": 3.0})
    env, info, u = fly_base_law(s, name, seed=2_000_014)
    key = int(env.params[P_NAV_KEY])  # the episode's (a single env does not autoreset)
    traj = simulate(apply_overrides(s, {"navigation.seed": key}), make_controller(name, s))
    np.testing.assert_allclose(u, traj.u_applied[:-1], rtol=1e-10, atol=1e-13)
    for k, value in traj.metrics.items():  # the truth's metrics
        assert info["metrics"][k] == pytest.approx(value, rel=1e-9, abs=1e-12), k
    # ... which differ from the errors' run without them
    clean = simulate(apply_overrides(s, {"navigation.scale": 0.0}), make_controller(name, s))
    assert not np.allclose(clean.u_applied, traj.u_applied)
    # the recorded histories are the truth's
    np.testing.assert_allclose(traj.follower_b[-1], env.state[FOLLOWER + S_B:FOLLOWER + S_B + 3],
                               rtol=1e-10)


def test_vector_env_rows_equal_single_envs_with_errors():
    kw = dict(scenario_overrides=NAV1)
    vec = gym.make_vec("prox_env/ProxOps-v0", num_envs=3, vectorization_mode="vector_entry_point",
                       **kw)
    obs, _ = vec.reset(seed=2_000_020)
    singles = [gym.make("prox_env/ProxOps-v0", **kw) for _ in range(3)]
    single_obs = [e.reset(seed=2_000_020 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.array(single_obs))
    rng = np.random.default_rng(2_000_021)
    for _ in range(5):
        acts = rng.uniform(-1, 1, (3, 6))
        obs, rew, *_ = vec.step(acts)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(acts[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rew[i] == r
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(vec.unwrapped.control_snapshot(i).X,
                                      e.unwrapped.control_snapshot().X)


def test_navigation_key_reads_the_generator_without_drawing():
    rng = np.random.default_rng(2_000_030)
    state = rng.bit_generator.state
    k1 = navigation_key(rng)
    assert rng.bit_generator.state == state and k1 == navigation_key(rng)
    rng.random()
    assert navigation_key(rng) != k1
    assert 0 <= k1 < 2 ** 53


@pytest.mark.parametrize("field,value,match", [
    ("scale", -1.0, r"navigation.scale must be in \[0, 1000\]"),
    ("correlation_time_s", 0.0, r"navigation.correlation_time_s must be in \(0, 1e\+07\]"),
    ("position_white_m", float("nan"), "navigation.position_white_m must be finite"),
    ("seed", 1.5, "navigation.seed must be an integer"),
])
def test_bad_settings_name_the_field(field, value, match):
    with pytest.raises(ConfigError, match=match):
        apply_overrides(load_scenario("paper_tf600"), {f"navigation.{field}": value})


def test_the_safety_filter_reads_the_measured_state():
    """Under navigation errors the filter acts on what the policy reads (a flight RTA has
    nothing else): each step's filtered force is filter_force of the MEASURED state (the
    one the observation encodes), bit for bit, and not that of the truth."""
    from prox_env.physics.actuators import saturate
    from prox_env.task.kernel import A_SAFETY, C_PERIOD, C_SAFETY
    from prox_env.task.observation import encode
    from prox_env.task.safety import FS_SIZE, SF_SIZE, filter_force
    kw = dict(scenario_overrides={"navigation.scale": 3.0}, safety_filter=True, tf=60.0)
    env = gym.make("prox_env/ProxOps-v0", **kw).unwrapped
    obs, _ = env.reset(seed=2_000_015, options={"position": [0.0, 12.0, 0.0],
                                                "velocity": [0.0, -1.2, 0.0]})
    cfg, lim = env.setup.cfg, env.limits
    fp = cfg[C_SAFETY:C_SAFETY + SF_SIZE]
    acted = differs = 0
    for _ in range(40):
        x, acc = env.state, env._acc.copy()
        xm = measured_state(x, acc[A_NAV_ERROR:A_NAV_ERROR + NAV_CHANNELS])
        m = control_snapshot(xm, env._t, env.params, env.setup.p_f)
        np.testing.assert_array_equal(obs, encode(m.eta_tilde, m.xi_rel, obs[12]))
        a = np.r_[0.0, 0.0, 0.0, -np.sign(m.Q.T @ m.X)]  # the box's corner at the leader
        phi_bar = saturate(a * lim, lim)[3:]
        want, truth = np.empty(3), np.empty(3)
        for state, out in ((xm, want), (x, truth)):
            filter_force(state, phi_bar.copy(), cfg[C_PERIOD], fp, lim[3:],
                         acc[A_SAFETY:A_SAFETY + FS_SIZE].copy(), out)
        obs, _, te, tr, info = env.step(a)
        np.testing.assert_array_equal(info["u_applied"][3:], want)
        acted += not np.array_equal(want, phi_bar)
        differs += not np.array_equal(want, truth)
        if te or tr:
            break
    assert acted > 5 and differs > 5  # the filter acted, and the measured state mattered
    assert info["status"] != "collision"


def test_simulate_filters_the_measured_state_as_the_kernel_does(fly_base_law):
    """simulate(..., safety_filter=True) under navigation errors: the same filtered forces
    as the kernel's (which reads the measured state, test above), bit for bit, from a start
    8 m from the leader closing at 1 m/s where the filter acts."""
    s = apply_overrides(load_scenario("paper_tf300"), {
        "integration.control_period": 1.0, "integration.tf": 60.0, "navigation.scale": 3.0,
        "initial_relative.position": [0.0, 8.0, 0.0],
        "initial_relative.velocity": [0.0, -1.0, 0.0]})
    env, info, u = fly_base_law(s, seed=2_000_016, safety_filter=True)
    key = int(env.params[P_NAV_KEY])
    traj = simulate(apply_overrides(s, {"navigation.seed": key}), make_controller("avftc", s),
                    safety_filter=True)
    assert info["safety_interventions"] > 0 and traj.safety["safety_interventions"] > 0
    np.testing.assert_array_equal(u, traj.u_applied[:-1])


def test_navigation_allowance_is_k_sigma_of_the_position_error():
    """The barrier radius grows by navigation_sigmas x the per-axis std of the position
    error (white and bias, times the scale), and by nothing with navigation off or k = 0."""
    from prox_env.task.kernel import C_SAFETY
    from prox_env.task.safety import SF_R_S, SafetyFilter, navigation_allowance
    base = load_scenario("paper_tf600")
    assert navigation_allowance(base, 3.0) == 0.0
    s3 = apply_overrides(base, {"navigation.scale": 3.0, "navigation.position_white_m": 0.03,
                                "navigation.position_bias_m": 0.04})
    assert navigation_allowance(s3, 3.0) == pytest.approx(3.0 * 3.0 * 0.05, rel=1e-15)
    assert navigation_allowance(s3, 0.0) == 0.0
    r_s = {}
    for scale, sig in ((0.0, 3.0), (3.0, 3.0), (3.0, 0.0)):
        env = gym.make("prox_env/ProxOps-v0", scenario_overrides={"navigation.scale": scale},
                       safety_filter={"navigation_sigmas": sig}).unwrapped
        r_s[scale, sig] = env.setup.cfg[C_SAFETY + SF_R_S]
    keep = 1.0 + SafetyFilter().margin_m
    assert r_s[0.0, 3.0] == r_s[3.0, 0.0] == keep
    assert r_s[3.0, 3.0] == pytest.approx(keep + 9.0 * math.hypot(0.02, 0.02), rel=1e-12)
    with pytest.raises(ConfigError, match="safety_filter.navigation_sigmas must be"):
        gym.make("prox_env/ProxOps-v0", safety_filter={"navigation_sigmas": -1.0})


def test_the_allowance_keeps_the_true_state_out_under_navigation_errors():
    """A policy that pushes at the leader with full force from 2 m, under navigation x3:
    the filter holds the MEASURED separation at the barrier, so without the allowance the
    true one dips into the keep-out sphere in some episodes; with the default 3 sigma it
    stays out in all (docs/model.md §12.7)."""
    def closest(sigmas, seed):
        env = gym.make("prox_env/ProxOps-v0", scenario_overrides={"navigation.scale": 3.0},
                       safety_filter={"navigation_sigmas": sigmas}, tf=120.0).unwrapped
        env.reset(seed=seed, options={"position": [0.0, 2.0, 0.0],
                                      "velocity": [0.0, -0.1, 0.0]})
        d = np.inf
        while True:
            m = control_snapshot(env.state, env._t, env.params, env.setup.p_f)
            d = min(d, float(np.linalg.norm(m.X)))
            _, _, te, tr, info = env.step(np.r_[0.0, 0.0, 0.0, -np.sign(m.Q.T @ m.X)])
            if te or tr:
                m = control_snapshot(env.state, env._t, env.params, env.setup.p_f)
                return min(d, float(np.linalg.norm(m.X)))
    seeds = range(2_000_300, 2_000_320)
    without = [closest(0.0, s) for s in seeds]
    with_allowance = [closest(3.0, s) for s in seeds]
    assert min(without) < 1.0  # the measured-state barrier alone is not a certificate
    assert min(with_allowance) > 1.0
