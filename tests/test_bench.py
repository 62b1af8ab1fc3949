"""``prox-env bench``'s env figures (cli/bench.py): every key it returns is described,
its ratios are the ratios of its figures, and the vector env's timed run splits into its
reset and its steps. Nothing here is timed against a target (speed is the bench's)."""

import math

import pytest

from prox_env.cli.bench import BENCH_UNITS, _vec_loop_times, bench_env


class _Recorder:
    """A stand-in vector env that records the calls made to it."""

    num_envs = 2

    def __init__(self):
        self.calls = []

    def reset(self, seed=None):
        self.calls.append(("reset", seed))

    def step(self, action):
        self.calls.append(("step", action))


def test_vec_loop_times_one_seeded_reset_then_every_step_per_run():
    env = _Recorder()
    total, reset, steps = _vec_loop_times(env, [1, 2, 3], repeats=2)
    run = [("reset", 0), ("step", 1), ("step", 2), ("step", 3)]
    assert env.calls == run * 3  # one warm-up run, then the timed ones
    # each run's total is its reset plus its steps, so the best total is at least the sum
    # of the best parts
    assert 0.0 <= reset and 0.0 <= steps and reset + steps <= total


@pytest.mark.slow
def test_bench_env_keys_are_described_and_its_ratios_are_its_figures():
    fig = bench_env(steps=300, num_envs=2, vec_steps=3, pendulum_steps=300, repeats=1)
    assert set(fig) <= set(BENCH_UNITS), sorted(set(fig) - set(BENCH_UNITS))
    assert all(math.isfinite(v) and v > 0.0 for v in fig.values()), fig
    for prefix in ("vec_env", "vec_env_fast"):
        assert fig[f"{prefix}_vs_serial"] == (fig[f"{prefix}_steps_per_s"]
                                              / fig[f"{prefix}_serial_steps_per_s"])
        assert fig[f"{prefix}_stepping_vs_serial"] == (
            fig[f"{prefix}_stepping_steps_per_s"] / fig[f"{prefix}_serial_stepping_steps_per_s"])
        for suffix in ("", "_serial"):  # the steps alone take less than the reset and steps
            key = f"{prefix}{suffix}"
            assert fig[f"{key}_stepping_steps_per_s"] > fig[f"{key}_steps_per_s"]
        assert 0.0 < fig[f"{prefix}_serial_reset_share"] < 1.0
    assert fig["env_fast_vs_pendulum"] == fig["env_fast_steps_per_s"] / fig["pendulum_steps_per_s"]
