"""Agents: smoke training of PPO and SAC, reload and evaluation, the evaluator's
agreement with the reproduction, and the errors a user will hit."""

import dataclasses
import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from prox_env.agents.config import AgentConfigError, load_agent_config  # noqa: E402
from prox_env.agents.evaluate import compare, evaluate, markdown_table  # noqa: E402
from prox_env.agents.policies import PolicyLoadError, make_policy  # noqa: E402
from prox_env.agents.train import train  # noqa: E402
from prox_env.cli import main  # noqa: E402
from prox_env.task.safety import SAFETY_KEYS  # noqa: E402
from prox_env.task.scoring import METRIC_KEYS, SMOOTHNESS_KEYS  # noqa: E402

TINY = {
    "ppo": dict(n_timesteps=256, n_envs=2, eval_freq=128, checkpoint_freq=128,
                hyperparams={"n_steps": 64, "batch_size": 64, "n_epochs": 1}),
    "sac": dict(n_timesteps=200, n_envs=2, eval_freq=100, checkpoint_freq=100,
                hyperparams={"learning_starts": 50, "buffer_size": 1000, "batch_size": 32}),
}


def tiny_config(algo, **extra):
    cfg = load_agent_config(algo=algo)
    small = dict(TINY[algo])
    small["hyperparams"] = {**cfg.hyperparams, **small["hyperparams"]}
    small["policy_kwargs"] = {**cfg.policy_kwargs, "net_arch": [16, 16]}
    small["env_kwargs"] = {**cfg.env_kwargs, "tf": 20.0}
    return dataclasses.replace(cfg, **{**small, **extra})


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    runs = {}
    for algo in ("ppo", "sac"):
        out = tmp_path_factory.mktemp(algo)
        # PPO with the progress bar `prox-env train` shows by default (needs tqdm + rich)
        train(tiny_config(algo), out, progress_bar=algo == "ppo")
        runs[algo] = out
    return runs


@pytest.mark.slow  # trains (the module's trained fixture)
def test_smoke_training_writes_the_run_layout(trained):
    for algo, out in trained.items():
        for name in ("model.zip", "vecnormalize.pkl", "config.yaml", "env_spec.json",
                     "training.json", "eval/evaluations.npz", "best/best_model.zip",
                     "best/vecnormalize.pkl", "training_curve.png"):
            assert (out / name).is_file(), (algo, name)
        assert list((out / "checkpoints").glob("*.zip"))
        assert list((out / "tb").iterdir())
        spec = json.loads((out / "env_spec.json").read_text())
        assert spec["observation_shape"] == [13] and spec["action_shape"] == [6]


@pytest.mark.slow  # trains (the module's trained fixture)
def test_reload_and_evaluate_trained_models(trained):
    specs = [f"{algo}:{path}" for algo, path in trained.items()]
    summaries, raw = evaluate(specs, env_id="prox_env/ProxOpsPaper-v0", episodes=1,
                              env_kwargs={"tf": 20.0})
    for spec in specs:
        s = summaries[spec]
        assert set(METRIC_KEYS) <= set(s) and {"return_mean", "return_std",
                                               "success_rate"} <= set(s)
        assert np.isfinite(s["return_mean"])
    assert "ppo:" in markdown_table(summaries)


@pytest.mark.slow  # trains
def test_resume_from_a_run(trained, tmp_path):
    cfg = tiny_config("ppo")
    model = train(cfg, tmp_path / "resumed", resume=trained["ppo"], timesteps=cfg.n_timesteps,
                  progress_bar=False)
    assert model.num_timesteps >= 2 * cfg.n_timesteps - cfg.n_envs * 64


@pytest.mark.slow  # a long reproduction (the paper's AVFTC 600 s run, twice)
def test_evaluator_matches_the_reproduction_for_avftc():
    from prox_env.baselines.reproduce import RUNS, run_paper_cases
    summaries, _ = evaluate(["avftc"], env_id="prox_env/ProxOpsPaper-v0", episodes=1,
                            env_kwargs={"control_period": 0.1})
    # the reproduction's own path for the one run compared (not the other five)
    records, _, _ = run_paper_cases(progress=False,
                                    runs=[r for r in RUNS if r.run == "avftc_tf600"])
    rec = next(r for r in records if r["run"] == "avftc_tf600")
    for key in METRIC_KEYS:
        assert summaries["avftc"][key] == pytest.approx(rec["metrics"][key], rel=1e-12), key


def test_evaluate_json_keyed_by_policy(capsys, tmp_path):
    assert main(["evaluate", "--policy", "zero", "--policy", "avftc", "--json",
                 "--env", "prox_env/ProxOpsPaper-v0", "--out", str(tmp_path)]) == 0
    for name in ("results.json", "results.csv"):
        assert (tmp_path / name).is_file()
    assert not (tmp_path / "histories.png").exists()  # --json: machine output, no plots
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"zero", "avftc"}
    for s in out.values():
        assert set(METRIC_KEYS) | {"return_mean", "return_std", "success_rate"} <= set(s)
    assert out["avftc"]["success_rate"] == 1.0 and out["zero"]["success_rate"] == 0.0
    assert out["avftc"]["return_mean"] > out["zero"]["return_mean"]


@pytest.mark.slow  # the whole leaderboard with its plots
def test_compare_writes_tables_and_plots(tmp_path):
    sections = compare(tmp_path, episodes=2, policies=("zero", "avftc"), progress=False)
    assert set(sections) == {"paper", "randomised"}
    assert sections["randomised"]["avftc"]["episodes"] == 2
    for name in ("results.json", "results.csv", "paper_histories.png",
                 "randomised_boxplots.png"):
        assert (tmp_path / name).is_file()


# ------------------------------------------------------------------ errors a user will hit

def test_unknown_algorithm():
    with pytest.raises(AgentConfigError, match="unknown algorithm 'dqn'"):
        load_agent_config(algo="dqn")
    assert main(["train", "--algo", "dqn"]) == 2  # argparse: one line, exit 2


def test_config_key_sb3_does_not_accept(tmp_path):
    bad = tmp_path / "ppo.yaml"
    bad.write_text("algo: ppo\nhyperparams:\n  learning_rat: 0.001\n")
    with pytest.raises(AgentConfigError, match="hyperparams.learning_rat is not an argument"):
        load_agent_config(bad, algo="ppo")
    bad.write_text("algo: ppo\nnum_envs: 3\n")
    with pytest.raises(AgentConfigError, match="unknown key 'num_envs'"):
        load_agent_config(bad, algo="ppo")
    bad.write_text("algo: ppo\nn_envs: 0\n")
    with pytest.raises(AgentConfigError, match=r"n_envs must be an integer in \[1, 1024\]"):
        load_agent_config(bad, algo="ppo")


def test_missing_model_file(tmp_path):
    import gymnasium as gym
    env = gym.make("prox_env/ProxOpsPaper-v0")
    with pytest.raises(PolicyLoadError, match="model file not found"):
        make_policy(f"ppo:{tmp_path / 'nothing.zip'}", env)
    with pytest.raises(PolicyLoadError, match="no model in"):
        make_policy(f"sac:{tmp_path}", env)
    with pytest.raises(PolicyLoadError, match="unknown policy 'pid'"):
        make_policy("pid", env)


@pytest.mark.slow  # trains (the module's trained fixture)
def test_model_trained_on_another_observation_layout(trained, tmp_path):
    import shutil

    import gymnasium as gym
    run = tmp_path / "old"
    shutil.copytree(trained["ppo"], run)
    spec = json.loads((run / "env_spec.json").read_text())
    spec["observation_layout"] = spec["observation_layout"][:-1]
    spec["observation_shape"] = [12]
    (run / "env_spec.json").write_text(json.dumps(spec))
    with pytest.raises(PolicyLoadError, match="trained on observation layout"):
        make_policy(f"ppo:{run}", gym.make("prox_env/ProxOpsPaper-v0"))


@pytest.mark.slow  # loads the shipped agents (torch) and flies a 600 s episode each
@pytest.mark.parametrize("algo", ["ppo", "sac", "guidance"])
def test_shipped_models_load_and_fly_the_paper_case(algo):
    """The committed models (agents/models/<algo>/) run one full paper episode and end
    within the issue's bar of 5 m and 5 deg."""
    summaries, _ = evaluate([algo], env_id="prox_env/ProxOpsPaper-v0", episodes=1)
    s = summaries[algo]
    assert s["statuses"] == {"time_limit": 1}
    assert s["pos_err_m"] < 5.0 and s["att_err_deg"] < 5.0


def test_a_diverging_controller_ends_its_episode_with_a_status():
    import gymnasium as gym

    from prox_env.agents.evaluate import run_episode
    from prox_env.baselines import AVFTC
    from prox_env.envs.policy_adapter import ControllerPolicy
    env = gym.make("prox_env/ProxOpsPaper-v0", control_period=0.1, tf=300.0)
    # [D6] (docs/model.md §5): with the proof's regressor at t_f = 300 s (Gamma doubled by [D11]),
    # c2 escapes near 88 s
    controller = AVFTC.from_scenario(env.unwrapped.scenario, adaptation_regressor="psi")
    result = run_episode(env, ControllerPolicy(controller, env), seed=0)
    assert result.status == "controller_diverged" and not result.success
    assert set(result.metrics) == set(METRIC_KEYS) | set(SMOOTHNESS_KEYS) | set(SAFETY_KEYS)
    assert all(np.isfinite(v) for v in result.metrics.values())
