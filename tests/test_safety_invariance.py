"""Forward invariance of the keep-out barrier under the truth model (docs/model.md §12.3):
fuzzed states on and near the barrier's boundary, the follower's mass and inertia at the
bounds of the randomisation, the disturbance scaled far up (the filter is told the
scale), perigee, the control periods of the robustness table, and policies that thrust
straight at the leader. Also: off by default (bit-identical), the vector env runs the
same filter, simulate's path, and a filter that never acts changes nothing."""

import functools
import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import prox_env  # noqa: F401
from prox_env.envs.env import ProxOpsEnv
from prox_env.physics.layout import FOLLOWER, LEADER, S_B, S_OMEGA, S_R, S_V
from prox_env.task.safety import SafetyFilter, barrier

KEEP_OUT = 1.0
DEFAULTS = SafetyFilter()
R_S = KEEP_OUT + DEFAULTS.margin_m
PHI_MAX, M_NOM = 5.67, 56.7
A1 = DEFAULTS.braking_fraction * PHI_MAX / (1.1 * M_NOM)  # the randomisation's m_hi

#: how long each fuzzed episode flies (s): from <= 60 m on the braking curve the
#: follower is stopped (or turned away) well within it
HORIZON_S = 60.0
SETTINGS = settings(max_examples=25, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
MANY = settings(max_examples=500, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])


@functools.lru_cache(maxsize=None)
def _env(period: float, perigee: bool, dist_scale: float, speed_limit: bool,
         on_off: bool = False):
    overrides = {"disturbance.scale": dist_scale}
    if on_off:  # pulse-width modulated on-off thrusters (docs/model.md §14)
        overrides["actuators.mode"] = "on_off"
    if perigee:  # the largest gravity differences
        overrides["leader.orbit.nu_deg"] = 0.0
    return ProxOpsEnv(control_period=period, tf=period * math.ceil(HORIZON_S / period),
                      scenario_overrides=overrides,
                      safety_filter={"speed_limit": speed_limit})


def _relative(x):
    d = x[FOLLOWER + S_B:FOLLOWER + S_B + 3] - x[LEADER + S_B:LEADER + S_B + 3]
    v = x[FOLLOWER + S_V:FOLLOWER + S_V + 3] - x[LEADER + S_V:LEADER + S_V + 3]
    return d, v


def _start(env, direction, rho, closing, tangential, tangent_angle, rate, mass, inertia,
           phase):
    """Reset ``env`` to a state at distance rho along ``direction`` (leader axes) closing
    in at ``closing`` x the braking curve's speed, with a tangential speed (ECI)."""
    direction = np.asarray(direction) / np.linalg.norm(direction)
    X = rho * direction
    opts = {"position": X.tolist(), "velocity": [0.0, 0.0, 0.0],
            "angular_velocity": list(rate), "mass_factor": mass,
            "inertia_factor": list(inertia), "disturbance_phase": phase}
    env.reset(seed=2_100_000, options=opts)
    x = env.unwrapped.state
    R0 = x[LEADER + S_R:LEADER + S_R + 9].reshape(3, 3)
    W0 = x[LEADER + S_OMEGA:LEADER + S_OMEGA + 3]
    d_hat = R0 @ direction
    t1 = np.cross(d_hat, [1.0, 0.0, 0.0])
    if np.linalg.norm(t1) < 0.1:
        t1 = np.cross(d_hat, [0.0, 1.0, 0.0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(d_hat, t1)
    speed = closing * math.sqrt(2.0 * A1 * (rho - R_S))
    v = -speed * d_hat + tangential * (math.cos(tangent_angle) * t1
                                       + math.sin(tangent_angle) * t2)
    X_dot = R0.T @ v - np.cross(W0, X)  # v = R0 (dX/dt + Omega0 x X)
    opts["velocity"] = X_dot.tolist()
    obs, info = env.reset(seed=2_100_000, options=opts)
    d, v_now = _relative(env.unwrapped.state)
    np.testing.assert_allclose(v_now, v, atol=1e-9)
    return obs


def _toward_leader(env, rng, kind):
    x = env.unwrapped.state
    d, v = _relative(x)
    R = x[FOLLOWER + S_R:FOLLOWER + S_R + 9].reshape(3, 3)
    at = -R.T @ d / np.linalg.norm(d)
    torque = rng.uniform(-1, 1, 3)
    if kind == "corner":  # the box's corner towards the leader: the most thrust there
        force = np.sign(at)
    elif kind == "straight":  # full thrust along the line of sight
        force = at / np.abs(at).max()
    elif kind == "closing":  # accelerate the approach: along -v, or at the leader
        force = -R.T @ v if np.linalg.norm(v) > 1e-9 else at
        force = force / np.abs(force).max() if np.abs(force).max() > 0 else at
    else:  # seeded random actions beyond the limits
        force = rng.uniform(-3, 3, 3)
    return np.r_[torque, force]


unit = st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1)


#: the fuzzed cases: control period, orbit position, disturbance scale (the filter is
#: told it), the speed limit on or off; a start on or near the braking curve (distance
#: gap beyond r_s, closing speed as a fraction of the curve's, tangential speed); the
#: follower's rate, its mass and inertia at the randomisation's bounds; the policy
CASES = dict(
    period=st.sampled_from([0.1, 0.5, 1.0, 2.0]), perigee=st.booleans(),
    dist_scale=st.sampled_from([1.0, 30.0, 100.0]), speed_limit=st.booleans(),
    direction=unit, gap=st.one_of(st.floats(0.0, 0.05), st.floats(0.0, 60.0)),
    closing=st.one_of(st.just(1.0), st.floats(0.99, 1.0), st.floats(0.0, 1.0)),
    tangential=st.floats(0.0, 2.0), tangent_angle=st.floats(0.0, 2 * math.pi),
    rate=st.tuples(*[st.floats(-0.02, 0.02)] * 3), mass=st.sampled_from([0.9, 1.1]),
    inertia=st.sampled_from([(0.7, 0.7, 1.3), (1.3, 1.3, 0.7), (0.7, 1.3, 1.3),
                             (1.3, 0.7, 0.7), (0.7, 0.7, 0.7), (1.3, 1.3, 1.3)]),
    phase=st.floats(0.0, 2000.0),
    kind=st.sampled_from(["corner", "straight", "closing", "random"]),
    seed=st.integers(0, 2 ** 31))


def _no_policy_enters(period, perigee, dist_scale, speed_limit, direction, gap, closing,
                      tangential, tangent_angle, rate, mass, inertia, phase, kind, seed,
                      on_off=False):
    env = _env(period, perigee, dist_scale, speed_limit, on_off)
    rho = R_S + 1e-6 + gap
    _start(env, direction, rho, closing, tangential, tangent_angle, rate, mass, inertia,
           phase)
    d, v = _relative(env.unwrapped.state)
    # on or inside the barrier's boundary, to the rounding of ECI positions of ~1e7 m
    assert barrier(float(np.linalg.norm(d)), float(d @ v / np.linalg.norm(d)), R_S, A1) \
        >= -1e-7
    rng = np.random.default_rng(seed)
    while True:
        _, _, term, trunc, info = env.step(_toward_leader(env, rng, kind))
        if term or trunc:
            break
    assert info["status"] != "collision"
    # the barrier's radius, not just 1 m (to SAFE_SET_TOL and the ECI rounding); on-off
    # thrusters: the radius is r_s + pwm_allowance, and the pulses stay within it of that
    assert info["min_separation_m"] >= R_S - 1e-5
    if not on_off:  # (the pulses may leave h_n a little below 0 at a period's end: the
        # filter then brakes along n and counts the step, docs/model.md §12.7)
        assert info["safety_uncertified"] == 0
    return info


@SETTINGS
@given(**CASES)
def test_no_policy_enters_the_keep_out_sphere(**case):
    _no_policy_enters(**case)


@SETTINGS
@given(**CASES)
def test_on_off_thrusters_keep_out_of_the_barrier_radius(**case):
    """The same fuzzed cases with pulse-width modulated on-off thrusters: the filter
    certifies the held force, the pulses front-load its impulse; the barrier radius grows
    by prox_env.task.safety.pwm_allowance, and the separation stays above r_s."""
    _no_policy_enters(**case, on_off=True)


@pytest.mark.slow
@MANY
@given(**CASES)
def test_no_policy_enters_the_keep_out_sphere_many(**case):
    """The same on 500 random (not derandomised) cases."""
    _no_policy_enters(**case)


#: (control period s, disturbance scale, how far beyond r_s the follower may stop, m):
#: with the scenario's disturbance the stop is within a few cm of r_s (measured: 5e-6,
#: 6e-4, 0.013 m at 0.1, 1, 2 s); with the disturbance x100 the filter assumes its bound
#: opposes the braking all along, which the true phase does not (measured 0.006, 0.22,
#: 0.52 m)
WORST_CASES = [(0.1, 1.0, 0.01), (1.0, 1.0, 0.01), (2.0, 1.0, 0.05),
               (0.1, 100.0, 0.05), (1.0, 100.0, 0.5), (2.0, 100.0, 1.0)]


@pytest.mark.parametrize("period,dist_scale,slack", WORST_CASES)
def test_worst_case_is_held_at_the_barrier_radius(period, dist_scale, slack):
    """Full thrust along the line of sight from exactly h = 0, the lightest follower (it
    accelerates most towards the leader), the largest inertia spread, perigee: the
    follower stops at r_s, within what the margins cost (not far outside it: the filter
    is not needlessly conservative)."""
    env = _env(period, True, dist_scale, False)
    _start(env, (0.0, 1.0, 0.0), R_S + 20.0, 1.0, 0.0, 0.0, (0.01, -0.01, 0.01), 0.9,
           (0.7, 0.7, 1.3), 0.0)
    rng = np.random.default_rng(0)
    while True:
        _, _, term, trunc, info = env.step(_toward_leader(env, rng, "straight"))
        if term or trunc:
            break
    assert info["status"] == "time_limit"
    assert R_S - 1e-5 <= info["min_separation_m"] < R_S + slack
    assert info["safety_interventions"] > 0.2 and info["safety_uncertified"] == 0


def test_off_by_default_and_unchanged_when_it_never_acts():
    """The filter off is today's env; on, with a policy that never comes near it (zero
    control drifts away), every number is the same."""
    plain = gym.make("prox_env/ProxOps-v0")
    off = gym.make("prox_env/ProxOps-v0", safety_filter=False)
    on = gym.make("prox_env/ProxOps-v0", safety_filter=True)
    assert plain.unwrapped.options.safety_filter is None
    np.testing.assert_array_equal(plain.unwrapped.setup.cfg, off.unwrapped.setup.cfg)
    rows = []
    for env in (plain, on):
        obs, _ = env.reset(seed=2_000_000)
        trace = [obs]
        for _ in range(120):
            obs, r, term, trunc, info = env.step(np.zeros(6))
            trace += [obs, [r], info["u_applied"]]
        rows.append(np.concatenate([np.ravel(t) for t in trace]))
        assert info["safety_interventions"] == 0.0
    np.testing.assert_array_equal(rows[0], rows[1])


def test_vector_env_runs_the_same_filter():
    """Rows of the vector env reproduce single envs under the filter, bit for bit."""
    from prox_env.envs.vector_env import ProxOpsVectorEnv
    n = 3
    both = {"speed_limit": True}  # both constraints (the speed limit acts here)
    venv = ProxOpsVectorEnv(num_envs=n, safety_filter=both, tf=120.0)
    single = ProxOpsEnv(safety_filter=both, tf=120.0)
    pos = [[0.0, 30.0, 0.0], [0.0, 0.0, 12.0], [20.0, 0.0, 0.0]]
    rows = [dict(position=p, velocity=[0.0, -0.5, 0.0]) for p in pos]
    outs = []
    for i in range(n):
        single.reset(seed=2_200_000 + i, options=rows[i])
        x = single.state
        trace = []
        for k in range(120):
            act = np.r_[0.0, 0.0, 0.0, np.sign(np.sin(np.arange(3) + k + i))]
            _, r, term, trunc, info = single.step(act)
            trace.append(np.r_[info["u_applied"], r, info["safety_interventions"]])
            if term or trunc:
                break
        outs.append(np.array(trace))
    for i in range(n):
        venv.reset(seed=[2_200_000 + j for j in range(n)],  # row j's seed, as the singles'
                   options={**rows[i], "reset_mask": np.eye(n, dtype=bool)[i]})
    for k in range(120):
        acts = np.array([np.r_[0.0, 0.0, 0.0, np.sign(np.sin(np.arange(3) + k + i))]
                         for i in range(n)])
        _, r, term, trunc, info = venv.step(acts)
        for i in range(n):
            if k < len(outs[i]):
                got = np.r_[info["u_applied"][i], r[i], info["safety_interventions"][i]]
                np.testing.assert_array_equal(got, outs[i][k])
    assert max(o[:, -1].max() for o in outs) > 0.0  # the filter acted


def test_simulate_flies_the_filter():
    """simulate(..., safety_filter=True) keeps a controller that rams the leader out of
    the sphere (the paper case at 0.1 s) and reports what the filter did."""
    from prox_env.scenario.config import load_scenario
    from prox_env.task.sim import simulate

    class Ram:
        name = "ram"

        def reset(self):
            pass

        def __call__(self, snap):  # the box's corner at the leader (follower axes)
            return np.r_[0.0, 0.0, 0.0, -5.67 * np.sign(snap.Q.T @ snap.X)]

    scen = load_scenario("paper_tf600", {"initial_relative.position": [0.0, 30.0, 0.0],
                                         "initial_relative.velocity": [0.0, -1.0, 0.0],
                                         "integration.tf": 120.0})
    free = simulate(scen, Ram())
    safe = simulate(scen, Ram(), safety_filter=True)
    sep_free = np.linalg.norm(free.follower_b - free.leader_b, axis=1).min()
    sep_safe = np.linalg.norm(safe.follower_b - safe.leader_b, axis=1).min()
    assert sep_free < KEEP_OUT and sep_safe >= R_S - 1e-5
    assert safe.safety["safety_interventions"] > 0 and safe.safety["safety_uncertified"] == 0
    assert safe.diagnostics["safety_changed"].max() == 1.0
    assert free.safety == {}
