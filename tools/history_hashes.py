"""SHA-256 of full time histories: the bit-for-bit check of a refactor.

Usage (from the repository root)::

    python tools/history_hashes.py                      # print {name: sha256} as JSON
    python tools/history_hashes.py --out before.json    # ... and write it
    python tools/history_hashes.py --compare before.json    # exit 1 naming any that differ

Run it on the commit before a change (``--out``) and after it (``--compare``): a change
that claims "no physics or numerics change" must leave every hash identical. What is
hashed (every float by its 8 bytes, so -0.0, NaN payloads and the last bit count):

* ``paper/<controller>_<scenario>``: the six paper runs (AVFTC and TSMC on
  ``paper_tf300``/``paper_tf600``/``paper_tf1800``) through ``simulate``: every array of
  the ``Trajectory`` (R, b, xi of both bodies, eta_tilde, xi_tilde, u_cmd, u_applied),
  every diagnostic, the metrics, the status and the saturation summary;
* ``env/<id>``: 3 episodes of uniformly random, seeded actions on every registered
  ``prox_env/`` id (read from Gymnasium's registry, so a new id is hashed at once):
  the reset observation, then each step's observation, reward, terminated, truncated,
  ``info["u_applied"]`` and (where present) ``info["metrics"]``;
* ``vector/<id>``: the native vector env (``gymnasium.make_vec(...,
  vectorization_mode="vector_entry_point")``, 8 envs, 50 steps of seeded random actions)
  of ``ProxOps-v0`` and ``ProxOpsResidual-v1``: observations, rewards, terminations,
  truncations, ``u_applied`` and ``metrics`` (with their masks);
* ``campaign/tiny``: ``prox-env campaign`` on a tiny campaign written to a temporary
  folder (4 policies x 2 cells x 2 episodes of 60 s): the sorted rows of
  ``episodes.csv`` and ``summary.csv``;
* ``reproduce/results``: ``prox-env reproduce --no-figures``: ``results.json`` without
  its wall-clock times and file paths.

The two command-line runs go in subprocesses started first, so they overlap the
in-process work. Seeds are in the analysis range (2,000,000+). The module paths it
imports are looked up under the env library's folders first and under the flat names
it had before them, so the same script hashes any commit on either side of that move.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import json
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: Seed base of everything drawn here (the "own analysis" range of the seed policy).
SEED = 2_000_000
VECTOR_IDS = ("ProxOps-v0", "ProxOpsResidual-v1")
EPISODES_PER_ID = 3
VECTOR_ENVS, VECTOR_STEPS = 8, 50
PAPER_CONTROLLERS = ("avftc", "tsmc")
PAPER_SCENARIOS = ("paper_tf300", "paper_tf600", "paper_tf1800")
#: The tiny campaign (its own seed; 60 s episodes keep it a few seconds).
CAMPAIGN_YAML = f"""\
name: hashcheck
task: prox_env/ProxOps-v0
policies: [avftc, tsmc, zero, random]
grid:
  disturbance.scale: [0.0, 3.0]
episodes: 2
seed: {SEED}
env_kwargs:
  tf: 60.0
"""
#: Keys of reproduce's results.json that are not results (wall-clock times, paths).
REPRODUCE_DROP = ("wall_time_s", "files")


def _module(*names: str):
    """The first of ``names`` that imports (the folder path, then the flat one)."""
    for name in names:
        try:
            return importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name is None or not name.startswith(exc.name):
                raise  # a missing dependency, not a missing module path
    raise ModuleNotFoundError(f"none of {names} imports")


class Digest:
    """A SHA-256 over a canonical byte encoding of nested values (type-tagged)."""

    def __init__(self):
        self._h = hashlib.sha256()

    def update(self, value) -> None:
        """Feed ``value``: arrays by dtype, shape and bytes; floats by their 8 bytes;
        dicts in sorted-key order; lists and tuples in order."""
        h = self._h
        if isinstance(value, dict):
            h.update(b"{%d" % len(value))
            for key in sorted(value, key=str):
                self.update(str(key))
                self.update(value[key])
            h.update(b"}")
        elif isinstance(value, (list, tuple)):
            h.update(b"[%d" % len(value))
            for item in value:
                self.update(item)
            h.update(b"]")
        elif isinstance(value, str):
            data = value.encode()
            h.update(b"s%d:" % len(data) + data)
        elif value is None:
            h.update(b"N")
        elif isinstance(value, (bool, np.bool_)):
            h.update(b"b1" if value else b"b0")
        elif isinstance(value, (int, np.integer)):
            h.update(b"i%d;" % int(value))
        elif isinstance(value, (float, np.floating)) and np.ndim(value) == 0:
            h.update(b"f" + struct.pack("<d", float(value)))
        else:
            arr = np.ascontiguousarray(value)
            h.update(f"a{arr.dtype.str}{arr.shape}".encode() + arr.tobytes())

    def hexdigest(self) -> str:
        """The SHA-256 of everything fed so far."""
        return self._h.hexdigest()


def _digest(*values) -> str:
    d = Digest()
    for v in values:
        d.update(v)
    return d.hexdigest()


# --------------------------------------------------------------------------------------
# in-process histories
# --------------------------------------------------------------------------------------


def paper_runs() -> dict[str, str]:
    """The six paper runs through ``simulate``."""
    config = _module("prox_env.scenario.config", "prox_env.config")
    sim = _module("prox_env.task.sim", "prox_env.sim")
    from prox_env.baselines import make_controller
    out = {}
    for scenario_name in PAPER_SCENARIOS:
        for controller_name in PAPER_CONTROLLERS:
            scenario = config.load_scenario(scenario_name)
            traj = sim.simulate(scenario, make_controller(controller_name, scenario))
            arrays = {k: getattr(traj, k) for k in traj.ARRAY_KEYS}
            out[f"paper/{controller_name}_{scenario_name}"] = _digest(
                arrays, traj.diagnostics, traj.metrics, traj.status, traj.saturation)
    return out


def _uniform(rng, space, shape=()):
    return rng.uniform(space.low, space.high, size=shape + space.shape).astype(space.dtype)


def registered_ids() -> list[str]:
    """Every id registered under the ``prox_env/`` namespace, without it, sorted."""
    import gymnasium as gym

    import prox_env  # noqa: F401  (registers the ids)
    return sorted(k.removeprefix("prox_env/") for k in gym.registry if k.startswith("prox_env/"))


def env_episodes() -> dict[str, str]:
    """Three random-action episodes on each registered id."""
    import gymnasium as gym

    out = {}
    for env_id in registered_ids():
        env = gym.make(f"prox_env/{env_id}")
        d = Digest()
        for episode in range(EPISODES_PER_ID):
            rng = np.random.default_rng(SEED + episode)
            obs, _ = env.reset(seed=SEED + episode)
            d.update(obs)
            while True:
                obs, reward, terminated, truncated, info = env.step(
                    _uniform(rng, env.action_space))
                # a lean info (v2) holds status and t while running: the full one
                full = info if "u_applied" in info else env.unwrapped.step_info()
                d.update([obs, reward, terminated, truncated, full["u_applied"],
                          info.get("metrics")])
                if terminated or truncated:
                    break
        env.close()
        out[f"env/{env_id}"] = d.hexdigest()
    return out


def vector_batches() -> dict[str, str]:
    """A native vector env batch of each of ``VECTOR_IDS``."""
    import gymnasium as gym

    import prox_env  # noqa: F401
    out = {}
    for env_id in VECTOR_IDS:
        venv = gym.make_vec(f"prox_env/{env_id}", num_envs=VECTOR_ENVS,
                            vectorization_mode="vector_entry_point")
        rng = np.random.default_rng(SEED + 100)
        d = Digest()
        obs, _ = venv.reset(seed=SEED + 100)
        d.update(obs)
        for _ in range(VECTOR_STEPS):
            obs, reward, terminated, truncated, info = venv.step(
                _uniform(rng, venv.single_action_space, (VECTOR_ENVS,)))
            d.update([obs, reward, terminated, truncated,
                      {k: info[k] for k in ("u_applied", "_u_applied", "metrics", "_metrics")
                       if k in info}])
        venv.close()
        out[f"vector/{env_id}"] = d.hexdigest()
    return out


# --------------------------------------------------------------------------------------
# the command line, in subprocesses
# --------------------------------------------------------------------------------------


def _cli(args, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "prox_env.cli", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(proc: subprocess.Popen, what: str) -> None:
    stdout, stderr = proc.communicate()
    if proc.returncode != 0:
        raise RuntimeError(f"{what} failed (exit {proc.returncode}): {stderr.strip()[-2000:]}")


def _sorted_lines(path: Path) -> list[str]:
    lines = path.read_text().splitlines()
    return lines[:1] + sorted(lines[1:])  # header, then rows in a fixed order


def start_cli_runs(work: Path) -> dict[str, subprocess.Popen]:
    """Start the tiny campaign and the reproduction in ``work``."""
    (work / "tiny.yaml").write_text(CAMPAIGN_YAML)
    return {
        "campaign": _cli(["campaign", "tiny.yaml", "--out", "camp", "--no-progress",
                          "--no-plots"], work),
        "reproduce": _cli(["reproduce", "--no-figures", "--no-progress", "--out", "rep"], work),
    }


def finish_cli_runs(work: Path, procs: dict[str, subprocess.Popen]) -> dict[str, str]:
    """Wait for the runs of :func:`start_cli_runs` and hash their results."""
    _finish(procs["campaign"], "prox-env campaign")
    _finish(procs["reproduce"], "prox-env reproduce")
    camp = work / "camp"
    results = json.loads((work / "rep" / "results.json").read_text())

    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k not in REPRODUCE_DROP}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x

    return {"campaign/tiny": _digest(_sorted_lines(camp / "episodes.csv"),
                                     _sorted_lines(camp / "summary.csv")),
            "reproduce/results": _digest(strip(results))}


def all_hashes() -> dict[str, str]:
    """Every hash, by name."""
    with tempfile.TemporaryDirectory(prefix="history_hashes_") as tmp:
        work = Path(tmp)
        procs = start_cli_runs(work)
        try:
            out = {**paper_runs(), **env_episodes(), **vector_batches()}
        except BaseException:
            for p in procs.values():
                p.kill()
                p.communicate()
            raise
        out.update(finish_cli_runs(work, procs))
    return dict(sorted(out.items()))


def main(argv=None) -> int:
    """Print the hashes; ``--out`` writes them, ``--compare`` checks them."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, help="write the hashes to this JSON file "
                    "(refused if it exists)")
    ap.add_argument("--compare", type=Path, help="compare with this JSON file: exit 1 "
                    "naming each hash that differs or that this run no longer computes "
                    "(a name new in this run, e.g. a new env id, is listed, not a failure)")
    args = ap.parse_args(argv)
    if args.out is not None and args.out.exists():
        print(f"history_hashes: {args.out} exists; not overwriting it", file=sys.stderr)
        return 2
    expected = None
    if args.compare is not None:
        try:
            expected = json.loads(args.compare.read_text())
        except (OSError, ValueError) as exc:
            print(f"history_hashes: cannot read --compare {args.compare}: {exc}",
                  file=sys.stderr)
            return 2
    t0 = time.perf_counter()
    hashes = all_hashes()
    print(json.dumps(hashes, indent=1))
    print(f"history_hashes: {len(hashes)} hashes in {time.perf_counter() - t0:.1f} s",
          file=sys.stderr)
    if args.out is not None:
        args.out.write_text(json.dumps(hashes, indent=1) + "\n")
    if expected is not None:
        differ = sorted(k for k in expected if k in hashes and expected[k] != hashes[k])
        lost = sorted(set(expected) - set(hashes))
        new = sorted(set(hashes) - set(expected))
        if new:
            print(f"history_hashes: new in this run (not in {args.compare}, not compared): "
                  + ", ".join(new), file=sys.stderr)
        if differ or lost:
            print(f"history_hashes: {len(differ)} differ from {args.compare}"
                  + (": " + ", ".join(differ) if differ else "")
                  + (f"; {len(lost)} no longer computed: " + ", ".join(lost) if lost else ""),
                  file=sys.stderr)
            return 1
        print(f"history_hashes: all {len(expected)} of {args.compare} identical",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
