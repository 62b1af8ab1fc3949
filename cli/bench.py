"""Speed figures printed by ``prox-env bench`` (measured, never asserted in tests).

Each ``bench_*`` function returns a dict of figures under the public JSON keys;
timings take the best of a few repeats to damp machine noise.
"""

from __future__ import annotations

import time

import numpy as np

from prox_env.scenario.config import Scenario, load_scenario
from prox_env.physics.dynamics import propagate
from prox_env.task.episode import episode_arrays
from prox_env.physics.reference import propagate_ref
from prox_env.task.sim import simulate


def _best_time(fn, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_integrator(scenario: Scenario, *, numpy_steps: int = 300,
                     fast_steps: int = 200_000) -> dict:
    """Microseconds per integrator (RKMK4) step of the two-body system: plain-numpy
    reference vs the compiled kernel looped in compiled code."""
    x0, p = episode_arrays(scenario)
    u = np.zeros(6)
    h = scenario.integration.dt
    propagate(x0.copy(), 0.0, h, 1, u, p)  # compile / load the cache outside the timing
    t_np = _best_time(lambda: propagate_ref(x0.copy(), 0.0, h, numpy_steps, u, p), 2)
    t_fast = _best_time(lambda: propagate(x0.copy(), 0.0, h, fast_steps, u, p))
    us_np = t_np / numpy_steps * 1e6
    us_fast = t_fast / fast_steps * 1e6
    return {"rk4_step_us_numpy": us_np, "rk4_step_us_fast": us_fast,
            "rk4_speedup": us_np / us_fast}


def bench_paper_run(scenario: Scenario, controller_factory=None, key="paper_run_s") -> dict:
    """Wall time of one full paper run through :func:`~prox_env.task.sim.simulate`."""
    make = controller_factory or (lambda: None)
    simulate(scenario, make())  # warm-up: JIT caches, imports
    return {key: _best_time(lambda: simulate(scenario, make()), 2)}


def _env_loop_time(env, actions, repeats: int = 3, warm: bool = True) -> float:
    """Best wall time of stepping ``env`` through ``actions`` (drawn in advance),
    resetting whenever an episode ends (a vector env autoresets itself); ``warm``: one
    untimed run first."""
    step, reset = env.step, env.reset
    vector = hasattr(env, "num_envs")

    def run():
        reset(seed=0)
        for a in actions:
            _, _, terminated, truncated, _ = step(a)
            if not vector and (terminated or truncated):
                reset()

    if warm:
        run()  # warm-up: JIT caches, first-call checks
    return _best_time(run, repeats)


def _vec_loop_times(venv, actions, repeats: int = 3) -> tuple[float, float, float]:
    """Best wall times (total, reset, steps) of ``reset(seed=0)`` and then stepping the
    vector env ``venv`` through ``actions`` (drawn in advance), after one untimed run.
    ``total`` is what :func:`_env_loop_time` measures (the reset and the steps of one
    run; the best run's), ``reset`` and ``steps`` the best of each part on its own: the
    reset of every row (the batched reset: draws in one compiled serial loop, the arrays
    by stacked NumPy, the initial observations on ``parallel``'s threads) weighs on a
    threads / serial ratio that times both."""
    best = [float("inf")] * 3
    for i in range(repeats + 1):
        t0 = time.perf_counter()
        venv.reset(seed=0)
        t1 = time.perf_counter()
        for a in actions:
            venv.step(a)
        t2 = time.perf_counter()
        if i:  # the first run warms up: JIT caches, first-call checks
            best = [min(b, t) for b, t in zip(best, (t2 - t0, t1 - t0, t2 - t1))]
    return best[0], best[1], best[2]


#: The accuracy-budgeted env of the ``*_fast_*`` figures (integration.stepping: budgeted,
#: the lean step info): v0's task at the step chosen for 1 mm / 1e-6 rad over t_f.
FAST_ENV = "prox_env/ProxOps-v2"


def bench_env(env_id: str = "prox_env/ProxOps-v0", *, steps: int = 20_000,
              num_envs: int = 256, vec_steps: int = 200, pendulum_steps: int = 20_000,
              fast_env_id: str = FAST_ENV, repeats: int = 3) -> dict:
    """Env steps per second at the default 1 s control period: the single env through
    ``gym.make`` (what it returns: Gymnasium's default wrappers on v0, the env itself on
    v2), today's (``env_id``) and the accuracy-budgeted one (``fast_env_id``),
    Gymnasium's ``Pendulum-v1`` through the same loop, for scale (the three timed in
    turn, ``repeats`` rounds, the best of each, so that their ratios come from one
    stretch of the run), and the native vector env of each at ``num_envs`` (numba
    threads, and a serial loop for comparison): ``*_steps_per_s`` times a run of one
    reset and ``vec_steps`` steps, ``*_stepping_steps_per_s`` the steps alone,
    ``*_reset_ms`` the reset alone (:func:`_vec_loop_times`). Actions are drawn in
    advance."""
    import gymnasium as gym

    import prox_env  # noqa: F401  (registers the ids)

    rng = np.random.default_rng(0)
    singles = {"env_steps_per_s": (gym.make(env_id), steps),
               "env_fast_steps_per_s": (gym.make(fast_env_id), steps),
               "pendulum_steps_per_s": (gym.make("Pendulum-v1"), pendulum_steps)}
    acts = {key: (rng.uniform(-2, 2, (n, 1)) if key.startswith("pendulum")
                  else rng.uniform(-1, 1, (n, 6))).astype(np.float32)
            for key, (_, n) in singles.items()}
    best = {key: float("inf") for key in singles}
    for key, (env, _) in singles.items():
        _env_loop_time(env, acts[key][:1000], repeats=1)  # warm-up: JIT caches, checks
    for _ in range(repeats):
        for key, (env, _) in singles.items():
            best[key] = min(best[key], _env_loop_time(env, acts[key], repeats=1, warm=False))
    figures = {key: singles[key][1] / best[key] for key in singles}
    for env, _ in singles.values():
        env.close()

    for prefix, vec_id in (("vec_env", env_id), ("vec_env_fast", fast_env_id)):
        for suffix, parallel in (("", True), ("_serial", False)):
            venv = gym.make_vec(vec_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                                parallel=parallel)
            a = rng.uniform(-1, 1, (vec_steps, num_envs, 6)).astype(np.float32)
            total, reset, stepping = _vec_loop_times(venv, a)
            figures[f"{prefix}{suffix}_steps_per_s"] = vec_steps * num_envs / total
            figures[f"{prefix}{suffix}_stepping_steps_per_s"] = vec_steps * num_envs / stepping
            figures[f"{prefix}{suffix}_reset_ms"] = reset * 1e3
            venv.close()
    single, fast = figures["env_steps_per_s"], figures["env_fast_steps_per_s"]
    for prefix in ("vec_env", "vec_env_fast"):
        figures[f"{prefix}_stepping_vs_serial"] = (
            figures[f"{prefix}_stepping_steps_per_s"]
            / figures[f"{prefix}_serial_stepping_steps_per_s"])
        # the serial loop's time that is the reset of every row
        figures[f"{prefix}_serial_reset_share"] = (figures[f"{prefix}_serial_reset_ms"] / 1e3
                                                   * figures[f"{prefix}_serial_steps_per_s"]
                                                   / (vec_steps * num_envs))
    return {**figures,
            "vec_env_vs_serial": (figures["vec_env_steps_per_s"]
                                  / figures["vec_env_serial_steps_per_s"]),
            "vec_env_speedup": figures["vec_env_steps_per_s"] / single,
            "env_vs_pendulum": single / figures["pendulum_steps_per_s"],
            "env_fast_vs_pendulum": fast / figures["pendulum_steps_per_s"],
            "env_fast_speedup": fast / single,
            "vec_env_fast_speedup": figures["vec_env_fast_steps_per_s"] / fast,
            "vec_env_fast_vs_serial": (figures["vec_env_fast_steps_per_s"]
                                       / figures["vec_env_fast_serial_steps_per_s"])}


#: (bench key suffix, scenario overrides) of the env options whose per-step cost is benched
#: against the default in the same run (issue 18: navigation errors, on-off thrusters).
ENV_OPTION_VARIANTS = (("navigation", {"navigation.scale": 1.0}),
                       ("on_off", {"actuators.mode": "on_off"}))


def bench_env_options(env_id: str = "prox_env/ProxOps-v0", *, steps: int = 20_000) -> dict:
    """Single-env steps/s with each of :data:`ENV_OPTION_VARIANTS` on, and the default
    env's in the same run (the same pre-drawn actions), and the ratio of each to it."""
    import gymnasium as gym

    import prox_env  # noqa: F401  (registers the ids)

    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 6)).astype(np.float32)
    rates = {}
    for name, overrides in (("default", {}), *ENV_OPTION_VARIANTS):
        env = gym.make(env_id, scenario_overrides=overrides)
        rates[name] = steps / _env_loop_time(env, actions)
        env.close()
    out = {"env_options_default_steps_per_s": rates["default"]}
    for name, _ in ENV_OPTION_VARIANTS:
        out[f"env_{name}_steps_per_s"] = rates[name]
        out[f"env_{name}_vs_default"] = rates[name] / rates["default"]
    return out


def bench_episodes(name: str, *, single: int = 20, batched: int = 1000) -> dict:
    """Randomised 600 s episodes per second at a 1 s control period with controller
    ``name``: the single-process path (the Python controller through ``env.step``, as
    ``prox-env evaluate`` runs it) and the compiled batched path (the controller in the
    native vector env's kernel, as ``prox-env campaign`` runs it), ``batched`` episodes
    in one vector env (its numba threads use the cores)."""
    from prox_env.agents.campaign import Campaign, Chunk, run_chunk
    from prox_env.agents.evaluate import RANDOM_ENV, evaluate
    # the episodes alone: the fuel yardstick (a plan per episode) is timed by bench_mpc
    evaluate([name], env_id=RANDOM_ENV, episodes=1, seed=0, yardstick=False)  # warm-up
    t_single = _best_time(lambda: evaluate([name], env_id=RANDOM_ENV, episodes=single,
                                           seed=0, yardstick=False), 1)
    campaign = Campaign(name="bench", policies=(name,), grid={}, episodes=batched,
                        chunk_episodes=batched, yardstick=False)
    run_chunk(Campaign(name="w", policies=(name,), grid={}, episodes=2, yardstick=False),
              Chunk(0, 0, 0, 2))
    t_vec = _best_time(lambda: run_chunk(campaign, Chunk(0, 0, 0, batched)), 1)
    fast = Campaign(name="bench", policies=(name,), grid={}, episodes=batched,
                    chunk_episodes=batched, task=FAST_ENV, yardstick=False)
    run_chunk(Campaign(name="w", policies=(name,), grid={}, episodes=2, task=FAST_ENV,
                       yardstick=False), Chunk(0, 0, 0, 2))
    t_fast = _best_time(lambda: run_chunk(fast, Chunk(0, 0, 0, batched)), 1)
    return {f"{name}_episodes_per_s": single / t_single,
            f"{name}_vec_episodes_per_s": batched / t_vec,
            f"{name}_vec_speedup": (batched / t_vec) / (single / t_single),
            f"{name}_fast_vec_episodes_per_s": batched / t_fast}


def _filter_cases(n: int, seed: int = 2_000_003):
    """``n`` states of the paper case with the follower 1.1-30 m from the leader, closing
    in at up to the braking curve's speed (so that the filter's keep-out and speed
    constraints are live), and commands drawn in the force box."""
    from prox_env.physics.layout import FOLLOWER, LEADER, S_B, S_V
    scenario = load_scenario("paper_tf600")
    x0, _ = episode_arrays(scenario)
    rng = np.random.default_rng(seed)
    xs = np.repeat(x0[None, :], n, axis=0)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    rho = rng.uniform(1.1, 30.0, n)
    closing = rng.uniform(0.0, 1.0, n) * np.sqrt(2 * 0.06 * (rho - 1.05))
    xs[:, FOLLOWER + S_B:FOLLOWER + S_B + 3] = (x0[LEADER + S_B:LEADER + S_B + 3]
                                                 + rho[:, None] * direction)
    xs[:, FOLLOWER + S_V:FOLLOWER + S_V + 3] = (x0[LEADER + S_V:LEADER + S_V + 3]
                                                 - closing[:, None] * direction
                                                 + rng.normal(scale=0.05, size=(n, 3)))
    phis = rng.uniform(-1, 1, (n, 3)) * scenario.actuators.force_max
    return scenario, xs, phis


def bench_safety_filter(*, calls: int = 20_000, steps: int = 2000, num_envs: int = 256,
                        vec_steps: int = 100) -> dict:
    """The run-time-assurance filter's cost (docs/model.md §12): microseconds per call of
    the compiled :func:`~prox_env.task.safety.filter_force` looped in compiled code over
    states 1.1-30 m from the leader closing in (:func:`_filter_cases`; the fraction where
    it changed the force is reported), and env steps per second of the single env and
    the native vector env with and without ``safety_filter=True`` (random actions on
    ProxOps-v0, in the same run, so the ratios compare like with like)."""
    import gymnasium as gym
    from numba import njit

    import prox_env  # noqa: F401  (registers the ids)
    from prox_env.physics.actuators import wrench_limits
    from prox_env.task.safety import (FILTER_CHANGED, FS_SIZE, SafetyFilter, filter_force,
                                      filter_params)

    @njit(cache=False)
    def loop(xs, phis, T, fp, lim, out):
        changed = 0
        fstate = np.zeros(FS_SIZE)
        for i in range(xs.shape[0]):
            fstate[:] = 0.0
            if filter_force(xs[i], phis[i], T, fp, lim, fstate, out) & FILTER_CHANGED:
                changed += 1
        return changed

    scenario, xs, phis = _filter_cases(calls)
    fp = filter_params(SafetyFilter(), scenario, None, 1.0)
    lim = wrench_limits(scenario.actuators.torque_max, scenario.actuators.force_max)[3:]
    out = np.empty(3)
    loop(xs[:10], phis[:10], 1.0, fp, lim, out)  # compile outside the timing
    t = _best_time(lambda: loop(xs, phis, 1.0, fp, lim, out))
    changed = loop(xs, phis, 1.0, fp, lim, out) / calls
    figures = {"safety_filter_step_us": t / calls * 1e6, "safety_filter_acted": changed}
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (steps, 6)).astype(np.float32)
    vacts = rng.uniform(-1, 1, (vec_steps, num_envs, 6)).astype(np.float32)
    for suffix, kwargs in (("", {}), ("_safety", {"safety_filter": True})):
        env = gym.make("prox_env/ProxOps-v0", **kwargs)
        figures[f"env{suffix}_steps_per_s"] = steps / _env_loop_time(env, acts)
        env.close()
        venv = gym.make_vec("prox_env/ProxOps-v0", num_envs=num_envs,
                            vectorization_mode="vector_entry_point", **kwargs)
        figures[f"vec_env{suffix}_steps_per_s"] = vec_steps * num_envs / _env_loop_time(
            venv, vacts)
        venv.close()
    figures["safety_filter_env_cost"] = (figures["env_steps_per_s"]
                                         / figures["env_safety_steps_per_s"])
    figures["safety_filter_vec_cost"] = (figures["vec_env_steps_per_s"]
                                         / figures["vec_env_safety_steps_per_s"])
    del figures["env_steps_per_s"], figures["vec_env_steps_per_s"]  # bench_env's keys
    return figures


def bench_mpc(*, episodes: int = 3, yardsticks: int = 10, seed: int = 2_000_000) -> dict:
    """The ``mpc`` controller on randomised 600 s episodes at the env's 1 s control period
    (single process, as ``prox-env evaluate`` runs it): p50 / p99 of the time of a whole
    re-plan (horizon, cone program, solve) and of the solver alone over every re-plan of
    ``episodes`` episodes, and episodes per second; and the fuel yardstick's time per
    episode (:func:`~prox_env.baselines.optimal.episode_yardstick`, cache cleared) over
    ``yardsticks`` episodes. Seeds from ``seed`` (the analysis range)."""
    import gymnasium as gym

    from prox_env.agents.evaluate import RANDOM_ENV, run_episode
    from prox_env.agents.policies import make_policy
    from prox_env.baselines import optimal

    env = gym.make(RANDOM_ENV)
    policy = make_policy("mpc", env)
    run_episode(env, policy, seed)  # warm-up: compile / load the kernels
    replan, solve = [], []
    t0 = time.perf_counter()
    for i in range(episodes):
        run_episode(env, policy, seed + 1 + i)
        replan += policy.controller.replan_s
        solve += policy.controller.solve_s
    wall = time.perf_counter() - t0
    optimal._CACHE.clear()
    t1 = time.perf_counter()
    for i in range(yardsticks):
        optimal.env_yardstick(env, seed + 1 + i)
    yard = (time.perf_counter() - t1) / yardsticks
    env.close()
    ms = 1e3 * np.asarray(replan)
    solve_ms = 1e3 * np.asarray(solve)
    return {"mpc_replan_p50_ms": float(np.percentile(ms, 50)),
            "mpc_replan_p99_ms": float(np.percentile(ms, 99)),
            "mpc_solve_p50_ms": float(np.percentile(solve_ms, 50)),
            "mpc_solve_p99_ms": float(np.percentile(solve_ms, 99)),
            "mpc_episodes_per_s": episodes / wall,
            "yardstick_s_per_episode": yard}


BENCH_UNITS = {
    "rk4_step_us_numpy": "µs per RK4 step, plain-numpy reference",
    "rk4_step_us_fast": "µs per RK4 step, compiled fast path",
    "rk4_speedup": "ratio numpy / fast",
    "paper_run_s": "s wall time, 600 s paper run, zero control (6000 control steps)",
    "avftc_paper_run_s": "s wall time, 600 s paper run with AVFTC",
    "tsmc_paper_run_s": "s wall time, 600 s paper run with TSMC",
    "env_steps_per_s": "steps/s, single env via gym.make, 1 s control period",
    "env_fast_steps_per_s": "the same, accuracy-budgeted ProxOps-v2 (1 s steps, lean info)",
    "vec_env_steps_per_s": "env-steps/s, native vector env, N = 256 (numba threads)",
    "vec_env_serial_steps_per_s": "env-steps/s, native vector env, N = 256, serial loop",
    "vec_env_fast_steps_per_s": "env-steps/s, native vector env of ProxOps-v2, N = 256",
    "vec_env_fast_serial_steps_per_s": "the same, serial loop",
    "pendulum_steps_per_s": "steps/s, Gymnasium Pendulum-v1, same loop (for scale)",
    "vec_env_speedup": "ratio vector env / single env",
    "env_vs_pendulum": "ratio single env / Pendulum-v1",
    "env_fast_vs_pendulum": "ratio ProxOps-v2 single env / Pendulum-v1",
    "env_fast_speedup": "ratio ProxOps-v2 / ProxOps-v0, single env",
    "vec_env_fast_speedup": "ratio ProxOps-v2 vector env / its single env",
    "vec_env_fast_vs_serial": "ratio ProxOps-v2 vector env, threads / serial loop",
    "vec_env_vs_serial": "ratio vector env, threads / serial loop",
    "vec_env_stepping_steps_per_s": "env-steps/s, native vector env, N = 256, the steps "
                                    "alone (the run's reset not timed)",
    "vec_env_serial_stepping_steps_per_s": "the same, serial loop",
    "vec_env_fast_stepping_steps_per_s": "the same, ProxOps-v2, numba threads",
    "vec_env_fast_serial_stepping_steps_per_s": "the same, ProxOps-v2, serial loop",
    "vec_env_stepping_vs_serial": "ratio vector env, threads / serial loop, the steps alone",
    "vec_env_fast_stepping_vs_serial": "the same, ProxOps-v2",
    "vec_env_reset_ms": "ms, one reset of the N = 256 rows (Python), threaded env",
    "vec_env_serial_reset_ms": "the same, serial-loop env",
    "vec_env_fast_reset_ms": "the same, ProxOps-v2, threaded env",
    "vec_env_fast_serial_reset_ms": "the same, ProxOps-v2, serial-loop env",
    "vec_env_serial_reset_share": "fraction of the serial loop's timed run that is its reset",
    "vec_env_fast_serial_reset_share": "the same, ProxOps-v2",
    "env_options_default_steps_per_s": "steps/s, single env, the default (baseline of the "
                                       "two below, same run)",
    "env_navigation_steps_per_s": "steps/s, single env, navigation errors on (scale 1)",
    "env_navigation_vs_default": "ratio navigation / default (1 = no cost)",
    "env_on_off_steps_per_s": "steps/s, single env, on-off thrusters (actuators.mode on_off)",
    "env_on_off_vs_default": "ratio on_off / default (1 = no cost)",
    "avftc_episodes_per_s": "randomised 600 s AVFTC episodes/s, single process (evaluate)",
    "avftc_vec_episodes_per_s": "the same, compiled batched in the vector env (campaign)",
    "avftc_vec_speedup": "ratio batched / single process",
    "avftc_fast_vec_episodes_per_s": "the same batched, ProxOps-v2 (accuracy-budgeted stepping)",
    "tsmc_episodes_per_s": "randomised 600 s TSMC episodes/s, single process (evaluate)",
    "tsmc_vec_episodes_per_s": "the same, compiled batched in the vector env (campaign)",
    "tsmc_vec_speedup": "ratio batched / single process",
    "tsmc_fast_vec_episodes_per_s": "the same batched, ProxOps-v2 (accuracy-budgeted stepping)",
    "mpc_replan_p50_ms": "ms, median whole MPC re-plan (horizon, cone program, Clarabel)",
    "mpc_replan_p99_ms": "ms, 99th percentile of the same",
    "mpc_solve_p50_ms": "ms, median Clarabel solve of a re-plan",
    "mpc_solve_p99_ms": "ms, 99th percentile of the same",
    "mpc_episodes_per_s": "randomised 600 s MPC episodes/s, single process (evaluate)",
    "yardstick_s_per_episode": "s per episode, fuel yardstick (Δv*, Δv_lower), uncached",
    "safety_filter_step_us": "µs per safety-filter call, compiled loop, 1.1-30 m closing in",
    "safety_filter_acted": "fraction of those calls where the filter changed the force",
    "env_safety_steps_per_s": "steps/s, single env, safety_filter=True, random actions",
    "vec_env_safety_steps_per_s": "env-steps/s, native vector env, N = 256, safety_filter=True",
    "safety_filter_env_cost": "ratio single-env steps/s without / with the filter (one run)",
    "safety_filter_vec_cost": "ratio vector-env steps/s without / with the filter (one run)",
}


def run_benchmarks(scenario_name: str = "paper_tf600", quick: bool = False) -> dict:
    """All figures of ``prox-env bench`` in one dict. ``quick``: about 20x fewer steps
    (a smoke run; the figures are then rougher)."""
    scenario = load_scenario(scenario_name)
    figures = {}
    figures.update(bench_integrator(scenario, numpy_steps=30, fast_steps=10_000) if quick
                   else bench_integrator(scenario))
    figures.update(bench_paper_run(scenario))
    from prox_env.baselines import make_controller  # the CLI layer may know the baselines
    for name in ("avftc", "tsmc"):
        figures.update(bench_paper_run(scenario, lambda n=name: make_controller(n, scenario),
                                       key=f"{name}_paper_run_s"))
    figures.update(bench_env(steps=1000, num_envs=16, vec_steps=20, pendulum_steps=1000)
                   if quick else bench_env())
    figures.update(bench_env_options(steps=1000) if quick else bench_env_options())
    for name in ("avftc", "tsmc"):
        figures.update(bench_episodes(name, single=2, batched=20) if quick
                       else bench_episodes(name))
    figures.update(bench_safety_filter(calls=2000, steps=300, num_envs=16, vec_steps=20)
                   if quick else bench_safety_filter())
    from prox_env.extras import available
    if available("clarabel") and available("scipy"):  # the [control] extra
        figures.update(bench_mpc(episodes=1, yardsticks=2) if quick else bench_mpc())
    else:
        import sys
        print("prox-env bench: the mpc_* and yardstick figures need the control extra: "
              "pip install 'prox_env[control]'", file=sys.stderr)
    return figures
