"""The native vector env against N independent single envs (SyncVectorEnv), its
autoreset modes, bad inputs, and Stable-Baselines3 through the adapter."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import prox_env  # noqa: F401  (registers the ids)
from prox_env.envs.env import ProxOpsEnv
from prox_env.task.episode import RandomizationRanges
from prox_env.envs.vector_env import ProxOpsVectorEnv

N = 4
# Short episodes whose rows leave the range at different steps: terminations,
# truncations and desynchronised autoresets within 20 steps (seed 3).
KWARGS = dict(tf=8.0, max_range=900.0, **prox_env.REGISTERED_TIMING,
              randomization=RandomizationRanges(position_offset_m=50.0, velocity_offset_mps=30.0))
SEED = 3


def assert_same(a, b, path="infos"):
    """Equal values, dtypes, shapes and keys, recursively (object arrays elementwise)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), (path, sorted(a.keys() ^ b.keys()))
        for key in a:
            assert_same(a[key], b[key], f"{path}[{key!r}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray), path
        assert (a.dtype, a.shape) == (b.dtype, b.shape), (path, a.dtype, b.dtype, a.shape, b.shape)
        if a.dtype == object:
            for i, (x, y) in enumerate(zip(a, b)):
                assert_same(x, y, f"{path}[{i}]")
        else:
            np.testing.assert_array_equal(a, b, err_msg=path)
    else:
        assert type(a) is type(b) and (a == b or (a is None and b is None)), (path, a, b)


def paired_envs(mode, n=N, **kwargs):
    kw = {**KWARGS, **kwargs}
    vec = ProxOpsVectorEnv(n, autoreset_mode=mode, **kw)
    ref = SyncVectorEnv([lambda: ProxOpsEnv(**kw) for _ in range(n)], autoreset_mode=mode)
    return vec, ref


#: v0's options and v2's (the budgeted stepping with the lean infos).
VERSIONS = {"v0": {}, "v2": {"stepping": "budgeted", "info": "lean"}}


@pytest.mark.parametrize("version", list(VERSIONS))
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_equals_independent_single_envs_across_autoresets(mode, version):
    vec, ref = paired_envs(mode, **VERSIONS[version])
    obs_v, info_v = vec.reset(seed=SEED)
    obs_r, info_r = ref.reset(seed=SEED)
    np.testing.assert_array_equal(obs_v, obs_r)
    assert_same(info_v, info_r)
    rng = np.random.default_rng(0)
    ends = set()
    for k in range(20):
        actions = rng.uniform(-1, 1, (N, 6)).astype(np.float32)
        out_v, out_r = vec.step(actions), ref.step(actions)
        for x, y in zip(out_v[:4], out_r[:4]):
            assert x.dtype == y.dtype
            np.testing.assert_array_equal(x, y)
        assert_same(out_v[4], out_r[4])
        if "u_applied" in out_v[4]:
            stepped = out_v[4]["_u_applied"]
            np.testing.assert_array_equal(vec.applied_wrench[stepped],
                                          out_v[4]["u_applied"][stepped])
        terminated, truncated = out_v[2], out_v[3]
        ends |= {("terminated", k) for _ in terminated[terminated]}
        ends |= {("truncated", k) for _ in truncated[truncated]}
    kinds = {kind for kind, _ in ends}
    assert kinds == {"terminated", "truncated"} and len({k for _, k in ends}) >= 3


def test_reset_mask_with_autoreset_disabled():
    vec, ref = paired_envs(AutoresetMode.DISABLED, tf=2.0)
    for env in (vec, ref):
        env.reset(seed=SEED)
    zeros = np.zeros((N, 6))
    for _ in range(2):
        out_v, out_r = vec.step(zeros), ref.step(zeros)
        assert_same(out_v[4], out_r[4])
    assert out_v[3].all()
    with pytest.raises(RuntimeError, match="reset_mask"):
        vec.step(zeros)
    mask = np.array([True, False, True, False])
    obs_v, info_v = vec.reset(options={"reset_mask": mask})
    obs_r, info_r = ref.reset(options={"reset_mask": mask.copy()})
    np.testing.assert_array_equal(obs_v, obs_r)
    assert_same(info_v, info_r)


def test_rows_follow_the_single_env_seeding_convention():
    vec = ProxOpsVectorEnv(3)
    obs, _ = vec.reset(seed=10)
    for i in range(3):
        single = ProxOpsEnv()
        obs_i, _ = single.reset(seed=10 + i)
        np.testing.assert_array_equal(obs[i], obs_i)
        assert single.conditions == vec.conditions[i]


def test_row_snapshot_is_the_single_env_snapshot():
    vec = ProxOpsVectorEnv(2, **prox_env.REGISTERED_TIMING)
    single = ProxOpsEnv(**prox_env.REGISTERED_TIMING)
    vec.reset(seed=4)
    single.reset(seed=5)
    action = np.full(6, 0.3)
    vec.step(np.stack([action, action]))
    single.step(action)
    a, b = vec.control_snapshot(1), single.control_snapshot()
    assert a.t == b.t == 1.0
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_parallel_and_serial_loops_agree():
    a = ProxOpsVectorEnv(5, parallel=True)
    b = ProxOpsVectorEnv(5, parallel=False)
    acts = np.random.default_rng(2).uniform(-1, 1, (5, 5, 6))
    for env in (a, b):
        env.reset(seed=0)
    for act in acts:
        out_a, out_b = a.step(act), b.step(act)
        for x, y in zip(out_a, out_b):
            assert_same(x, y)


def test_make_vec_uses_the_native_implementation():
    envs = gym.make_vec("prox_env/ProxOps-v0", num_envs=3)
    assert isinstance(envs.unwrapped, ProxOpsVectorEnv)
    assert envs.action_space.shape == (3, 6) and envs.observation_space.shape == (3, 13)
    envs = gym.make_vec("prox_env/ProxOpsPaper-v0", num_envs=2,
                        vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.SAME_STEP, control_period=0.1)
    obs, _ = envs.reset(seed=0)
    np.testing.assert_array_equal(obs[0], obs[1])  # the fixed paper case in every row
    assert envs.unwrapped.autoreset_mode == AutoresetMode.SAME_STEP
    assert envs.unwrapped.scenario.integration.control_period == 0.1


def test_bad_inputs_raise_and_leave_the_state():
    vec = ProxOpsVectorEnv(3)
    with pytest.raises(RuntimeError, match="before reset"):
        vec.step(np.zeros((3, 6)))
    vec.reset(seed=0)
    xs = vec.states
    bad = np.zeros((3, 6))
    bad[2, 4] = np.nan
    with pytest.raises(ValueError, match=r"actions\[2\] must be finite"):
        vec.step(bad)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((2, 6)))
    np.testing.assert_array_equal(vec.states, xs)
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": [True, False, True]})
    with pytest.raises(ValueError, match="unknown reset option"):
        vec.reset(options={"bogus": 1})
    with pytest.raises(ValueError, match="num_envs"):
        ProxOpsVectorEnv(0)
    with pytest.raises(ValueError, match="autoreset_mode"):
        ProxOpsVectorEnv(2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="keep_out_radius"):
        ProxOpsVectorEnv(2, keep_out_radius=-1.0)


def test_sb3_adapter_infos_and_ppo_learns():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from prox_env.envs.sb3 import SB3VecEnv, make_sb3_vec_env

    with pytest.raises(ValueError, match="SAME_STEP"):
        SB3VecEnv(ProxOpsVectorEnv(2))
    venv = make_sb3_vec_env("prox_env/ProxOps-v0", num_envs=2, seed=0, tf=3.0)
    obs = venv.reset()
    assert obs.shape == (2, 13) and venv.reset_infos[0]["status"] == "running"
    for _ in range(3):
        obs, rewards, dones, infos = venv.step(np.zeros((2, 6), dtype=np.float32))
    assert dones.all() and rewards.dtype == np.float32
    for info in infos:
        assert info["TimeLimit.truncated"] is True and info["status"] == "time_limit"
        assert info["terminal_observation"].shape == (13,) and "metrics" in info
        assert info["terminal_observation"][12] == 0.0 and obs[0][12] == 1.0

    model = PPO("MlpPolicy", VecMonitor(make_sb3_vec_env(num_envs=4, seed=0, tf=20.0)),
                n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=256)
    assert model.num_timesteps == 256 and len(model.ep_info_buffer) > 0


# ------------------------------------------------------------------ issue 20
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_vector_env_round_trips_mid_episode(how):
    import copy
    import pickle
    vec = ProxOpsVectorEnv(3, scenario_overrides={"controllers.avftc.rho": 20})
    vec.reset(seed=[5, 6, 7])
    rng = np.random.default_rng(2_000_002)
    for _ in range(4):
        vec.step(rng.uniform(-1, 1, (3, 6)))
    twin = pickle.loads(pickle.dumps(vec)) if how == "pickle" else copy.deepcopy(vec)
    for _ in range(5):
        a = rng.uniform(-1, 1, (3, 6))
        x, y = vec.step(a), twin.step(a)
        for u, v in zip(x[:4], y[:4]):
            np.testing.assert_array_equal(u, v)
    np.testing.assert_array_equal(vec.reset()[0], twin.reset()[0])  # generators copied


def test_make_vec_refuses_more_rows_than_it_can_serve():
    from prox_env.envs.vector_env import MAX_NUM_ENVS
    with pytest.raises(ValueError, match=f"num_envs must be an integer in \\[1, {MAX_NUM_ENVS:,}\\]"):
        gym.make_vec("prox_env/ProxOps-v0", num_envs=10**6,
                     vectorization_mode="vector_entry_point")
