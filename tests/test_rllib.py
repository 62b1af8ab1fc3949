"""The README's RLlib recipe runs: RLlib PPO on prox_env/ProxOps-v0 for a couple of
iterations, the env built in RLlib's env-runner processes by the ``module:id`` form, numba
on one thread per runner. Needs ``ray[rllib]`` (which pins gymnasium 1.2.2, so CI runs
this file in a virtual environment of its own: .ci/rllib_check.sh)."""

import pytest

pytest.importorskip("ray.rllib")


@pytest.mark.slow  # trains (RLlib)
@pytest.mark.xdist_group("ray")
def test_rllib_ppo_trains_on_the_env(tmp_path, ray_cluster):
    """On the session's Ray (conftest.ray_cluster: 2 CPUs, numba on one thread)."""
    from ray.rllib.algorithms.ppo import PPOConfig

    config = (
        PPOConfig()
        # "prox_env:..." makes gymnasium import prox_env inside each env-runner process
        .environment("prox_env:prox_env/ProxOps-v0", env_config={"tf": 50.0})
        .env_runners(num_env_runners=1, num_envs_per_env_runner=2)
        .learners(num_learners=0)
        .training(train_batch_size_per_learner=400, minibatch_size=100, num_epochs=2)
        .rl_module(model_config={"fcnet_hiddens": [32, 32]})
    )
    algo = config.build_algo()
    for _ in range(2):
        result = algo.train()
    steps = result["num_env_steps_sampled_lifetime"]
    assert steps >= 800
    algo.save_to_path(str(tmp_path / "checkpoint"))
    algo.stop()
