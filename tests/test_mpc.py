"""The ``mpc`` controller (prox_env.baselines.mpc): registry and settings, the missing
extra, the attitude law it borrows from AVFTC, and closed-loop flights through the env at
coarse settings (the targets on held-out episodes are measured in docs/baselines.md, not
here)."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import prox_env  # noqa: F401
from prox_env import baselines
from prox_env.agents.evaluate import PAPER_ENV, evaluate
from prox_env.baselines.avftc import AVFTC
from prox_env.baselines.mpc import MPC, MPCSettings
from prox_env.scenario.config import ConfigError, apply_overrides, load_scenario
from prox_env.extras import MissingExtraError
from prox_env.task.sim import simulate

pytest.importorskip("clarabel")

PAPER = load_scenario("paper_tf600")
#: coarse enough for a test (a re-plan every 2 s on a 20 s grid: ~2 s an episode)
COARSE = {"controllers.mpc.replan_period_s": 2.0, "controllers.mpc.node_spacing_s": 20.0}


def test_registered_with_its_settings():
    assert "mpc" in baselines.controller_names()
    entry = baselines.controller_entry("mpc")
    assert entry.settings is MPCSettings
    resolved = baselines.resolved_settings(PAPER)["mpc"]
    assert resolved["force_fraction"] == MPCSettings().force_fraction
    bad = apply_overrides(PAPER, {"controllers.mpc.force_fraction": 1.5})
    with pytest.raises(ConfigError, match="controllers.mpc.force_fraction"):
        baselines.check_scenario(bad)
    with pytest.raises(ConfigError, match="controllers.mpc.first_force_fraction"):
        MPCSettings(force_fraction=0.9, first_force_fraction=0.5)


def test_missing_extra_names_it(monkeypatch):
    import importlib

    real = importlib.import_module

    def no_clarabel(name, *args):
        if name.split(".")[0] == "clarabel":
            raise ImportError(f"No module named {name!r}", name=name)
        return real(name, *args)

    monkeypatch.setattr(importlib, "import_module", no_clarabel)
    with pytest.raises(MissingExtraError, match=r"pip install 'prox_env\[control\]'"):
        baselines.make_controller("mpc", PAPER)


def test_attitude_is_avftcs_rotational_law_with_its_translation_estimates_still():
    """The torque half of Eq. 53-55 reads Θ̃, ω̃, k̂₁, ĉ₁ only: AVFTC replayed on the MPC's
    states (translation included) commands the MPC's torque exactly, while its own k̂₂, ĉ₂
    adapt on s_φ of a translation it does not fly; the MPC keeps them still."""
    s = apply_overrides(PAPER, {"integration.tf": 20.0, "controllers.gamma_schedule.mode": "fixed",
                                **COARSE})
    mpc = MPC.from_scenario(s)
    traj = simulate(s, mpc)
    ref = AVFTC.from_scenario(s)
    torques = [ref.command(traj.eta[k], traj.xi_rel[k], traj.t[k])[:3] for k in range(len(traj.t))]
    np.testing.assert_allclose(traj.u_cmd[:, :3], np.array(torques), rtol=1e-12, atol=1e-15)
    g = mpc.attitude.gains
    assert traj.diagnostics["k2_hat"][-1] == g.k2_0 and traj.diagnostics["c2_hat"][-1] == g.c2_0
    assert ref.estimates[1] > 1.1 * g.k2_0  # the replayed law's translational gain drifts
    assert traj.diagnostics["k1_hat"][-1] > g.k1_0  # the rotational ones adapt
    assert traj.diagnostics["failures"][-1] == 0


def test_full_avftc_on_the_mpc_trajectory_escapes_where_the_mpc_does_not():
    """Why the translation is not fed to the attitude law: at t_f = 20 s (Γ x 30 by [D11])
    AVFTC's ĉ₂, adapting on the MPC's s_φ, escapes in seconds (measured 3.3 s)."""
    from prox_env.task.control import ControllerDiverged

    s = apply_overrides(PAPER, {"integration.tf": 20.0, **COARSE})
    traj = simulate(s, MPC.from_scenario(s))
    assert traj.status == "time_limit"
    ref = AVFTC.from_scenario(s)
    with pytest.raises(ControllerDiverged, match="c2_hat"):
        for k in range(len(traj.t)):
            ref.command(traj.eta[k], traj.xi_rel[k], traj.t[k])


def test_paper_case_through_the_env():
    """Through env.step like every policy: it arrives, with about the yardstick's fuel."""
    from prox_env.baselines.optimal import env_yardstick

    kw = {"scenario_overrides": COARSE}
    summaries, raw = evaluate(["mpc"], env_id=PAPER_ENV, episodes=1, seed=0, env_kwargs=kw)
    s = summaries["mpc"]
    env = gym.make(PAPER_ENV, **kw)
    star = env_yardstick(env, 0).delta_v_star_mps
    env.close()
    assert s["success_rate"] == 1.0 and s["collisions"] == 0
    assert s["pos_err_m"] < 0.1
    assert star <= s["delta_v_mps"] < 1.05 * star
    assert s["sign_flip_rate"] == 0.0


def test_keep_out_in_closed_loop():
    """Behind a non-tumbling leader the direct transfer crosses it: the MPC goes around."""
    kw = {"scenario_overrides": {**COARSE, "integration.tf": 300.0,
                                 "leader.angular_velocity": [0.0, 0.0, 0.0],
                                 "initial_relative.position": [0.3, -300.0, 0.2],
                                 "initial_relative.velocity": [0.0, 0.0, 0.0],
                                 "initial_relative.angular_velocity": [0.0, 0.0, 0.0]}}
    summaries, _ = evaluate(["mpc"], env_id=PAPER_ENV, episodes=1, seed=0, env_kwargs=kw)
    s = summaries["mpc"]
    assert s["collisions"] == 0
    assert s["min_separation_m"] >= 1.0
    assert s["success_rate"] == 1.0


def test_deterministic_and_reset_between_episodes():
    s = apply_overrides(PAPER, {"integration.tf": 30.0, **COARSE})
    mpc = MPC.from_scenario(s)
    a = simulate(s, mpc)
    b = simulate(s, mpc)  # simulate resets the controller
    np.testing.assert_array_equal(a.u_cmd, b.u_cmd)
    assert len(mpc.replan_s) == 15  # one re-plan every 2 s, 0 … 28 s (none at t_f)
    assert all(t > 0.0 for t in mpc.solve_s)


def test_arrival_lead_ends_the_plans_early():
    """arrival_lead_s: the plans end at t_f - lead (no re-plan after it, zero force from
    then on: the guidance env's base law flies the rest); it must be less than t_f."""
    s = apply_overrides(PAPER, {"integration.tf": 30.0, **COARSE,
                                "controllers.mpc.arrival_lead_s": 10.0})
    mpc = MPC.from_scenario(s)
    assert mpc.tf == 20.0
    a = simulate(s, mpc)
    assert len(mpc.replan_s) == 10  # one re-plan every 2 s, 0 ... 18 s
    steps = a.u_cmd.shape[0]
    after = int(round(20.0 / s.integration.control_period))
    assert steps > after
    np.testing.assert_array_equal(a.u_cmd[after:, 3:], 0.0)
    assert np.abs(a.u_cmd[:after, 3:]).max() > 0.0
    with pytest.raises(ConfigError, match="controllers.mpc.arrival_lead_s"):
        MPC.from_scenario(apply_overrides(s, {"controllers.mpc.arrival_lead_s": 30.0}))
    with pytest.raises(ConfigError, match="controllers.mpc.arrival_lead_s"):
        MPCSettings(arrival_lead_s=-1.0)


def _spy_arrivals(mpc, check=None) -> list:
    """The (t, arrival) of every re-plan of ``mpc`` (its ``_arrival`` wrapped), each
    ``(arrival, target)`` passed to ``check`` first if given."""
    arrivals, real = [], mpc._arrival

    def spy(t):
        out = real(t)
        if check is not None:
            check(out)
        arrivals.append((t, out[0]))
        return out

    mpc._arrival = spy
    return arrivals


def test_min_horizon_keeps_flying_after_the_nominal_arrival():
    """min_horizon_s H: once less than H is left to t_f - lead, each re-plan arrives at
    t + H (an ephemeris point, at most t_f) at the hold point as the leader holds it there,
    so the force does not stop at the nominal arrival; 0 (the default) is the plain MPC."""
    from prox_env.baselines.optimal import LeaderEphemeris
    s = apply_overrides(PAPER, {"integration.tf": 30.0, **COARSE,
                                "controllers.mpc.arrival_lead_s": 10.0,
                                "controllers.mpc.min_horizon_s": 6.0})
    mpc = MPC.from_scenario(s)

    def target_is_the_hold_point(out):
        # the target is the hold point at the arrival, as the ephemeris up to it says
        k = int(np.searchsorted(mpc._eph.t, out[0] - 1e-9))
        head = LeaderEphemeris(*(getattr(mpc._eph, f)[:k + 1]
                                 for f in ("t", "b", "v", "R", "omega")))
        np.testing.assert_allclose(out[1], head.target(mpc.p_f), rtol=0, atol=1e-12)

    arrivals = _spy_arrivals(mpc, target_is_the_hold_point)
    a = simulate(s, mpc)
    assert len(mpc.replan_s) == 15  # every 2 s, 0 ... 28 s: on after the nominal 20 s
    for t, arrival in arrivals:
        assert arrival >= min(max(20.0, t + 6.0), 30.0) - 1e-9
        assert arrival <= min(max(20.0, t + 6.0) + mpc.settings.ephemeris_step_s, 30.0)
    after = int(round(20.0 / s.integration.control_period))
    assert np.abs(a.u_cmd[after:, 3:]).max() > 0.0
    assert MPCSettings().min_horizon_s == 0.0
    with pytest.raises(ConfigError, match="controllers.mpc.min_horizon_s"):
        MPCSettings(min_horizon_s=-1.0)


def test_overrun_horizon_moves_the_arrival_once_it_has_passed():
    """overrun_horizon_s W: the plans are the plain MPC's until the nominal arrival; the
    first re-plan at or after it moves the arrival to t + W, where it stays (not receding)
    until it passes in turn."""
    s = apply_overrides(PAPER, {"integration.tf": 30.0, **COARSE,
                                "controllers.mpc.arrival_lead_s": 16.0,
                                "controllers.mpc.overrun_horizon_s": 6.0})
    mpc = MPC.from_scenario(s)
    arrivals = _spy_arrivals(mpc)
    a = simulate(s, mpc)
    got = dict(arrivals)
    assert all(got[t] == 14.0 for t in got if t < 14.0)
    assert got[14.0] == got[16.0] == got[18.0] == 20.0  # 14 + 6, then fixed
    assert got[20.0] == 26.0 and got[22.0] == got[24.0] == 26.0
    assert got[26.0] == got[28.0] == 30.0  # capped at t_f
    after = int(round(14.0 / s.integration.control_period))
    assert np.abs(a.u_cmd[after:, 3:]).max() > 0.0
    plain = simulate(apply_overrides(s, {"controllers.mpc.overrun_horizon_s": 0.0}),
                     MPC.from_scenario(apply_overrides(
                         s, {"controllers.mpc.overrun_horizon_s": 0.0})))
    np.testing.assert_array_equal(plain.u_cmd[after:, 3:], 0.0)
    with pytest.raises(ConfigError, match="controllers.mpc.overrun_horizon_s"):
        MPCSettings(overrun_horizon_s=-1.0)


def test_settings_override_at_construction():
    mpc = MPC(MPCSettings(), scenario=PAPER, force_fraction=0.5)
    assert mpc.settings.force_fraction == 0.5
    assert mpc.a_max == pytest.approx(0.5 * PAPER.actuators.force_max
                                      / PAPER.follower.mass_nominal)
    with pytest.raises(TypeError):
        MPC(MPCSettings(), scenario=PAPER, no_such_field=1)
    assert dataclasses.asdict(mpc.settings)["replan_period_s"] == 1.0


def test_campaign_runs_it_on_single_envs():
    """No compiled form: a campaign flies it through single envs (one short episode)."""
    from prox_env.agents.campaign import Campaign, Chunk, run_chunk

    campaign = Campaign(name="mpc", policies=("mpc",), grid={}, episodes=1,
                        env_kwargs={"tf": 60.0, "scenario_overrides": COARSE})
    (row,) = run_chunk(campaign, Chunk(0, 0, 0, 1))
    assert row["policy"] == "mpc" and row["status"] == "time_limit"
    assert np.isfinite(row["delta_v_mps"]) and row["delta_v_mps"] > 0.0
