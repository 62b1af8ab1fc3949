"""prox-env demos (Minari datasets), the warm start from them, env variants and CAPS."""

import json

import gymnasium as gym
import numpy as np
import pytest

import prox_env  # noqa: F401

pytest.importorskip("minari")
pytest.importorskip("stable_baselines3")

from prox_env.agents.demos import DemoError, load_demos, record_demos  # noqa: E402

SEED = 2_000_010  # analysis seeds


@pytest.fixture(scope="module")
def avftc_demos(tmp_path_factory):
    out = tmp_path_factory.mktemp("demos")
    result = record_demos("avftc", 2, out, seed=SEED, progress=False)
    return out, result


def test_dataset_loads_back_and_matches_a_replay(avftc_demos, monkeypatch):
    """minari.load_dataset with MINARI_DATASETS_PATH finds the dataset; replaying its
    actions from the same seeds gives the same observations, rewards and ends."""
    import minari
    out, result = avftc_demos
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(out))
    ds = minari.load_dataset(result.dataset_id)
    assert ds.total_episodes == 2 and result.episodes == 2
    meta = ds.storage.metadata
    assert meta["algorithm_name"] == "avftc" and meta["prox_env_policy"] == "avftc"
    assert meta["prox_env_env_id"] == "prox_env/ProxOps-v0"
    assert list(meta["prox_env_seeds"]) == [SEED, SEED + 1]
    assert json.loads(meta["prox_env_env_kwargs"]) == {}
    env = gym.make("prox_env/ProxOps-v0")
    for k, ep in enumerate(ds.iterate_episodes()):
        assert list(ds.storage.get_episode_metadata([k]))[0]["seed"] == SEED + k
        obs, _ = env.reset(seed=SEED + k)
        np.testing.assert_array_equal(ep.observations[0], obs)
        for t, action in enumerate(ep.actions):
            obs, reward, term, trunc, info = env.step(action)
            np.testing.assert_array_equal(ep.observations[t + 1], obs)
            assert ep.rewards[t] == pytest.approx(reward, rel=1e-12, abs=1e-12)
            assert (ep.terminations[t], ep.truncations[t]) == (term, trunc)
            np.testing.assert_array_equal(ep.infos["u_applied"][t + 1], info["u_applied"])
            assert ep.infos["pos_err_m"][t + 1, 0] == info["pos_err_m"]
        assert ep.truncations[-1] or ep.terminations[-1]
        assert len(ep.actions) == len(ep.observations) - 1


def test_controller_through_v0_action_space_is_the_controller(avftc_demos):
    """On ProxOps-v0 the recorded actions are AVFTC's command / limits (clipped to the
    action box): the applied wrench is AVFTC's, as its own evaluation applies it."""
    from prox_env.agents.evaluate import evaluate
    out, result = avftc_demos
    ds = load_demos(result.path)
    ep = next(ds.iterate_episodes())
    summary, _ = evaluate(["avftc"], env_id="prox_env/ProxOps-v0", episodes=1, seed=SEED)
    assert ep.infos["delta_v_mps"][-1, 0] == pytest.approx(
        summary["avftc"]["delta_v_mps"], rel=1e-9)


def test_existing_dataset_is_never_overwritten(avftc_demos):
    out, result = avftc_demos
    before = sorted(p.stat().st_mtime_ns for p in result.path.rglob("*") if p.is_file())
    with pytest.raises(DemoError, match="exists"):
        record_demos("avftc", 1, out, seed=SEED, progress=False)
    after = sorted(p.stat().st_mtime_ns for p in result.path.rglob("*") if p.is_file())
    assert before == after


@pytest.mark.parametrize("kwargs, match", [({"episodes": 0}, "--episodes"),
                                           ({"episodes": True}, "--episodes"),
                                           ({"name": "a/b"}, "--name"),
                                           ({"seed": -1}, "--seed")])
def test_bad_requests_name_the_argument(tmp_path, kwargs, match):
    args = {"episodes": 1, **kwargs}
    with pytest.raises(DemoError, match=match):
        record_demos("avftc", args.pop("episodes"), tmp_path, progress=False, **args)


def test_guidance_demos_fly_avftc_until_capture(tmp_path):
    """Through the guidance env's action space AVFTC's demonstration is its own flight:
    the recorded force actions are AVFTC's force / phi_max until capture, then zero."""
    from prox_env.task.observation import OBS_SIZE
    r = record_demos("avftc", 1, tmp_path, env_id="prox_env/ProxOpsGuidance-v1", seed=SEED,
                     progress=False)
    ep = next(load_demos(r.path).iterate_episodes())
    phase = ep.observations[:-1, OBS_SIZE + 12]
    assert phase[0] == 0.0 and phase[-1] == 1.0
    np.testing.assert_array_equal(ep.actions[phase == 1.0], 0.0)
    np.testing.assert_array_equal(ep.actions[:, :3], 0.0)
    assert r.successes == 1  # AVFTC's own flight succeeds on this seed


def test_an_agents_recording_names_the_env_it_flew(tmp_path):
    """The shipped guidance agent flies a ProxOpsGuidance-v1 task on its own v2 hand-over:
    the dataset names v2's id and brake fraction (it replays on v2's interface and is
    refused for a v1 training env), not the task's v1 with no options."""
    from prox_env import GUIDANCE_V2_BRAKE_FRACTION
    from prox_env.agents.demos import recorded_env, replay_env
    r = record_demos("guidance", 1, tmp_path, env_id="prox_env/ProxOpsGuidance-v1", seed=SEED,
                     env_kwargs={"tf": 300.0}, progress=False)
    assert r.dataset_id.startswith("prox_env/ProxOpsGuidance-v1/")  # the task's namespace
    ds = load_demos(r.path)
    env_id, kwargs, first = recorded_env(ds, r.path)
    assert env_id == "prox_env/ProxOpsGuidance-v2" and first == SEED
    assert kwargs["guidance"]["capture_brake_fraction"] == GUIDANCE_V2_BRAKE_FRACTION
    assert kwargs["tf"] == 300.0
    v2 = gym.make("prox_env/ProxOpsGuidance-v2").unwrapped.setup
    replay_env(env_id, kwargs, v2, r.path).close()
    with pytest.raises(DemoError, match="another interface"):
        replay_env(env_id, kwargs, gym.make("prox_env/ProxOpsGuidance-v1").unwrapped.setup,
                   r.path)


@pytest.mark.slow  # trains (behaviour cloning and a value fit, 30 epochs)
def test_warm_start_clones_the_demonstrations(avftc_demos):
    """Behaviour cloning brings the PPO actor's mean action to the demonstrated one."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from prox_env.agents.warmstart import warm_start
    from prox_env.envs.sb3 import make_sb3_vec_env
    _, result = avftc_demos
    venv = VecNormalize(make_sb3_vec_env("prox_env/ProxOps-v0", num_envs=2, seed=7_000_000),
                        norm_reward=False)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, seed=0, device="cpu")
    summary = warm_start(model, venv, {"datasets": [str(result.path)], "epochs": 30,
                                       "batch_size": 256}, log=lambda *_: None)
    assert summary["samples"] == 1200 and summary["episodes"] == 2
    assert summary["after"]["action_mse"] < 0.2 * summary["before"]["action_mse"]
    assert summary["after"]["value_rmse"] < summary["before"]["value_rmse"]
    assert venv.obs_rms.count > 1200  # the statistics saw the demonstrations


def test_env_variants_rows_are_the_variants_envs():
    """ConcatVecEnv of two variants steps each variant's rows as its own vector env."""
    from prox_env.agents.envs import ConcatVecEnv
    from prox_env.envs.sb3 import make_sb3_vec_env
    a = [make_sb3_vec_env("prox_env/ProxOps-v0", num_envs=2, seed=s, tf=t, parallel=False)
         for s, t in ((7_000_000, 400.0), (7_100_000, 600.0))]
    b = [make_sb3_vec_env("prox_env/ProxOps-v0", num_envs=2, seed=s, tf=t, parallel=False)
         for s, t in ((7_000_000, 400.0), (7_100_000, 600.0))]
    cat = ConcatVecEnv(a)
    obs = cat.reset()
    np.testing.assert_array_equal(obs, np.concatenate([v.reset() for v in b]))
    rng = np.random.default_rng(0)
    for _ in range(5):
        act = rng.uniform(-1, 1, (4, 6)).astype(np.float32)
        cat.step_async(act)
        o, r, d, _ = cat.step_wait()
        for j, v in enumerate(b):
            v.step_async(act[2 * j:2 * j + 2])
            oj, rj, dj, _ = v.step_wait()
            np.testing.assert_array_equal(o[2 * j:2 * j + 2], oj)
            np.testing.assert_array_equal(r[2 * j:2 * j + 2], rj)
    assert cat.get_attr("options")[0].tf == 400.0 and cat.get_attr("options")[3].tf == 600.0


def test_caps_loss_is_zero_for_a_constant_policy_and_positive_otherwise():
    import torch

    from prox_env.agents.caps import CAPSPPO
    from prox_env.envs.sb3 import make_sb3_vec_env
    venv = make_sb3_vec_env("prox_env/ProxOps-v0", num_envs=1, seed=7_000_000)
    model = CAPSPPO("MlpPolicy", venv, n_steps=32, batch_size=32, device="cpu", seed=0,
                    caps_temporal=1.0, caps_spatial=1.0, caps_sigma=0.1)
    x = torch.randn(16, venv.observation_space.shape[0])
    loss, l_t, l_s = model.caps_loss(x, x + 1.0, torch.ones(16))
    assert float(l_t) > 0 and float(l_s) > 0
    with torch.no_grad():  # a policy whose mean ignores the state has no CAPS cost
        for p in model.policy.action_net.parameters():
            p.zero_()
    loss, l_t, l_s = model.caps_loss(x, x + 1.0, torch.ones(16))
    assert float(loss) == 0.0
    with pytest.raises(ValueError, match="caps_sigma"):
        CAPSPPO("MlpPolicy", venv, caps_sigma=0.0, device="cpu")


def test_a_dataset_naming_a_module_env_id_is_refused_without_importing_it(avftc_demos, tmp_path):
    """A dataset is untrusted input: its recorded env id of gym's ``module:Env`` form
    (gym.make would import the module) is refused naming the field; nothing is imported."""
    import shutil
    import sys

    from prox_env.agents.demos import demo_transitions, training_env_setup
    _, result = avftc_demos
    copy = tmp_path / "crafted-v0"
    shutil.copytree(result.path, copy)
    meta_path = copy / "data" / "metadata.json"
    meta = json.loads(meta_path.read_text())
    module = "prox_env_test_dataset_side_effect"
    meta["prox_env_env_id"] = f"{module}:Env"
    meta_path.write_text(json.dumps(meta))
    (tmp_path / f"{module}.py").write_text("raise SystemExit('imported')\n")
    sys.path.insert(0, str(tmp_path))
    try:
        env = gym.make("prox_env/ProxOps-v0")
        with pytest.raises(ValueError, match="prox_env_env_id must be a prox_env env id"):
            demo_transitions([copy], training_env_setup(env))
        assert module not in sys.modules
    finally:
        sys.path.remove(str(tmp_path))
