"""Convert the shipped agents (agents/models/<name>/) to the policy format and prove the
conversion exact.

    python tools/convert_models.py [NAME ...] [--observations N] [--drop-pkl]

For each agent folder: the ORIGINAL is loaded as before this format existed, with
pickles (``ALGO.load(model.zip)`` and ``pickle.load(vecnormalize.pkl)``; these are the
project's own files); the folder gets ``policy.safetensors``, ``policy.json`` and
``vecnormalize.json`` (agents/serialization.py), which are then loaded back through
``prox_env.agents.policies.load_model`` -- no pickle -- and compared with the original:

* actions on N observations (half recorded along episodes of the agent's own env with
  seeds 2,000,000+, half random normal x 50 around them): max |action difference| must
  be exactly 0;
* the paper case (``ProxOpsPaper-v0``, seed 0) flown by both: every summary value must
  be identical (the leaderboard's paper-case row).

It prints one line per agent and exits 1 if any difference is not zero. After a
successful conversion ``--drop-pkl`` removes ``vecnormalize.pkl`` from the folder (what
ships is then plain data; ``model.zip`` stays for fine-tuning, read without unpickling).
"""

from __future__ import annotations

import argparse
import pickle
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def _original(folder: Path, algo: str):
    from prox_env.agents.config import algo_class
    model = algo_class(algo).load(str(folder / "model.zip"), device="cpu")
    stats = None
    if (folder / "vecnormalize.pkl").is_file():
        with open(folder / "vecnormalize.pkl", "rb") as fh:
            stats = pickle.load(fh)  # noqa: S301 (the project's own shipped file)
    return model, stats


def _observations(spec: str, n: int) -> np.ndarray:
    from prox_env.agents.evaluate import RANDOM_ENV, make_policy_env
    from prox_env.agents.policies import resolve_policy
    env = make_policy_env(resolve_policy(spec), RANDOM_ENV)
    rng = np.random.default_rng(2_000_000)
    rows = []
    seed = 2_000_000
    while len(rows) < n // 2:
        obs, _ = env.reset(seed=seed)
        seed += 1
        for _ in range(100):
            rows.append(np.asarray(obs, dtype=np.float32))
            obs, _, term, trunc, _ = env.step(env.action_space.sample())
            if term or trunc or len(rows) >= n // 2:
                break
    env.close()
    recorded = np.stack(rows)
    noisy = recorded + rng.standard_normal(recorded.shape).astype(np.float32) * 50.0
    return np.concatenate([recorded, noisy]).astype(np.float32)


def _summary(spec_or_policy, policy, env_id):
    from prox_env.agents.evaluate import make_policy_env, run_episode, summarise
    from prox_env.agents.policies import resolve_policy
    env = make_policy_env(resolve_policy(spec_or_policy), env_id)
    result = run_episode(env, policy, 0)
    env.close()
    return summarise([result])


def convert(name: str, n_obs: int, drop_pkl: bool) -> bool:
    """Convert one shipped agent; returns whether it is exact."""
    from prox_env.agents.evaluate import PAPER_ENV
    from prox_env.agents.policies import SB3Policy, SHIPPED_MODELS, load_model, saved_algo
    from prox_env.agents.serialization import save_policy, save_stats
    folder = SHIPPED_MODELS / name
    algo = saved_algo(folder / "model.zip")
    model, stats = _original(folder, algo)
    if stats is not None:
        save_stats(stats, folder / "vecnormalize.json")
    save_policy(model, folder, algo=algo,
                normalization="vecnormalize.json" if stats is not None else None)
    safe_model, safe_stats = load_model(algo, folder)
    obs = _observations(name, n_obs)
    original = SB3Policy(model, stats)
    converted = SB3Policy(safe_model, safe_stats)
    a0 = original.predict(obs)[0]
    a1 = converted.predict(obs)[0]
    max_diff = float(np.max(np.abs(np.asarray(a0, np.float64) - np.asarray(a1, np.float64))))
    s0 = _summary(name, original, PAPER_ENV)
    s1 = _summary(name, converted, PAPER_ENV)
    same_row = s0 == s1
    print(f"{name:<10} {algo:<4} {len(obs)} observations: max |Δaction| = {max_diff:g}; "
          f"paper case {'identical' if same_row else 'DIFFERS'} (pos_err_m {s0['pos_err_m']:.6g}, "
          f"att_err_deg {s0['att_err_deg']:.6g}, delta_v_mps {s0['delta_v_mps']:.6g}, "
          f"return {s0['return_mean']:.6g})")
    ok = max_diff == 0.0 and same_row
    if ok and drop_pkl and (folder / "vecnormalize.pkl").is_file():
        (folder / "vecnormalize.pkl").unlink()
    return ok


def main(argv=None) -> int:
    """Convert the named (default: every) shipped agent; exit 1 on any difference."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*")
    parser.add_argument("--observations", type=int, default=400)
    parser.add_argument("--drop-pkl", action="store_true",
                        help="remove vecnormalize.pkl once the conversion is exact")
    args = parser.parse_args(argv)
    from prox_env.agents.policies import SHIPPED_MODELS
    names = args.names or sorted(d.name for d in SHIPPED_MODELS.iterdir()
                                 if (d / "model.zip").is_file())
    ok = all([convert(name, args.observations, args.drop_pkl) for name in names])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
