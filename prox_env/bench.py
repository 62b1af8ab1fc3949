"""Speed figures printed by ``prox-env bench`` (measured, never asserted in tests).

Each ``bench_*`` function returns a dict of figures under the public JSON keys;
timings take the best of a few repeats to damp machine noise.
"""

from __future__ import annotations

import time

import numpy as np

from .config import Scenario, load_scenario
from .dynamics import propagate
from .model import initial_state, pack_params
from .reference import propagate_ref
from .sim import simulate


def _best_time(fn, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_integrator(scenario: Scenario, *, numpy_steps: int = 300,
                     fast_steps: int = 200_000) -> dict:
    """Microseconds per RK4 step of the two-body system: plain-numpy reference vs
    the compiled kernel looped in compiled code."""
    x0 = initial_state(scenario)
    p = pack_params(scenario)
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
    """Wall time of one full paper run through :func:`~prox_env.sim.simulate`."""
    make = controller_factory or (lambda: None)
    simulate(scenario, make())  # warm-up: JIT caches, imports
    return {key: _best_time(lambda: simulate(scenario, make()), 2)}


BENCH_UNITS = {
    "rk4_step_us_numpy": "µs per RK4 step, plain-numpy reference",
    "rk4_step_us_fast": "µs per RK4 step, compiled fast path",
    "rk4_speedup": "ratio numpy / fast",
    "paper_run_s": "s wall time, 600 s paper run, zero control (6000 control steps)",
    "avftc_paper_run_s": "s wall time, 600 s paper run with AVFTC",
    "tsmc_paper_run_s": "s wall time, 600 s paper run with TSMC",
}


def run_benchmarks(scenario_name: str = "paper_tf600") -> dict:
    """All figures of ``prox-env bench`` in one dict."""
    scenario = load_scenario(scenario_name)
    figures = {}
    figures.update(bench_integrator(scenario))
    figures.update(bench_paper_run(scenario))
    from baselines import make_controller
    for name in ("avftc", "tsmc"):
        figures.update(bench_paper_run(scenario, lambda n=name: make_controller(n, scenario),
                                       key=f"{name}_paper_run_s"))
    return figures
