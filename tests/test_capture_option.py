"""The capture phase as one option step (agents/rlpd.py ``CaptureOption``,
``option_demo_transitions``) and the actor start of ``init_actor``: checked against the
same episode flown step by step by the shipped guidance pair (PhasedPolicy)."""

import numpy as np
import pytest

import prox_env  # noqa: F401

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")
gym = pytest.importorskip("gymnasium")

from prox_env.agents.policies import SHIPPED_MODELS  # noqa: E402

SEED = 2_000_040  # analysis seeds
GAMMA = 0.995
ENV = "prox_env/ProxOpsGuidance-v2"  # the shipped guidance agent's env (its env_spec.json)
KWARGS = {"control_period": 1.0, "reward_weights": {"fuel": 1.0}}

needs_guidance = pytest.mark.skipif(not (SHIPPED_MODELS / "guidance" / "capture").is_dir(),
                                    reason="no shipped guidance agent")


def _flown_step_by_step(seed):
    """The shipped guidance pair on one episode: (observations, rewards, index of the
    first step whose observation is in the capture phase, its approach network)."""
    from prox_env.agents.policies import Policy
    policy = Policy.parse("guidance")
    env = gym.make(ENV, **KWARGS)
    flown = policy.single(env)
    obs, _ = env.reset(seed=seed)
    observations, rewards, done = [obs], [], False
    while not done:
        obs, r, term, trunc, _ = env.step(flown.predict(obs)[0])
        observations.append(obs)
        rewards.append(r)
        done = term or trunc
    observations = np.asarray(observations)
    phase = observations[:, 25] > 0.5
    return observations, np.asarray(rewards), int(np.argmax(phase)), flown.approach


@needs_guidance
@pytest.mark.slow
def test_the_option_step_returns_the_discounted_rest_of_the_episode():
    """Flying the approach network through CaptureOption gives the same approach steps as
    the pair flying step by step, and the step that reaches capture returns the episode's
    last observation, sum_j gamma^j r_(k+j) over the rest, terminated, no truncation."""
    from prox_env.agents.rlpd import wrap_capture_option
    observations, rewards, first_capture, approach = _flown_step_by_step(SEED)
    assert 0 < first_capture < len(rewards)
    for discount in (GAMMA, 1.0):
        env = wrap_capture_option(gym.make(ENV, **KWARGS), "residual", discount)
        obs, _ = env.reset(seed=SEED)
        got, steps = [], 0
        while True:
            np.testing.assert_allclose(obs, observations[steps], rtol=0, atol=1e-6)
            obs, r, term, trunc, info = env.step(approach.predict(obs)[0])
            got.append(r)
            steps += 1
            if term or trunc:
                break
        assert steps == first_capture  # the step into capture is the last one
        assert term and not trunc
        np.testing.assert_allclose(got[:-1], rewards[:first_capture - 1], rtol=1e-12)
        rest = rewards[first_capture - 1:]
        np.testing.assert_allclose(got[-1], np.sum(rest * discount ** np.arange(len(rest))),
                                   rtol=1e-9)
        np.testing.assert_allclose(obs, observations[-1], rtol=0, atol=1e-6)
        assert info["option_steps"] == len(rest) - 1


@needs_guidance
@pytest.mark.slow
def test_demonstrations_become_approach_transitions_with_the_option_step(tmp_path):
    """A recorded guidance episode replays as its approach transitions: the rewards of
    the recording up to capture, then one option transition carrying the discounted
    rest as the capture agent flies it (here the recording's own capture agent)."""
    from prox_env.agents.demos import record_demos
    from prox_env.agents.rlpd import option_demo_transitions
    observations, rewards, first_capture, _ = _flown_step_by_step(SEED)
    demo = record_demos("guidance", 1, tmp_path, env_id=ENV, env_kwargs=KWARGS, seed=SEED,
                        name="g", progress=False)
    setup = gym.make(ENV, **KWARGS).unwrapped.setup
    tr = option_demo_transitions([str(demo.path)], setup, "residual", GAMMA,
                                 observation_shape=(31,))
    assert tr.episodes == 1 and len(tr) == first_capture
    np.testing.assert_array_equal(tr.dones, np.r_[np.zeros(first_capture - 1), 1.0])
    np.testing.assert_allclose(tr.observations, observations[:first_capture], atol=1e-6)
    np.testing.assert_allclose(tr.rewards[:-1], rewards[:first_capture - 1], rtol=1e-6)
    rest = rewards[first_capture - 1:]
    np.testing.assert_allclose(tr.rewards[-1], np.sum(rest * GAMMA ** np.arange(len(rest))),
                               rtol=1e-6)


def test_a_capture_option_needs_the_dummy_vector_env():
    from prox_env.agents.config import AgentConfig, AgentConfigError
    with pytest.raises(AgentConfigError, match="capture_option needs vec_env: dummy"):
        AgentConfig(algo="rlpd", env_id=ENV, eval_env_id=ENV, capture_option="residual")
    with pytest.raises(AgentConfigError, match="init_actor must be null or a folder"):
        AgentConfig(algo="rlpd", env_id=ENV, eval_env_id=ENV, init_actor=3)
    with pytest.raises(AgentConfigError, match="init_actor and warm_start both set"):
        AgentConfig(algo="rlpd", env_id=ENV, eval_env_id=ENV, init_actor="runs/bc",
                    warm_start={"datasets": ["demos/x"]})


def test_an_unknown_capture_agent_is_refused_with_one_line(tmp_path):
    from prox_env.agents.rlpd import capture_agent_folder
    with pytest.raises(ValueError, match="capture_option 'nope'"):
        capture_agent_folder("nope")
    assert capture_agent_folder("residual") == SHIPPED_MODELS / "residual"


def test_init_actor_copies_the_actor_and_refuses_another_layout(tmp_path):
    """init_actor_from: the new model's actor is the source's (same actions), its critics
    stay its own; a source of another layout is refused."""
    from prox_env.agents.rlpd import RLPD, init_actor_from
    env = gym.make("prox_env/ProxOps-v1", control_period=2.0)
    src = RLPD("MlpPolicy", env, policy_kwargs={"net_arch": [8, 8]}, seed=1, device="cpu")
    (tmp_path / "src").mkdir()
    src.save(tmp_path / "src" / "model.zip")
    dst = RLPD("MlpPolicy", env, policy_kwargs={"net_arch": [8, 8]}, seed=2, device="cpu")
    critic = [p.detach().clone() for p in dst.critic.parameters()]
    init_actor_from(dst, env, tmp_path / "src")
    obs = env.observation_space.sample()
    np.testing.assert_array_equal(dst.predict(obs, deterministic=True)[0],
                                  src.predict(obs, deterministic=True)[0])
    for before, after in zip(critic, dst.critic.parameters()):
        torch.testing.assert_close(before, after.detach())
    other = RLPD("MlpPolicy", env, policy_kwargs={"net_arch": [4]}, device="cpu")
    with pytest.raises(ValueError, match="layout is not this model's"):
        init_actor_from(other, env, tmp_path / "src")


def test_the_training_env_of_a_capture_option_config_is_found_under_its_vec_stack():
    """make_training_env wraps each env of a capture_option config (dummy vector env, its
    normalisation on top); capture_option_of finds the agent and the learner's gamma
    there (what RLPD replays its demonstrations with), the evaluation env has gamma 1."""
    from prox_env.agents.config import AgentConfig
    from prox_env.agents.envs import make_eval_env, make_training_env
    from prox_env.agents.rlpd import capture_option_of
    cfg = AgentConfig(algo="rlpd", env_id=ENV, eval_env_id=ENV, env_kwargs=KWARGS, n_envs=2,
                      vec_env="dummy", capture_option="residual",
                      normalize={"norm_obs": True, "norm_reward": False},
                      hyperparams={"gamma": GAMMA})
    folder, discount = capture_option_of(make_training_env(cfg))
    assert folder == str(SHIPPED_MODELS / "residual") and discount == GAMMA
    assert capture_option_of(make_eval_env(cfg))[1] == 1.0
    plain = AgentConfig(algo="rlpd", env_id=ENV, eval_env_id=ENV, n_envs=1, vec_env="dummy")
    assert capture_option_of(make_training_env(plain)) is None


def test_env_variants_on_the_dummy_vector_env_keep_the_capture_option():
    """env_variants with vec_env dummy (what a capture_option config needs): one
    make_vec_env per variant, stepped as one; each row has its variant's t_f, each row
    is wrapped in the capture option, the demonstrations' setup is the first variant's."""
    from prox_env.agents.config import AgentConfig
    from prox_env.agents.demos import training_env_setup
    from prox_env.agents.envs import make_training_env
    from prox_env.agents.rlpd import CaptureOption, capture_option_of
    cfg = AgentConfig(algo="rlpd", env_id=ENV, eval_env_id=ENV, env_kwargs=KWARGS, n_envs=4,
                      vec_env="dummy", capture_option="residual",
                      env_variants=[{}, {"tf": 450.0}],
                      normalize={"norm_obs": True, "norm_reward": False},
                      hyperparams={"gamma": GAMMA})
    venv = make_training_env(cfg)
    assert capture_option_of(venv) == (str(SHIPPED_MODELS / "residual"), GAMMA)
    rows = [e for v in venv.venv.venvs for e in v.envs]
    assert [e.unwrapped.setup.scenario.integration.tf for e in rows] == [600.0, 600.0, 450.0, 450.0]
    assert venv.env_is_wrapped(CaptureOption) == [True] * 4
    assert training_env_setup(venv).scenario.integration.tf == 600.0
    obs = venv.reset()
    assert obs.shape == (4, 31)


def test_demo_handover_is_checked():
    from prox_env.agents.config import load_agent_config
    from prox_env.agents.rlpd import RLPD
    from prox_env.scenario.validation import ConfigError
    with pytest.raises(ValueError, match="demo_handover must be one of recorded, training"):
        RLPD("MlpPolicy", gym.make("prox_env/ProxOps-v1", control_period=2.0),
             demo_handover="v2", device="cpu")
    cfg = load_agent_config("rlpd_approach_v2")
    assert cfg.hyperparams["demo_handover"] == "training"
    assert cfg.eval_episodes == 30 and len(cfg.env_variants) == cfg.n_envs
    from prox_env.agents.config import AgentConfig
    with pytest.raises(ConfigError, match="demo_handover must be one of recorded, training"):
        AgentConfig(algo="rlpd", env_id=ENV, eval_env_id=ENV,
                    hyperparams={"demo_handover": "later"})


@needs_guidance
@pytest.mark.slow
def test_demo_handover_training_replays_a_v1_recording_with_v2s_hand_over(tmp_path):
    """A v1 recording (the shipped guidance pair on ProxOpsGuidance-v1) for a v2 training
    env: refused as recorded (its hand-over rule is part of the interface); replayed with
    the training env's hand-over, its transitions are those of the recorded actions flown
    through CaptureOption on v2 itself (earlier hand-over by the brake rule: fewer
    approach steps than the v1 replay), rewards and the option step included."""
    import json
    import shutil

    from prox_env.agents.demos import record_demos
    from prox_env.agents.rlpd import option_demo_transitions, wrap_capture_option
    v1 = "prox_env/ProxOpsGuidance-v1"
    agent = tmp_path / "g1agent"  # the shipped pair with a v1 interface (it records on v1)
    shutil.copytree(SHIPPED_MODELS / "guidance", agent)
    spec = json.loads((agent / "env_spec.json").read_text())
    spec.update(env_id=v1, interface={})
    (agent / "env_spec.json").write_text(json.dumps(spec))
    demo = record_demos(f"rlpd:{agent}", 1, tmp_path, env_id=v1, env_kwargs=KWARGS, seed=SEED,
                        name="g1", progress=False)
    from prox_env.agents.demos import DemoError
    setup = gym.make(ENV, **KWARGS).unwrapped.setup
    with pytest.raises(DemoError, match="recorded on an env with another interface: guidance"):
        option_demo_transitions([str(demo.path)], setup, "residual", GAMMA)  # "recorded"
    recorded = option_demo_transitions([str(demo.path)], gym.make(v1, **KWARGS).unwrapped.setup,
                                       "residual", GAMMA, observation_shape=(31,))
    tr = option_demo_transitions([str(demo.path)], setup, "residual", GAMMA,
                                 observation_shape=(31,), handover="training")
    env = wrap_capture_option(gym.make(ENV, **KWARGS), "residual", GAMMA)
    obs, _ = env.reset(seed=SEED)
    rewards = []
    for a in recorded.actions:
        obs, r, term, trunc, _ = env.step(a)
        rewards.append(r)
        if term or trunc:
            break
    assert len(tr) == len(rewards) < len(recorded)  # v2's brake rule hands over earlier
    np.testing.assert_allclose(tr.observations, recorded.observations[:len(tr)], atol=1e-6)
    np.testing.assert_allclose(tr.rewards, rewards, rtol=1e-6)
    np.testing.assert_array_equal(tr.dones, np.r_[np.zeros(len(tr) - 1), 1.0])
