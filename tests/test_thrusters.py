"""On-off thrusters (scenario ``actuators.mode: on_off``, docs/model.md §14): the
pulse widths realise the saturated force by PWM with the minimum impulse bit and the
timing quantum, the pulse train is integrated exactly (against a fine integration of the
same train), delta-v and the recorded force are what the thrusters delivered, the kernel
and simulate() agree, and the default (continuous) is unchanged."""

import gymnasium as gym
import numpy as np
import pytest

import prox_env  # noqa: F401
from prox_env.baselines import make_controller
from prox_env.physics.actuators import (propagate_pulsed, pulse_effort, pulse_wrench,
                                        pulse_widths, wrench_limits)
from prox_env.physics.dynamics import propagate
from prox_env.physics.layout import FOLLOWER, P_FOLLOWER_M, S_B, S_V
from prox_env.scenario.config import ConfigError, apply_overrides, load_scenario
from prox_env.task.episode import episode_arrays
from prox_env.task.sim import simulate

LIMITS = wrench_limits(0.01, 5.67)
ON_OFF = {"actuators.mode": "on_off"}


def test_pulse_widths_are_pwm_quantised_and_drop_below_the_impulse_bit():
    u = np.array([0.0, 0.0, 0.0, 5.67, -2.835, 0.03])
    w = pulse_widths(u, LIMITS, 1.0, 0.0, 0.0)
    np.testing.assert_allclose(w, [1.0, 0.5, 0.03 / 5.67], rtol=1e-15)
    w = pulse_widths(u, LIMITS, 1.0, 0.0, 0.01)  # to the nearest 10 ms
    np.testing.assert_allclose(w, [1.0, 0.5, 0.01], rtol=1e-12)
    w = pulse_widths(u, LIMITS, 1.0, 0.1, 0.01)  # 5.67 N x 10 ms = 0.0567 N s < 0.1: dropped
    np.testing.assert_allclose(w, [1.0, 0.5, 0.0], rtol=1e-12)
    w = pulse_widths(np.array([0, 0, 0, 0.004, 0, -0.02]), LIMITS, 2.0, 0.0, 0.01)
    np.testing.assert_allclose(w, [0.0, 0.0, 0.01], atol=1e-15)  # 1.4 ms rounds to 0
    out = np.empty(6)
    pulse_wrench(u, LIMITS, np.array([1.0, 0.5, 0.01]), 0.3, out)
    np.testing.assert_array_equal(out, [0, 0, 0, 5.67, -5.67, 0.0])


def _state():
    x, p = episode_arrays(load_scenario("paper_tf600"))
    return x, p


def test_the_pulse_train_is_integrated_exactly():
    """One 1 s period at h = 0.1 s with edges inside the RK4 steps, against the same
    train integrated with h = 1 ms on a grid that holds every edge: within 1e-9 m; the
    same step without the split at the edges is off by ~1e-3 m."""
    x0, p = _state()
    u = np.array([1e-3, -2e-3, 5e-3, 4.0, -1.3, 0.4])
    w = pulse_widths(u, LIMITS, 1.0, 0.0, 0.001)  # edges at 0.705, 0.229, 0.071 s
    assert all(0 < wi < 1 and round(wi / 0.1, 6) % 1 for wi in w)
    split = x0.copy()
    propagate_pulsed(split, 0.0, 0.1, 10, u, LIMITS, w, p)
    fine = x0.copy()
    wrench = np.empty(6)
    for j in range(1000):
        pulse_wrench(u, LIMITS, w, j * 1e-3, wrench)
        propagate(fine, j * 1e-3, 1e-3, 1, wrench, p)
    pos = slice(FOLLOWER + S_B, FOLLOWER + S_B + 3)
    vel = slice(FOLLOWER + S_V, FOLLOWER + S_V + 3)

    def rel(x):
        return x[pos] - x[S_B:S_B + 3]

    assert np.max(np.abs(rel(split) - rel(fine))) < 1e-7
    assert np.max(np.abs(split[vel] - fine[vel])) < 1e-9
    naive = x0.copy()
    for j in range(10):  # the wrench of each step's start held over the whole step
        pulse_wrench(u, LIMITS, w, j * 0.1, wrench)
        propagate(naive, j * 0.1, 0.1, 1, wrench, p)
    assert np.max(np.abs(rel(naive) - rel(fine))) > 1e-4


def test_delta_v_and_the_mean_force_are_what_the_thrusters_delivered():
    u = np.array([1e-3, 0.0, -2e-3, 4.0, -1.3, 0.4])
    w = pulse_widths(u, LIMITS, 1.0, 0.0, 0.0)
    m = 56.7
    dv, imp, mean = pulse_effort(u, LIMITS, w, 1.0, m)
    s = (np.arange(1_000_000) + 0.5) * 1e-6  # midpoint rule on a 1 us grid
    force = np.where(s[:, None] < w, np.sign(u[3:]) * LIMITS[3:], 0.0)
    assert dv == pytest.approx(np.mean(np.linalg.norm(force, axis=1)) / m, rel=1e-5)
    np.testing.assert_allclose(mean, u[3:], rtol=1e-12)  # PWM: the mean is the command
    assert imp == pytest.approx(np.linalg.norm(u[:3]), rel=1e-15)
    assert dv > np.linalg.norm(u[3:]) / m  # pulses cost more than the continuous force
    # a step cut short at 0.2 s: only what fired by then
    dv2, _, mean2 = pulse_effort(u, LIMITS, w, 0.2, m)
    np.testing.assert_allclose(mean2 * 0.2, np.sign(u[3:]) * LIMITS[3:] * np.minimum(w, 0.2))


def test_kernel_and_simulate_agree_on_off(fly_base_law):
    s = apply_overrides(load_scenario("paper_tf300"), {"integration.control_period": 1.0,
                                                       **ON_OFF})
    _, info, u = fly_base_law(s, seed=2_000_040)
    traj = simulate(s, make_controller("avftc", s))
    np.testing.assert_allclose(u, traj.u_applied[:-1], rtol=1e-10, atol=1e-13)
    for k, value in traj.metrics.items():
        assert info["metrics"][k] == pytest.approx(value, rel=1e-9, abs=1e-12), k
    cont = simulate(apply_overrides(s, {"actuators.mode": "continuous"}),
                    make_controller("avftc", s))
    assert traj.metrics["delta_v_mps"] != cont.metrics["delta_v_mps"]


def test_env_info_reports_the_delivered_force_and_delta_v():
    env = gym.make("prox_env/ProxOps-v0", scenario_overrides=ON_OFF)
    env.reset(seed=2_000_041)
    a = np.array([0.3, -0.2, 0.1, 0.5, -0.25, 0.006])  # 6 ms -> 5 ms: 0.028 N s, dropped
    _, _, _, _, info = env.step(a)
    lim = env.unwrapped.limits
    w = pulse_widths(a * lim, lim, 1.0, 0.05, 0.005)  # the defaults
    np.testing.assert_allclose(w, [0.5, 0.25, 0.0], atol=1e-12)
    np.testing.assert_allclose(info["u_applied"][3:], np.sign(a[3:]) * lim[3:] * w, rtol=1e-12)
    np.testing.assert_array_equal(info["u_applied"][:3], a[:3] * lim[:3])
    dv, _, _ = pulse_effort(a * lim, lim, w, 1.0, env.unwrapped.params[P_FOLLOWER_M])
    assert info["delta_v_mps"] == pytest.approx(dv, rel=1e-14)


def test_continuous_named_is_the_default_bit_for_bit():
    a = gym.make("prox_env/ProxOps-v1", scenario_overrides={"actuators.mode": "continuous",
                                                            "actuators.pulse_quantum_s": 0.3})
    b = gym.make("prox_env/ProxOps-v1")
    oa, _ = a.reset(seed=2_000_042)
    ob, _ = b.reset(seed=2_000_042)
    rng = np.random.default_rng(2_000_043)
    for _ in range(10):
        act = rng.uniform(-1, 1, 6)
        oa, ra, *_, ia = a.step(act)
        ob, rb, *_, ib = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb and ia["delta_v_mps"] == ib["delta_v_mps"]


@pytest.mark.parametrize("field,value,match", [
    ("mode", "pulsed", "actuators.mode must be one of 'continuous', 'on_off'"),
    ("min_impulse_bit_Ns", -0.1, r"actuators.min_impulse_bit_Ns must be in \[0, 1e\+06\]"),
    ("pulse_quantum_s", float("inf"), "actuators.pulse_quantum_s must be finite"),
])
def test_bad_settings_name_the_field(field, value, match):
    with pytest.raises(ConfigError, match=match):
        apply_overrides(load_scenario("paper_tf600"), {f"actuators.{field}": value})


def test_thruster_actions_map_onto_the_env_action():
    from prox_env.envs.thruster_actions import ThrusterActions
    base = gym.make("prox_env/ProxOps-v0", scenario_overrides=ON_OFF)
    env = ThrusterActions(base)
    assert isinstance(env.action_space, gym.spaces.Dict)
    a = env.action({"torque": np.array([0.5, -1.0, 0.0]), "thrusters": np.array([0, 1, 2])})
    np.testing.assert_array_equal(a, [0.5, -1.0, 0.0, -1.0, 0.0, 1.0])
    env.reset(seed=2_000_044)
    _, _, _, _, info = env.step({"torque": np.zeros(3), "thrusters": np.array([2, 1, 0])})
    lim = base.unwrapped.limits
    np.testing.assert_allclose(info["u_applied"][3:], [lim[3], 0.0, -lim[5]])  # a full period
    flat = ThrusterActions(base, torque_levels=5)
    assert list(flat.action_space.nvec) == [5, 5, 5, 3, 3, 3]
    np.testing.assert_array_equal(flat.action(np.array([0, 2, 4, 1, 1, 2])),
                                  [-1.0, 0.0, 1.0, 0.0, 0.0, 1.0])
    for bad in (np.array([0, 2, 5, 1, 1, 1]), np.array([0, 2, 1, 1, 1, 1.5]),
                np.zeros(5)):
        with pytest.raises(ValueError, match="must"):
            flat.action(bad)
    with pytest.raises(ValueError, match="torque_levels must be an odd integer >= 3"):
        ThrusterActions(base, torque_levels=4)
    from stable_baselines3.common.env_checker import check_env
    check_env(flat, warn=True)  # SB3 takes the MultiDiscrete form (PPO, A2C)


def test_robustness_has_the_variants_and_refuses_an_unknown_one(tmp_path, capsys):
    from prox_env.agents.evaluate import ROBUSTNESS_VARIANTS
    from prox_env.cli import main
    assert ROBUSTNESS_VARIANTS["navigation x1"] == {"scenario_overrides": {"navigation.scale": 1.0}}
    assert ROBUSTNESS_VARIANTS["navigation x3"] == {"scenario_overrides": {"navigation.scale": 3.0}}
    assert ROBUSTNESS_VARIANTS["on-off thrusters"] == {
        "scenario_overrides": {"actuators.mode": "on_off"}}
    out = tmp_path / "rob"
    assert main(["robustness", "--variant", "navigation", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'navigation' is not a robustness variant" in err[0]
    assert not out.exists()  # nothing written on bad input


def test_budgeted_stepping_flies_the_same_pulse_train():
    """ProxOps-v2 (1 s steps, checks on the 0.1 s grid) under on-off thrusters against v0
    (0.1 s steps): the same pulses (the same delivered force and delta-v, bit for bit),
    observations to the float32 resolution of the compressed values and the final error
    within the integration budget. The pulse edges fall inside the 1 s step, so each step
    is split into constant-wrench pieces (kernel.hold_pulsed_segment)."""
    envs = [gym.make(f"prox_env/ProxOps-{v}", scenario_overrides=ON_OFF) for v in ("v0", "v2")]
    obs = [e.reset(seed=2_000_045)[0] for e in envs]
    np.testing.assert_array_equal(obs[0], obs[1])
    rng = np.random.default_rng(2_000_045)
    for _ in range(150):
        a = rng.uniform(-1, 1, 6)
        (o0, r0, *_), (o1, r1, *_) = (e.step(a) for e in envs)
        np.testing.assert_allclose(o0, o1, rtol=0, atol=1e-4)
        assert r1 == pytest.approx(r0, rel=1e-6, abs=1e-9)
    i0, i1 = (e.unwrapped.step_info() for e in envs)
    np.testing.assert_array_equal(i0["u_applied"], i1["u_applied"])
    assert i1["delta_v_mps"] == i0["delta_v_mps"]
    assert abs(i1["pos_err_m"] - i0["pos_err_m"]) < 1e-3  # BUDGET_POSITION_M


def test_budgeted_on_off_collision_is_cut_short_on_the_check_grid():
    """A 20 m/s fly-through with pulses ending at 0.235, 0.37 and 0.7 s (inside the 1 s
    budgeted step and inside the 0.1 s steps): inside the keep-out sphere between steps.
    v2 finds it on the 0.1 s grid at v0's time, with v0's minimum separation and Δv."""
    options = {"position": [10.5, 0.3, 0.0], "velocity": [-20.0, 0.0, 0.0]}
    action = np.array([0.0, 0.0, 0.0, 0.37, -0.7, 0.235])
    out = []
    for v in ("v0", "v2"):
        env = gym.make(f"prox_env/ProxOps-{v}", scenario_overrides=ON_OFF)
        env.reset(seed=0, options=options)
        _, _, terminated, _, info = env.step(action)
        out.append((terminated, info["status"], info["t"], info["min_separation_m"],
                    info["delta_v_mps"]))
    assert out[0][:3] == out[1][:3] == (True, "collision", pytest.approx(0.5))
    assert out[1][3] == pytest.approx(out[0][3], abs=1e-6)
    assert out[1][4] == pytest.approx(out[0][4], rel=1e-12) and out[0][4] > 0
