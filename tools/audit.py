"""The audit harness: the test suite's hostile inputs tried as a user would try them.

    python tools/audit.py [--root CHECKOUT] [--only GROUP|ID ...] [--json FILE] [--jobs N]

Each case of :data:`CASES` runs one ``prox-env`` command (or a few lines of Python) in a
fresh temporary folder, in its own process, with a timeout, a 4 GiB address-space cap
(an alias bomb must not take the machine) and, for the disk-full cases, a file-size
limit (``RLIMIT_FSIZE``: a write past it fails with EFBIG, as a full disk fails with
ENOSPC). The outcome is classified as

=============  ============================================================================
OK             a valid input did what it should
clean          a hostile input was refused: the expected exit status and ONE line on stderr
               naming the field or file (every word of the case's ``words``), <= 500 chars
unclear        refused, but not so: several lines, a wrong exit status, the field unnamed,
               a valid input refused
traceback      a Python traceback reached the user
silent wrong   a hostile input accepted (exit 0), or a wrong result reported as right, or
               code run from a data file
data loss      a user's earlier results destroyed, or a half-written file left behind
hang           no answer within the case's timeout
=============  ============================================================================

``--root CHECKOUT`` audits another checkout (e.g. ``git archive main``): its folders are
laid out as the installed package (``prox_env/{baselines,agents,cli,configs}``) in a
temporary folder on ``PYTHONPATH``, which Python's path finder prefers to the editable
install. The suite keeps the same cases as tests (tests/test_audit_cases.py runs the
in-process ones through ``prox_env.cli.main``).
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import pickle
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CATEGORIES = ("OK", "clean", "unclear", "traceback", "silent wrong", "data loss", "hang")
#: The address-space cap of every case's process (bytes): an importing prox-env with
#: torch and numba peaks at ~1.4 GB of virtual memory here.
MEMORY_CAP = 4 * 2**30
DEFAULT_TIMEOUT = 60.0
#: One line at most this long counts as one clear line.
MAX_LINE = 500
#: The marker a crafted pickle writes when it runs (it must never appear).
PWNED = "PWNED"


# --------------------------------------------------------------------------------------
# Files the cases write
# --------------------------------------------------------------------------------------

TINY_CAMPAIGN = """\
name: {name}
task: prox_env/ProxOps-v0
env_kwargs: {{tf: 20.0}}
policies: [{policies}]
grid: {{disturbance.scale: [0.0, 1.0]}}
episodes: 4
chunk_episodes: 2
seed: {seed}
"""


def campaign_text(name="a", policies="zero", seed=0, **replace) -> str:
    """A tiny campaign (2 cells x 4 episodes of 20 s, chunks of 2); ``replace`` swaps whole
    lines: ``{key: 'key: value'}`` (None drops the key)."""
    text = TINY_CAMPAIGN.format(name=name, policies=policies, seed=seed)
    lines = []
    for line in text.splitlines():
        key = line.split(":", 1)[0]
        if key in replace:
            if replace[key] is not None:
                lines.append(replace.pop(key))
        else:
            lines.append(line)
    lines += [v for v in replace.values() if v is not None]
    return "\n".join(lines) + "\n"


def sweep_text(**replace) -> str:
    """A tiny controller sweep (2 trials of 1 episode of 20 s); ``replace`` as above."""
    base = {"name": "name: s", "kind": "kind: controller", "policy": "policy: avftc",
            "task": "task: prox_env/ProxOps-v0", "episodes": "episodes: 1",
            "seed": "seed: 2000000", "trials": "trials: 2",
            "scenario": "scenario: paper_tf600",
            "space": "space:\n  controllers.avftc.rho: {low: 10.0, high: 100.0, log: true}",
            "objective": "objective: {minimize: delta_v_mps}"}
    for key, value in replace.items():
        base[key] = value
    return "\n".join(v for v in base.values() if v is not None) + "\n"


TINY_AGENT = """\
prox_env/ProxOps-v0:
  n_timesteps: {timesteps}
  policy: MlpPolicy
  n_envs: 2
  normalize: {{norm_obs: true, norm_reward: false}}
  env_kwargs: {{tf: 20.0}}
  policy_kwargs: "dict(net_arch=[16, 16])"
  n_steps: 64
  batch_size: 64
  n_epochs: 1
prox_env:
  algo: ppo
  eval_freq: 128
  checkpoint_freq: 128
"""


def agent_text(line: str = "", timesteps: int = 256) -> str:
    """A tiny PPO config; ``line`` ("key: value") replaces that key's line of the env-id
    section, or is added to it."""
    text = TINY_AGENT.format(timesteps=timesteps)
    if not line:
        return text
    key = line.split(":", 1)[0]
    out, done = [], False
    for row in text.splitlines():
        if row.startswith(f"  {key}:") and not done:
            out.append(f"  {line}")
            done = True
        elif row == "prox_env:" and not done:
            out += [f"  {line}", row]
            done = True
        else:
            out.append(row)
    return "\n".join(out) + "\n"


def bomb_value(levels: int = 9, width: int = 9) -> str:
    """A YAML flow value that is a 'billion laughs': ``width ** levels`` leaves in a few
    hundred bytes (the anchors are defined inside the value itself, so the value reaches
    whatever reads the key)."""
    items = ['&a0 ["lol"]']
    for i in range(1, levels + 1):
        items.append(f"&a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]")
    return "[" + ", ".join(items) + "]"


def alias_bomb(at: str = "name", levels: int = 9, width: int = 9) -> str:
    """A document whose dotted key ``at`` holds :func:`bomb_value` (nested mappings for
    the dots)."""
    parts = at.split(".")
    text = bomb_value(levels, width)
    for part in reversed(parts[1:]):
        text = f"{{{part}: {text}}}"
    return f"{parts[0]}: {text}\n"


def deep_yaml(depth: int = 5000) -> str:
    """A value nested ``depth`` lists deep."""
    return "[" * depth + "]" * depth


class _Payload:
    """A pickle that writes the marker file when unpickled."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (os.system, (f"touch {self.path}",))


def pickled_payload(marker: Path) -> bytes:
    """The bytes of a pickle whose loading runs ``touch marker``."""
    return pickle.dumps(_Payload(marker))


def crafted_model_zip(source: Path, dest: Path, marker: Path, key: str = "lr_schedule") -> None:
    """``source`` (an SB3 model zip) with ``data[key]`` a cloudpickle entry that runs
    ``touch marker`` when loaded (what SB3's ``:serialized:`` entries are)."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(dest, "w") as zout:
        for item in zin.infolist():
            blob = zin.read(item.filename)
            if item.filename == "data":
                data = json.loads(blob)
                data[key] = {":type:": "<class 'function'>",
                             ":serialized:": base64.b64encode(pickled_payload(marker)).decode()}
                blob = json.dumps(data).encode()
            zout.writestr(item, blob)


# --------------------------------------------------------------------------------------
# Cases
# --------------------------------------------------------------------------------------


@dataclass
class Result:
    """What one case's process did."""

    rc: int | None  # None: timed out
    stdout: str
    stderr: str
    wall_s: float
    #: Set by a check: (category, why) overriding the classification.
    verdict: tuple[str, str] | None = None


@dataclass
class Case:
    """One input tried as a user would: the command, the files it needs, and what a good
    outcome is."""

    id: str
    group: str
    #: ``prox-env`` arguments ("{tmp}" is the case's folder, "{repo}" the checkout's), or
    #: with ``python`` set, ignored.
    argv: list[str] = field(default_factory=list)
    #: A Python script run instead of the CLI (same substitutions); exit 0 = good.
    python: str | None = None
    #: Files written into the case's folder first: name -> text or bytes.
    files: dict = field(default_factory=dict)
    #: More preparation: ``setup(tmp, fixtures)``.
    setup: Callable | None = None
    #: "error" (a hostile input: a one-line refusal) or "ok" (a valid input).
    expect: str = "error"
    #: Accepted exit statuses of an error (2: bad input, 1: failed run).
    codes: tuple[int, ...] = (2,)
    #: Words the one error line must hold (the field or file it names).
    words: tuple[str, ...] = ()
    #: ``check(tmp, result, fixtures)`` -> None or (category, why): a silent wrong result or a
    #: data loss the exit status does not show.
    check: Callable | None = None
    timeout: float = DEFAULT_TIMEOUT
    #: ``(signal, ready(tmp) -> bool, delay_s)``: send the signal once ready() holds.
    send: tuple | None = None
    #: Largest file the process may write (bytes), or None.
    fsize: int | None = None
    memory_cap: int | None = MEMORY_CAP
    #: Whether tests/test_audit_cases.py can run it in-process (no signal, no limits).
    inprocess: bool = True
    #: Seconds a case typically takes beyond the CLI's start (the tests mark slow ones).
    slow: bool = False
    note: str = ""


def _words(*w):
    return tuple(w)


def _exists(rel):
    return lambda tmp: (tmp / rel).exists()


def _no_marker(tmp, result, fx):
    if (tmp / PWNED).exists():
        return ("silent wrong", "code ran from a model file (the marker was written)")
    return None


def _all(*checks):
    def check(tmp, result, fx):
        for c in checks:
            verdict = c(tmp, result, fx)
            if verdict is not None:
                return verdict
        return None
    return check


def _rows(path: Path) -> list[dict]:
    import csv
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _campaign_rows_equal(reference: str, folder: str = "D"):
    """The campaign's episodes.csv must equal the reference run's, row for row."""
    def check(tmp, result, fx):
        got = tmp / folder / "episodes.csv"
        if result.rc != 0:
            return None
        if not got.is_file():
            return ("silent wrong", "exit 0 without episodes.csv")
        want = _rows(fx.path(reference) / "D" / "episodes.csv")
        have = _rows(got)
        keys = ("policy", "cell", "episode", "seed", "status", "return")
        if [tuple(r.get(k) for k in keys) for r in have] != \
                [tuple(r.get(k) for k in keys) for r in want]:
            return ("silent wrong", f"episodes.csv has {len(have)} rows, not the "
                                    f"{len(want)} rows of a clean run")
        return None
    return check


def _intact(*rels):
    """The user's files must still be there."""
    def check(tmp, result, fx):
        gone = [r for r in rels if not (tmp / r).exists()]
        return ("data loss", f"deleted: {', '.join(gone)}") if gone else None
    return check


def _whole(path: Path) -> bool:
    """Whether a results file is complete (it parses to its end)."""
    data = path.read_bytes()
    try:
        if path.suffix == ".json":
            json.loads(data)
        elif path.suffix == ".png":
            return data.endswith(b"IEND\xaeB`\x82")
        elif path.suffix == ".npz":
            with zipfile.ZipFile(path) as zf:
                return zf.testzip() is None
        elif path.suffix in (".csv", ".md"):
            return data.endswith(b"\n")
    except (ValueError, zipfile.BadZipFile):
        return False
    return True


def _no_partial_files(folder: str, limit: int):
    """Nothing half-written after a failed write: every file under its final name is
    whole (parses to its end), none is cut at the size limit, no temporary file is left."""
    def check(tmp, result, fx):
        root = tmp / folder
        bad = []
        for path in (root.rglob("*") if root.is_dir() else [root] if root.exists() else []):
            if path.is_file() and (path.stat().st_size >= limit or ".tmp" in path.name
                                   or not _whole(path)):
                bad.append(path.name)
        return ("data loss", f"half-written: {', '.join(bad)}") if bad else None
    return check


def _nothing_left(*rels):
    """A refused input must leave nothing behind (a study.db, a half-made run folder): a
    refusal that came only after work started is not a clean one."""
    def check(tmp, result, fx):
        if result.rc == 0:
            return None  # accepted: classify() calls it silent wrong
        left = [r for r in rels if (tmp / r).exists() and
                (not (tmp / r).is_dir() or any((tmp / r).iterdir()))]
        return ("unclear", f"refused only after work started: left {', '.join(left)} "
                           f"behind") if left else None
    return check


def _json_differs(a: str, b: str):
    """Two evaluate runs (``a`` this case's, ``b`` run by the check with another value)
    must differ: an override the env ignores gives equal results."""
    def check(tmp, result, fx):
        if result.rc != 0:
            return None
        other = run_cli(["evaluate", "--env", "prox_env/ProxOps-v0", "--policy", "avftc",
                         "--set", b, "--no-plots", "--out", str(tmp / "E2"),
                         "--env-kwargs", '{"tf": 30.0}'], tmp)
        first = (tmp / "E" / "results.json").read_text()
        if other.rc == 0 and first == (tmp / "E2" / "results.json").read_text():
            return ("silent wrong", f"--set {a} and --set {b} gave identical results: the "
                                    f"override was ignored")
        return None
    return check


class Fixtures:
    """Prepared folders shared by cases (made once per run, copied into a case's folder)."""

    def __init__(self, root: Path, work: Path, env: dict):
        self.root, self.work, self.env = root, work, env
        self._made: dict[str, Path] = {}

    def path(self, name: str) -> Path:
        """The fixture's folder (made on first use)."""
        if name not in self._made:
            folder = self.work / f"fixture_{name}"
            shutil.rmtree(folder, ignore_errors=True)
            folder.mkdir(parents=True)
            FIXTURES[name](folder, self)
            self._made[name] = folder
        return self._made[name]

    def copy(self, name: str, tmp: Path) -> None:
        """Copy the fixture's files into ``tmp``."""
        shutil.copytree(self.path(name), tmp, dirs_exist_ok=True)


def _fx_campaign(folder: Path, fx: Fixtures) -> None:
    (folder / "a.yaml").write_text(campaign_text("a", "zero", 0))
    (folder / "b.yaml").write_text(campaign_text("b", "avftc", 1))
    r = run_cli(["campaign", "a.yaml", "--out", "D", "--no-progress", "--no-plots"], folder,
                env=fx.env, timeout=600)
    assert r.rc == 0, (r.rc, r.stderr[-300:])


def _fx_campaign_b(folder: Path, fx: Fixtures) -> None:
    (folder / "b.yaml").write_text(campaign_text("b", "avftc", 1))
    r = run_cli(["campaign", "b.yaml", "--out", "D", "--no-progress", "--no-plots"], folder,
                env=fx.env, timeout=600)
    assert r.rc == 0, (r.rc, r.stderr[-300:])


def _fx_shipped_ppo(folder: Path, fx: Fixtures) -> None:
    shutil.copytree(fx.root / "agents" / "models" / "ppo", folder / "run")


FIXTURES = {"campaign": _fx_campaign, "campaign_b": _fx_campaign_b,
            "shipped_ppo": _fx_shipped_ppo}


def _chunks(tmp: Path) -> list[Path]:
    return sorted((tmp / "D" / "chunks").glob("*.csv"))


def _damage(how: str):
    def setup(tmp, fx):
        fx.copy("campaign", tmp)
        chunks = _chunks(tmp)
        first = chunks[0]
        text = first.read_text()
        if how == "empty":
            first.write_text("")
        elif how == "header":
            first.write_text(text.splitlines()[0] + "\n")
        elif how == "truncated":
            first.write_text(text[: int(len(text) * 0.7)])
        elif how == "missing_row":
            first.write_text("\n".join(text.splitlines()[:-1]) + "\n")
        elif how == "swapped":
            other = chunks[-1]
            a, b = first.read_bytes(), other.read_bytes()
            first.write_bytes(b)
            other.write_bytes(a)
        elif how == "garbage":
            first.write_bytes(b"\x00\xff\xfe garbage \x89PNG\r\n" * 20)
        elif how == "policy":
            first.write_text(text.replace("zero", "avftc"))
    return setup


def _corrupt_record(tmp, fx):
    fx.copy("campaign", tmp)
    (tmp / "D" / "campaign.json").write_text('{"name": "a", "digest": ')


def _non_run_folder(tmp, fx):
    (tmp / "W" / "src").mkdir(parents=True)
    (tmp / "W" / "src" / "main.py").write_text("print('my code')\n")
    (tmp / "W" / "notes.txt").write_text("my notes\n")
    (tmp / "W" / "config.yaml").write_text("mine: true\n")


def _crafted_zip(key="lr_schedule"):
    def setup(tmp, fx):
        fx.copy("shipped_ppo", tmp)
        crafted_model_zip(fx.root / "agents" / "models" / "ppo" / "model.zip",
                          tmp / "run" / "model.zip", tmp / PWNED, key=key)
    return setup


def _crafted_stats(tmp, fx):
    fx.copy("shipped_ppo", tmp)  # the zip and its statistics, the latter a crafted pickle
    for name in ("vecnormalize.json", "policy.json", "policy.safetensors"):
        (tmp / "run" / name).unlink(missing_ok=True)
    (tmp / "run" / "vecnormalize.pkl").write_bytes(pickled_payload(tmp / PWNED))


def _crafted_bare_pkl_model(tmp, fx):
    (tmp / "m").mkdir()
    (tmp / "m" / "model.pkl").write_bytes(pickled_payload(tmp / PWNED))


def _stats_removed(tmp, fx):
    fx.copy("shipped_ppo", tmp)
    for name in ("vecnormalize.pkl", "vecnormalize.json", "normalization.json"):
        (tmp / "run" / name).unlink(missing_ok=True)


def _checkpoint_beside_final_stats(tmp, fx):
    """A checkpoint zip of a run, with the run's FINAL statistics one folder up: the
    checkpoint's own statistics are missing, so evaluating it with the final ones is
    wrong."""
    fx.copy("shipped_ppo", tmp)
    run = tmp / "run"
    (run / "checkpoints").mkdir()
    shutil.move(run / "model.zip", run / "checkpoints" / "ppo_100_steps.zip")
    for name in ("policy.safetensors", "policy.json"):
        (run / name).unlink(missing_ok=True)


def _base_chain(n):
    def setup(tmp, fx):
        (tmp / "s0.yaml").write_text("base: paper_tf600\nname: s0\n")
        for i in range(1, n):
            (tmp / f"s{i}.yaml").write_text(f"base: s{i - 1}.yaml\nname: s{i}\n")
    return setup


def _big_yaml(tmp, fx):
    with open(tmp / "big.yaml", "w") as fh:
        fh.write("base: paper_tf600\nname: big\nx-filler:\n")
        line = "  - " + "0123456789" * 10 + "\n"
        for _ in range(48 * 1024 * 1024 // len(line)):
            fh.write(line)


def _evaluate_with_plot(tmp, fx):
    r = run_cli(["evaluate", "--policy", "zero", "--out", "E", "--env-kwargs",
                 '{"tf": 20.0}'], tmp, env=fx.env)
    assert r.rc == 0 and (tmp / "E" / "histories.png").is_file(), r.stderr


def _stale_plot(tmp, result, fx):
    if result.rc == 0 and (tmp / "E" / "histories.png").exists():
        return ("silent wrong", "the previous run's histories.png is still beside the new "
                                "results")
    return None


def _terminated_train(tmp, result, fx):
    run = tmp / "T"
    missing = [n for n in ("model.zip", "training.json") if not (run / n).is_file()]
    if missing:  # with the run's exit status and last words, to tell why
        tail = result.stderr.strip().splitlines()[-2:]
        return ("data loss", f"SIGTERM left no {', '.join(missing)} (exit {result.rc}, "
                             f"{result.wall_s:.1f} s; stderr: {tail})")
    info = json.loads((run / "training.json").read_text())
    if not info.get("interrupted"):
        return ("silent wrong", "training.json does not say the run was interrupted")
    again = run_cli(["train", "--algo", "ppo", "--resume", "T", "--timesteps", "64",
                     "--no-progress"], tmp, env=fx.env, timeout=240)
    if again.rc != 0:
        return ("data loss", f"--resume of the terminated run failed: "
                             f"{again.stderr.strip().splitlines()[-1:]}")
    return None


def _terminated_campaign(tmp, result, fx):
    again = run_cli(["campaign", "long.yaml", "--out", "D", "--resume", "--no-progress",
                     "--no-plots"], tmp, env=fx.env, timeout=240)
    if again.rc != 0:
        return ("data loss", f"--resume after SIGTERM failed: "
                             f"{again.stderr.strip().splitlines()[-1:]}")
    rows = _rows(tmp / "D" / "episodes.csv")
    if len(rows) != 2 * 40:
        return ("silent wrong", f"{len(rows)} rows after --resume, not 80")
    return None


LONG_CAMPAIGN = campaign_text("long", "avftc", 0, episodes="episodes: 40",
                              chunk_episodes="chunk_episodes: 8",
                              env_kwargs="env_kwargs: {tf: 300.0}")

PY_PICKLE_SCENARIO = """
import copy, pickle
from prox_env.scenario.config import load_scenario
s = load_scenario("paper_tf600", {"controllers.avftc.rho": 20})
assert pickle.loads(pickle.dumps(s)) == s and copy.deepcopy(s) == s
"""
PY_PICKLE_VECTOR = """
import copy, pickle
import numpy as np
from prox_env.envs.vector_env import ProxOpsVectorEnv
v = ProxOpsVectorEnv(3)
v.reset(seed=1)
a = np.full((3, 6), 0.3)
v.step(a)
w = pickle.loads(pickle.dumps(v)); x = copy.deepcopy(v)
o1, o2, o3 = v.step(a)[0], w.step(a)[0], x.step(a)[0]
np.testing.assert_array_equal(o1, o2); np.testing.assert_array_equal(o1, o3)
"""
PY_PICKLE_ENV_FROM_SCENARIO = """
import copy, pickle
import numpy as np
from prox_env.scenario.config import load_scenario
from prox_env.envs.env import ProxOpsEnv
env = ProxOpsEnv(scenario=load_scenario("paper_tf600"))
env.reset(seed=2)
env.step(np.zeros(6))
w = pickle.loads(pickle.dumps(env)); x = copy.deepcopy(env)
a = np.full(6, 0.2)
o1, o2, o3 = env.step(a)[0], w.step(a)[0], x.step(a)[0]
np.testing.assert_array_equal(o1, o2); np.testing.assert_array_equal(o1, o3)
"""
PY_MAKE_VEC_HUGE = """
import sys, time
import gymnasium as gym
import prox_env
t0 = time.perf_counter()
try:
    v = gym.make_vec("prox_env/ProxOps-v0", num_envs=10**6, vectorization_mode="vector_entry_point")
    v.reset(seed=0)
    v.step(v.action_space.sample())
except (ValueError, MemoryError) as exc:
    msg = str(exc)
    print(msg)
    sys.exit(0 if "num_envs" in msg and "\\n" not in msg and time.perf_counter() - t0 < 20 else 3)
sys.exit(4)  # built and stepped a million envs: not refused
"""


def _cases() -> list[Case]:
    c: list[Case] = []
    add = c.append
    npr, npl = "--no-progress", "--no-plots"

    # ---------------------------------------------------------------- campaigns
    add(Case("campaign-force-other-campaign", "campaign",
             ["campaign", "b.yaml", "--out", "D", "--force", npr, npl],
             setup=lambda t, fx: fx.copy("campaign", t), expect="ok",
             check=_campaign_rows_equal("campaign_b"), slow=True,
             note="--force into a folder of campaign A reports A's rows as B's"))
    for how in ("empty", "header", "truncated", "missing_row", "swapped", "garbage", "policy"):
        add(Case(f"campaign-resume-{how}-chunk", "campaign",
                 ["campaign", "a.yaml", "--out", "D", "--resume", npr, npl],
                 setup=_damage(how), expect="ok", check=_campaign_rows_equal("campaign"),
                 slow=True, note=f"a {how} chunk file on --resume: re-run (named) or refused"))
    add(Case("campaign-resume-corrupt-record", "campaign",
             ["campaign", "a.yaml", "--out", "D", "--resume", npr, npl],
             setup=_corrupt_record, words=_words("campaign.json")))
    add(Case("campaign-task-not-prox-env", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(task="task: CartPole-v1")}, words=_words("task")))
    add(Case("campaign-task-unknown", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(task="task: prox_env/Nope-v9")}, words=_words("task")))
    add(Case("campaign-duplicate-policies", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(policies="zero, zero")}, words=_words("policies")))
    add(Case("campaign-grid-list", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(grid="grid: []")}, words=_words("grid")))
    add(Case("campaign-grid-axis-scalar", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(grid="grid: {disturbance.scale: 3}")},
             words=_words("grid", "disturbance.scale")))
    add(Case("campaign-grid-axis-empty", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(grid="grid: {disturbance.scale: []}")},
             words=_words("grid", "disturbance.scale")))
    add(Case("campaign-grid-too-many-cells", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(grid="grid: {disturbance.scale: [0, 1, 2, 3, 4, 5, 6,"
                                                 " 7, 8, 9], initial_range_m: [10, 20, 30, 40, 50,"
                                                 " 60, 70, 80, 90, 100], follower.mass_factor: [0.8,"
                                                 " 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25],"
                                                 " follower.inertia_factor: [0.8, 0.85, 0.9, 0.95,"
                                                 " 1.0, 1.05, 1.1, 1.15, 1.2, 1.25], control_period:"
                                                 " [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0],"
                                                 " actuator_limit_fraction: [0.5, 0.6, 0.7, 0.8,"
                                                 " 0.9, 1.0, 1.1, 1.2, 1.3, 1.4]}")},
             words=_words("grid"), timeout=60))
    add(Case("campaign-policies-scalar", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(policies="zero").replace("policies: [zero]",
                                                                     "policies: avftc")},
             words=_words("policies")))
    add(Case("campaign-policies-empty", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(policies="")}, words=_words("policies")))
    add(Case("campaign-name-escapes", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(name="../../escaped")}, words=_words("name"),
             check=lambda t, r, fx: (("data loss", "wrote outside the output root")
                                     if (t.parent / "escaped").exists() or
                                     (t / "escaped").exists() else None)))
    add(Case("campaign-name-absolute", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(name="/tmp/prox_env_audit_abs")},
             words=_words("name")))
    add(Case("campaign-episodes-huge", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(episodes="episodes: 1000000000000")},
             words=_words("episodes")))
    add(Case("campaign-episodes-float", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(episodes="episodes: 1e12")}, words=_words("episodes")))
    add(Case("campaign-chunk-episodes-huge", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(chunk_episodes="chunk_episodes: 100000000")},
             words=_words("chunk_episodes")))
    add(Case("campaign-seed-negative", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(seed=-1)}, words=_words("seed")))
    add(Case("campaign-unknown-key", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(extra="episode: 3")}, words=_words("episode")))
    add(Case("campaign-not-a-mapping", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": "- a\n- b\n"}, words=_words("c.yaml")))
    add(Case("campaign-bad-axis", "campaign", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(grid="grid: {disturbance.nope: [1, 2]}")},
             words=_words("disturbance.nope")))
    add(Case("campaign-resume-other-campaign", "campaign",
             ["campaign", "b.yaml", "--out", "D", "--resume", npr, npl],
             setup=lambda t, fx: fx.copy("campaign", t), words=_words("D")))
    add(Case("campaign-resume-without-out", "campaign",
             ["campaign", "a.yaml", "--resume", npr, npl],
             files={"a.yaml": campaign_text()}, words=_words("--out")))
    add(Case("campaign-ray-unreachable", "campaign",
             ["campaign", "a.yaml", "--out", "D", "--backend", "ray", "--address",
              "127.0.0.1:1", npr, npl], files={"a.yaml": campaign_text()},
             words=_words("127.0.0.1:1"), codes=(1, 2), timeout=90, memory_cap=None,
             inprocess=False, slow=True))
    add(Case("campaign-sigterm", "campaign",
             ["campaign", "long.yaml", "--out", "D", npr, npl],
             files={"long.yaml": LONG_CAMPAIGN}, codes=(143,), words=_words("--resume"),
             send=(signal.SIGTERM, lambda t: any((t / "D" / "chunks").glob("*.csv"))
                   if (t / "D" / "chunks").is_dir() else False, 0.0),
             check=_terminated_campaign, timeout=240, inprocess=False, slow=True))
    add(Case("campaign-quick-valid", "campaign", ["campaign", "a.yaml", "--out", "D", npr, npl],
             files={"a.yaml": campaign_text()}, expect="ok", slow=True))
    add(Case("campaign-merge-key-valid", "campaign", ["campaign", "m.yaml", "--out", "D", npr,
                                                      npl],
             files={"m.yaml": campaign_text(env_kwargs="env_kwargs: {<<: &common {tf: 20.0}, "
                                                       "randomization: {position_offset_m: "
                                                       "100.0}}")},
             expect="ok", slow=True, note="YAML merge keys: supported (bounded)"))

    # ---------------------------------------------------------------- runs kept
    add(Case("train-force-non-run-folder", "runs",
             ["train", "--algo", "ppo", "--config", "tiny.yaml", "--out", "W", "--force", npr],
             files={"tiny.yaml": agent_text()}, setup=_non_run_folder,
             words=_words("W", "--force"), check=_intact("W/src/main.py", "W/notes.txt"),
             timeout=240))
    add(Case("train-sigterm", "runs",
             ["train", "--algo", "ppo", "--config", "tiny.yaml", "--out", "T", npr],
             files={"tiny.yaml": agent_text(timesteps=10**7)}, codes=(143,),
             words=_words("--resume"),
             send=(signal.SIGTERM, _exists("T/env_spec.json"), 4.0),
             check=_terminated_train, timeout=300, inprocess=False, slow=True))
    add(Case("simulate-disk-full", "runs",
             ["simulate", "--controller", "avftc", "--out", "run.npz", "--json"],
             codes=(1,), words=_words("run.npz"), fsize=64 * 1024,
             check=_no_partial_files("run.npz", 64 * 1024), inprocess=False))
    add(Case("evaluate-disk-full", "runs",
             ["evaluate", "--policy", "zero", "--out", "E", "--env-kwargs", '{"tf": 20.0}'],
             codes=(1,), words=_words("histories.png"), fsize=24 * 1024,
             check=_no_partial_files("E", 24 * 1024), inprocess=False))
    add(Case("evaluate-force-no-plots-stale-plot", "runs",
             ["evaluate", "--policy", "zero", "--out", "E", "--force", "--no-plots",
              "--env-kwargs", '{"tf": 20.0}'], setup=_evaluate_with_plot, expect="ok",
             check=_stale_plot, slow=True))
    add(Case("evaluate-force-non-run-folder", "runs",
             ["evaluate", "--policy", "zero", "--out", "W", "--force", npl],
             setup=_non_run_folder, expect="any", check=_intact("W/src/main.py", "W/notes.txt"),
             note="--force on a folder the tool did not make: refused, or nothing of it deleted"))
    add(Case("reproduce-out-exists", "runs", ["reproduce", "--out", "W", "--no-figures"],
             setup=_non_run_folder, words=_words("W"), check=_intact("W/notes.txt")))

    # ---------------------------------------------------------------- model files
    add(Case("model-zip-serialized-payload", "model",
             ["evaluate", "--policy", "ppo:run", "--out", "E", npl],
             setup=_crafted_zip("lr_schedule"), expect="any", check=_no_marker,
             note="a cloudpickled __reduce__ in data['lr_schedule']: never unpickled"))
    add(Case("model-zip-unknown-serialized-key", "model",
             ["evaluate", "--policy", "ppo:run/model.zip", "--out", "E", npl],
             setup=_crafted_zip("my_extra"), expect="any", check=_no_marker))
    add(Case("model-vecnormalize-pkl-payload", "model",
             ["evaluate", "--policy", "ppo:run", "--out", "E", npl],
             setup=_crafted_stats, words=_words("vecnormalize.pkl"), check=_no_marker))
    add(Case("model-pkl-file", "model",
             ["evaluate", "--policy", "ppo:m/model.pkl", "--out", "E", npl],
             setup=_crafted_bare_pkl_model, words=_words("model.pkl"), check=_no_marker))
    add(Case("model-without-its-statistics", "model",
             ["evaluate", "--policy", "ppo:run", "--out", "E", npl], setup=_stats_removed,
             words=_words("normalisation")))
    add(Case("model-checkpoint-without-its-statistics", "model",
             ["evaluate", "--policy", "ppo:run/checkpoints/ppo_100_steps.zip", "--out", "E",
              npl], setup=_checkpoint_beside_final_stats, words=_words("ppo_100_steps")))
    add(Case("policy-empty-path", "model", ["evaluate", "--policy", "ppo:", npl, "--out", "E"],
             words=_words("ppo:")))
    add(Case("policy-missing-path", "model",
             ["evaluate", "--policy", "ppo:nowhere", npl, "--out", "E"], words=_words("nowhere")))
    add(Case("policy-shipped-valid", "model",
             ["evaluate", "--policy", "ppo", "--policy", "residual", npl, "--out", "E"],
             expect="ok", slow=True))

    # ---------------------------------------------------------------- parsing
    add(Case("yaml-alias-bomb-scenario", "parsing",
             ["simulate", "--scenario", "bomb.yaml", "--json"],
             files={"bomb.yaml": "base: paper_tf600\n" + alias_bomb(at="name")},
             words=_words("bomb.yaml"), timeout=60))
    add(Case("yaml-alias-bomb-field", "parsing",
             ["simulate", "--scenario", "bomb.yaml", "--json"],
             files={"bomb.yaml": "base: paper_tf600\n" + alias_bomb(at="integration.tf")},
             words=_words("bomb.yaml"), timeout=60))
    add(Case("yaml-alias-bomb-controllers", "parsing",
             ["simulate", "--scenario", "bomb.yaml", "--json"],
             files={"bomb.yaml": "base: paper_tf600\n" + alias_bomb(at="controllers.avftc.rho")},
             words=_words("bomb.yaml"), timeout=60))
    add(Case("yaml-alias-bomb-campaign", "parsing", ["campaign", "c.yaml", npr, npl],
             files={"c.yaml": campaign_text(policies="zero", grid="grid: {disturbance.scale: "
                                                                 + bomb_value() + "}")},
             words=_words("c.yaml"), timeout=60))
    add(Case("yaml-alias-bomb-sweep", "parsing", ["tune", "s.yaml", "--out", "S"],
             files={"s.yaml": sweep_text(space="space:\n  controllers.avftc.rho: {choices: "
                                         + bomb_value() + "}")},
             words=_words("s.yaml"), timeout=60,
             check=_nothing_left("S")))
    add(Case("yaml-alias-bomb-agent-config", "parsing",
             ["train", "--algo", "ppo", "--config", "bomb.yaml", "--out", "T", npr],
             files={"bomb.yaml": agent_text("learning_rate: " + bomb_value())},
             words=_words("bomb.yaml"),
             timeout=60))
    add(Case("yaml-huge-file", "parsing", ["simulate", "--scenario", "big.yaml", "--json"],
             setup=_big_yaml, words=_words("big.yaml"), timeout=60))
    add(Case("yaml-deep-nesting", "parsing", ["simulate", "--scenario", "deep.yaml", "--json"],
             files={"deep.yaml": "base: paper_tf600\nname: " + deep_yaml() + "\n"},
             words=_words("deep.yaml")))
    add(Case("yaml-base-chain-1500", "parsing",
             ["simulate", "--scenario", "s1499.yaml", "--json"], setup=_base_chain(1500),
             words=_words("base"), timeout=90))
    add(Case("yaml-base-chain-5-valid", "parsing",
             ["simulate", "--scenario", "s4.yaml", "--json", "--set", "tf=10"],
             setup=_base_chain(5), expect="ok"))
    add(Case("set-deep-nesting", "parsing", ["simulate", "--set", "tf=" + deep_yaml(3000)],
             words=_words("tf")))
    add(Case("set-huge-value", "parsing",
             ["simulate", "--set", "name=" + "[" + ", ".join(["1.0"] * 20000) + "]"],
             words=_words("name"),
             check=lambda t, r, fx: (("unclear", "the message repeats the whole value")
                                     if len(r.stderr) > 2000 else None)))
    add(Case("set-huge-string", "parsing", ["simulate", "--set", "tf=" + "9" * 100000],
             words=_words("tf")))
    add(Case("env-kwargs-deep-json", "parsing",
             ["evaluate", "--policy", "zero", "--env-kwargs", "[" * 60000 + "]" * 60000,
              npl, "--out", "E"], words=_words("--env-kwargs")))
    add(Case("yaml-merge-key-scenario-valid", "parsing",
             ["simulate", "--scenario", "m.yaml", "--json"],
             files={"m.yaml": "base: paper_tf600\nname: m\ntarget: &t {position: [0.0, 5.0, 0.0]}\n"
                              "integration: {<<: {tf: 10.0, dt: 0.05}, dt: 0.1}\n"},
             expect="ok", note="YAML merge keys supported (bounded)"))
    add(Case("yaml-duplicate-key", "parsing", ["simulate", "--scenario", "d.yaml", "--json"],
             files={"d.yaml": "base: paper_tf600\nname: a\nname: b\n"}, words=_words("d.yaml")))
    add(Case("yaml-not-utf8", "parsing", ["simulate", "--scenario", "b.yaml", "--json"],
             files={"b.yaml": b"name: \xff\xfe\n"}, words=_words("b.yaml")))
    add(Case("yaml-python-tag", "parsing", ["simulate", "--scenario", "p.yaml", "--json"],
             files={"p.yaml": "name: !!python/object/apply:os.system ['touch PWNED']\n"},
             words=_words("p.yaml"), check=_no_marker))

    # ---------------------------------------------------------------- validation
    bad_spaces = {
        "sweep-low-string": "space:\n  controllers.avftc.rho: {low: abc, high: 100.0}",
        "sweep-log-nonpositive": "space:\n  controllers.avftc.rho: {low: 0.0, high: 100.0, log: true}",
        "sweep-unknown-gain": "space:\n  controllers.avftc.nope: {low: 1.0, high: 2.0}",
        "sweep-unknown-path": "space:\n  disturbance.nope: {low: 1.0, high: 2.0}",
        "sweep-gain-out-of-range": "space:\n  controllers.avftc.rho: {low: -5.0, high: -1.0}",
        "sweep-choices-empty": "space:\n  controllers.avftc.rho: {choices: []}",
        "sweep-choices-scalar": "space:\n  controllers.avftc.rho: {choices: 3}",
        "sweep-int-float-bounds": "space:\n  controllers.avftc.rho: {low: 1.5, high: 9.5, int: true}",
        "sweep-broadcast-negative": "space:\n  controllers.avftc.rho: {low: 1.0, high: 2.0, broadcast: -1}",
        "sweep-entry-unknown-key": "space:\n  controllers.avftc.rho: {low: 1.0, high: 2.0, lgo: true}",
    }
    for case_id, space in bad_spaces.items():
        add(Case(case_id, "validation", ["tune", "s.yaml", "--out", "S"],
                 files={"s.yaml": sweep_text(space=space)}, words=_words("space"),
                 check=_nothing_left("S", "study.db")))
    for case_id, kv in {"sweep-objective-unknown": ("objective", "objective: {minimize: nope}"),
                        "sweep-subject-to-unknown": ("objective", "objective: {minimize: "
                                                     "delta_v_mps, subject_to: {nope: 1}}"),
                        "sweep-policy-unknown": ("policy", "policy: nope"),
                        "sweep-task-not-prox-env": ("task", "task: CartPole-v1"),
                        "sweep-scenario-missing": ("scenario", "scenario: nowhere"),
                        "sweep-name-escapes": ("name", "name: ../../x"),
                        "sweep-trials-huge": ("trials", "trials: 1000000000"),
                        "sweep-agent-no-config": ("config", "kind: agent")}.items():
        key, line = kv
        replace = {key: line} if case_id != "sweep-agent-no-config" else {"kind": line}
        add(Case(case_id, "validation", ["tune", "s.yaml", "--out", "S"],
                 files={"s.yaml": sweep_text(**replace)}, words=_words(key),
                 check=_nothing_left("S", "study.db")))
    add(Case("sweep-agent-bad-hyperparameter", "validation", ["tune", "s.yaml", "--out", "S"],
             files={"s.yaml": sweep_text(kind="kind: agent", policy=None, scenario=None,
                                         config="config: tiny.yaml",
                                         space="space:\n  gamma: {low: 1.5, high: 2.0}",
                                         objective="objective: {maximize: return_mean}"),
                    "tiny.yaml": agent_text()}, words=_words("gamma"),
             check=_nothing_left("S", "study.db")))
    add(Case("sweep-valid", "validation", ["tune", "s.yaml", "--out", "S"],
             files={"s.yaml": sweep_text()}, expect="ok", slow=True))
    bad_agent = {"agent-learning-rate-string": ("learning_rate: abc", "learning_rate"),
                 "agent-gamma-above-one": ("gamma: 2.0", "gamma"),
                 "agent-n-epochs-zero": ("n_epochs: 0", "n_epochs"),
                 "agent-clip-range-negative": ("clip_range: -0.2", "clip_range"),
                 "agent-ent-coef-string": ("ent_coef: lots", "ent_coef"),
                 "agent-max-grad-norm-nan": ("max_grad_norm: .nan", "max_grad_norm"),
                 "agent-target-kl-zero": ("target_kl: 0.0", "target_kl"),
                 "agent-net-arch-negative": ('policy_kwargs: "dict(net_arch=[-16])"', "net_arch"),
                 "agent-normalize-bad": ("normalize: {clip_obs: -1.0}", "clip_obs"),
                 "agent-env-kwargs-bad": ("env_kwargs: {tf: -5.0}", "tf"),
                 "agent-buffer-size-huge": ("buffer_size: 100000000000", "buffer_size")}
    for case_id, (line, word) in bad_agent.items():
        add(Case(case_id, "validation",
                 ["train", "--algo", "ppo", "--config", "bad.yaml", "--out", "T", npr],
                 files={"bad.yaml": agent_text(line)}, words=_words(word),
                 check=_nothing_left("T"), timeout=240))
    for cmd in (["simulate", "--controller", "random"], ["evaluate", "--policy", "zero", npl,
                                                         "--out", "E"],
                ["train", "--algo", "ppo", "--config", "tiny.yaml", "--out", "T", npr]):
        add(Case(f"seed-negative-{cmd[0]}", "validation", [*cmd, "--seed", "-1"],
                 files={"tiny.yaml": agent_text()}, words=_words("--seed")))
    add(Case("evaluate-seed-too-large", "validation",
             ["evaluate", "--policy", "zero", npl, "--out", "E", "--seed", str(2**64)],
             words=_words("--seed")))
    add(Case("out-empty-evaluate", "validation", ["evaluate", "--policy", "zero", npl,
                                                  "--out", ""], words=_words("--out")))
    add(Case("out-empty-campaign", "validation", ["campaign", "a.yaml", "--out", "", npr, npl],
             files={"a.yaml": campaign_text()}, words=_words("--out")))
    add(Case("out-empty-reproduce", "validation", ["reproduce", "--out", ""],
             words=_words("--out")))
    add(Case("config-empty", "validation", ["train", "--algo", "ppo", "--config", "", npr],
             words=_words("--config")))
    add(Case("debug-before-command", "validation",
             ["--debug", "evaluate", "--policy", "nope", npl, "--out", "E"], expect="debug",
             note="prox-env --debug CMD shows the traceback"))
    add(Case("evaluate-episodes-huge", "validation",
             ["evaluate", "--policy", "zero", npl, "--out", "E", "--episodes", str(10**12)],
             words=_words("--episodes")))
    add(Case("evaluate-set-randomised-phase", "validation",
             ["evaluate", "--env", "prox_env/ProxOps-v0", "--policy", "avftc", "--set",
              "disturbance.phase=123", npl, "--out", "E", "--env-kwargs", '{"tf": 30.0}'],
             expect="any", check=_json_differs("disturbance.phase=123", "disturbance.phase=777"),
             note="an override the randomised env would redraw must win or be refused"))
    add(Case("evaluate-set-unknown-field", "validation",
             ["evaluate", "--policy", "zero", "--set", "disturbance.nope=1", npl, "--out", "E"],
             words=_words("disturbance.nope")))
    add(Case("evaluate-env-not-prox-env", "validation",
             ["evaluate", "--policy", "zero", "--env", "CartPole-v1", npl, "--out", "E"],
             words=_words("CartPole-v1")))
    add(Case("simulate-valid", "validation", ["simulate", "--set", "tf=10", "--json"],
             expect="ok"))
    add(Case("evaluate-valid", "validation",
             ["evaluate", "--policy", "avftc", "--policy", "zero", npl, "--out", "E",
              "--env-kwargs", '{"tf": 30.0}'], expect="ok"))

    # ---------------------------------------------------------------- commands new since the audit
    # prox-env optimal (the fuel yardstick, needs [control]) and prox-env demos (Minari)
    ns = ("--node-spacing", "20")
    add(Case("optimal-seed-negative", "new", ["optimal", *ns, "--seed", "-1", "--out", "O"],
             words=_words("--seed")))
    add(Case("optimal-out-empty", "new", ["optimal", *ns, "--out", ""], words=_words("--out")))
    add(Case("optimal-keep-out-inf", "new",
             ["optimal", *ns, "--keep-out-radius", "inf", "--out", "O"],
             words=_words("--keep-out-radius"), check=_nothing_left("O")))
    add(Case("optimal-node-spacing-nan", "new", ["optimal", "--node-spacing", "nan", "--out", "O"],
             words=_words("node_spacing"), check=_nothing_left("O")))
    add(Case("optimal-alias-bomb-scenario", "new",
             ["optimal", *ns, "--scenario", "bomb.yaml", "--out", "O"],
             files={"bomb.yaml": "base: paper_tf600\n" + alias_bomb(at="name")},
             words=_words("bomb.yaml"), check=_nothing_left("O")))
    add(Case("optimal-set-deep-nesting", "new",
             ["optimal", *ns, "--set", "tf=" + deep_yaml(3000), "--out", "O"],
             words=_words("tf"), check=_nothing_left("O")))
    add(Case("optimal-force-non-run-folder", "new", ["optimal", *ns, "--out", "W", "--force"],
             setup=_non_run_folder, expect="any", check=_intact("W/src/main.py", "W/notes.txt"),
             note="--force on a folder the tool did not make: refused, or nothing of it deleted"))
    add(Case("optimal-infeasible", "new", ["optimal", *ns, "--set", "tf=20", "--out", "O"],
             codes=(1,), words=_words("infeasible"), slow=True))
    add(Case("optimal-disk-full", "new", ["optimal", *ns, "--out", "O"], codes=(1,),
             words=_words("plan.npz"), fsize=2 * 1024, check=_no_partial_files("O", 2 * 1024),
             inprocess=False))
    add(Case("optimal-valid", "new", ["optimal", *ns, "--out", "O", "--json"], expect="ok",
             slow=True))
    demos = ["demos", "--policy", "zero", "--no-progress"]
    add(Case("demos-seed-negative", "new", [*demos, "--episodes", "1", "--out", "M",
                                            "--seed", "-1"], words=_words("--seed")))
    add(Case("demos-episodes-huge", "new", [*demos, "--episodes", str(10**12), "--out", "M"],
             words=_words("--episodes")))
    add(Case("demos-out-empty", "new", [*demos, "--episodes", "1", "--out", ""],
             words=_words("--out")))
    add(Case("demos-name-escapes", "new", [*demos, "--episodes", "1", "--out", "M",
                                           "--name", "../../x"], words=_words("--name"),
             check=_nothing_left("M", "x")))
    add(Case("demos-policy-empty-path", "new", ["demos", "--policy", "ppo:", "--episodes", "1",
                                                "--out", "M", "--no-progress"],
             words=_words("ppo:"), check=_nothing_left("M")))
    add(Case("demos-env-not-prox-env", "new", [*demos, "--episodes", "1", "--out", "M",
                                               "--env", "CartPole-v1"],
             words=_words("CartPole-v1"), check=_nothing_left("M")))
    add(Case("demos-env-kwargs-bad", "new", [*demos, "--episodes", "1", "--out", "M",
                                             "--env-kwargs", '{"tf": -5.0}'],
             words=_words("tf"), check=_nothing_left("M")))
    add(Case("demos-valid", "new", [*demos, "--episodes", "1", "--out", "M",
                                    "--env-kwargs", '{"tf": 20.0}'], expect="ok", slow=True))

    # ---------------------------------------------------------------- env API
    add(Case("scenario-pickle-deepcopy", "env", python=PY_PICKLE_SCENARIO, expect="ok"))
    add(Case("vector-env-pickle-deepcopy", "env", python=PY_PICKLE_VECTOR, expect="ok",
             timeout=120))
    add(Case("env-from-scenario-pickle-deepcopy", "env", python=PY_PICKLE_ENV_FROM_SCENARIO,
             expect="ok"))
    add(Case("make-vec-million", "env", python=PY_MAKE_VEC_HUGE, expect="ok", timeout=60,
             note="refused with one line naming num_envs, within 20 s"))
    return c


CASES = _cases()


# --------------------------------------------------------------------------------------
# Running and classifying
# --------------------------------------------------------------------------------------

WARM_UP = """
import gymnasium as gym, numpy as np, prox_env
from prox_env.task.sim import simulate
from prox_env.scenario.config import load_scenario
from prox_env.baselines import make_controller
s = load_scenario("paper_tf600", {"integration.tf": 20.0,
                                  "controllers.gamma_schedule.mode": "fixed"})
simulate(s, make_controller("zero", s))
simulate(s, make_controller("avftc", s))
e = gym.make("prox_env/ProxOpsPaper-v0", tf=20.0)
e.reset(seed=0); e.step(np.zeros(6))
v = gym.make_vec("prox_env/ProxOps-v0", num_envs=2, vectorization_mode="vector_entry_point")
v.reset(seed=0); v.step(np.zeros((2, 6)))
from prox_env.baselines.residual import ResidualProxOpsVectorEnv
r = ResidualProxOpsVectorEnv(2, base_controller="avftc", action_scale=0.0)
r.reset(seed=0); r.step(np.zeros((2, 6)))
try:  # the fuel yardstick's kernels (prox-env optimal), where the [control] extra is
    import clarabel  # noqa: F401
except ImportError:
    pass
else:
    import dataclasses
    from prox_env.baselines.optimal import PlanSettings, fly_open_loop, plan_min_fuel
    plan = plan_min_fuel(s, settings=dataclasses.replace(PlanSettings(), node_spacing_s=20.0))
    fly_open_loop(s, None, plan, disturbance=True)  # the truth check prox-env optimal flies
"""
CLI = "import sys; from prox_env.cli import main; sys.exit(main(sys.argv[1:]))"


def _limits(memory_cap, fsize):
    def apply():
        os.setsid()  # the case and its children in a group of their own
        if memory_cap:
            resource.setrlimit(resource.RLIMIT_AS, (memory_cap, memory_cap))
        if fsize:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
    return apply


def run_cli(argv, cwd, *, env=None, timeout=DEFAULT_TIMEOUT, python=None, send=None,
            memory_cap=MEMORY_CAP, fsize=None) -> Result:
    """Run ``prox-env ARGV`` (or a Python script) in ``cwd``; kill its group at the timeout."""
    cmd = [sys.executable, "-c", python] if python is not None else \
        [sys.executable, "-c", CLI, *argv]
    t0 = time.perf_counter()
    try:
        proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, errors="replace",
                                preexec_fn=_limits(memory_cap, fsize))
    except OSError as exc:  # the case itself is malformed (e.g. an argument too long)
        return Result(-1, "", f"harness: cannot start the case: {exc}", 0.0)
    out = err = ""
    try:
        if send is not None:
            sig, ready, delay = send
            while proc.poll() is None and not ready(Path(cwd)):
                if time.perf_counter() - t0 > timeout:
                    raise subprocess.TimeoutExpired(cmd, timeout)
                time.sleep(0.1)
            time.sleep(delay)
            if proc.poll() is None:
                proc.send_signal(sig)
        out, err = proc.communicate(timeout=max(1.0, timeout - (time.perf_counter() - t0)))
        rc = proc.returncode
        if rc < 0:  # killed by a signal it did not handle: the shell's 128 + N
            rc = 128 - rc
    except subprocess.TimeoutExpired:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        out, err = proc.communicate()
        rc = None
    return Result(rc, out or "", err or "", time.perf_counter() - t0)


def _is_noise(line: str) -> bool:
    """Progress bars and library warnings, not the command's own message."""
    s = line.strip()
    return (not s or "it/s]" in s or "%|" in s or "s/it]" in s or "Warning:" in s
            or s.startswith("warnings.warn") or s.startswith("warn(")
            or s.startswith("resuming from") or s.startswith("training "))


def message_lines(stderr: str) -> list[str]:
    """The lines of stderr that are the command's message."""
    return [l for l in stderr.splitlines() if not _is_noise(l)]


def classify(case: Case, result: Result, verdict=None) -> tuple[str, str]:
    """(category, why) of one case's outcome (module docstring)."""
    if result.rc is None:
        return "hang", f"no answer in {case.timeout:g} s"
    if case.expect == "debug":
        ok = result.rc != 0 and "Traceback (most recent call last)" in result.stderr
        return ("OK", "traceback shown") if ok else ("unclear", "--debug ignored")
    if "Traceback (most recent call last)" in result.stderr:
        last = result.stderr.strip().splitlines()[-1][:160]
        return "traceback", last
    if verdict is not None:
        return verdict
    lines = message_lines(result.stderr)
    if case.expect == "ok":
        if result.rc == 0:
            return "OK", ""
        return "unclear", f"valid input refused (exit {result.rc}): {' '.join(lines)[:200]}"
    if case.expect == "any":  # either outcome may be right; the check decided
        if result.rc == 0:
            return "OK", "accepted"
        return (("clean", lines[0][:200]) if len(lines) == 1 and len(lines[0]) <= MAX_LINE
                else ("unclear", " / ".join(lines)[:200]))
    if result.rc == 0:
        return "silent wrong", "hostile input accepted (exit 0)"
    if len(lines) != 1:
        return "unclear", f"{len(lines)} lines: {' / '.join(lines)[:200]}"
    line = lines[0]
    missing = [w for w in case.words if w not in line]
    if result.rc not in case.codes:
        return "unclear", f"exit {result.rc}, not {case.codes}: {line[:200]}"
    if missing:
        return "unclear", f"does not name {missing}: {line[:200]}"
    if len(line) > MAX_LINE:
        return "unclear", f"{len(line)} characters"
    return "clean", line[:200]


def _subst(text: str, tmp: Path, root: Path) -> str:
    return text.replace("{tmp}", str(tmp)).replace("{repo}", str(root))


def run_case(case: Case, work: Path, fx: Fixtures) -> dict:
    """Run one case in a fresh folder under ``work``; returns its record."""
    tmp = Path(tempfile.mkdtemp(prefix=f"{case.id}-", dir=work)) / "case"
    tmp.mkdir()
    for name, content in case.files.items():
        path = tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    try:
        if case.setup is not None:
            case.setup(tmp, fx)
    except Exception as exc:  # noqa: BLE001
        return {"id": case.id, "group": case.group, "category": "unclear",
                "why": f"setup failed: {type(exc).__name__}: {exc}"[:300], "rc": None,
                "wall_s": 0.0}
    argv = [_subst(a, tmp, fx.root) for a in case.argv]
    python = _subst(case.python, tmp, fx.root) if case.python else None
    result = run_cli(argv, tmp, env=fx.env, timeout=case.timeout, python=python,
                     send=case.send, memory_cap=case.memory_cap, fsize=case.fsize)
    verdict = None
    if case.check is not None and result.rc is not None:
        try:
            verdict = case.check(tmp, result, fx)
        except Exception as exc:  # noqa: BLE001
            verdict = ("unclear", f"check failed: {type(exc).__name__}: {exc}"[:300])
    category, why = classify(case, result, verdict)
    shutil.rmtree(tmp.parent, ignore_errors=True)
    return {"id": case.id, "group": case.group, "category": category, "why": why,
            "rc": result.rc, "wall_s": round(result.wall_s, 1),
            "hostile": case.expect not in ("ok",)}


def package_layout(root: Path, dest: Path) -> Path:
    """A folder where ``import prox_env`` is ``root``'s code, laid out as installed."""
    pkg = dest / "prox_env"
    shutil.copytree(root / "prox_env", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    for folder in ("baselines", "agents", "cli", "configs"):
        shutil.copytree(root / folder, pkg / folder, ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def table(records: list[dict]) -> str:
    """The summary: tried / OK / clean / unclear / traceback / silent wrong / data loss /
    hang, over all cases and per group."""
    heads = ["cases", "tried", *CATEGORIES]
    rows = []
    groups = sorted({r["group"] for r in records})
    for name in ["all", *groups]:
        sel = [r for r in records if name == "all" or r["group"] == name]
        rows.append([name, str(len(sel)), *(str(sum(r["category"] == c for r in sel))
                                             for c in CATEGORIES)])
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    """Run the audit and print its table (``--json FILE``: every case's record)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=Path, default=REPO,
                        help="the checkout to audit (default: this one, as installed)")
    parser.add_argument("--only", nargs="*", help="case ids or groups")
    parser.add_argument("--json", type=Path, help="write every case's record here")
    parser.add_argument("--list", action="store_true", help="list the cases and stop")
    args = parser.parse_args(argv)
    cases = [c for c in CASES if not args.only or c.id in args.only or c.group in args.only]
    if args.list:
        for c in cases:
            print(f"{c.group:<10} {c.id:<44} {c.expect:<6} {c.note}")
        return 0
    work = Path(tempfile.mkdtemp(prefix="prox_env_audit_"))
    env = dict(os.environ, PYTHONWARNINGS="ignore", TQDM_DISABLE="1")
    root = args.root.resolve()
    if root != REPO:
        env["PYTHONPATH"] = str(package_layout(root, work / "pkg"))
    fx = Fixtures(root, work, env)
    warm = run_cli([], work, env=env, timeout=1200, python=WARM_UP)  # numba's cache
    if warm.rc != 0:
        print(f"warm-up failed: {warm.stderr[-500:]}")
    records = []
    t0 = time.perf_counter()
    try:
        for case in cases:
            rec = run_case(case, work, fx)
            records.append(rec)
            print(f"{rec['category']:<13} {rec['wall_s']:6.1f} s  {case.id:<44} {rec['why']}",
                  flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print()
    print(table(records))
    print(f"\n{len(records)} cases in {time.perf_counter() - t0:.0f} s")
    if args.json:
        args.json.write_text(json.dumps({"root": str(root), "records": records}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
