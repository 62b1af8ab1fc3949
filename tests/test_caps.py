"""PPO with CAPS terms in the actor loss (agents/caps.py): the successor pairs, the
terms against their definition, and that they make the trained policy smoother."""

import numpy as np
import pytest

import prox_env  # noqa: F401

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")

from prox_env.agents.caps import CAPSPPO  # noqa: E402
from prox_env.agents.config import AgentConfigError, check_hyperparams  # noqa: E402

#: A short episode (8 control steps) so that a rollout of 12 steps crosses an episode end.
SHORT = {"tf": 8.0, "control_period": 1.0}


def _model(n_epochs=1, learning_rate=3e-4, **caps):
    from prox_env.envs.sb3 import make_sb3_vec_env
    venv = make_sb3_vec_env("prox_env/ProxOps-v1", num_envs=3, seed=2_000_000, parallel=False,
                            **SHORT)
    return CAPSPPO("MlpPolicy", venv, n_steps=12, batch_size=12, n_epochs=n_epochs, seed=0,
                   learning_rate=learning_rate, device="cpu",
                   policy_kwargs={"net_arch": [16, 16]}, **caps)


def test_successors_are_the_next_step_of_the_same_env():
    """Flattened like SB3's buffer (env-major): row e * n_steps + t pairs obs[t, e] with
    obs[t + 1, e] (the observation after the rollout for its last step), masked where
    s_{t+1} starts a new episode."""
    model = _model()
    _, callback = model._setup_learn(36, None)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=12)
    buf = model.rollout_buffer
    nxt, same = model._successors()
    obs, starts = buf.observations, buf.episode_starts
    n_steps, n_envs = starts.shape
    for e in range(n_envs):
        for t in range(n_steps):
            row = e * n_steps + t
            expected = obs[t + 1, e] if t + 1 < n_steps else model._last_obs[e]
            np.testing.assert_array_equal(nxt[row], expected)
            start_next = starts[t + 1, e] if t + 1 < n_steps else model._last_episode_starts[e]
            assert same[row] == 1.0 - start_next
    assert 0.0 in same and 1.0 in same  # the rollout crossed an episode end


def test_caps_terms_are_their_definition():
    """L_T is the mean Euclidean distance of μ over the same-episode pairs only; L_S
    vanishes at σ → 0 and grows with σ; the total is λ_T L_T + λ_S L_S."""
    model = _model(caps_temporal=2.0, caps_spatial=3.0, caps_sigma=1e-3)
    gen = torch.Generator().manual_seed(0)
    obs = torch.randn(8, 19, generator=gen)
    nxt = torch.randn(8, 19, generator=gen)
    mask = torch.tensor([1, 1, 0, 1, 0, 1, 1, 1], dtype=torch.float32)
    with torch.no_grad():
        total, l_t, l_s = model.caps_loss(obs, nxt, mask)
        mu, mu_n = model.mean_action(obs), model.mean_action(nxt)
    d = torch.linalg.norm(mu - mu_n, dim=1)
    assert float(l_t) == pytest.approx(float(d[mask == 1].mean()), rel=1e-5)
    assert float(total) == pytest.approx(2.0 * float(l_t) + 3.0 * float(l_s), rel=1e-6)
    model.caps_sigma = 1.0
    with torch.no_grad():
        _, _, l_s_wide = model.caps_loss(obs, nxt, mask)
    assert float(l_s) < 0.05 * float(l_s_wide)
    assert np.all(np.abs(model.mean_action(obs * 1e3).detach().numpy()) <= 1.0)  # clipped


def test_temporal_term_makes_the_trained_policy_smoother():
    """The same PPO run with λ_T = 10 ends with consecutive actions closer together on the
    rollout's states than with the terms off (which is SB3's PPO)."""
    def trained(lam):
        model = _model(n_epochs=5, learning_rate=1e-3, caps_temporal=lam, caps_spatial=0.0)
        model.learn(12 * 3 * 6)
        flat = model.rollout_buffer.observations  # flattened env-major: row e * 12 + t
        rows = np.array([e * 12 + t for e in range(3) for t in range(11)])
        obs, nxt = torch.as_tensor(flat[rows]), torch.as_tensor(flat[rows + 1])
        with torch.no_grad():
            return float(torch.linalg.norm(model.mean_action(obs) - model.mean_action(nxt),
                                           dim=1).mean())
    assert trained(10.0) < 0.5 * trained(0.0)


def test_config_accepts_ppo_arguments_and_checks_caps_ones():
    """ppo_caps takes every PPO argument (it passes them on) and refuses unknown ones;
    a bad CAPS value names its argument."""
    check_hyperparams("ppo_caps", {"n_steps": 256, "gamma": 0.995, "caps_temporal": 0.1})
    with pytest.raises(AgentConfigError, match="hyperparams.n_step is not an argument"):
        check_hyperparams("ppo_caps", {"n_step": 256})
    with pytest.raises(ValueError, match="caps_sigma"):
        _model(caps_sigma=0.0)
    with pytest.raises(ValueError, match="caps_temporal"):
        _model(caps_temporal=-1.0)


def test_resume_takes_the_caps_terms_and_learning_rate_from_the_config(tmp_path):
    """Fine-tuning a plain PPO run with ``--algo ppo_caps --resume``: the resumed model
    runs with the config's λ_T, λ_S, σ and learning rate, not the file's (SB3's load keeps
    the saved ones: a plain PPO file has no CAPS terms, and rebuilds the learning-rate
    schedule from the saved rate)."""
    import dataclasses

    from prox_env.agents.config import load_agent_config
    from prox_env.agents.train import train

    def tiny(algo, **hyper):
        cfg = load_agent_config(algo="ppo")
        return dataclasses.replace(
            cfg, algo=algo, n_timesteps=128, n_envs=2, eval_freq=10**6, checkpoint_freq=10**6,
            hyperparams={**cfg.hyperparams, "n_steps": 64, "batch_size": 64, "n_epochs": 1,
                         **hyper},
            policy_kwargs={**cfg.policy_kwargs, "net_arch": [16, 16]},
            env_kwargs={**cfg.env_kwargs, "tf": 20.0})

    train(tiny("ppo", learning_rate=3e-4), tmp_path / "plain", progress_bar=False)
    model = train(tiny("ppo_caps", learning_rate=1e-5, caps_temporal=2.5, caps_spatial=0.25,
                       caps_sigma=0.125),
                  tmp_path / "caps", resume=tmp_path / "plain", timesteps=128,
                  progress_bar=False)
    assert isinstance(model, CAPSPPO)
    assert (model.caps_temporal, model.caps_spatial, model.caps_sigma) == (2.5, 0.25, 0.125)
    assert model.lr_schedule(1.0) == pytest.approx(1e-5)
    assert model.policy.optimizer.param_groups[0]["lr"] == pytest.approx(1e-5)


@pytest.mark.parametrize("name", ["ppo_smooth", "ppo_caps_finetune", "ppo_caps_finetune_nofuel",
                                  "ppo_caps_strong", "ppo_caps_off", "ppo_caps_slow",
                                  "ppo_dagger", "ppo_dagger_caps", "ppo_dagger_off"])
def test_packaged_caps_configs_load(name):
    """Each packaged CAPS config passes the config checks (its arguments are CAPSPPO's,
    its env kwargs valid) and says what it sets."""
    from prox_env.agents.config import load_agent_config
    cfg = load_agent_config(name, algo="ppo_caps")
    assert cfg.algo == "ppo_caps" and cfg.env_id == "prox_env/ProxOps-v1"
    assert {"caps_temporal", "caps_spatial", "caps_sigma"} <= set(cfg.hyperparams)
    if name in ("ppo_caps_off", "ppo_dagger_off"):
        assert cfg.hyperparams["caps_temporal"] == cfg.hyperparams["caps_spatial"] == 0.0


@pytest.mark.parametrize("name", ["ppo_dagger_caps", "ppo_dagger_off"])
def test_dagger_fine_tune_configs_keep_the_clones_setup(name):
    """The fine-tuning configs of a DAgger clone (cloned with ppo_smooth.yaml's model and
    reward) keep its env, reward, network and every hyperparameter that ``--resume`` keeps
    from the model file, so the resume is accepted and the clone's value head is valid;
    only the learning rate and the CAPS terms (RESUME_FROM_CONFIG) may differ, and there
    is no warm start (the clone is resumed, not re-cloned)."""
    from prox_env.agents.caps import CAPSPPO
    from prox_env.agents.config import load_agent_config
    from prox_env.agents.train import resume_from_config
    clone, tune = load_agent_config("ppo_smooth", algo="ppo_caps"), \
        load_agent_config(name, algo="ppo_caps")
    free = set(resume_from_config(CAPSPPO))
    assert {k: v for k, v in tune.hyperparams.items() if k not in free} == \
        {k: v for k, v in clone.hyperparams.items() if k not in free}
    assert (tune.env_id, tune.env_kwargs, tune.policy_kwargs, tune.normalize) == \
        (clone.env_id, clone.env_kwargs, clone.policy_kwargs, clone.normalize)
    assert tune.warm_start is None


def test_resume_takes_the_learning_rate_and_refuses_a_kept_hyperparameter(tmp_path):
    """A plain ``--algo ppo --resume`` with a config of another learning rate trains at the
    config's (SB3's load alone keeps the file's); a config that changes a hyperparameter the
    resume keeps from the file (n_epochs) is refused in one line naming it, not ignored."""
    import dataclasses

    from prox_env.agents.config import load_agent_config
    from prox_env.agents.train import RunDirError, train

    def tiny(**hyper):
        cfg = load_agent_config(algo="ppo")
        return dataclasses.replace(
            cfg, n_timesteps=128, n_envs=2, eval_freq=10**6, checkpoint_freq=10**6,
            hyperparams={**cfg.hyperparams, "n_steps": 64, "batch_size": 64, "n_epochs": 1,
                         **hyper},
            policy_kwargs={**cfg.policy_kwargs, "net_arch": [16, 16]},
            env_kwargs={**cfg.env_kwargs, "tf": 20.0})

    train(tiny(learning_rate=3e-4), tmp_path / "plain", progress_bar=False)
    model = train(tiny(learning_rate=2e-5), tmp_path / "lr", resume=tmp_path / "plain",
                  timesteps=128, progress_bar=False)
    assert model.learning_rate == pytest.approx(2e-5)
    assert model.policy.optimizer.param_groups[0]["lr"] == pytest.approx(2e-5)
    with pytest.raises(RunDirError, match=r"config's n_epochs = 3 differs from the resumed "
                                          r"model's 1"):
        train(tiny(n_epochs=3), tmp_path / "epochs", resume=tmp_path / "plain", timesteps=128,
              progress_bar=False)
    assert not (tmp_path / "epochs" / "model.zip").exists()
