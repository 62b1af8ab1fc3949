"""The Gymnasium env: registration, API checkers, seeding, episodes, bad inputs, the
controller adaptor against the direct simulation, pickling, rendering."""

import math
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest

import prox_env  # noqa: F401  (registers the ids)
from prox_env.scenario.config import load_scenario
from prox_env.task.control import ControllerDiverged
from prox_env.envs.env import ProxOpsEnv
from prox_env.task.episode import (OPTION_KEYS, RandomizationRanges, episode_arrays,
                                   inertia_is_physical, paper_conditions, sample_episode)
from prox_env.physics.layout import P_FOLLOWER_M
from prox_env.task.observation import decode
from prox_env.envs.policy_adapter import ControllerPolicy
from prox_env.task.scoring import (METRIC_KEYS, REWARD_TERM_KEYS, RewardWeights, episode_return,
                                   tracking_errors)
from prox_env.task.sim import simulate

IDS = ("prox_env/ProxOps-v0", "prox_env/ProxOpsPaper-v0")
STEP_KEYS = {"t", "status", "pos_err_m", "att_err_deg", "vel_err_mps", "angvel_err_radps",
             *REWARD_TERM_KEYS, "u_cmd", "u_applied", "delta_v_mps", "torque_impulse_Nms"}


class PD:
    """A deterministic PD law on the snapshot (the test's stand-in for a baseline)."""

    name = "pd"
    KP = np.array([0.02, 0.02, 0.02, 0.01, 0.01, 0.01])
    KD = np.array([0.5, 0.5, 0.5, 0.3, 0.3, 0.3])

    def reset(self):
        self.calls = 0

    def __call__(self, snap):
        self.calls += 1
        return -self.KP * snap.eta_tilde - self.KD * snap.xi_rel


def rollout(env, seed, n_steps, action_seed=0, options=None):
    obs, info = env.reset(seed=seed, options=options)
    rng = np.random.default_rng(action_seed)
    out = [(obs, info)]
    for _ in range(n_steps):
        out.append(env.step(rng.uniform(-1, 1, 6).astype(np.float32)))
    return out


# ------------------------------------------------------------------ registration, checkers
@pytest.mark.parametrize("env_id", IDS)
def test_make_and_spaces(env_id):
    env = gym.make(env_id)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (6,), np.float32)
    assert env.observation_space.shape == (13,) and env.observation_space.dtype == np.float32
    assert env.unwrapped.control_period == 1.0
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_without_warnings(env_id):
    from gymnasium.utils.env_checker import check_env
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env_without_warnings(env_id):
    from stable_baselines3.common.env_checker import check_env
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, warn=True)
    env.close()


#: The registered ids whose ``gym.make`` returns the env itself (no OrderEnforcing, no
#: PassiveEnvChecker: prox_env._UNWRAPPED_MAKE), read from the registry.
UNWRAPPED_IDS = sorted(i for i, spec in gym.registry.items()
                       if i.startswith("prox_env/") and not spec.order_enforce)


def test_only_v2_is_made_without_wrappers():
    assert UNWRAPPED_IDS == ["prox_env/ProxOps-v2", "prox_env/ProxOpsPaper-v2"]
    for env_id in UNWRAPPED_IDS:
        assert gym.registry[env_id].disable_env_checker
    env = gym.make(IDS[0])  # v0 keeps Gymnasium's default wrappers
    assert isinstance(env, gym.wrappers.OrderEnforcing)
    assert isinstance(env.env, gym.wrappers.PassiveEnvChecker)


@pytest.mark.parametrize("env_id", UNWRAPPED_IDS)
def test_env_made_without_wrappers_keeps_their_guarantees(env_id):
    """What OrderEnforcing and PassiveEnvChecker guard, the env does itself: step() and
    render() refused before reset(), step() after the end, Gymnasium's check_env
    passes on what gym.make returns; bad actions get their one-line errors."""
    from gymnasium.utils.env_checker import check_env
    env = gym.make(env_id, tf=2.0)
    assert env is env.unwrapped and isinstance(env, ProxOpsEnv)
    with pytest.raises(RuntimeError, match=r"step\(\) before reset"):
        env.step(np.zeros(6, dtype=np.float32))
    with pytest.raises(RuntimeError, match=r"render\(\) before reset"):
        env.render()
    env.reset(seed=2_000_000)
    for bad, words in (([np.nan] * 6, "finite"), (np.zeros(5), "shape"),
                       (np.full(6, np.inf, dtype=np.float32), "finite"), ("abc", "real numbers")):
        with pytest.raises(ValueError, match=words):
            env.step(bad)
    assert env.control_step == 0  # refused actions change nothing
    env.step(np.zeros(6, dtype=np.float32))
    *_, truncated, info = env.step(np.zeros(6, dtype=np.float32))
    assert truncated and info["status"] == "time_limit"
    with pytest.raises(RuntimeError, match="time_limit"):
        env.step(np.zeros(6, dtype=np.float32))
    made = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(made)
    made.close()
    env.close()


def test_import_stays_light():
    code = ("import sys, gymnasium as gym, prox_env; gym.make('prox_env/ProxOps-v0');"
            "heavy = [m for m in ('matplotlib', 'torch', 'stable_baselines3') if m in sys.modules];"
            "assert not heavy, heavy")
    subprocess.run([sys.executable, "-c", code], check=True)


# ------------------------------------------------------------------ seeding, episodes
def test_same_seed_same_rollout_different_seed_different_start():
    env = gym.make(IDS[0])
    a, b = rollout(env, 7, 20), rollout(env, 7, 20)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            if isinstance(u, dict):
                assert u.keys() == v.keys()
                for k in u:
                    np.testing.assert_array_equal(u[k], v[k])
            else:
                np.testing.assert_array_equal(u, v)
    c = rollout(env, 8, 0)
    assert not np.array_equal(a[0][0], c[0][0])


def test_paper_env_is_the_fixed_paper_case():
    env = gym.make(IDS[1])
    obs1, _ = env.reset(seed=1)
    obs2, _ = env.reset(seed=2)
    np.testing.assert_array_equal(obs1, obs2)
    scenario = load_scenario("paper_tf600")
    x0, p = episode_arrays(scenario, paper_conditions(scenario))
    np.testing.assert_array_equal(env.unwrapped.state, x0)  # bit for bit what simulate flies
    np.testing.assert_array_equal(env.unwrapped.params, p)
    eta, xi_rel, t_left = decode(obs1)
    np.testing.assert_allclose(np.linalg.norm(eta[:3]), math.radians(120.0), rtol=1e-6)
    assert t_left == 1.0


def test_randomised_draws_stay_in_the_documented_ranges():
    scenario = load_scenario("paper_tf600")
    ranges = RandomizationRanges()
    rng = np.random.default_rng(0)
    centre = np.array(scenario.initial_relative.position)
    v0, w0 = np.array(scenario.initial_relative.velocity), \
        np.array(scenario.initial_relative.angular_velocity)
    for _ in range(300):
        c = sample_episode(rng, scenario, ranges)
        assert np.all(np.abs(np.array(c.position) - centre) <= 200.0)
        assert np.all(np.abs(np.array(c.velocity) - v0) <= 1.0)
        assert 60.0 <= c.attitude_angle_deg <= 150.0
        assert np.linalg.norm(c.attitude_axis) == pytest.approx(1.0)
        assert np.all(np.abs(np.array(c.angular_velocity) - w0) <= 2e-3)
        assert all(0.7 <= f <= 1.3 for f in c.inertia_factor)
        assert inertia_is_physical(c.follower_inertia(scenario))
        assert 0.9 <= c.mass_factor <= 1.1 and 0.0 <= c.disturbance_phase < 2000.0


def test_reset_options_pin_values_without_changing_the_other_draws():
    env = gym.make(IDS[0]).unwrapped
    env.reset(seed=3)
    free = env.conditions
    env.reset(seed=3, options={"mass_factor": 1.05, "position": [400.0, 0.0, 0.0]})
    pinned = env.conditions
    assert pinned.mass_factor == 1.05 and pinned.position == (400.0, 0.0, 0.0)
    for key in OPTION_KEYS:
        if key not in ("mass_factor", "position"):
            assert getattr(pinned, key) == getattr(free, key), key
    assert env.control_snapshot().X == pytest.approx([400.0, 0.0, 0.0])
    assert env.params[P_FOLLOWER_M] == pytest.approx(1.05 * 56.7)


@pytest.mark.parametrize("options, words", [
    ({"bogus": 1}, "unknown reset option"),
    ({"position": [1.0, 2.0]}, "options['position']"),
    ({"position": [0.5, 0.0, 0.0]}, "options['position']"),
    ({"position": [6000.0, 0.0, 0.0]}, "options['position']"),
    ({"attitude_angle_deg": 200.0}, "options['attitude_angle_deg']"),
    ({"attitude_axis": [0, 0, 0]}, "options['attitude_axis']"),
    ({"mass_factor": -1.0}, "options['mass_factor']"),
    ({"inertia_factor": [0.1, 0.1, 10.0]}, "triangle inequality"),
    ({"disturbance_phase": float("nan")}, "options['disturbance_phase']"),
])
def test_bad_reset_options_raise(options, words):
    env = gym.make(IDS[0])
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("]", r"\]")):
        env.reset(seed=0, options=options)


# ------------------------------------------------------------------ steps and info
def test_info_and_reward_terms_sum_exactly():
    env = gym.make(IDS[0])
    _, info0 = env.reset(seed=0)
    assert info0["status"] == "running" and info0["t"] == 0.0
    rng = np.random.default_rng(0)
    for k in range(1, 6):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 6))
        assert STEP_KEYS <= info.keys() and "metrics" not in info
        assert reward == sum(info[key] for key in REWARD_TERM_KEYS)  # exactly, in this order
        assert info["t"] == k * 1.0 and info["status"] == "running"
        eta, xi_rel, t_left = decode(obs)
        att, pos, vel, rate = tracking_errors(eta, xi_rel)
        np.testing.assert_allclose([att, pos, vel, rate],
                                   [info["att_err_deg"], info["pos_err_m"], info["vel_err_mps"],
                                    info["angvel_err_radps"]], rtol=1e-5)
        assert t_left == pytest.approx(1.0 - k / 600.0)


def test_float64_action_is_not_rounded_and_saturation_is_the_clip():
    env = gym.make(IDS[1])
    env.reset(seed=0)
    limits = env.unwrapped.limits
    action = np.array([0.1 + 1e-12, -0.3, 2.5, 0.7, -5.0, 1.0 / 3.0])
    _, _, _, _, info = env.step(action)
    np.testing.assert_array_equal(info["u_cmd"], action * limits)
    np.testing.assert_array_equal(info["u_applied"], np.clip(action, -1, 1) * limits)
    assert info["delta_v_mps"] == pytest.approx(
        np.linalg.norm(info["u_applied"][3:]) / (1.1 * 56.7) * 1.0)


@pytest.mark.parametrize("action, words", [
    (np.array([0.0, np.nan, 0, 0, 0, 0]), "finite"),
    (np.array([0.0, 0, 0, np.inf, 0, 0], dtype=np.float32), "finite"),
    (np.zeros(5), "shape"),
    (np.zeros((1, 6)), "shape"),
    ("left", "real numbers"),
    (["1"] * 6, "real numbers"),  # strings are not coerced
    ([True, False, True, False, True, False], "real numbers"),  # nor booleans
    (np.ones(6) * (1 + 1j), "real numbers"),  # nor complex (the imaginary part dropped)
    (np.ma.masked_array(np.zeros(6), mask=[1, 0, 0, 0, 0, 0]), "masked"),
    (np.full(6, 1.7e308), "representable"),  # action * limits overflows to inf
    (np.array([object()] * 6), "real numbers"),
])
def test_bad_actions_raise_and_leave_the_state(action, words):
    env = gym.make(IDS[1])
    env.reset(seed=0)
    x = env.unwrapped.state
    with pytest.raises(ValueError, match=words):
        env.step(action)
    np.testing.assert_array_equal(env.unwrapped.state, x)
    assert env.unwrapped.control_step == 0
    env.step(np.zeros(6))  # still usable


@pytest.mark.parametrize("kwargs, words", [
    ({"control_period": 0.15}, "control_period"),
    ({"control_period": 0.0}, "control_period"),
    ({"control_period": "1"}, "control_period"),
    ({"tf": 600.05}, "tf"),  # not a whole multiple of the 0.1 s control period
    ({"dt": -0.1}, "dt"),
    ({"keep_out_radius": -1.0}, "keep_out_radius"),
    ({"keep_out_radius": 6.0}, "keep_out_radius"),
    ({"max_range": 1.0}, "max_range"),
    ({"max_range": 1000.0}, "max_range"),  # the randomised starts reach 1109 m
    ({"scenario": 3}, "scenario"),
    ({"scenario": "no_such_scenario"}, "no_such_scenario"),
    ({"reward_weights": {"position": -1.0}}, "reward_weights.position"),
    ({"reward_weights": 1.0}, "reward_weights"),
    ({"randomization": {"mass_factor": (0.0, 1.0)}}, "randomization.mass_factor"),
    ({"randomization": "wide"}, "randomization"),
    ({"render_mode": "human"}, "render_mode"),
])
def test_bad_constructor_arguments_name_the_problem(kwargs, words):
    with pytest.raises(ValueError, match=words):
        ProxOpsEnv(**kwargs)


def test_unknown_constructor_argument_fails():
    with pytest.raises(TypeError, match="bogus"):
        ProxOpsEnv(bogus=1)


def test_step_outside_an_episode_raises():
    env = ProxOpsEnv(tf=2.0, **prox_env.REGISTERED_TIMING)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros(6))
    env.reset(seed=0)
    env.step(np.zeros(6))
    *_, truncated, info = env.step(np.zeros(6))
    assert truncated and info["status"] == "time_limit"
    with pytest.raises(RuntimeError, match="time_limit"):
        env.step(np.zeros(6))


# ------------------------------------------------------------------ episode end
def test_zero_action_on_the_paper_env_runs_to_the_time_limit():
    env = gym.make(IDS[1])
    env.reset(seed=0)
    steps, ret, done = 0, 0.0, False
    while not done:
        _, reward, terminated, truncated, info = env.step(np.zeros(6))
        steps, ret, done = steps + 1, ret + reward, terminated or truncated
    assert steps == 600 and truncated and not terminated
    assert info["status"] == "time_limit" and info["t"] == 600.0
    assert tuple(info["metrics"]) == METRIC_KEYS and info["is_success"] is False
    assert info["metrics"]["delta_v_mps"] == 0.0
    traj = simulate(env.unwrapped.scenario)  # zero control at the env's 1 s period
    assert info["metrics"] == traj.metrics
    assert ret == pytest.approx(episode_return(traj.eta, traj.xi_rel, traj.u_applied,
                                               env.unwrapped.limits, 1.0), rel=1e-12)


def test_collision_terminates_with_the_terminal_penalty():
    env = gym.make(IDS[0])
    env.reset(seed=0, options={"position": [3.0, 0.0, 0.0], "velocity": [-2.0, 0.0, 0.0]})
    done = False
    while not done:
        _, reward, terminated, truncated, info = env.step(np.zeros(6))
        done = terminated or truncated
    assert terminated and not truncated and info["status"] == "collision"
    assert info["pos_err_m"] < 6.1 and 0.0 < info["t"] < 3.0
    remaining = 600.0 - info["t"]
    assert info["reward_terminal"] == pytest.approx(-RewardWeights().total_weight * remaining)
    assert reward == sum(info[k] for k in REWARD_TERM_KEYS)
    assert set(info["metrics"]) == set(METRIC_KEYS) and not info["is_success"]


def test_leaving_the_range_terminates():
    env = gym.make(IDS[0], max_range=2000.0)
    env.reset(seed=0, options={"position": [1990.0, 0.0, 0.0], "velocity": [20.0, 0.0, 0.0]})
    _, _, terminated, _, info = env.step(np.zeros(6))
    assert terminated and info["status"] == "out_of_range"
    assert info["t"] == pytest.approx(0.5)  # cut at the first RK4 step beyond 2000 m


def test_non_finite_state_terminates_with_a_finite_observation():
    env = gym.make(IDS[1])
    obs0, _ = env.reset(seed=0)
    env.unwrapped._x[30] = np.nan  # a follower rate: white-box fault injection
    obs, reward, terminated, _, info = env.step(np.zeros(6))
    assert terminated and info["status"] == "non_finite"
    np.testing.assert_array_equal(obs, obs0)  # the last finite observation
    assert math.isfinite(reward) and math.isnan(info["metrics"]["pos_err_m"])


# ------------------------------------------------------------------ controller adaptor
def test_controller_through_the_env_equals_simulate():
    """ProxOpsPaper-v0 at the paper's 0.1 s: env + ControllerPolicy follows simulate's
    arithmetic (snapshot at t_k, command, saturate, RK4 with the wrench held)."""
    env = gym.make(IDS[1], control_period=0.1)
    policy = ControllerPolicy(PD(), env)
    obs, _ = env.reset(seed=0)
    ret, done, start = 0.0, False, True
    while not done:
        action, state = policy.predict(obs, episode_start=np.array([start]))
        assert state is None and action.dtype == np.float64
        obs, reward, terminated, truncated, info = env.step(action)
        ret, done, start = ret + reward, terminated or truncated, False
    assert info["status"] == "time_limit" and env.unwrapped.control_step == 6000
    scenario = env.unwrapped.scenario
    assert scenario == load_scenario("paper_tf600")
    traj = simulate(scenario, PD())
    for key in METRIC_KEYS:
        assert info["metrics"][key] == pytest.approx(traj.metrics[key], rel=1e-12, abs=1e-15)
    assert ret == pytest.approx(episode_return(traj.eta, traj.xi_rel, traj.u_applied,
                                               env.unwrapped.limits, 0.1), rel=1e-12)


def test_controller_policy_resets_batches_and_checks():
    env = gym.make(IDS[1])
    pd = PD()
    policy = ControllerPolicy(pd, env)
    obs, _ = env.reset(seed=0)
    a1, _ = policy.predict(obs)  # episode_start None at step 0: resets the controller
    assert pd.calls == 1 and a1.shape == (6,)
    env.step(a1)
    a2, _ = policy.predict(obs[None, :], episode_start=np.array([False]))
    assert pd.calls == 2 and a2.shape == (1, 6)
    policy.predict(obs, episode_start=np.array([True]))
    assert pd.calls == 1

    class Broken(PD):
        def __call__(self, snap):
            return np.full(6, np.nan)

    with pytest.raises(ValueError, match="not finite"):
        ControllerPolicy(Broken(), env).predict(obs)

    class Diverging(PD):
        def __call__(self, snap):
            raise ControllerDiverged("c2 escaped")

    with pytest.raises(ControllerDiverged):
        ControllerPolicy(Diverging(), env).predict(obs)
    with pytest.raises(ValueError, match="ProxOpsEnv"):
        ControllerPolicy(PD(), gym.make("Pendulum-v1"))


def test_control_period_of_a_tenth_of_a_second():
    env = gym.make(IDS[0], control_period=0.1, tf=1.0)
    env.reset(seed=0)
    for k in range(1, 11):
        *_, truncated, info = env.step(np.zeros(6))
        assert info["t"] == pytest.approx(0.1 * k) and truncated == (k == 10)


# ------------------------------------------------------------------ pickling, processes, render
def test_pickle_round_trip():
    env = gym.make(IDS[0], tf=30.0)
    clone = pickle.loads(pickle.dumps(env))
    a, b = rollout(env, 5, 3), rollout(clone, 5, 3)
    np.testing.assert_array_equal(a[-1][0], b[-1][0])
    assert a[-1][1] == b[-1][1]


@pytest.mark.slow  # starts SB3 subprocess workers
def test_runs_under_sb3_subproc_vec_env():
    from stable_baselines3.common.vec_env import SubprocVecEnv
    # a fresh worker process: "module:id" makes gym.make import prox_env (registration)
    venv = SubprocVecEnv([lambda: gym.make("prox_env:prox_env/ProxOps-v0", tf=3.0)] * 2)
    try:
        venv.seed(0)
        obs = venv.reset()
        assert obs.shape == (2, 13)
        for _ in range(4):
            obs, rewards, dones, infos = venv.step(np.zeros((2, 6), dtype=np.float32))
        assert obs.shape == (2, 13) and rewards.shape == (2,)
        assert "is_success" in infos[0] or not dones[0]
    finally:
        venv.close()


def test_render_rgb_array():
    env = gym.make(IDS[0], render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(6))
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    renderer = env.unwrapped._renderer
    env.step(np.zeros(6))
    assert env.render().shape == img.shape and env.unwrapped._renderer is renderer
    env.close()


# ------------------------------------------------------------------ issue 20
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_an_env_built_from_a_scenario_object_round_trips(how):
    import copy
    env = ProxOpsEnv(scenario=load_scenario("paper_tf600", {"controllers.avftc.rho": 20}))
    env.reset(seed=3)
    env.step(np.full(6, 0.2))
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    for _ in range(3):
        a, b = env.step(np.full(6, -0.1)), twin.step(np.full(6, -0.1))
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1]


@pytest.mark.parametrize("path, condition, value", [
    ("disturbance.phase", "disturbance_phase", 123.0),
    ("follower.mass_factor", "mass_factor", 1.05),
    ("initial_relative.attitude_angle_deg", "attitude_angle_deg", 33.0),
])
def test_an_explicit_override_of_a_drawn_quantity_wins_on_a_randomised_id(path, condition,
                                                                          value):
    plain = gym.make("prox_env/ProxOps-v0").unwrapped
    pinned = gym.make("prox_env/ProxOps-v0", scenario_overrides={path: value}).unwrapped
    for seed in (2_000_003, 2_000_004):
        plain.reset(seed=seed)
        pinned.reset(seed=seed)
        assert getattr(pinned.conditions, condition) == value
        assert getattr(plain.conditions, condition) != value
        for other in ("position", "velocity", "angular_velocity"):  # the other draws
            assert getattr(pinned.conditions, other) == getattr(plain.conditions, other)


def test_an_inertia_override_pins_the_scenario_inertia():
    env = gym.make("prox_env/ProxOps-v0",
                   scenario_overrides={"follower.inertia_factor": 1.5}).unwrapped
    env.reset(seed=2_000_005)
    np.testing.assert_array_equal(env.conditions.follower_inertia(env.scenario),
                                  env.scenario.follower.inertia_true)
    assert env.conditions.inertia_factor is None
