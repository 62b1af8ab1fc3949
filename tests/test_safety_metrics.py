"""The safety filter's figures travel from the kernel record through ``info`` into the
evaluation tables, JSON and CSV (prox-env evaluate / compare / robustness) and the
campaign rows and summaries (issue 18: ``safety_interventions``, ``safety_delta_u``)."""

import csv
import json

import gymnasium as gym
import numpy as np

import prox_env  # noqa: F401
from prox_env.agents import campaign as camp
from prox_env.agents.evaluate import (ROBUSTNESS_VARIANTS, markdown_table, robustness_table,
                                      run_episode, summarise, write_results)
from prox_env.physics.layout import FOLLOWER, LEADER, S_B, S_R
from prox_env.task.safety import SAFETY_KEYS

CLOSE = {"initial_relative.position": [0.0, 30.0, 0.0],
         "initial_relative.velocity": [0.0, -1.0, 0.0]}


class Ram:
    """Full thrust at the leader (the box's corner, follower axes), whatever it sees."""

    def __init__(self, env):
        self.env = env

    def predict(self, obs, episode_start=None, deterministic=True):
        x = self.env.unwrapped.state
        d = x[FOLLOWER + S_B:FOLLOWER + S_B + 3] - x[LEADER + S_B:LEADER + S_B + 3]
        R = x[FOLLOWER + S_R:FOLLOWER + S_R + 9].reshape(3, 3)
        return np.r_[0.0, 0.0, 0.0, np.sign(-R.T @ d)], None


def _episodes(safety_filter):
    env = gym.make("prox_env/ProxOpsPaper-v0", tf=90.0, scenario_overrides=CLOSE,
                   safety_filter=safety_filter)
    out = [run_episode(env, Ram(env), seed=2_000_000 + i) for i in range(2)]
    env.close()
    return out


def test_evaluate_reports_what_the_filter_did(tmp_path):
    free, safe = _episodes(False), _episodes(True)
    assert all(r.status == "collision" for r in free)
    assert all(r.status == "time_limit" for r in safe)
    for r in free:
        assert {k: r.metrics[k] for k in SAFETY_KEYS} == dict.fromkeys(SAFETY_KEYS, 0.0)
    for r in safe:
        assert 0.0 < r.metrics["safety_interventions"] <= 1.0
        assert r.metrics["safety_delta_u"] > 0.0 and r.metrics["safety_uncertified"] == 0.0
        assert r.metrics["min_separation_m"] >= 1.0
    s = summarise(safe)
    assert s["safety_interventions"] == np.mean([r.metrics["safety_interventions"] for r in safe])
    assert s["safety_delta_u"] == np.mean([r.metrics["safety_delta_u"] for r in safe])
    table = markdown_table({"ram": s, "ram unfiltered": summarise(free)})
    assert "filter acted" in table.splitlines()[0] and "filter Δu" in table.splitlines()[0]
    assert f"{100 * s['safety_interventions']:.2g} %" in table.splitlines()[2]
    write_results(tmp_path, {"randomised": {"ram": s}})
    saved = json.loads((tmp_path / "results.json").read_text())["randomised"]["ram"]
    assert saved["safety_interventions"] == s["safety_interventions"]
    with open(tmp_path / "results.csv", newline="") as fh:
        row = next(csv.DictReader(fh))
    assert float(row["safety_delta_u"]) == s["safety_delta_u"]
    cell = robustness_table({"safety filter": {"ram": s}}).splitlines()[2]
    assert "filter" in cell


def test_robustness_has_a_safety_filter_variant():
    assert [v for v in ROBUSTNESS_VARIANTS.values() if v.get("safety_filter") is True]


def test_campaign_rows_and_summary_carry_the_filter_figures():
    c = camp.Campaign(name="sf", policies=("zero",), grid={}, episodes=2,
                      env_kwargs={"safety_filter": True, "tf": 20.0})
    rows = camp.run_chunk(c, camp.Chunk(0, 0, 0, 2))
    for r in rows:
        assert set(SAFETY_KEYS) <= set(r) and r["safety_interventions"] == 0.0
    summary = camp.summarise(rows, c)
    assert summary[0]["mean_safety_interventions"] == 0.0
    assert "filter acted" in camp.summary_markdown(summary, c)


def test_simulate_refuses_bad_filter_arguments():
    import pytest

    from prox_env.scenario.config import load_scenario
    from prox_env.scenario.validation import ConfigError
    from prox_env.task.sim import simulate
    scen = load_scenario("paper_tf600", {"integration.tf": 1.0})
    with pytest.raises(ConfigError, match="keep_out_radius must be"):
        simulate(scen, safety_filter=True, keep_out_radius=-1.0)
    with pytest.raises(ConfigError, match="safety_filter.margin_m must be"):
        simulate(scen, safety_filter={"margin_m": "wide"})
    with pytest.raises(ConfigError, match="safety_filter must be true, false, null"):
        simulate(scen, safety_filter="on")
