"""Off-policy learning from demonstrations (agents/rlpd.py) and the demonstration
transitions it reads (agents/demos.py): reward replay, DAgger labels, the mixed buffer,
LayerNorm critics, the actor delay, saving and loading."""

import json

import numpy as np
import pytest

import prox_env  # noqa: F401

pytest.importorskip("minari")
pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")

from prox_env.agents.demos import (DemoError, demo_transitions, load_demos,  # noqa: E402
                                   record_demos)

SEED = 2_000_020  # analysis seeds
#: Episodes of 300 control steps of 2 s (AVFTC's gains are set for t_f = 600 s: with a
#: shorter t_f its adaptive estimates escape).
SHORT = {"control_period": 2.0}
STEPS = 300
FUEL = {"fuel": 3.0, "action_rate": 1.0}


@pytest.fixture(scope="module")
def v1_demos(tmp_path_factory):
    """AVFTC on ProxOps-v1 twice: with the benchmark reward and with a training reward."""
    out = tmp_path_factory.mktemp("demos")
    plain = record_demos("avftc", 2, out, env_id="prox_env/ProxOps-v1", env_kwargs=SHORT,
                         seed=SEED, name="plain", progress=False)
    fuel = record_demos("avftc", 2, out, env_id="prox_env/ProxOps-v1",
                        env_kwargs={**SHORT, "reward_weights": FUEL}, seed=SEED, name="fuel",
                        progress=False)
    return plain, fuel


def _setup(env_id="prox_env/ProxOps-v1", **kwargs):
    import gymnasium as gym
    env = gym.make(env_id, **{**SHORT, **kwargs})
    setup = env.unwrapped.setup
    env.close()
    return setup


def test_replayed_rewards_are_those_of_a_recording_with_that_reward(v1_demos):
    """Replaying the benchmark-reward recording on a training reward gives, step for step,
    the rewards that the same episodes recorded with that reward hold."""
    plain, fuel = v1_demos
    replayed = demo_transitions([str(plain.path)], _setup(reward_weights=FUEL))
    recorded = demo_transitions([str(fuel.path)])
    as_is = demo_transitions([str(plain.path)])
    np.testing.assert_allclose(replayed.rewards, recorded.rewards, rtol=1e-6, atol=1e-6)
    assert not np.allclose(as_is.rewards, recorded.rewards)  # the fuel term changes them
    np.testing.assert_array_equal(replayed.observations, recorded.observations)
    assert replayed.episodes == 2 and len(replayed) == 2 * STEPS
    # each episode ends once, by truncation at t_f; the next observation is the step's
    assert replayed.dones.sum() == 2 and replayed.timeouts.sum() == 2
    np.testing.assert_array_equal(replayed.next_observations[:STEPS - 1],
                                  replayed.observations[1:STEPS])


def test_demonstrations_of_another_interface_are_refused(v1_demos):
    """A training env with another action filter (or observation) cannot use them: the
    error names the option."""
    plain, _ = v1_demos
    with pytest.raises(DemoError, match="action_filter_s"):
        demo_transitions([str(plain.path)], _setup(action_filter_s=1.0))


def test_expert_labels_the_states_the_policy_visits(tmp_path):
    """--expert: the env is flown by the policy (zero control here), and the expert's
    action for each visited observation is the info expert_action; at the reset state it
    is the expert's own first action."""
    own = record_demos("avftc", 1, tmp_path, env_id="prox_env/ProxOps-v1", env_kwargs=SHORT,
                       seed=SEED, name="own", progress=False)
    dagger = record_demos("zero", 1, tmp_path, env_id="prox_env/ProxOps-v1",
                          env_kwargs=SHORT, seed=SEED, name="dagger", expert="avftc",
                          progress=False)
    ep_own = next(load_demos(own.path).iterate_episodes())
    ep = next(load_demos(dagger.path).iterate_episodes())
    np.testing.assert_array_equal(ep.actions, 0.0)  # the policy flew
    labels = ep.infos["expert_action"]
    assert labels.shape == (STEPS + 1, 6)
    np.testing.assert_allclose(labels[0], ep_own.actions[0], rtol=1e-6, atol=1e-7)
    assert np.abs(labels[1:-1]).max() > 0.1  # the expert keeps acting on the drifting states
    tr = demo_transitions([str(dagger.path)])
    np.testing.assert_array_equal(tr.expert_actions, np.clip(labels[:-1], -1, 1))
    assert load_demos(dagger.path).storage.metadata["prox_env_expert"] == "avftc"
    with pytest.raises(DemoError, match="--expert must be a registered controller"):
        record_demos("zero", 1, tmp_path, env_id="prox_env/ProxOps-v1", env_kwargs=SHORT,
                     seed=SEED, name="bad", expert="sac", progress=False)


def _vec(num_envs=2, **kwargs):
    from stable_baselines3.common.vec_env import VecNormalize

    from prox_env.envs.sb3 import make_sb3_vec_env
    return VecNormalize(make_sb3_vec_env("prox_env/ProxOps-v1", num_envs=num_envs,
                                         seed=7_000_000, parallel=False, **SHORT, **kwargs),
                        norm_reward=False)


def test_mixed_buffer_draws_its_share_of_demonstrations(v1_demos):
    """demo_ratio 0.5: the first half of a batch are demonstration transitions (normalised
    like the online ones), the rest online; all demonstrations while the online buffer is
    empty."""
    from prox_env.agents.rlpd import DemoMixReplayBuffer
    plain, _ = v1_demos
    venv = _vec()
    demo = demo_transitions([str(plain.path)])
    buf = DemoMixReplayBuffer(100, venv.observation_space, venv.action_space, n_envs=2,
                              demo_ratio=0.5)
    buf.set_demonstrations(demo)
    batch = buf.sample(16, env=venv)
    assert buf.last_demo_count == 16  # nothing online yet
    obs = venv.reset()
    for _ in range(5):
        act = np.zeros((2, 6), dtype=np.float32)
        nxt, rew, done, infos = venv.step(act)
        buf.add(venv.get_original_obs(), venv.get_original_obs(), act, rew, done, infos)
    batch = buf.sample(16, env=venv)
    assert buf.last_demo_count == 8
    demo_rows = venv.normalize_obs(demo.observations).astype(np.float32)
    for row in batch.observations[:8].numpy():
        assert np.min(np.abs(demo_rows - row).max(axis=1)) < 1e-6
    online = venv.normalize_obs(buf.observations[:5].reshape(-1, 19)).astype(np.float32)
    for row in batch.observations[8:].numpy():
        assert np.min(np.abs(online - row).max(axis=1)) < 1e-6
    with pytest.raises(ValueError, match="demo_ratio"):
        DemoMixReplayBuffer(10, venv.observation_space, venv.action_space, demo_ratio=1.5)
    del obs


def test_the_bc_term_targets_the_expert_labels_of_the_demonstration_rows(v1_demos):
    """The buffer hands the BC term each demonstration row's expert label (a DAgger
    dataset's), row by row with the batch, not the action flown."""
    import dataclasses

    from prox_env.agents.rlpd import DemoMixReplayBuffer
    plain, _ = v1_demos
    venv = _vec()
    demo = demo_transitions([str(plain.path)])
    labelled = dataclasses.replace(demo, expert_actions=-demo.actions)  # labels != flown
    buf = DemoMixReplayBuffer(100, venv.observation_space, venv.action_space, n_envs=2,
                              demo_ratio=1.0)
    buf.set_demonstrations(labelled)
    batch = buf.sample(32, env=venv)
    torch.testing.assert_close(buf.last_demo_expert, -batch.actions)


def test_layer_norm_critics():
    """critic_layer_norm (default): a LayerNorm after each hidden layer of every Q network;
    false: SB3's critic."""
    from prox_env.agents.rlpd import RLPD
    venv = _vec()
    model = RLPD("MlpPolicy", venv, policy_kwargs={"net_arch": [8, 8], "n_critics": 3},
                 device="cpu", seed=0)
    for q in model.critic.q_networks:
        assert sum(isinstance(m, torch.nn.LayerNorm) for m in q) == 2
    assert len(model.critic.q_networks) == 3
    plain = RLPD("MlpPolicy", venv, device="cpu", seed=0,
                 policy_kwargs={"net_arch": [8, 8], "critic_layer_norm": False})
    assert not any(isinstance(m, torch.nn.LayerNorm) for m in plain.critic.modules())
    with pytest.raises(ValueError, match="critic_subset"):
        RLPD("MlpPolicy", venv, critic_subset=5, device="cpu")
    with pytest.raises(ValueError, match="bc_weight"):
        RLPD("MlpPolicy", venv, bc_weight=-1.0, device="cpu")


@pytest.mark.slow
def test_rlpd_trains_with_demonstrations_saves_and_loads(v1_demos, tmp_path):
    """prox-env train --algo rlpd: the offline critic updates run before the first step,
    the actor stays as warm-started until actor_delay_steps, the demonstrations sit in the
    buffer (and its saved file), and the saved model loads as --policy rlpd:PATH."""
    import yaml

    from prox_env.agents.config import load_agent_config
    from prox_env.agents.policies import make_policy, resolve_policy
    from prox_env.agents.rlpd import DemoMixReplayBuffer
    from prox_env.agents.train import train
    plain, _ = v1_demos
    cfg_path = tmp_path / "rlpd.yaml"
    cfg_path.write_text(yaml.safe_dump({
        "prox_env/ProxOps-v1": {
            "n_timesteps": 80, "policy": "MlpPolicy", "n_envs": 2,
            "normalize": {"norm_obs": True, "norm_reward": False},
            "env_kwargs": {**SHORT, "reward_weights": FUEL},
            "policy_kwargs": "dict(net_arch=[16, 16], n_critics=4)",
            "learning_starts": 10, "batch_size": 16, "gradient_steps": 2, "gamma": 0.99,
            "demo_datasets": [str(plain.path)], "critic_subset": 2, "offline_steps": 20,
            "actor_delay_steps": 10_000, "bc_weight": 1.0},
        "prox_env": {"algo": "rlpd", "eval_env_id": "prox_env/ProxOps-v1", "eval_freq": 40,
                     "checkpoint_freq": 40, "seed": 7_000_000, "save_replay_buffer": True,
                     "env_parallel": False, "eval_reward": "training",
                     "warm_start": {"datasets": [str(plain.path)], "epochs": 5,
                                    "log_std": -4.0}}}))
    cfg = load_agent_config(cfg_path)
    seen = {}

    from stable_baselines3.common.callbacks import BaseCallback

    class Probe(BaseCallback):
        def _on_training_start(self):
            seen["updates_at_start"] = self.model._n_updates
            seen["actor"] = [p.detach().clone() for p in self.model.actor.parameters()]
            seen["critic"] = [p.detach().clone() for p in self.model.critic.parameters()]

        def _on_step(self):
            return True

    model = train(cfg, tmp_path / "run", callback=Probe(), progress_bar=False,
                  save_replay_buffer=True)
    assert seen["updates_at_start"] == 20  # the offline critic updates
    assert model._n_updates > 20
    for before, after in zip(seen["actor"], model.actor.parameters()):
        torch.testing.assert_close(before, after.detach())  # actor still the warm start
    assert any(not torch.equal(b, a.detach())
               for b, a in zip(seen["critic"], model.critic.parameters()))
    assert isinstance(model.replay_buffer, DemoMixReplayBuffer)
    assert len(model.replay_buffer.demo) == 2 * STEPS
    with torch.no_grad():  # the warm start's exploration noise
        _, log_std, _ = model.actor.get_action_dist_params(
            torch.zeros(1, 19, dtype=torch.float32))
    torch.testing.assert_close(log_std, torch.full_like(log_std, -4.0))
    # the online part is saved as plain arrays (no pickle; the demonstration half is not
    # in this file)
    with np.load(tmp_path / "run" / "replay_buffer.npz", allow_pickle=False) as saved:
        assert "observations" in saved.files
        assert json.loads(str(saved["__meta__"]))["pos"] == model.replay_buffer.pos
    info = json.loads((tmp_path / "run" / "training.json").read_text())
    assert info["demonstration_warm_start"]["episodes"] == 2
    spec = resolve_policy(f"rlpd:{tmp_path / 'run'}")
    assert spec.algo == "rlpd"
    import gymnasium as gym
    env = gym.make("prox_env/ProxOps-v1", **SHORT)
    policy = make_policy(spec, env)
    obs, _ = env.reset(seed=SEED)
    action, _ = policy.predict(obs)
    assert action.shape == (6,) and np.all(np.abs(action) <= 1.0)
    # the model zip, read without unpickling, loads too (its demonstration buffer class
    # rebuilt from its plain replay_buffer_kwargs) and is the same policy
    from prox_env.agents.rlpd import RLPD
    from prox_env.agents.serialization import load_sb3_zip
    loaded = load_sb3_zip(RLPD, tmp_path / "run" / "model.zip", device="cpu")
    assert loaded.replay_buffer_class is DemoMixReplayBuffer
    zipped = make_policy(resolve_policy(f"rlpd:{tmp_path / 'run' / 'model.zip'}"), env)
    np.testing.assert_array_equal(zipped.predict(obs)[0], action)
