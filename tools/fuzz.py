"""Fuzzing the env, the vector env and the scenario loader (``make fuzz``).

    python tools/fuzz.py [--episodes N] [--seed S]

1. Vector-env episodes with random actions (uniform in [-3, 3], bang-bang at the limits,
   and occasional huge finite values), under random but valid randomisation ranges and
   control periods: no NaN, no observation outside the space, the reward terms summing
   exactly to the reward, a known status at every end.
2. Random scenario overrides (valid and invalid values of every numeric field): every
   accepted scenario simulates 60 s to a finite state (or stops with a validity status),
   every rejected one names its field.
3. Random campaign and sweep files (a valid file mutated: keys dropped, values replaced by
   values of other types, out-of-range numbers, strings, nested lists, alias bombs, huge
   numbers, unknown keys), written as YAML and loaded by ``load_campaign`` /
   ``load_sweep``: each is accepted (and then its plan is consistent), or refused with a
   ``ValueError`` whose one-line message names the file, within a time bound; any other
   exception, a multi-line message or a slow answer is a defect.

The test suite runs a small budget of each (tests/test_fuzz.py); ``make fuzz`` a large one.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

FIELDS = {  # dotted path -> a generator of raw values (valid and invalid)
    "follower.mass_nominal": "positive",
    "follower.mass_factor": "factor",
    "follower.inertia_factor": "factor",
    "leader.mass": "positive",
    "actuators.torque_max": "positive",
    "actuators.force_max": "positive",
    "disturbance.scale": "positive",
    "disturbance.phase": "any",
    "initial_relative.position": "vector",
    "initial_relative.velocity": "vector",
    "initial_relative.angular_velocity": "rate",
    "initial_relative.attitude_axis": "vector",
    "initial_relative.attitude_angle_deg": "angle",
    "leader.angular_velocity": "rate",
    "leader.attitude_rotvec": "vector",
    "integration.dt": "step",
    "target.position": "vector",
}


def _magnitude(rng):
    return float(10.0 ** rng.uniform(-12, 12))


def raw_value(rng, kind):
    """A random raw value of ``kind``, sometimes outside any valid range, sometimes not a
    number at all."""
    r = rng.random()
    if r < 0.04:
        bad = [float("nan"), float("inf"), "x", None, True, [1.0]]
        return bad[int(rng.integers(len(bad)))]
    if kind in ("vector", "rate"):
        scale = 10.0 ** rng.uniform(-6, 7 if kind == "vector" else 2)
        return (rng.standard_normal(3) * scale).tolist()
    if kind == "factor":
        return float(10.0 ** rng.uniform(-3, 3)) * (1 if rng.random() < 0.95 else -1)
    if kind == "angle":
        return float(rng.uniform(-30, 210))
    if kind == "step":
        return float(rng.choice([0.01, 0.05, 0.1, 0.2, 1e-5, 20.0]))
    if kind == "any":
        return float(rng.standard_normal() * 10.0 ** rng.uniform(0, 12))
    return _magnitude(rng) * (1 if rng.random() < 0.9 else -1)


def fuzz_scenarios(n: int, seed: int = 0, tf: float = 60.0) -> dict:
    """``n`` random override sets; returns counts. Raises AssertionError on a defect."""
    from prox_env.scenario.config import ConfigError, load_scenario
    from prox_env.task.sim import simulate

    rng = np.random.default_rng(seed)
    counts = {"accepted": 0, "rejected": 0, "validity_status": 0}
    for _ in range(n):
        keys = rng.choice(list(FIELDS), size=int(rng.integers(1, 4)), replace=False)
        overrides = {str(k): raw_value(rng, FIELDS[str(k)]) for k in keys}
        overrides["integration.tf"] = tf
        overrides["integration.control_period"] = overrides.get("integration.dt", 0.1)
        try:
            scenario = load_scenario("paper_tf600", overrides)
        except ConfigError as exc:
            msg = str(exc)
            assert any(k in msg for k in overrides) or "leader.orbit" in msg, (overrides, msg)
            counts["rejected"] += 1
            continue
        counts["accepted"] += 1
        traj = simulate(scenario)
        assert traj.status != "non_finite", (overrides, traj.status)
        last = np.concatenate([traj.follower_b[-1], traj.follower_xi[-1], traj.leader_b[-1]])
        assert np.all(np.isfinite(last)), overrides
        if traj.status != "time_limit":
            counts["validity_status"] += 1
    return counts


def fuzz_vector_env(episodes: int, seed: int = 0, num_envs: int = 16) -> dict:
    """About ``episodes`` vector-env episodes with random actions; returns counts."""
    import gymnasium as gym

    import prox_env  # noqa: F401
    from prox_env.task.scoring import REWARD_TERM_KEYS

    rng = np.random.default_rng(seed)
    done_episodes, steps, statuses = 0, 0, {}
    while done_episodes < episodes:
        period = float(rng.choice([0.5, 1.0, 2.0, 5.0]))
        ranges = {"position_offset_m": float(rng.uniform(0, 400)),
                  "inertia_factor": tuple(sorted(rng.uniform(0.3, 2.0, 2))),
                  "attitude_angle_deg": (0.0, 180.0)}
        venv = gym.make_vec("prox_env/ProxOps-v0", num_envs=num_envs,
                            vectorization_mode="vector_entry_point", control_period=period,
                            tf=120.0, randomization=ranges,
                            autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
        space = venv.single_observation_space
        obs, _ = venv.reset(seed=int(rng.integers(2**31)))
        for _ in range(int(120 / period) * 3):
            mode = rng.random()
            if mode < 0.6:
                actions = rng.uniform(-3, 3, (num_envs, 6))
            elif mode < 0.95:
                actions = np.sign(rng.standard_normal((num_envs, 6)))
            else:
                actions = rng.standard_normal((num_envs, 6)) * 1e30
            obs, rewards, terminated, truncated, infos = venv.step(actions)
            steps += num_envs
            assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
            assert all(space.contains(o) for o in obs.astype(np.float32))
            # rows that just ended report their last step in final_info (SAME_STEP)
            ended = terminated | truncated
            for src, rows in ((infos, ~ended), (infos.get("final_info", {}), ended)):
                if rows.any():
                    total = 0.0
                    for k in REWARD_TERM_KEYS:  # summed in the env's order
                        total = total + np.asarray(src[k])[rows]
                    np.testing.assert_array_equal(total, rewards[rows])
            if ended.any():
                for s in infos["final_info"]["status"][ended]:
                    statuses[s] = statuses.get(s, 0) + 1
                done_episodes += int(ended.sum())
        venv.close()
    return {"episodes": done_episodes, "env_steps": steps, "statuses": statuses}


VALID_CAMPAIGN = {"name": "fz", "task": "prox_env/ProxOps-v0", "env_kwargs": {"tf": 20.0},
                  "policies": ["zero", "avftc"], "grid": {"disturbance.scale": [0.0, 1.0],
                                                          "control_period": [1.0, 2.0]},
                  "episodes": 3, "chunk_episodes": 2, "seed": 5}
VALID_SWEEP = {"name": "fz", "kind": "controller", "policy": "avftc",
               "task": "prox_env/ProxOps-v0", "episodes": 2, "seed": 2_000_000, "trials": 3,
               "scenario": "paper_tf600",
               "space": {"controllers.avftc.rho": {"low": 10.0, "high": 100.0, "log": True},
                         "controllers.avftc.p": {"low": 0.01, "high": 0.03, "broadcast": 6}},
               "objective": {"minimize": "delta_v_mps", "subject_to": {"success_rate": 0.5}}}
#: Seconds one file may take to be accepted or refused (a bound, not a benchmark: a file
#: of a few hundred bytes must never take minutes).
LOAD_TIME_BOUND_S = 20.0


def _hostile_value(rng):
    """A value of a random kind, often of the wrong type for wherever it lands."""
    kinds = [lambda: None, lambda: True, lambda: int(rng.integers(-10**6, 10**6)),
             lambda: int(10 ** rng.uniform(0, 30)), lambda: float(rng.standard_normal() * 1e3),
             lambda: float("nan"), lambda: float("inf"), lambda: -1, lambda: 0, lambda: "",
             lambda: "avftc", lambda: "../../x", lambda: "x" * int(rng.integers(1, 500)),
             lambda: [], lambda: {}, lambda: [1, 2, 3], lambda: {"a": [1, {"b": None}]},
             lambda: [[[[[1]]]]], lambda: ["zero", "zero"], lambda: {"low": 1, "high": 0},
             lambda: {"choices": []}, lambda: {"minimize": "nope"}]
    return kinds[int(rng.integers(len(kinds)))]()


def _mutate(rng, data):
    """A copy of ``data`` with 1-3 mutations at random paths."""
    import copy
    data = copy.deepcopy(data)
    for _ in range(int(rng.integers(1, 4))):
        node, key = data, None
        while True:  # walk down to a random place
            keys = list(node) if isinstance(node, dict) else list(range(len(node))) \
                if isinstance(node, list) else []
            if not keys:
                break
            key = keys[int(rng.integers(len(keys)))]
            if rng.random() < 0.5 or not isinstance(node[key], (dict, list)) or not node[key]:
                break
            node = node[key]
        if key is None:
            continue
        r = rng.random()
        if r < 0.15 and isinstance(node, dict):
            del node[key]
        elif r < 0.25 and isinstance(node, dict):
            node[f"unknown_{int(rng.integers(100))}"] = _hostile_value(rng)
        else:
            node[key] = _hostile_value(rng)
    return data


def _bomb_text(rng) -> str:
    levels = int(rng.integers(3, 10))
    items = ['&a0 ["lol"]'] + [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]"
                               for i in range(1, levels + 1)]
    return "[" + ", ".join(items) + "]"


def fuzz_files(n: int, seed: int = 0, kind: str = "campaign") -> dict:
    """``n`` mutated campaign (or sweep) files loaded; returns counts. Raises
    AssertionError on a defect (module docstring, item 3)."""
    import tempfile
    from pathlib import Path

    import yaml

    from prox_env.agents.campaign import load_campaign, plan
    from prox_env.agents.tune import load_sweep
    rng = np.random.default_rng(seed)
    valid = VALID_CAMPAIGN if kind == "campaign" else VALID_SWEEP
    load = load_campaign if kind == "campaign" else load_sweep
    counts = {"accepted": 0, "refused": 0, "slowest_s": 0.0}
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"{kind}.yaml"
        for i in range(n):
            data = _mutate(rng, valid)
            text = yaml.safe_dump(data, sort_keys=False)
            if rng.random() < 0.05:  # an alias bomb under a random top-level key
                key = list(valid)[int(rng.integers(len(valid)))]
                text = "\n".join(l for l in text.splitlines()
                                 if not l.startswith(f"{key}:")) + f"\n{key}: {_bomb_text(rng)}\n"
            path.write_text(text)
            t0 = time.perf_counter()
            try:
                loaded = load(path)
            except ValueError as exc:
                msg = str(exc)
                assert "\n" not in msg and len(msg) < 2000, (i, text, msg)
                assert str(path) in msg or path.name in msg, (i, text, msg)
                counts["refused"] += 1
            else:
                counts["accepted"] += 1
                if kind == "campaign":
                    chunks = plan(loaded)
                    assert sum(c.stop - c.start for c in chunks) == \
                        loaded.episodes * len(loaded.cells()) * len(loaded.policies)
            wall = time.perf_counter() - t0
            counts["slowest_s"] = max(counts["slowest_s"], round(wall, 3))
            assert wall < LOAD_TIME_BOUND_S, (i, text, wall)
    return counts


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=8000)
    parser.add_argument("--scenarios", type=int, default=2000)
    parser.add_argument("--files", type=int, default=1000,
                        help="mutated campaign files and as many sweep files")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    print("vector env:", fuzz_vector_env(args.episodes, args.seed))
    print("scenarios:", fuzz_scenarios(args.scenarios, args.seed))
    print("campaign files:", fuzz_files(args.files, args.seed, "campaign"))
    print("sweep files:", fuzz_files(args.files, args.seed, "sweep"))
    print(f"fuzz passed in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
