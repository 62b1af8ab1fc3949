"""Where the time of one env step goes: Python, the kernel (integration, relative state and
observation, reward), the info and observation copies; plus a cProfile of a stepping loop.

Usage (from the repository root)::

    python tools/step_profile.py [--cpu] [--vector] [ENV_ID ...]   # default: ProxOps-v0 and -v2

``--cpu`` times by the process's CPU time instead of the wall clock (for a shared,
loaded machine: what other processes take is then not counted). ``--vector`` adds the
native vector env of each id at N = 256 (what ``prox-env bench``'s ``vec_env*`` figures
time): one reset of every row (threaded, serial loop, and the row path that reset options
take; with a cProfile of each), the batch kernel alone threaded and serial (per row), and
the Python side of its ``step``; under ``--cpu`` the threaded kernel's figure is the CPU
time of both threads (its excess over the serial one is the threads' overhead).

Each figure is the best of several repeats (µs per step), random actions drawn in advance,
the episode reset when it ends, as ``prox-env bench`` steps. Python parts are timed by
calling the same pieces the env's ``step`` calls; the kernel's parts by compiled loops
over the same state (restored every iteration, so every step is a step from the same
episode state). Works on any commit of the flat-array kernel: without the episode
buffer (``kernel.transition_buffer``) it times ``kernel.transition`` with the env's arrays.
"""

from __future__ import annotations

import cProfile
import io
import pstats
import sys
import time
import timeit

import gymnasium as gym
import numba
import numpy as np
from numba import njit

import prox_env  # noqa: F401  (registers the ids)
from prox_env.envs import env_setup
from prox_env.physics import dynamics
from prox_env.task import kernel
from prox_env.task.kernel import (C_LIMITS, C_RW, O_ANGVEL_ERR, O_ATT_ERR, O_POS_ERR, O_VEL_ERR,
                                  RW_SIZE)
from prox_env.task.scoring import effort_increment, policy_terms, reward_terms

STEPS = 20_000
REPEATS = 7
TIMER = time.perf_counter


def _best(fn, n, repeats=REPEATS):
    """Best time of ``fn()`` over repeats, per unit of ``n`` (µs)."""
    return min(timeit.repeat(fn, number=1, repeat=repeats, timer=TIMER)) / n * 1e6


@njit
def _loop_transition(x0, acc0, x, acc, k, action, p, cfg, obs, out, n):
    s = 0
    for _ in range(n):
        x[:] = x0
        acc[:] = acc0
        s += kernel.transition(x, k, action, p, cfg, acc, obs, out)
    return s


@njit
def _loop_restore(x0, acc0, x, acc, n):
    for _ in range(n):
        x[:] = x0
        acc[:] = acc0


@njit
def _loop_integrate(x0, x, t0, u, p, cfg, n):
    """The period's integration alone: the segment of the kernel (or, on a kernel
    without it, the fixed-step loop of truth_step)."""
    work = np.empty((dynamics.WORK_ROWS + 1, x.shape[0]))
    h = cfg[kernel.C_DT]
    m = int(cfg[kernel.C_N_SUB])
    for _ in range(n):
        x[:] = x0
        if HAS_SEGMENT:
            kernel.hold_segment(x, t0, h, m, u, p, cfg, 1e30, work)
        else:
            for j in range(m):
                dynamics.truth_step(x, t0 + j * h, h, u, p, work)


@njit
def _loop_observe(x, p, cfg, acc0, acc, obs, out, n):
    s = 0.0
    w = np.empty(256)
    for _ in range(n):
        acc[:] = acc0
        if OBSERVE_ARGS == 9:  # with the control instant k1 (navigation errors)
            a, b = kernel._observe_state(x, 1.0, 1, p, cfg, acc, obs, out, w)
        elif OBSERVE_ARGS == 8:
            a, b = kernel._observe_state(x, 1.0, p, cfg, acc, obs, out, w)
        else:
            a, b = kernel._observe_state(x, 1.0, p, cfg, acc, obs, out)
        s += a
    return s


@njit
def _loop_reward(out, cfg, u, n):
    limits = cfg[C_LIMITS:C_LIMITS + 6]
    rw = cfg[C_RW:C_RW + RW_SIZE]
    s = 0.0
    for _ in range(n):
        r = reward_terms(out[O_POS_ERR], out[O_ATT_ERR], out[O_VEL_ERR], out[O_ANGVEL_ERR],
                         u, limits, 1.0, rw)
        q = policy_terms(u, u, u, limits, 1.0, rw)
        d = effort_increment(u, 60.0, 1.0)
        s += r[0] + q[0] + d[0]
    return s


HAS_SEGMENT = hasattr(kernel, "hold_segment")
#: The kernel's _observe_state signature on this commit: 7 arguments (no scratch), 8 (with
#: the scratch w), 9 (with the control instant k1 too, since the navigation errors).
OBSERVE_ARGS = kernel._observe_state.py_func.__code__.co_argcount
HAS_BUFFER = hasattr(kernel, "transition_buffer")
#: The env's kernel call returns (status, t, reward) since issue 21's second round.
HAS_STEP_BUFFER = hasattr(kernel, "step_buffer")


def profile(env_id: str) -> dict:
    """The per-part figures of one env step of ``env_id`` (µs), printed and returned."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (STEPS, 6)).astype(np.float32)
    wrapped = gym.make(env_id)
    env = wrapped.unwrapped

    def loop(e):
        e.reset(seed=0)
        for a in actions:
            _, _, terminated, truncated, _ = e.step(a)
            if terminated or truncated:
                e.reset()

    loop(wrapped)
    fig = {"gym.make step": _best(lambda: loop(wrapped), STEPS),
           "unwrapped step": _best(lambda: loop(env), STEPS)}
    # the kernel from a mid-episode state
    env.reset(seed=0)
    for a in actions[:100]:
        env.step(a)
    a = actions[100]
    a64 = a.astype(np.float64)
    x0, acc0 = env._x.copy(), env._acc.copy()
    x, acc = x0.copy(), acc0.copy()
    p, out = env._p.copy(), env._out.copy()
    cfg = np.array(env.setup.cfg)
    obs = np.zeros(env._obs.shape[0], dtype=env._obs.dtype)
    k = env.control_step
    n = 20_000
    for fn, args in ((_loop_transition, (x0, acc0, x, acc, k, a, p, cfg, obs, out, 2)),
                     (_loop_restore, (x0, acc0, x, acc, 2)),
                     (_loop_integrate, (x0, x, float(k), a64 * env.setup.limits, p, cfg, 2)),
                     (_loop_observe, (x0, p, cfg, acc0, acc, obs, out, 2)),
                     (_loop_reward, (out, cfg, a64, 2))):
        fn(*args)
    restore = _best(lambda: _loop_restore(x0, acc0, x, acc, n), n)
    fig["kernel: transition (compiled loop)"] = _best(
        lambda: _loop_transition(x0, acc0, x, acc, k, a, p, cfg, obs, out, n), n) - restore
    fig["kernel: integration of the period"] = _best(
        lambda: _loop_integrate(x0, x, float(k), a64 * env.setup.limits, p, cfg, n), n) - restore
    fig["kernel: relative state, errors, observation, law"] = _best(
        lambda: _loop_observe(x0, p, cfg, acc0, acc, obs, out, n), n) - restore
    fig["kernel: reward terms and effort"] = _best(lambda: _loop_reward(out, cfg, a64, n), n)
    fig["kernel: the rest (action path, checks, record)"] = (
        fig["kernel: transition (compiled loop)"] - fig["kernel: integration of the period"]
        - fig["kernel: relative state, errors, observation, law"]
        - fig["kernel: reward terms and effort"])
    # the Python pieces of env.step
    m = 100_000
    fig["python: action check (as_action)"] = _best(
        lambda: [env_setup.as_action(a, (6,)) for _ in range(m)], m, 5)
    if HAS_BUFFER:
        buf = env._buf.copy()
        kernel_call = kernel.step_buffer if HAS_STEP_BUFFER else kernel.transition_buffer
        kernel_call(buf, k, a)

        def call():
            for _ in range(m):
                buf[:] = env._buf
                kernel_call(buf, k, a)

        def restore_only():
            for _ in range(m):
                buf[:] = env._buf
    else:
        cfg_ro = env._cfg
        def call():
            for _ in range(m):
                x[:] = x0
                acc[:] = acc0
                kernel.transition(x, k, a, p, cfg_ro, acc, obs, out)

        def restore_only():
            for _ in range(m):
                x[:] = x0
                acc[:] = acc0
    fig["python: kernel call (dispatch + kernel)"] = _best(call, m, 5) - _best(restore_only, m, 5)
    fig["python: dispatch alone"] = (fig["python: kernel call (dispatch + kernel)"]
                                     - fig["kernel: transition (compiled loop)"])
    o = env._out.tolist()
    fig["python: full info (record.tolist + step_info)"] = _best(
        lambda: [env_setup.step_info(env._out.tolist(), 0) for _ in range(m)], m, 5)
    fig["python: lean info"] = _best(lambda: [{"status": "running", "t": o[0]} for _ in range(m)],
                                     m, 5)
    ob = env._obs
    fig["python: observation copy"] = _best(
        lambda: [ob.astype(np.float32) for _ in range(m)], m, 5)
    fig["wrappers (gym.make - unwrapped)"] = fig["gym.make step"] - fig["unwrapped step"]
    clock = "CPU time" if TIMER is time.process_time else "wall clock"
    print(f"\n{env_id}: µs per step (best of {REPEATS}, {clock})")
    for key, value in fig.items():
        print(f"  {key:52s} {value:7.3f}")
    pr = cProfile.Profile()
    pr.enable()
    loop(wrapped)
    pr.disable()
    s = io.StringIO()
    pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(8)
    lines = [ln for ln in s.getvalue().splitlines() if ln.strip()]
    print("  cProfile (tottime):")
    for ln in lines[2:14]:
        print("   ", ln[:150])
    return fig


def profile_vector(env_id: str, num_envs: int = 256, repeats: int = 30) -> dict:
    """Where the time of one native vector env step of ``env_id`` goes (µs per vector
    step of ``num_envs`` rows), and its reset's: printed and returned. The kernel is
    timed from the same mid-episode rows every repeat (restored, the restore's time
    subtracted), so the threaded and serial figures time the same work."""
    rng = np.random.default_rng(2_000_001)

    def make(parallel):
        v = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                         parallel=parallel)
        v.reset(seed=0)
        return v

    threaded, serial = make(True), make(False)
    a = rng.uniform(-1, 1, (num_envs, 6)).astype(np.float32)
    for v in (threaded, serial):
        for _ in range(5):
            v.step(a)
    u = serial.unwrapped
    names = ("_xs", "_ks", "_accs", "_obs", "_outs", "_status")
    saved = {name: getattr(u, name).copy() for name in names}
    active = np.ones(num_envs, dtype=bool)

    def restore(w=u):
        for name in names:
            getattr(w, name)[...] = saved[name]
        w._needs_reset[:] = False

    def batch(fn):
        restore()
        fn(u._xs, u._ks, a, u._ps, u._cfg, u._accs, u._obs, u._outs, active, u._status)

    def step(v):
        restore(v.unwrapped)
        v.step(a)

    def best(fn, n=repeats):
        return min(timeit.repeat(fn, number=1, repeat=n, timer=TIMER)) * 1e6

    batch(kernel.transition_batch_parallel)
    batch(kernel.transition_batch_serial)
    fig = {"reset of every row, threads": best(lambda: threaded.reset(seed=0)),
           "reset of every row, serial loop": best(lambda: serial.reset(seed=0))}
    batched = serial.unwrapped._batched
    serial.unwrapped._batched = False  # the row path (reset options, pinned conditions)
    fig["reset of every row, row path"] = best(lambda: serial.reset(seed=0), max(3, repeats // 5))
    serial.unwrapped._batched = batched
    for v in (threaded, serial):  # back to stepping state after the resets
        v.reset(seed=0)
        v.step(a)
    rest = best(restore)
    fig["kernel, threads (transition_batch_parallel)"] = best(
        lambda: batch(kernel.transition_batch_parallel)) - rest
    fig["kernel, serial loop (transition_batch_serial)"] = best(
        lambda: batch(kernel.transition_batch_serial)) - rest
    fig["step, threads"] = best(lambda: step(threaded)) - rest
    fig["step, serial loop"] = best(lambda: step(serial)) - rest
    fig["python side of step (serial step - serial kernel)"] = (
        fig["step, serial loop"] - fig["kernel, serial loop (transition_batch_serial)"])
    clock = "CPU time" if TIMER is time.process_time else "wall clock"
    print(f"\n{env_id}, native vector env, N = {num_envs}: µs (best of {repeats}, {clock}; "
          f"numba threads: {numba.get_num_threads()})")
    for key, value in fig.items():
        print(f"  {key:52s} ({value / num_envs:6.3f} per row) {value:9.1f}")
    for label, path_batched, n in (("batched", batched, 20), ("row path", False, 3)):
        serial.unwrapped._batched = path_batched
        pr = cProfile.Profile()
        pr.enable()
        for _ in range(n):
            serial.reset(seed=0)
        pr.disable()
        s = io.StringIO()
        pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(8)
        lines = [ln for ln in s.getvalue().splitlines() if ln.strip()]
        print(f"  cProfile of {n} resets of every row, serial loop, {label} (tottime):")
        for ln in lines[2:14]:
            print("   ", ln[:150])
    serial.unwrapped._batched = batched
    threaded.close()
    serial.close()
    return fig


if __name__ == "__main__":
    args = sys.argv[1:]
    if "--cpu" in args:
        args.remove("--cpu")
        TIMER = time.process_time
    vector = "--vector" in args
    if vector:
        args.remove("--vector")
    for env_id in args or ("prox_env/ProxOps-v0", "prox_env/ProxOps-v2"):
        profile(env_id)
        if vector:
            profile_vector(env_id)
