"""Δv* beside every score (agents/yardstick.py): the fuel ratio of a policy flying the plan
itself is 1, the columns are in every output (evaluate, compare, robustness, campaign;
JSON strict), the cache hits and misses as the episode's digest says, a policy that never
moves and an episode without a plan have no ratio (a status says why), and without the
[control] extra the columns are absent with one line saying why."""

import json
import math
import sys

import gymnasium as gym
import numpy as np
import pytest

import prox_env  # noqa: F401
from prox_env.agents import yardstick as fuel
from prox_env.agents.evaluate import (EpisodeResult, evaluate, markdown_table, robustness,
                                      robustness_table, run_episode, write_results)
from prox_env.cli import main
from prox_env.extras import MissingExtraError

pytest.importorskip("clarabel")

RANDOM = "prox_env/ProxOps-v0"
PAPER = "prox_env/ProxOpsPaper-v0"
SEED = 2_000_000  # analysis seeds (2,000,000+): never a test or leaderboard seed


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh, empty disk cache and memory cache; the counters from zero."""
    monkeypatch.setenv(fuel.CACHE_ENV, str(tmp_path / "yardstick"))
    fuel.clear_memory()
    monkeypatch.setattr(fuel, "STATS", fuel.CacheStats())
    yield tmp_path / "yardstick"
    fuel.clear_memory()


class FlyThePlan:
    """A controller that flies a plan open loop: the plan's ECI force of the current
    interval in body axes (R^T phi), no torque."""

    name = "fly_the_plan"

    def __init__(self, plan):
        self.plan = plan

    def reset(self):
        """Nothing to reset."""

    def __call__(self, snap):
        k = int(np.clip(np.searchsorted(self.plan.t, snap.t + 1e-9, "right") - 1, 0,
                        len(self.plan.t) - 2))
        return np.concatenate((np.zeros(3), snap.R.T @ self.plan.force_eci[k]))


def test_a_policy_flying_the_plan_has_a_fuel_ratio_of_one(cache):
    """The known case: flown through env.step, the plan spends its own Δv (the force ball
    is inside the actuator box whatever the attitude, so nothing saturates)."""
    from prox_env.baselines.optimal import env_episode_conditions, plan_min_fuel
    from prox_env.envs.policy_adapter import ControllerPolicy
    env = gym.make(RANDOM)
    base = env.unwrapped
    plan = plan_min_fuel(base.scenario, env_episode_conditions(env, SEED),
                         keep_out_radius=base.setup.keep_out_radius)
    assert plan.status == "optimal"
    result = run_episode(env, ControllerPolicy(FlyThePlan(plan), env), SEED)
    f = fuel.env_episode_fuel(env, SEED, result.metrics["delta_v_mps"])
    env.close()
    assert f["fuel_ratio_status"] == "ok"
    assert f["delta_v_star_mps"] == pytest.approx(plan.delta_v_star_mps, rel=1e-12)
    assert f["fuel_ratio"] == pytest.approx(1.0, abs=1e-6)
    assert f["delta_v_lower_mps"] <= f["delta_v_star_mps"]
    # and a policy that spends twice the fuel has a ratio of 2
    assert fuel.episode_fuel(2 * result.metrics["delta_v_mps"],
                             fuel.cached_yardstick(base.scenario,
                                                   env_episode_conditions(env, SEED),
                                                   base.setup.keep_out_radius))["fuel_ratio"] \
        == pytest.approx(2.0, abs=1e-5)


def test_evaluate_has_the_columns_zero_has_no_ratio_and_json_is_strict(cache, tmp_path):
    summaries, raw = evaluate(["zero", "avftc"], env_id=RANDOM, episodes=2, seed=SEED)
    for name in ("zero", "avftc"):
        for r in raw[name]:
            assert set(r.fuel) == set(fuel.EPISODE_KEYS)
            assert r.fuel["fuel_ratio_status"] in fuel.ratio_statuses()
        s = summaries[name]
        assert 0 < s["delta_v_lower_mps"] <= s["delta_v_star_mps"] < 20
    # the same episodes: the same yardstick for both policies (computed once each)
    assert [r.fuel["delta_v_star_mps"] for r in raw["zero"]] == \
        [r.fuel["delta_v_star_mps"] for r in raw["avftc"]]
    assert fuel.STATS.computed == 2 and fuel.STATS.memory == 2
    # zero never moves: no ratio (NaN, never a silent 0) and a status saying why
    assert all(math.isnan(r.fuel["fuel_ratio"]) and r.fuel["fuel_ratio_status"] == "no_thrust"
               for r in raw["zero"])
    assert math.isnan(summaries["zero"]["fuel_ratio"])
    assert summaries["zero"]["fuel_ratio_statuses"] == {"no_thrust": 2}
    # AVFTC: Δv / Δv* of each episode, median over them
    ratios = [r.metrics["delta_v_mps"] / r.fuel["delta_v_star_mps"] for r in raw["avftc"]]
    assert summaries["avftc"]["fuel_ratio"] == pytest.approx(float(np.median(ratios)))
    assert summaries["avftc"]["fuel_ratio"] > 1.0
    table = markdown_table(summaries)
    assert "Δv/Δv*" in table and "upper bound of the optimum" in table
    assert "| zero |" in table and "| – |" in table
    write_results(tmp_path / "out", {RANDOM: summaries})
    text = (tmp_path / "out" / "results.json").read_text()
    assert "NaN" not in text
    assert json.loads(text)[RANDOM]["zero"]["fuel_ratio"] is None
    header = (tmp_path / "out" / "results.csv").read_text().splitlines()[0].split(",")
    assert {"fuel_ratio", "delta_v_star_mps", "delta_v_lower_mps"} <= set(header)


def test_an_episode_without_a_plan_has_no_ratio_and_a_status(cache):
    """Actuators too weak to reach the hold point in t_f: the planner says infeasible, the
    episode has no ratio (NaN, status plan_infeasible), nothing crashes."""
    summaries, raw = evaluate(["avftc"], env_id=PAPER, episodes=1,
                              env_kwargs={"scenario_overrides": {"actuators.force_max": 0.05}})
    f = raw["avftc"][0].fuel
    assert f["fuel_ratio_status"] == "plan_infeasible"
    assert math.isnan(f["fuel_ratio"]) and math.isnan(f["delta_v_star_mps"])
    assert math.isnan(summaries["avftc"]["fuel_ratio"])
    assert summaries["avftc"]["fuel_ratio_episodes"] == 0


def plan_of(y):
    """A yardstick without its solve time (which a recomputation changes)."""
    return (y.delta_v_star_mps, y.delta_v_lower_mps, y.status)


def test_the_cache_hits_misses_and_is_invalidated(cache):
    from prox_env.baselines.optimal import env_episode_conditions
    env = gym.make(RANDOM)
    base = env.unwrapped
    scen, keep = base.scenario, base.setup.keep_out_radius
    c0, c1 = env_episode_conditions(env, SEED), env_episode_conditions(env, SEED + 1)
    env.close()
    y0 = fuel.cached_yardstick(scen, c0, keep)
    assert (fuel.STATS.computed, fuel.STATS.memory, fuel.STATS.disk) == (1, 0, 0)
    assert fuel.cached_yardstick(scen, c0, keep) == y0  # memory
    assert (fuel.STATS.computed, fuel.STATS.memory) == (1, 1)
    files = list(cache.rglob("*.json"))
    assert len(files) == 1
    fuel.clear_memory()  # a new process: the disk cache answers, the same numbers
    assert fuel.cached_yardstick(scen, c0, keep) == y0
    assert (fuel.STATS.computed, fuel.STATS.disk) == (1, 1)
    # other conditions, another scenario, another keep-out radius: each computed anew
    fuel.cached_yardstick(scen, c1, keep)
    from prox_env.scenario.config import apply_overrides
    weaker = apply_overrides(scen, {"actuators.force_max": 4.0})
    y_weak = fuel.cached_yardstick(weaker, c0, keep)
    fuel.cached_yardstick(scen, c0, keep + 1.0)
    assert fuel.STATS.computed == 4 and len(list(cache.rglob("*.json"))) == 4
    assert y_weak.delta_v_star_mps != y0.delta_v_star_mps
    # a corrupted or tampered entry is never believed: recomputed and written over
    data = json.loads(files[0].read_text())
    for bad in ("{not json", json.dumps({**data, "delta_v_star_mps": -1.0}),
                json.dumps({**data, "status": "great"}), json.dumps({**data, "digest": "0" * 64}),
                "x" * (fuel.CACHE_MAX_BYTES + 1)):
        files[0].write_text(bad)
        fuel.clear_memory()
        before = (fuel.STATS.computed, fuel.STATS.invalid)
        assert plan_of(fuel.cached_yardstick(scen, c0, keep)) == plan_of(y0)
        assert (fuel.STATS.computed, fuel.STATS.invalid) == (before[0] + 1, before[1] + 1)
    rewritten = json.loads(files[0].read_text())
    assert {**rewritten, "solve_s": 0} == {**data, "solve_s": 0}
    # the cache folder is safe to delete
    import shutil
    shutil.rmtree(cache)
    fuel.clear_memory()
    assert plan_of(fuel.cached_yardstick(scen, c0, keep)) == plan_of(y0)


def test_the_disk_cache_can_be_switched_off(cache, monkeypatch):
    monkeypatch.setenv(fuel.CACHE_ENV, "off")
    assert fuel.cache_dir() is None
    from prox_env.baselines.optimal import env_episode_conditions
    env = gym.make(PAPER)
    fuel.cached_yardstick(env.unwrapped.scenario, env_episode_conditions(env, 0),
                          env.unwrapped.setup.keep_out_radius)
    env.close()
    assert not cache.exists()


def test_cli_evaluate_json_and_no_yardstick(cache, tmp_path, capsys):
    assert main(["evaluate", "--policy", "zero", "--policy", "avftc", "--json",
                 "--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    assert "NaN" not in out
    data = json.loads(out)
    assert data["zero"]["fuel_ratio"] is None and data["avftc"]["fuel_ratio"] > 1.0
    assert data["avftc"]["delta_v_star_mps"] == pytest.approx(7.14, abs=0.01)  # the paper case
    assert main(["evaluate", "--policy", "avftc", "--json", "--no-yardstick",
                 "--out", str(tmp_path / "b")]) == 0
    captured = capsys.readouterr()
    assert "fuel_ratio" not in json.loads(captured.out)["avftc"]
    assert "fuel_ratio" not in captured.err


def test_without_the_control_extra_the_columns_are_absent_with_one_line(cache, tmp_path,
                                                                        capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "clarabel", None)  # import clarabel -> ImportError
    assert "pip install 'prox_env[control]'" in fuel.unavailable_reason()
    assert main(["evaluate", "--policy", "avftc", "--out", str(tmp_path / "e")]) == 0
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if "fuel_ratio" in line]
    assert len(lines) == 1 and "prox_env[control]" in lines[0]
    assert "Δv/Δv*" not in captured.out
    assert "fuel_ratio" not in json.loads((tmp_path / "e" / "results.json").read_text())[PAPER]["avftc"]
    with pytest.warns(UserWarning, match=r"prox_env\[control\]"):
        summaries, _ = evaluate(["zero"], env_id=PAPER)
    assert "fuel_ratio" not in summaries["zero"]
    with pytest.raises(MissingExtraError, match=r"prox_env\[control\]"):
        evaluate(["zero"], env_id=PAPER, yardstick=True)


def test_robustness_table_and_json_have_the_ratio(cache):
    results = robustness(["avftc"], episodes=1, seed=SEED, progress=False,
                         variants={"nominal": {},
                                   "actuators 50 %": {"scenario_overrides": {
                                       "actuators.force_max": 2.835}}})
    assert results["nominal"]["avftc"]["fuel_ratio"] > 1.0
    # the variant's own Δv*: weaker actuators, another plan
    assert results["actuators 50 %"]["avftc"]["delta_v_star_mps"] != \
        results["nominal"]["avftc"]["delta_v_star_mps"]
    table = robustness_table(results)
    assert table.count("×Δv*") == 2


def test_compare_writes_the_ratio_and_draws_the_optimum(cache, tmp_path):
    from prox_env.agents.evaluate import compare
    sections = compare(tmp_path / "lb", episodes=2, seed=SEED, policies=("zero", "avftc"),
                       progress=False)
    for section in ("paper", "randomised"):
        assert sections[section]["avftc"]["fuel_ratio"] > 1.0
        assert "fuel_ratio" in sections[section]["zero"]
    assert (tmp_path / "lb" / "dominance.png").stat().st_size > 0
    data = json.loads((tmp_path / "lb" / "results.json").read_text())
    assert data["randomised"]["avftc"]["fuel_ratio"] == sections["randomised"]["avftc"]["fuel_ratio"]


def test_the_dominance_plot_draws_each_episodes_optimum():
    from prox_env.agents import plots
    plt = plots._pyplot()

    def episode(dv, pos, star):
        f = {} if star is None else {"delta_v_star_mps": star, "delta_v_lower_mps": star - 0.3}
        return EpisodeResult(0.0, True, "timeout", {"delta_v_mps": dv, "pos_err_m": pos}, fuel=f)

    fig, ax = plt.subplots()
    results = [episode(20.0, 0.1, 7.0), episode(22.0, 0.2, 8.0), episode(21.0, 0.1, 9.0)]
    assert plots._draw_optimum(ax, results)
    xs = sorted(float(line.get_xdata()[0]) for line in ax.get_lines())
    assert xs == pytest.approx([7.7, 8.0])  # median Δv_lower, median Δv*
    assert "Δv*" in " ".join(t for t in ax.get_legend_handles_labels()[1])
    fig2, ax2 = plt.subplots()
    assert not plots._draw_optimum(ax2, [episode(20.0, 0.1, None)])
    plt.close(fig)
    plt.close(fig2)


@pytest.mark.slow  # a campaign
def test_campaign_rows_have_the_yardstick_once_per_episode(cache, tmp_path, monkeypatch):
    from prox_env.agents.campaign import Campaign, run_campaign
    spec = dict(name="fuel", policies=("avftc", "zero"), episodes=2, seed=5,
                grid={"disturbance.scale": [1.0]})
    result = run_campaign(Campaign(**spec), tmp_path / "c", progress=False, plots=False)
    rows = result["rows"]
    assert len(rows) == 4
    for r in rows:
        assert set(fuel.EPISODE_KEYS) <= set(r)
    by = {(r["policy"], r["episode"]): r for r in rows}
    for e in range(2):
        assert by["avftc", e]["delta_v_star_mps"] == by["zero", e]["delta_v_star_mps"]
        assert by["avftc", e]["fuel_ratio"] == pytest.approx(
            by["avftc", e]["delta_v_mps"] / by["avftc", e]["delta_v_star_mps"])
        assert math.isnan(by["zero", e]["fuel_ratio"])
        assert by["zero", e]["fuel_ratio_status"] == "no_thrust"
    assert fuel.STATS.computed == 2  # once per episode, not per policy
    header = (tmp_path / "c" / "episodes.csv").read_text().splitlines()[0].split(",")
    assert {"delta_v_star_mps", "delta_v_lower_mps", "fuel_ratio", "fuel_ratio_status"} <= set(header)
    s = {x["policy"]: x for x in result["summary"]}
    assert s["avftc"]["median_fuel_ratio"] > 1.0 and math.isnan(s["zero"]["median_fuel_ratio"])
    assert "Δv/Δv*" in (tmp_path / "c" / "summary.md").read_text()
    # yardstick: false -> no planner, no columns
    off = run_campaign(Campaign(**{**spec, "yardstick": False}), tmp_path / "d", progress=False,
                       plots=False)
    assert "fuel_ratio" not in off["rows"][0] and fuel.STATS.computed == 2
    assert "fuel_ratio" not in (tmp_path / "d" / "episodes.csv").read_text()
    # without the [control] extra: the rows go without the columns, and a warning says why
    monkeypatch.setitem(sys.modules, "clarabel", None)
    with pytest.warns(UserWarning, match=r"prox_env\[control\]"):
        bare = run_campaign(Campaign(**spec), tmp_path / "e", progress=False, plots=False)
    assert "fuel_ratio" not in bare["rows"][0]


def test_a_campaign_file_says_whether_it_wants_the_yardstick(tmp_path):
    from prox_env.agents.campaign import load_campaign, row_keys
    from prox_env.scenario.validation import ConfigError
    path = tmp_path / "c.yaml"
    path.write_text("policies: [avftc]\ngrid: {}\nepisodes: 2\n")
    assert load_campaign(path).yardstick is True
    assert set(fuel.EPISODE_KEYS) <= set(row_keys(load_campaign(path)))
    path.write_text("policies: [avftc]\ngrid: {}\nepisodes: 2\nyardstick: false\n")
    off = load_campaign(path)
    assert off.yardstick is False and not set(fuel.EPISODE_KEYS) & set(row_keys(off))
    path.write_text("policies: [avftc]\ngrid: {}\nepisodes: 2\nyardstick: 3\n")
    with pytest.raises(ConfigError, match="yardstick must be true or false"):
        load_campaign(path)


def test_the_dominance_plot_tells_more_than_ten_policies_apart(tmp_path, monkeypatch):
    """matplotlib has ten colours: the 11th policy's median gets the 1st's colour and
    another marker, so no two legend entries look alike."""
    from matplotlib.axes import Axes

    from prox_env.agents import plots
    drawn = []
    scatter = Axes.scatter

    def recording(self, *args, **kwargs):
        if "label" in kwargs:
            drawn.append((kwargs["label"], kwargs["color"], kwargs.get("marker")))
        return scatter(self, *args, **kwargs)
    monkeypatch.setattr(Axes, "scatter", recording)
    result = EpisodeResult(0.0, True, "timeout", {"delta_v_mps": 20.0, "pos_err_m": 0.1})
    raw = {"avftc": [result], **{f"p{i}": [result] for i in range(10)}}
    plots.plot_dominance(raw, tmp_path / "d.png")
    looks = [(colour, marker) for _, colour, marker in drawn]
    assert len(drawn) == 11 and len(set(looks)) == 11
    assert drawn[0][1] == drawn[10][1] and drawn[0][2] != drawn[10][2]
