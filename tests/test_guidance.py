"""The guidance action path (prox_env/ProxOpsGuidance-v1), the discounted progress shaping
and the terminal penalty's weights."""

import math

import gymnasium as gym
import numpy as np
import pytest

import prox_env  # noqa: F401
from prox_env.baselines.guidance import GuidanceProxOpsEnv, GuidanceProxOpsVectorEnv
from prox_env.baselines.residual import ResidualProxOpsEnv
from prox_env.envs.env_setup import GuidanceOptions
from prox_env.task.kernel import A_PHASE, A_POTENTIAL, O_U_LAW
from prox_env.task.observation import OBS_LEADER_RATE_SCALE_RADPS, OBS_SIZE, OBS_TIME_SCALE_S
from prox_env.physics.relative import relative_state
from prox_env.task.scoring import RewardWeights, progress_potential, terminal_penalty
from prox_env.scenario.validation import ConfigError

SEED = 2_000_003  # analysis seeds


def _pass_through(env, info):
    """The guidance action that flies AVFTC's own force (no filter): u_law / phi_max (the
    law's next command, float64, from the env's record)."""
    a = np.zeros(6)
    u_law = env.unwrapped._out[O_U_LAW:O_U_LAW + 6]
    a[3:] = np.clip(u_law[3:] / env.unwrapped.limits[3:], -1.0, 1.0)
    return a


def test_guidance_flying_the_base_laws_force_is_the_base_law():
    """Guidance with the law's own force as the action until capture, zero after (no
    filter), flies exactly what the
    residual env flies with a zero action: AVFTC alone (an independent path: there the
    force comes from the law inside the kernel, here from the action)."""
    g = GuidanceProxOpsEnv(action_filter_s=0.0, guidance={"capture_radius_m": 2.0},
                           **prox_env.REGISTERED_TIMING)
    r = ResidualProxOpsEnv(action_filter_s=0.0, **prox_env.REGISTERED_TIMING)
    og, ig = g.reset(seed=SEED)
    orr, ir = r.reset(seed=SEED)
    phases = []
    for _ in range(600):
        action = _pass_through(g, ig) if og[OBS_SIZE + 12] == 0.0 else np.zeros(6)
        og, rg, tg, trg, ig2 = g.step(action)
        orr, rr, tr, trr, ir = r.step(np.zeros(6))
        ig = ig2
        phases.append(g._acc[A_PHASE])
        np.testing.assert_allclose(ig["u_applied"], ir["u_applied"], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(og[:OBS_SIZE], orr[:OBS_SIZE])
        np.testing.assert_array_equal(og[OBS_SIZE + 6:OBS_SIZE + 12], orr[OBS_SIZE + 6:])
        assert rg == pytest.approx(rr, abs=1e-9)
        if tg or trg:
            break
    assert (tg, trg) == (tr, trr)
    assert ig["metrics"]["delta_v_mps"] == pytest.approx(ir["metrics"]["delta_v_mps"], rel=1e-12)
    assert phases[0] == 0.0 and phases[-1] == 1.0  # the hand-over happened, and stuck
    assert np.all(np.diff(phases) >= 0.0)


def test_capture_at_the_latest_lead_and_the_approach_force_is_the_policys():
    """With no force from the policy the follower coasts (zero applied force) until
    t_f - capture_lead_s, then the base law flies (capture is sticky). (A whole 600 s of
    coasting is not flown: AVFTC's estimates, adapting to the growing error it does not
    fly, escape at ~210 s and end the episode as controller_diverged.)"""
    env = GuidanceProxOpsEnv(randomization=None, **prox_env.REGISTERED_TIMING,
                             guidance={"capture_lead_s": 550.0, "capture_radius_m": 0.0})
    obs, info = env.reset()
    assert obs.shape == (OBS_SIZE + 18,) and env.observation_space.contains(obs)
    g = OBS_SIZE + 12
    assert obs[g] == 0.0
    assert obs[g + 1] == pytest.approx(600.0 / OBS_TIME_SCALE_S)
    assert obs[g + 2] == pytest.approx(600.0 / OBS_TIME_SCALE_S)
    rate = env.state[12:15]  # the leader's body rate (leader block first)
    np.testing.assert_allclose(obs[g + 3:g + 6], rate / OBS_LEADER_RATE_SCALE_RADPS, rtol=1e-6)
    for k in range(600):
        obs, _, term, trunc, info = env.step(np.zeros(6))
        t = info["t"]
        if t < 50.0:  # step k + 1 ended before capture: the next command is the policy's
            assert obs[g] == 0.0
        else:
            assert obs[g] == 1.0
        if k < 50:  # flown in the approach: no force at all
            assert np.all(info["u_applied"][3:] == 0.0)
        else:  # AVFTC flies the capture
            assert np.linalg.norm(info["u_applied"][3:]) > 0.0
        if term or trunc:
            break
    assert info["status"] == "time_limit" and obs[g + 1] == 0.0


def test_guidance_vector_env_rows_equal_single_envs():
    vec = GuidanceProxOpsVectorEnv(2)
    singles = [GuidanceProxOpsEnv() for _ in range(2)]
    ov, _ = vec.reset(seed=SEED)
    os_ = [e.reset(seed=SEED + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(ov, np.stack(os_))
    rng = np.random.default_rng(0)
    for _ in range(50):
        a = rng.uniform(-1, 1, (2, 6))
        ov, rv, *_ = vec.step(a)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(a[i])
            np.testing.assert_array_equal(ov[i], o)
            assert rv[i] == r


def test_guidance_registered_pair():
    env = gym.make("prox_env/ProxOpsGuidancePaper-v1")
    obs, _ = env.reset()
    assert obs.shape == (31,)
    assert env.unwrapped.options.guidance == GuidanceOptions()
    assert env.unwrapped.options.randomization is None


def test_guidance_v2_is_v1_with_the_brake_hand_over():
    for suffix in ("", "Paper"):
        v1 = gym.make(f"prox_env/ProxOpsGuidance{suffix}-v1").unwrapped.options
        v2 = gym.make(f"prox_env/ProxOpsGuidance{suffix}-v2").unwrapped.options
        assert v2.guidance == GuidanceOptions(
            capture_brake_fraction=prox_env.GUIDANCE_V2_BRAKE_FRACTION)
        assert v1.guidance == GuidanceOptions() and v1.guidance.capture_brake_fraction == 0.0
        assert {k: v for k, v in vars(v1).items() if k != "guidance"} == \
            {k: v for k, v in vars(v2).items() if k != "guidance"}


@pytest.mark.parametrize("kwargs, field", [
    ({"guidance": {"capture_radius_m": -1.0}}, "guidance.capture_radius_m"),
    ({"guidance": {"capture_lead_s": math.nan}}, "guidance.capture_lead_s"),
    ({"guidance": {"capture_brake_fraction": -0.1}}, "guidance.capture_brake_fraction"),
    ({"guidance": {"capture_brake_fraction": 11.0}}, "guidance.capture_brake_fraction"),
    ({"guidance": {"bogus": 1.0}}, "bogus"),
])
def test_bad_guidance_options_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        GuidanceProxOpsEnv(**kwargs)


def test_guidance_needs_a_base_law():
    with pytest.raises(ConfigError, match="guidance needs a base law"):
        gym.make("prox_env/ProxOps-v1", guidance={})


def test_discounted_progress_shaping_against_the_potential():
    """r_progress = g_p Phi(s') - Phi(s), Phi computed independently from the env's state
    (prox_env.physics.relative + scoring.progress_potential)."""
    gamma = 0.97
    rw = {"progress": 10.0, "progress_translation_gain": 3.0, "progress_discount": gamma}
    env = gym.make("prox_env/ProxOps-v0", reward_weights=rw)
    base = env.unwrapped
    arr = RewardWeights(**rw).to_array()

    def phi():
        eta, xi = relative_state(base.state, base.setup.p_f)
        return progress_potential(eta, xi, arr)

    env.reset(seed=SEED)
    rng = np.random.default_rng(1)
    prev = phi()
    assert base._acc[A_POTENTIAL] == pytest.approx(prev, rel=1e-12)
    for _ in range(30):
        _, _, _, _, info = env.step(rng.uniform(-1, 1, 6))
        now = phi()
        assert info["reward_progress"] == pytest.approx(gamma * now - prev, rel=1e-9, abs=1e-12)
        prev = now


def test_progress_discount_validated():
    with pytest.raises(ConfigError, match=r"reward_weights\.progress_discount"):
        RewardWeights(progress_discount=1.5)


def test_terminal_penalty_leaves_out_the_training_rate_and_fuel_weights():
    plain = RewardWeights().to_array()
    shaped = RewardWeights(action_rate=2.0, fuel=10.0).to_array()
    assert terminal_penalty(shaped, 100.0) == terminal_penalty(plain, 100.0)
    w = RewardWeights()
    total = w.position + w.attitude + w.velocity + w.angular_velocity + w.effort
    assert terminal_penalty(plain, 100.0) == pytest.approx(-total * 100.0 / w.time_scale_s)


def test_train_sets_the_progress_discount_from_gamma():
    """A training reward with a progress term gets gamma_p = the config's gamma; one that
    sets it, or has no progress term, is left alone."""
    import dataclasses

    from prox_env.agents.config import load_agent_config
    from prox_env.agents.train import with_progress_discount
    sac = load_agent_config(algo="sac")  # progress 100, gamma 0.99
    assert with_progress_discount(sac).env_kwargs["reward_weights"]["progress_discount"] == 0.99
    pinned = dataclasses.replace(sac, env_kwargs={"reward_weights": {
        "progress": 100.0, "progress_discount": 1.0}})
    assert with_progress_discount(pinned) == pinned
    residual = load_agent_config("residual", algo="ppo")  # no progress term
    assert with_progress_discount(residual) == residual


def _brake_ratios(env, steps: int):
    """||nu_tilde||^2 / (2 a_max ||a||) after each of ``steps`` steps of full thrust on one
    body axis (the speed grows) and the phase then, a_max = force_max / m_nom from the
    scenario."""
    scen = env.unwrapped.scenario
    a_max = scen.actuators.force_max / scen.follower.mass_nominal
    obs, _ = env.reset()
    ratios, phases = [], []
    for _ in range(steps):
        obs, _, term, trunc, info = env.step(np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]))
        ratios.append(info["vel_err_mps"] ** 2 / (2.0 * a_max * info["pos_err_m"]))
        phases.append(obs[OBS_SIZE + 12])
        assert not (term or trunc)
    return np.array(ratios), np.array(phases)


def test_brake_hand_over_at_the_first_instant_the_stopping_distance_reaches_the_distance():
    """capture_brake_fraction beta: the phase flips at the end of the first step whose
    ||nu||^2 >= 2 beta a_max ||a|| (the ratio computed here from the step's info and the
    scenario's limits), not before, and sticks; 0 (the default) never fires."""
    base = dict(randomization=None, **prox_env.REGISTERED_TIMING)
    off = {"capture_lead_s": 0.0, "capture_radius_m": 0.0}
    ratios, phases = _brake_ratios(GuidanceProxOpsEnv(**base, guidance=off), 120)
    assert np.all(phases == 0.0)
    k = 60 + int(np.argmax(ratios[60:100]))  # a step well inside the window
    beta = float(ratios[k]) * (1.0 - 1e-9)  # (below it by far more than the rounding)
    first = int(np.argmax(ratios >= beta))  # the first step reaching it (k or earlier)
    assert 0 < first <= k
    env = GuidanceProxOpsEnv(**base, guidance={**off, "capture_brake_fraction": beta})
    ratios_b, phases_b = _brake_ratios(env, first + 5)
    # identical until the hand-over (the rule changes nothing before it fires) ...
    np.testing.assert_array_equal(ratios_b[:first + 1], ratios[:first + 1])
    # ... which happens after exactly that step, for good
    assert np.all(phases_b[:first] == 0.0) and np.all(phases_b[first:] == 1.0)
    # a fraction just above the largest ratio reached never fires
    env = GuidanceProxOpsEnv(**base, guidance={**off, "capture_brake_fraction":
                                               float(ratios[:first + 5].max()) * 1.001})
    assert np.all(_brake_ratios(env, first + 5)[1] == 0.0)


def test_agent_configs_check_guidance_and_residual_arguments_as_the_envs_build_them():
    """A training config's env check translates the arguments as the env class does (its
    base law and defaults): ProxOpsGuidance-v2's registered guidance options and a
    residual config's base_controller are accepted, a bad guidance value is named."""
    from prox_env.agents.config import AgentConfig, AgentConfigError
    for env_id in ("prox_env/ProxOpsGuidance-v1", "prox_env/ProxOpsGuidance-v2"):
        AgentConfig(algo="ppo", env_id=env_id, eval_env_id=env_id)
    AgentConfig(algo="ppo", env_id="prox_env/ProxOpsResidual-v1",
                eval_env_id="prox_env/ProxOpsResidual-v1", env_kwargs={"base_controller": "tsmc"})
    with pytest.raises(AgentConfigError, match="guidance.capture_brake_fraction must be"):
        AgentConfig(algo="ppo", env_id="prox_env/ProxOpsGuidance-v1",
                    eval_env_id="prox_env/ProxOpsGuidance-v1",
                    env_kwargs={"guidance": {"capture_brake_fraction": -1.0}})
