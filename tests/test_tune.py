"""Sweeps: a 3-trial Optuna sweep of controller gains (local and on Ray Tune) and of
agent hyperparameters, each writing its study and a best configuration that the other
commands accept."""

import json

import pytest
import yaml

pytest.importorskip("optuna")

from prox_env.agents.tune import Sweep, load_sweep, run_sweep  # noqa: E402
from prox_env.scenario.config import load_scenario  # noqa: E402
from prox_env.scenario.validation import ConfigError  # noqa: E402

CONTROLLER = dict(name="t_ctrl", kind="controller", policy="avftc", episodes=2, seed=200000,
                  trials=3, space={"controllers.avftc.rho": {"low": 10.0, "high": 100.0, "log": True},
                                   "controllers.avftc.p": {"low": 0.01, "high": 0.03, "broadcast": 6}},
                  objective={"minimize": "delta_v_mps", "subject_to": {"success_rate": 0.5}})


@pytest.mark.slow  # a sweep, local and on Ray Tune
@pytest.mark.xdist_group("ray")
def test_controller_sweep_local_and_ray(tmp_path, request):
    local = run_sweep(Sweep(**CONTROLLER), tmp_path / "local")
    assert len(local["trials"]) == 3 and (tmp_path / "local" / "study.db").is_file()
    best = load_scenario(local["files"]["best"])  # the best gains, as a scenario file
    assert best.controllers["avftc"]["rho"] == pytest.approx(local["best_params"]["controllers.avftc.rho"])
    from prox_env.agents.campaign import load_campaign
    assert load_campaign(tmp_path / "local" / "best_campaign.yaml").policies == ("avftc",)
    request.getfixturevalue("ray_cluster")  # the session's Ray (conftest), if ray is installed
    ray = run_sweep(Sweep(**CONTROLLER), tmp_path / "ray", backend="ray")
    assert len(ray["trials"]) == 3 and (tmp_path / "ray" / "ray" / "t_ctrl").is_dir()
    # the same sampler seed proposes the same gains: the same best, either way
    assert ray["best_params"] == pytest.approx(local["best_params"])


#: The packaged residual config cut to the least that still trains, evaluates and writes a
#: run (2 envs x 64 steps, a 32-unit net, one 60 s evaluation episode): the sweep's path
#: (trials, the study, best.yaml that load_agent_config reads) is what the test checks,
#: not what the agent learns. The packaged config's 16 envs x 256 steps and 10 evaluation
#: episodes made it a 7-minute test.
TINY_RESIDUAL = {"prox_env/ProxOpsResidual-v1": {
    "n_timesteps": 128, "policy": "MlpPolicy", "n_envs": 2,
    "normalize": {"norm_obs": True, "norm_reward": False},
    "env_kwargs": {"control_period": 1.0, "tf": 60.0},
    "policy_kwargs": "dict(net_arch=[32, 32])",
    "learning_rate": 3.0e-4, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
    "prox_env": {"algo": "ppo", "vec_env": "native", "eval_env_id": "prox_env/ProxOpsResidual-v1",
                 "eval_episodes": 1, "eval_seed": 1000000, "torch_threads": 1,
                 "seed": 7000000}}


@pytest.mark.slow  # a sweep that trains
def test_agent_sweep_writes_a_config_train_accepts(tmp_path):
    pytest.importorskip("stable_baselines3")
    base = tmp_path / "tiny_residual.yaml"
    base.write_text(yaml.safe_dump(TINY_RESIDUAL))
    sweep = Sweep(name="t_agent", kind="agent", config=str(base), n_timesteps=128, episodes=1,
                  trials=2, space={"learning_rate": {"low": 1e-5, "high": 1e-3, "log": True},
                                   "n_epochs": {"low": 1, "high": 3, "int": True}},
                  objective={"maximize": "return_mean"})
    result = run_sweep(sweep, tmp_path / "sweep")
    assert len(result["trials"]) == 2
    from prox_env.agents.config import load_agent_config
    cfg = load_agent_config(result["files"]["best"])
    assert cfg.hyperparams["learning_rate"] == pytest.approx(result["best_params"]["learning_rate"])
    assert json.loads((tmp_path / "sweep" / "best.json").read_text())["metric"] == "return_mean"


def test_packaged_sweeps_load_and_bad_ones_name_the_key(tmp_path):
    assert load_sweep("avftc_fuel").kind == "controller"
    assert load_sweep("ppo_lr").kind == "agent"
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**CONTROLLER, "objective": {"minimise": "x"}}))
    with pytest.raises(ConfigError, match="objective"):
        load_sweep(bad)
    bad.write_text(yaml.safe_dump({**CONTROLLER, "trails": 3}))
    with pytest.raises(ConfigError, match="trails"):
        load_sweep(bad)
