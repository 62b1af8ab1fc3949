"""The accuracy-budgeted stepping (``integration.stepping: budgeted``, the v2 ids): the
step it chooses, its accuracy, the separation checks between its steps, the lean info.

Budget: each body within 1 mm and 1e-6 rad over t_f of DOP853 at rtol 1e-12
(``dynamics.BUDGET_POSITION_M``, ``BUDGET_ATTITUDE_RAD``). The whole table (every case of
the accuracy table and the randomised episodes' extremes) is
``tools/integrator_accuracy.py budget``; here the worst case against DOP853 (slow) and,
fast, the hardest cases against the fixed 0.1 s step, itself within 4e-6 m / 2.4e-9 rad of
DOP853 in them (tests/test_integrator_accuracy.py).
"""

import copy
import dataclasses
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import prox_env  # noqa: F401  (registers the ids)
from prox_env.physics import dynamics
from prox_env.physics.dynamics import BUDGET_ATTITUDE_RAD, BUDGET_POSITION_M
from prox_env.physics.layout import FOLLOWER, LEADER, S_B, S_OMEGA, S_R
from prox_env.scenario.config import ConfigError, apply_overrides, load_scenario
from prox_env.task.episode import episode_arrays, paper_conditions

LIMITS = np.array([0.01] * 3 + [5.67] * 3)
PERIOD = 1.0


def rotation_angle(Ra, Rb):
    """Angle of Ra^T Rb (rad), robust near zero."""
    D = Ra.T @ Rb
    w = 0.5 * np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    return math.atan2(np.linalg.norm(w), 0.5 * (np.trace(D) - 1.0))


def errors(x, y):
    """(position m, attitude rad) of each body of x against y, the worst of the two."""
    pos = att = 0.0
    for off in (LEADER, FOLLOWER):
        pos = max(pos, np.linalg.norm(x[off + S_B:off + S_B + 3] - y[off + S_B:off + S_B + 3]))
        Ry = y[off + S_R:off + S_R + 9].reshape(3, 3)
        U, _, Vt = np.linalg.svd(Ry)  # a reference R may not be projected: its polar factor
        att = max(att, rotation_angle(x[off + S_R:off + S_R + 9].reshape(3, 3), U @ Vt))
    return pos, att


def scenario(stepping, **over):
    base = load_scenario("paper_tf600", {"integration.control_period": PERIOD, **over})
    return apply_overrides(base, {"integration.stepping": stepping})


def run(integ, x0, p, control):
    """x0 flown under ``control(k, x)`` (held each period) at the stepping of ``integ``;
    returns the final state and the control applied."""
    x, us = x0.copy(), []
    for k in range(integ.n_control_steps):
        us.append(control(k, x))
        dynamics.propagate(x, k * PERIOD, integ.step, integ.integrator_steps_per_control,
                           us[-1], p, integ.max_rotation)
    return x, us


def spin_up(k, x):
    """tau = tau_max sign(Omega) and full force: the fastest spin-up the limits allow."""
    return np.r_[LIMITS[:3] * np.sign(x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3] + 1e-12),
                 LIMITS[3:]]


def light_follower(s):
    """The lightest follower of the randomised draw: inertia x0.7, mass x0.9."""
    return dataclasses.replace(paper_conditions(s), inertia_factor=(0.7,) * 3, mass_factor=0.9)


# ------------------------------------------------------------------ the step it chooses
@pytest.mark.parametrize("period, dt, n_steps, checks", [
    (1.0, 0.1, 1, 10), (2.0, 0.1, 2, 10), (1.5, 0.1, 3, 5), (0.1, 0.1, 1, 1), (0.7, 0.1, 1, 7),
    (3.0, 1.0, 3, 1), (1.0, 0.5, 1, 2)])
def test_budgeted_step_is_the_longest_whole_grid_step_within_the_limit(period, dt, n_steps,
                                                                       checks):
    timing = {"integration.dt": dt, "integration.control_period": period,
              "integration.tf": 210 * period}
    integ = scenario("budgeted", **timing).integration
    assert (integ.integrator_steps_per_control, integ.checks_per_step) == (n_steps, checks)
    assert integ.step == pytest.approx(period / n_steps) and integ.step <= dynamics.BUDGETED_STEP_S
    assert integ.max_rotation == dynamics.BUDGETED_MAX_ROTATION
    fixed = scenario("fixed", **timing)
    assert fixed.integration.step == dt and fixed.integration.checks_per_step == 1
    assert fixed.integration.integrator_steps_per_control == round(period / dt)


@pytest.mark.parametrize("overrides, words", [
    ({"integration.stepping": "adaptive"}, ["integration.stepping", "budgeted"]),
    ({"integration.stepping": "budgeted", "integration.dt": 2.0,
      "integration.control_period": 2.0}, ["integration.dt", "budgeted", "<= 1"]),
])
def test_bad_stepping_is_refused_naming_the_field(overrides, words):
    with pytest.raises(ConfigError) as exc:
        load_scenario("paper_tf600", overrides)
    assert all(w in str(exc.value) for w in words), str(exc.value)


# ------------------------------------------------------------------ accuracy
@pytest.mark.parametrize("conditions", [None, light_follower], ids=["paper", "light"])
def test_spin_up_within_the_budget_of_the_fixed_step(conditions):
    """The hardest cases of the table (the body-axes thrust turning with the fastest
    spin-up the limits allow), budgeted against the fixed 0.1 s step under the same
    control: within half the budget, which leaves the other half for the fixed step's own
    error (4e-6 m in these cases, far less)."""
    s = scenario("budgeted")
    x0, p = episode_arrays(s, conditions(s) if conditions else None)
    x, us = run(s.integration, x0, p, spin_up)
    y, _ = run(scenario("fixed").integration, x0, p, lambda k, _: us[k])
    pos, att = errors(x, y)
    assert np.linalg.norm(x[FOLLOWER + S_OMEGA:FOLLOWER + S_OMEGA + 3]) > 1.4  # it did spin up
    assert pos < 0.5 * BUDGET_POSITION_M and att < 0.5 * BUDGET_ATTITUDE_RAD, (pos, att)


@pytest.mark.slow
def test_light_follower_spin_up_within_the_budget_of_dop853():
    """The worst case of tools/integrator_accuracy.py budget against the independent
    reference (DOP853 at rtol 1e-12 on the paper-form derivative of prox_env.physics.reference)."""
    pytest.importorskip("scipy")
    from prox_env.physics import reference
    s = scenario("budgeted")
    x0, p = episode_arrays(s, light_follower(s))
    x, us = run(s.integration, x0, p, spin_up)
    y = x0.copy()
    for k, u in enumerate(us):
        y = reference.solve_ref(y, k * PERIOD, (k + 1) * PERIOD, u, p)
    pos, att = errors(x, y)
    assert pos < BUDGET_POSITION_M and att < BUDGET_ATTITUDE_RAD, (pos, att)


# ------------------------------------------------------------------ the env
def test_v2_ids_are_v0_at_the_budgeted_step():
    for name in ("ProxOps-v2", "ProxOpsPaper-v2"):
        env = gym.make(f"prox_env/{name}")
        base = env.unwrapped
        assert base.scenario.integration.stepping == "budgeted" and base.options.info == "lean"
        v0 = gym.make(f"prox_env/{name.replace('v2', 'v0')}").unwrapped
        assert env.observation_space == v0.observation_space
        assert env.action_space == v0.action_space


def test_v2_episode_agrees_with_v0():
    """The same seeded episode and actions on v0 (0.1 s) and v2 (budgeted): the same
    observations to float32 resolution of the compressed values, rewards and final
    errors within the budget's effect."""
    envs = [gym.make(f"prox_env/ProxOps-{v}") for v in ("v0", "v2")]
    obs = [e.reset(seed=2_000_001)[0] for e in envs]
    np.testing.assert_array_equal(obs[0], obs[1])
    rng = np.random.default_rng(2_000_001)
    for _ in range(200):
        a = rng.uniform(-1, 1, 6)
        (o0, r0, *_), (o1, r1, *_) = (e.step(a) for e in envs)
        np.testing.assert_allclose(o0, o1, rtol=0, atol=1e-4)
        assert r1 == pytest.approx(r0, rel=1e-6, abs=1e-9)
    i0, i1 = (e.unwrapped.step_info() for e in envs)
    assert abs(i1["pos_err_m"] - i0["pos_err_m"]) < BUDGET_POSITION_M
    assert i1["delta_v_mps"] == i0["delta_v_mps"]  # the same applied wrench


def test_lean_info_while_running_and_full_info_at_the_end():
    env = gym.make("prox_env/ProxOpsPaper-v2", tf=5.0)
    full_keys = set(gym.make("prox_env/ProxOpsPaper-v0", tf=5.0).unwrapped.reset(seed=0)[1])
    _, info = env.reset(seed=0)
    assert set(info) == full_keys  # reset infos are full
    for k in range(1, 6):
        _, _, terminated, truncated, info = env.step(np.zeros(6))
        full = env.unwrapped.step_info()
        assert full["t"] == info["t"] == pytest.approx(k) and full["status"] == info["status"]
        if k < 5:
            assert set(info) == {"status", "t"} and "u_applied" in full
    assert truncated and set(info) == set(full) and {"metrics", "is_success"} <= set(info)
    assert info["metrics"] == full["metrics"] and info["reward_pos"] == full["reward_pos"]
    np.testing.assert_array_equal(info["u_applied"], full["u_applied"])


def test_info_option_is_validated():
    with pytest.raises(ValueError, match="info"):
        gym.make("prox_env/ProxOps-v0", info="everything")


def test_collision_between_steps_is_found_on_the_check_grid():
    """A fly-through at 20 m/s: inside the 1 m keep-out sphere only between two 1 s
    steps. The budgeted env finds it on the 0.1 s grid, at the fixed env's time."""
    options = {"position": [10.5, 0.3, 0.0], "velocity": [-20.0, 0.0, 0.0]}
    out = []
    for v in ("v0", "v2"):
        env = gym.make(f"prox_env/ProxOps-{v}")
        env.reset(seed=0, options=options)
        _, _, terminated, _, info = env.step(np.zeros(6))
        out.append((terminated, info["status"], info["t"], info["min_separation_m"]))
    assert out[0][:3] == out[1][:3] == (True, "collision", pytest.approx(0.5))
    assert out[1][3] == pytest.approx(out[0][3], abs=1e-6)


def test_v2_deep_copy_and_pickle_continue_mid_episode():
    env = gym.make("prox_env/ProxOps-v2")
    env.reset(seed=3)
    for _ in range(3):
        env.step(np.full(6, 0.3))
    for clone in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        a = env.unwrapped
        b = clone.unwrapped
        assert b._x.base is b._buf and not np.shares_memory(a._buf, b._buf)
        np.testing.assert_array_equal(b.state, a.state)
        r1 = copy.deepcopy(env).step(np.full(6, -0.5))
        r2 = clone.step(np.full(6, -0.5))
        np.testing.assert_array_equal(r1[0], r2[0])
        assert r1[1] == r2[1]
