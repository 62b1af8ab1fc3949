"""Session-wide test settings: the fuel yardstick's disk cache (agents/yardstick.py) goes
to a temporary folder, never the user's ~/.cache, for this process and the CLI
subprocesses it starts. And the expensive references shared by several test files: the
converged DOP853 solutions (:class:`Dop853References`)."""

import os
import tempfile

import numpy as np
import pytest


def pytest_configure(config):
    """Point ``PROX_ENV_YARDSTICK_CACHE`` at a fresh temporary folder (unless set)."""
    os.environ.setdefault("PROX_ENV_YARDSTICK_CACHE",
                          tempfile.mkdtemp(prefix="prox_env_yardstick_test_"))


#: The actuator limits [tau_max (N m) x 3, phi_max (N) x 3] the reference cases fly.
DOP853_LIMITS = (0.01,) * 3 + (5.67,) * 3
#: The controls the DOP853 references fly, by name: control period k -> the wrench held.
DOP853_CASES = {
    "zero control": lambda k: np.zeros(6),
    "full-torque spin-up": lambda k: np.r_[np.array(DOP853_LIMITS)[:3], 0.0, 0.0, 0.0],
    "full torque + full force": lambda k: np.array(DOP853_LIMITS),
    "period-2 bang-bang": lambda k: np.array(DOP853_LIMITS) * (1.0 if k % 2 == 0 else -1.0),
}
#: Per-period DOP853 references computed in this session: (scenario, case, period) -> the
#: episode arrays and the states at the end of each control period so far (extended on
#: demand, never recomputed).
_DOP853_PERIODS: dict = {}


class Dop853References:
    """The converged references shared by test_dynamics and test_integrator_accuracy:
    ``refs(scenario, case, n_periods)`` is the scenario's episode state (no draw) flown
    under ``DOP853_CASES[case]`` (held each control period), the states at the end of
    periods 1..n_periods, each from the one before by scipy's DOP853 at rtol 1e-12
    (:func:`prox_env.physics.reference.solve_ref`). Computed once per session and
    extended when a test needs more periods: the same calls in the same order as a test
    solving them itself, so the same floats."""

    cases = DOP853_CASES

    def __call__(self, scenario: str, case: str, n_periods: int, period: float = 1.0):
        """The states after periods 1..``n_periods`` (copies)."""
        from prox_env.physics import reference
        from prox_env.scenario.config import load_scenario
        from prox_env.task.episode import episode_arrays
        control = DOP853_CASES[case]
        key = (scenario, case, period)
        if key not in _DOP853_PERIODS:
            x0, p = episode_arrays(load_scenario(scenario))
            _DOP853_PERIODS[key] = {"x0": x0, "p": p, "states": []}
        entry = _DOP853_PERIODS[key]
        states = entry["states"]
        while len(states) < n_periods:
            k = len(states)
            y = states[-1] if states else entry["x0"]
            states.append(reference.solve_ref(y, k * period, (k + 1) * period, control(k),
                                              entry["p"]))
        return [s.copy() for s in states[:n_periods]]


def _fly_base_law(scenario, base_controller="avftc", seed=None, **env_kwargs):
    """(env, last info, u_applied per step) of one episode of ``scenario`` flown by the
    compiled base law alone: the residual env with a zero action and no residual authority,
    no action filter and v0's observation (what ``simulate`` with the Python controller is
    compared against)."""
    from prox_env.baselines.residual import ResidualProxOpsEnv
    env = ResidualProxOpsEnv(base_controller=base_controller, scenario=scenario,
                             randomization=None, action_scale=0.0, observation="v0",
                             action_filter_s=0.0, **env_kwargs)
    env.reset(seed=seed)
    u = []
    while True:
        _, _, te, tr, info = env.step(np.zeros(6))
        u.append(info["u_applied"])
        if te or tr:
            return env, info, np.array(u)


@pytest.fixture(scope="session")
def fly_base_law():
    """:func:`_fly_base_law`: one episode flown by the compiled base law alone."""
    return _fly_base_law


@pytest.fixture(scope="session")
def dop853():
    """The session's shared DOP853 references (:class:`Dop853References`)."""
    return Dop853References()


#: The example plugin's folder, on the shared Ray's PYTHONPATH (tests/test_plugins.py's
#: Ray test imports it in the tasks).
PLUGIN_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                          "examples", "pd_controller_plugin")


@pytest.fixture(scope="session")
def ray_cluster(tmp_path_factory):
    """One local Ray (2 CPUs) for every Ray test of the session, started at the first
    that needs it and shut down at the end: ``run_ray`` and the Ray Tune sweep use a Ray
    already running and leave it running, so the tests pay one start (~10 s) and reuse
    warm workers. Its tasks get what each run would have given its own Ray: numba, OpenMP
    and MKL on one thread, the example plugin's folder on PYTHONPATH (importable, never
    imported unless a task is told to), and ``PROX_ENV_CAMPAIGN_PID_DIR`` = the returned
    folder (where chunk tasks write their pid: the killed-worker test empties it first).
    Under pytest-xdist the Ray tests share one worker (``xdist_group("ray")``)."""
    ray = pytest.importorskip("ray")
    from prox_env.agents.campaign import PID_DIR_ENV
    if ray.is_initialized():  # pragma: no cover (a test left one running)
        ray.shutdown()
    pid_dir = tmp_path_factory.mktemp("ray_pids")
    python_path = os.pathsep.join(p for p in (PLUGIN_DIR, os.environ.get("PYTHONPATH")) if p)
    env_vars = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                PID_DIR_ENV: str(pid_dir), "PYTHONPATH": python_path}
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
             runtime_env={"env_vars": env_vars})
    try:
        yield pid_dir
    finally:
        ray.shutdown()
