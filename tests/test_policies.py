"""The policy object: a ``--policy`` spec parsed once into a :class:`Policy` that flies one
env (``.single``) and every row of a native vector env (``.batched``) with the same
actions for the same state; the registry carries the compiled laws the batched path runs;
``zero`` and ``random`` have one implementation, in a campaign as in ``evaluate``; the
residual env reads its scenario once."""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import prox_env  # noqa: E402,F401
from prox_env import baselines  # noqa: E402
from prox_env.agents.campaign import Campaign, Chunk, episode_seed, run_chunk  # noqa: E402
from prox_env.agents.evaluate import run_episode  # noqa: E402
from prox_env.agents.policies import (SHIPPED_MODELS, AgentBatch, ControllerBatch,  # noqa: E402
                                      KernelLawBatch, Policy, PolicyLoadError)
from prox_env.task.control import ControllerDiverged  # noqa: E402

TASK = "prox_env/ProxOps-v0"
#: 120 control steps, the Γ schedule fixed (at short t_f it would scale AVFTC's Γ up until
#: its estimates escape, [D11]): enough to compare commands step by step
SHORT = {"tf": 120.0, "scenario_overrides": {"controllers.gamma_schedule.mode": "fixed"}}
SEEDS = [11, 12, 13]


@pytest.fixture
def restored_registry():
    """Tests here register controllers: the registry is put back afterwards."""
    from prox_env.baselines import registry
    saved = dict(registry._REGISTRY)
    yield
    registry._REGISTRY.clear()
    registry._REGISTRY.update(saved)


def test_every_spec_kind_parses_once_into_a_policy():
    kinds = {"zero": "kernel law", "random": "controller per row", "tsmc": "kernel law",
             "avftc": "kernel law", "ppo": "agent", "residual": "agent",
             f"ppo:{SHIPPED_MODELS / 'ppo'}": "agent"}
    for spec, kind in kinds.items():
        policy = Policy.parse(spec)
        assert policy.name == spec and policy.batched_kind == kind, spec
        assert Policy.parse(policy) is policy  # an object is never parsed again
    residual = Policy.parse("residual")
    assert residual.is_agent and residual.env_id == "prox_env/ProxOpsResidual-v1"
    assert Policy.parse("avftc").compiled.law == "avftc"
    assert Policy.parse("random").compiled is None
    for bad, words in (("pid", "unknown policy 'pid'"), ("ppo:/no/such/run", "not found"),
                       ("xyz:/tmp", "unknown policy"), ("", "non-empty string")):
        with pytest.raises(PolicyLoadError, match=words):
            Policy.parse(bad)


def _single_run(policy, seed, steps):
    env = policy.make_env(TASK, SHORT)
    predictor = policy.single(env, seed=seed)
    obs, _ = env.reset(seed=seed)
    actions, applied = [], []
    for k in range(steps):
        action, _ = predictor.predict(obs, episode_start=np.array([k == 0]))
        obs, _, te, tr, info = env.step(action)
        actions.append(np.asarray(action, dtype=float))
        applied.append(info["u_applied"])
        assert not (te or tr)
    env.close()
    return np.array(actions), np.array(applied)


def _batched_run(policy, seeds, steps):
    venv = policy.make_vector_env(TASK, len(seeds), SHORT)
    batch = policy.batched(venv, seeds=seeds)
    obs, _ = venv.reset(seed=list(seeds))
    batch.reset()
    actions, applied = [], []
    for _ in range(steps):
        a = batch.act(obs)
        assert not batch.diverged.any()
        obs, _, te, tr, info = venv.step(a)
        actions.append(np.asarray(a, dtype=float).copy())
        applied.append(info["u_applied"])
        assert not (te | tr).any()
    venv.close()
    return np.array(actions).transpose(1, 0, 2), np.array(applied).transpose(1, 0, 2), batch


@pytest.mark.parametrize("spec", ["zero", "random", "tsmc", "avftc", "ppo", "residual"])
def test_single_and_batched_give_the_same_commands_for_the_same_states(spec):
    """Row i of the batched policy (seeded with seeds[i]) flies exactly as ``.single`` with
    seed seeds[i] on a single env reset with that seed: the same actions (a Python
    controller per row, an agent) or the same applied wrench (a compiled law in the
    kernel, equal to the Python controller to 1e-12, as tests/test_kernel_laws.py shows
    over a paper run)."""
    policy = Policy.parse(spec)
    steps = 25
    b_actions, b_applied, batch = _batched_run(policy, SEEDS, steps)
    expected = {"kernel law": KernelLawBatch, "controller per row": ControllerBatch,
                "agent": AgentBatch}[policy.batched_kind]
    assert type(batch) is expected
    for i, seed in enumerate(SEEDS):
        s_actions, s_applied = _single_run(policy, seed, steps)
        if policy.batched_kind == "controller per row":
            np.testing.assert_array_equal(b_actions[i], s_actions)
            np.testing.assert_array_equal(b_applied[i], s_applied)
        elif policy.batched_kind == "agent":  # the same first state; then see below
            np.testing.assert_allclose(b_actions[i, 0], s_actions[0], rtol=1e-5, atol=1e-7)
        else:
            np.testing.assert_array_equal(b_actions[i], 0.0)  # the law commands
            np.testing.assert_allclose(b_applied[i], s_applied, rtol=1e-12, atol=1e-15)
    if spec == "random":  # the draws differ from row to row (each its own stream)
        assert not np.array_equal(b_actions[0], b_actions[1])
    if policy.batched_kind == "agent":
        _agent_rows_act_as_single(policy)


def _agent_rows_act_as_single(policy, steps=25):
    """An agent's batched actions are its single ``predict`` on each row's observation
    (float32 inference on a batch vs on one row: equal to rounding, so the trajectories
    are compared state by state, not over a run that would amplify the last bit)."""
    venv = policy.make_vector_env(TASK, len(SEEDS), SHORT)
    batch = policy.batched(venv, seeds=SEEDS)
    env = policy.make_env(TASK, SHORT)
    single = policy.single(env)
    obs, _ = venv.reset(seed=SEEDS)
    env_obs, _ = env.reset(seed=SEEDS[0])
    np.testing.assert_array_equal(env_obs, obs[0])  # the same env, row for row
    for _ in range(steps):
        a = batch.act(obs)
        for i in range(len(SEEDS)):
            np.testing.assert_allclose(a[i], single.predict(obs[i])[0], rtol=1e-5, atol=1e-7)
        obs, *_ = venv.step(a)
    venv.close()
    env.close()


def test_a_compiled_policy_refuses_a_vector_env_without_its_law():
    from prox_env.envs.vector_env import ProxOpsVectorEnv
    venv = ProxOpsVectorEnv(2, **SHORT)
    with pytest.raises(ValueError, match="does not run its compiled law"):
        Policy.parse("avftc").batched(venv)
    with pytest.raises(ValueError, match="belong to its interface"):
        Policy.parse("tsmc").make_vector_env(TASK, 2, {"action_scale": 1.0})
    with pytest.raises(ValueError, match="one per row"):
        Policy.parse("random").batched(venv, seeds=[1])


def test_random_has_one_implementation_in_campaigns_and_evaluate():
    """A campaign's ``random`` rows are RandomController's stream, seeded with the
    episode's seed: the same episode as ``evaluate`` flies on a single env with that
    seed, value for value."""
    campaign = Campaign(name="r", policies=("random", "zero"), grid={}, episodes=3,
                        env_kwargs=SHORT)
    for p, spec in enumerate(campaign.policies):
        rows = run_chunk(campaign, Chunk(p, 0, 0, 3))
        policy = Policy.parse(spec)
        for e, row in enumerate(rows):
            seed = episode_seed(campaign.seed, 0, e)
            env = policy.make_env(TASK, SHORT)
            r = run_episode(env, policy.single(env, seed=seed), seed)
            assert (row["status"], row["return"]) == (r.status, r.episode_return), spec
            assert all(row[k] == r.metrics[k] for k in r.metrics), spec


class _Escaping:
    """A controller whose "estimate" escapes after ``after`` steps (ControllerDiverged)."""

    def __init__(self, after):
        self.after, self.k = after, 0

    def reset(self):
        self.k = 0

    def __call__(self, snapshot):
        self.k += 1
        if self.k > self.after:
            raise ControllerDiverged("estimate escaped")
        return -0.01 * np.concatenate([snapshot.xi_rel[:3], 50.0 * snapshot.xi_rel[3:]])


@pytest.mark.parametrize("task", [TASK, "prox_env/ProxOps-v2"])
def test_a_python_controller_per_row_equals_single_envs_divergence_included(restored_registry,
                                                                            task):
    """A controller without a compiled form (a plugin's) runs as one Python controller per
    row; its campaign rows equal the single-env episodes of evaluate exactly, a row whose
    controller diverges included (status controller_diverged, the indices of the state it
    had reached; with v2's lean infos too)."""
    baselines.register_controller("escaping", lambda scenario, seed: _Escaping(
        10 if seed is not None and seed % 2 else 10_000))
    policy = Policy.parse("escaping")
    assert policy.batched_kind == "controller per row"
    campaign = Campaign(name="e", policies=("escaping",), grid={}, episodes=4, env_kwargs=SHORT,
                        task=task)
    rows = run_chunk(campaign, Chunk(0, 0, 0, 4))
    statuses = set()
    for e, row in enumerate(rows):
        seed = episode_seed(campaign.seed, 0, e)
        env = policy.make_env(task, SHORT)
        r = run_episode(env, policy.single(env, seed=seed), seed)
        assert (row["status"], row["success"], row["return"]) == \
            (r.status, r.success, r.episode_return)
        assert row["t_end"] == env.unwrapped.t
        assert all(row[k] == r.metrics[k] for k in r.metrics)
        statuses.add(row["status"])
    assert statuses == {"controller_diverged", "time_limit"}  # both paths exercised


def test_the_registry_carries_the_compiled_laws(restored_registry):
    from prox_env.baselines.kernel_laws import avftc_params
    from prox_env.baselines.residual import ResidualProxOpsEnv
    from prox_env.scenario.config import apply_overrides, load_scenario
    assert baselines.KERNEL_LAWS == ("zero", "tsmc", "avftc")
    assert baselines.compiled_controller_names() == baselines.KERNEL_LAWS
    s = load_scenario("paper_tf600")
    assert baselines.kernel_law("zero", s).code == 0
    with pytest.raises(ValueError, match="has no compiled form"):
        baselines.kernel_law("random", s)

    # a plugin's compiled controller: AVFTC's law with twice the robust gain rho
    def soft_params(scenario):
        rho = baselines.AVFTCGains().rho
        return avftc_params(apply_overrides(scenario, {"controllers.avftc.rho": 2 * rho}))

    baselines.register_controller("avftc_rho2", lambda scenario, seed: None, law="avftc",
                                  pack=soft_params)
    assert "avftc_rho2" in baselines.KERNEL_LAWS
    assert Policy.parse("avftc_rho2").batched_kind == "kernel law"
    law = baselines.kernel_law("avftc_rho2", s)
    assert law.name == "avftc" and law.params != baselines.kernel_law("avftc", s).params
    env = ResidualProxOpsEnv(base_controller="avftc_rho2", randomization=None)
    assert env.options.base_law == baselines.kernel_law("avftc_rho2", env.scenario)
    for kwargs, words in (({"law": "pid", "pack": soft_params}, "kernel's laws"),
                          ({"law": "avftc"}, "both law and pack")):
        with pytest.raises(ValueError, match=words):
            baselines.register_controller("bad_law", lambda scenario, seed: None, **kwargs)
    with pytest.raises(ValueError, match="already registered"):
        baselines.register_controller("avftc_rho2", lambda scenario, seed: None)
    baselines.register_controller("avftc_rho2", lambda scenario, seed: None, replace=True)
    with pytest.raises(ValueError, match="built in"):
        baselines.register_controller("zero", lambda scenario, seed: None, replace=True)


def test_the_residual_env_reads_its_scenario_once(monkeypatch):
    """The base law is packed from the scenario the env runs, which is loaded and
    validated once per env (the env takes the resolved Scenario as is)."""
    from prox_env.envs import env_setup
    from prox_env.baselines.residual import ResidualProxOpsEnv, ResidualProxOpsVectorEnv
    calls = []
    real = env_setup.load_scenario
    monkeypatch.setattr(env_setup, "load_scenario",
                        lambda *a, **k: calls.append(a) or real(*a, **k))
    env = ResidualProxOpsEnv(scenario="paper_tf600", tf=120.0, control_period=1.0,
                             randomization=None)
    assert len(calls) == 1
    assert env.scenario.integration.tf == 120.0 and env.scenario.integration.control_period == 1.0
    ResidualProxOpsVectorEnv(2, scenario="paper_tf600", scenario_overrides={"tf": 120.0})
    assert len(calls) == 2
