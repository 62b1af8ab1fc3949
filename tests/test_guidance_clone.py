"""The guidance agent's behaviour cloning (agents/warmstart.py): the capture-phase states
labelled by a residual agent (``warm_start.capture_expert``), and what it refuses."""

import gymnasium as gym
import numpy as np
import pytest

import prox_env  # noqa: F401

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

from prox_env.agents.phased import PHASE_ENTRY  # noqa: E402
from prox_env.agents.warmstart import capture_expert_labels  # noqa: E402

SEED = 2_000_030  # analysis seeds


def _guidance_observations(steps: int = 40):
    """The first ``steps`` observations of a guidance episode flown with zero action and
    forced into capture at t = steps/2 (a capture lead of t_f - steps/2), so that half are
    in each phase (AVFTC flies from there; its gains are set for t_f = 600 s)."""
    env = gym.make("prox_env/ProxOpsGuidance-v1", guidance={"capture_lead_s": 600.0 - steps / 2})
    obs, _ = env.reset(seed=SEED)
    rows = [obs]
    for _ in range(steps - 1):
        obs, *_ = env.step(np.zeros(6, dtype=np.float32))
        rows.append(obs)
    return env, np.asarray(rows, dtype=np.float32)


def test_capture_states_are_labelled_by_the_residual_agent_on_its_own_entries():
    """Only the rows in the capture phase are labelled; each label is the shipped residual
    agent's action on the first 25 entries (its own env's observation), computed there
    independently of the relabelling."""
    from prox_env.agents.envs import observation_layout_of
    from prox_env.agents.policies import make_policy
    env, obs = _guidance_observations()
    phase = observation_layout_of(env).index(PHASE_ENTRY)
    targets, mask = capture_expert_labels("residual", env, obs)
    np.testing.assert_array_equal(mask, obs[:, phase] > 0.5)
    assert 0 < mask.sum() < len(obs)
    residual = make_policy("residual", gym.make("prox_env/ProxOpsResidual-v1"))
    for row, target in zip(obs[mask], targets):
        np.testing.assert_allclose(target, residual.predict(row[:25], deterministic=True)[0],
                                   rtol=0, atol=1e-6)


def test_an_agent_on_another_action_path_is_refused():
    """The pure-RL ppo (ProxOps-v1: 19 entries, which are the guidance env's first 19) flies
    a full-authority action without a base law: not the capture phase's residual law."""
    env, obs = _guidance_observations(10)
    with pytest.raises(ValueError, match="another action path"):
        capture_expert_labels("ppo", env, obs)
    with pytest.raises(ValueError, match="not a trained agent"):
        capture_expert_labels("avftc", env, obs)


def test_an_env_without_a_capture_phase_is_refused():
    env = gym.make("prox_env/ProxOpsResidual-v1")
    obs = np.zeros((2, 25), dtype=np.float32)
    with pytest.raises(ValueError, match="no capture phase"):
        capture_expert_labels("residual", env, obs)


# ---------------------------------------------------------------------------------------
# The shipped guidance agent: approach network + capture network (agents/phased.py)
# ---------------------------------------------------------------------------------------


class _Const:
    """A stand-in network: the same action for every row, recording what it was shown."""

    def __init__(self, value: float):
        self.value, self.seen = value, []

    def predict(self, obs, deterministic=True):
        self.seen.append(np.array(obs))
        return np.full((len(obs), 6), self.value, dtype=np.float32), None


def test_phased_policy_gives_each_row_its_phases_network():
    from prox_env.agents.phased import PhasedPolicy
    approach, capture = _Const(0.5), _Const(-0.25)
    policy = PhasedPolicy(approach, capture, capture_entries=3, phase_index=4)
    obs = np.zeros((4, 6), dtype=np.float32)
    obs[[1, 3], 4] = 1.0
    action, _ = policy.predict(obs)
    np.testing.assert_array_equal(action[:, 0], [0.5, -0.25, 0.5, -0.25])
    assert capture.seen[0].shape == (2, 3)  # only its rows, only its entries
    single, _ = policy.predict(obs[1])
    np.testing.assert_array_equal(single, np.full(6, -0.25))


def test_the_shipped_guidance_agent_flies_the_capture_as_the_residual_agent():
    """``--policy guidance`` loads both networks; in the capture phase its action is the
    shipped residual agent's on the first 25 entries, before it the approach network's."""
    from prox_env.agents.phased import PhasedPolicy
    from prox_env.agents.policies import SHIPPED_MODELS, Policy, make_policy
    if not (SHIPPED_MODELS / "guidance" / "capture").is_dir():
        pytest.skip("no shipped guidance agent")
    env, obs = _guidance_observations()
    policy = Policy.parse("guidance")
    flown = policy.single(policy.make_env("prox_env/ProxOpsGuidance-v1"))
    assert isinstance(flown, PhasedPolicy)
    residual = make_policy("residual", gym.make("prox_env/ProxOpsResidual-v1"))
    phase = obs[:, 25] > 0.5
    actions = flown.predict(obs)[0]
    np.testing.assert_allclose(actions[phase], residual.predict(obs[phase][:, :25])[0],
                               rtol=0, atol=1e-6)
    np.testing.assert_allclose(actions[~phase], flown.approach.predict(obs[~phase])[0],
                               rtol=0, atol=1e-6)


def test_a_capture_agent_of_another_action_path_is_refused_when_loading(tmp_path):
    """A guidance folder whose capture/ holds the pure-RL ppo is refused in one line."""
    import shutil

    from prox_env.agents.policies import SHIPPED_MODELS, Policy
    from prox_env.agents.ship import ship_capture
    if not (SHIPPED_MODELS / "guidance").is_dir():
        pytest.skip("no shipped guidance agent")
    folder = tmp_path / "guidance"
    shutil.copytree(SHIPPED_MODELS / "guidance", folder, ignore=shutil.ignore_patterns("capture"))
    ship_capture(SHIPPED_MODELS / "ppo", folder)
    policy = Policy.parse(f"rlpd:{folder}")
    with pytest.raises(ValueError, match="another action path"):
        policy.single(policy.make_env("prox_env/ProxOpsGuidance-v1"))


def test_a_capture_env_spec_naming_a_module_env_id_is_refused_without_importing_it(tmp_path):
    """capture/env_spec.json is untrusted input: an env id of the ``module:Env`` form
    (which gym.make would import) is refused in one line naming the field, and the module
    is never imported."""
    import json
    import shutil
    import sys

    from prox_env.agents.policies import SHIPPED_MODELS, Policy
    if not (SHIPPED_MODELS / "guidance").is_dir():
        pytest.skip("no shipped guidance agent")
    folder = tmp_path / "guidance"
    shutil.copytree(SHIPPED_MODELS / "guidance", folder)
    spec_path = folder / "capture" / "env_spec.json"
    spec = json.loads(spec_path.read_text())
    module = "prox_env_test_capture_side_effect"
    (tmp_path / f"{module}.py").write_text("raise SystemExit('imported')\n")
    sys.path.insert(0, str(tmp_path))
    try:
        spec["env_id"] = f"{module}:Env"
        spec_path.write_text(json.dumps(spec))
        policy = Policy.parse(f"rlpd:{folder}")
        with pytest.raises(ValueError, match="env_spec.json env_id must be a prox_env env id"):
            policy.single(policy.make_env("prox_env/ProxOpsGuidance-v1"))
        assert module not in sys.modules
    finally:
        sys.path.remove(str(tmp_path))


def test_a_run_ships_for_a_sibling_guidance_id_with_the_same_spaces(tmp_path):
    """``ship(..., env_id=)`` writes the env spec of the other id (its interface: v2's brake
    hand-over) and refuses an id whose observation layout is not the run's."""
    from prox_env.agents.policies import SHIPPED_MODELS, Policy
    from prox_env.agents.ship import ship
    from prox_env.files import read_json
    if not (SHIPPED_MODELS / "guidance").is_dir():
        pytest.skip("no shipped guidance agent")
    out = ship(SHIPPED_MODELS / "guidance", tmp_path / "g2", final=True,
               env_id="prox_env/ProxOpsGuidance-v2")
    spec = read_json(out / "env_spec.json")
    assert spec["env_id"] == "prox_env/ProxOpsGuidance-v2"
    assert spec["interface"]["guidance"] == {
        "capture_brake_fraction": prox_env.GUIDANCE_V2_BRAKE_FRACTION}
    env = Policy.parse(f"rlpd:{out}").make_env("prox_env/ProxOps-v0")
    assert env.unwrapped.options.guidance.capture_brake_fraction == \
        prox_env.GUIDANCE_V2_BRAKE_FRACTION
    with pytest.raises(ValueError, match="observation_layout is not the run's"):
        ship(SHIPPED_MODELS / "guidance", tmp_path / "r", final=True,
             env_id="prox_env/ProxOpsResidual-v1")


def test_a_capture_agent_is_checked_on_its_action_path_not_the_tasks_timing():
    """The control period and RK4 step are the task's (the robustness variants fly every
    policy at 0.5 s and 2 s): they are not compared; any other interface entry is."""
    from prox_env.agents.phased import TASK_TIMING_KEYS, check_capture_agent
    layout = ["x", "y", PHASE_ENTRY]
    own = {"action_path": "residual", "base_law": True, "control_period": 1.0, "dt": 1.0}
    env = {**own, "control_period": 0.5, "dt": 0.5, "guidance": {"capture_lead_s": 150.0}}
    assert set(TASK_TIMING_KEYS) == {"control_period", "dt"}
    assert check_capture_agent("c", ["x", "y"], own, layout, env) == (2, 2)
    with pytest.raises(ValueError, match="another action path: action_path"):
        check_capture_agent("c", ["x", "y"], own, layout, {**env, "action_path": "full"})


def test_the_shipped_guidance_agent_flies_another_control_period_as_the_residual_agent():
    """At a control period of 0.5 s (a robustness variant) ``--policy guidance`` loads both
    networks, and in the capture phase its action is the residual agent's as that agent
    flies the same period alone (``prox-env robustness --policy residual``)."""
    from prox_env.agents.phased import PhasedPolicy
    from prox_env.agents.policies import SHIPPED_MODELS, Policy
    if not (SHIPPED_MODELS / "guidance" / "capture").is_dir():
        pytest.skip("no shipped guidance agent")
    policy = Policy.parse("guidance")
    env = policy.make_env("prox_env/ProxOps-v0", {"control_period": 0.5})
    assert env.unwrapped.setup.scenario.integration.control_period == 0.5
    flown = policy.single(env)
    assert isinstance(flown, PhasedPolicy)
    residual = Policy.parse("residual")
    alone = residual.single(residual.make_env("prox_env/ProxOps-v0", {"control_period": 0.5}))
    obs, _ = env.reset(seed=SEED)
    rows = np.repeat(obs[None, :], 3, axis=0)
    rows[:, flown.phase_index] = 1.0  # the capture phase
    rows[1, :25] *= 0.5
    np.testing.assert_allclose(flown.predict(rows)[0], alone.predict(rows[:, :25])[0],
                               rtol=0, atol=1e-6)
