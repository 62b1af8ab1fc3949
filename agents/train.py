"""Train a PPO or SAC agent on prox_env.

    prox-env train --algo ppo [--config configs/agents/ppo.yaml] [--timesteps N]
                   [--seed S] [--n-envs K] [--out DIR] [--force]
                   [--resume DIR_OR_ZIP] [--save-replay-buffer]

Output directory layout (one run)::

    DIR/model.zip             latest model (end of the last segment, or where it was interrupted)
    DIR/policy.safetensors    its policy network's tensors   } what evaluate loads: plain data,
    DIR/policy.json           its architecture and spaces    } no pickle (agents/serialization.py)
    DIR/vecnormalize.json     its observation / reward normalisation statistics (numbers)
    DIR/vecnormalize.pkl      the same statistics as VecNormalize pickles them (rl-zoo, SB3)
    DIR/replay_buffer.npz     its replay buffer (SAC with --save-replay-buffer; numpy arrays)
    DIR/.prox-env-run.json    the marker of a prox-env run folder (its command and state)
    DIR/config.yaml           the resolved configuration (what actually ran)
    DIR/env_spec.json         env id, observation layout and spaces (checked on load)
    DIR/training.json         steps, wall time, steps/s; one entry per segment (resumes)
    DIR/best/best_model.zip   best model on the evaluation env (+ best/vecnormalize.json and
                              .pkl, best/policy.safetensors and best/policy.json)
    DIR/checkpoints/          <algo>_<N>_steps.zip with <algo>_vecnormalize_<N>_steps.json and
                              .pkl (+ <algo>_replay_buffer_<N>_steps.npz): CheckpointCallback's
                              names
    DIR/eval/evaluations.npz  evaluation history of the whole run (across resumes)
    DIR/training_curve.png    evaluation return vs steps
    (training.json also holds "demonstration_warm_start": the warm start's losses, when the
    config has a warm_start section)
    DIR/tb/                   TensorBoard logs

Run directories are never overwritten or mixed:

* Every file is written atomically (:func:`prox_env.files.atomic_write`: a temporary file
  renamed over the target), so a full disk or a kill never leaves a truncated model,
  checkpoint or statistics file under its name; a failed write is one line naming the
  file, exit status 1.
* ``--out DIR`` must not exist or be empty; a non-empty DIR is refused (continue it
  with ``--resume DIR``, or pass ``--force`` to delete its contents first: only a folder
  prox-env marked as a run, :data:`prox_env.files.RUN_MARKER`, or one holding nothing but
  the names of this layout). Without
  ``--out`` each run gets a fresh numbered directory, as rl-zoo does: ``runs/<algo>_1``,
  ``runs/<algo>_2``, ... (one more than the highest number there). An output
  location that cannot be written is refused before anything is built.
* Ctrl-C, or SIGTERM (what ``timeout``, ``kill`` and batch schedulers send), saves the
  current model, its normalisation statistics (and replay buffer) as a checkpoint and as
  DIR/model.zip, writes training.json with ``"interrupted": true`` and exits with status
  130 (SIGTERM: 143); ``--resume DIR`` continues from there.
* Resuming reads the model zip without unpickling anything
  (:func:`prox_env.agents.serialization.load_sb3_zip`: SB3's pickled entries are rebuilt
  from this run's config), the statistics from their JSON file (an earlier version's
  ``.pkl`` with the restricted unpickler) and the replay buffer from its ``.npz``; a
  pickled replay buffer of an earlier version needs ``--trust-pickle``.
* ``--resume DIR`` continues from the newest state of DIR (the checkpoint or model.zip
  with the most steps, never best/), with the normalisation statistics and replay
  buffer saved with that state; ``--resume DIR/checkpoints/<algo>_<N>_steps.zip``
  from that checkpoint. It writes into DIR itself (new checkpoints beside the old
  ones, the evaluation history and best model carried on), or into ``--out NEW``.
  ``--timesteps N`` then means N more steps; by default the steps left to the
  config's ``n_timesteps``. Without ``--config`` the run's own config.yaml is used.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import os
import re
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from prox_env import files

from .config import AgentConfig, algo_class, load_agent_config, resolve_policy_kwargs
from .envs import env_spec_record, make_eval_env, make_training_env
from .signals import Terminated, signals_ignored

#: Where runs go without ``--out`` (relative to the working directory).
RUNS_ROOT = Path("runs")
#: The names a prox-env train run directory holds (patterns): ``--force`` clears a folder
#: of an earlier version (no run marker, :data:`prox_env.files.RUN_MARKER`) only if every
#: entry in it is one of these.
RUN_NAMES = ("model.zip", "policy.safetensors", "policy.json", "vecnormalize.json",
             "vecnormalize.pkl", "replay_buffer.npz", "replay_buffer.pkl", "config.yaml",
             "env_spec.json", "training.json", "training_curve.png", "best", "checkpoints",
             "eval", "tb")


class RunDirError(ValueError):
    """An output or resume location that cannot be used; the message says why."""


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM: ``terminated``) during training, after the state was saved
    (``str()`` is the one line the CLI prints; exit status 130, or 143 for SIGTERM)."""

    def __init__(self, algo: str, steps: int, checkpoint: Path, out: Path,
                 terminated: bool = False):
        self.algo, self.steps, self.checkpoint, self.out = algo, steps, Path(checkpoint), Path(out)
        self.terminated = terminated
        super().__init__(f"{'terminated' if terminated else 'interrupted'} at {steps:,} steps; "
                         f"saved {self.checkpoint}; continue with: prox-env train --algo {algo} "
                         f"--resume {self.out}")

    def __str__(self) -> str:
        return self.args[0]


# --------------------------------------------------------------------------------------
# Files of a run: checkpoints, the state to resume from
# --------------------------------------------------------------------------------------


def checkpoint_paths(folder, prefix: str, steps: int) -> tuple[Path, Path, Path]:
    """(model, normalisation (.pkl; its plain twin has ``.json``), replay buffer (.npz)) of
    a checkpoint at ``steps``: SB3's CheckpointCallback's names."""
    folder = Path(folder)
    return (folder / f"{prefix}_{steps}_steps.zip",
            folder / f"{prefix}_vecnormalize_{steps}_steps.pkl",
            folder / f"{prefix}_replay_buffer_{steps}_steps.npz")


def _existing_stats(pkl: Path) -> Path | None:
    """The statistics saved as ``pkl`` names them: the JSON twin if there, else the .pkl."""
    for path in (pkl.with_suffix(".json"), pkl):
        if path.is_file():
            return path
    return None


def _existing_buffer(npz: Path) -> Path | None:
    """A replay buffer saved under ``npz``'s name (or an earlier version's ``.pkl``)."""
    for path in (npz, npz.with_suffix(".pkl")):
        if path.is_file():
            return path
    return None


_CHECKPOINT = re.compile(r"(?P<prefix>.+)_(?P<steps>\d+)_steps\.zip")


@dataclass(frozen=True)
class ResumeState:
    """A saved model to continue, with the files saved with it."""

    model: Path
    steps: int
    #: The normalisation statistics saved with the model (``expected_stats``), or None.
    stats: Path | None
    expected_stats: Path
    replay_buffer: Path | None
    #: The run directory the model belongs to.
    run_dir: Path
    #: Whether no state of ``run_dir`` has more steps.
    newest: bool = True

    def describe(self) -> str:
        """One line saying which state a resume starts from."""
        return (f"resuming from {self.model} at {self.steps:,} steps (normalisation "
                f"{self.stats or 'none'}, replay buffer {self.replay_buffer or 'none'})")


def _zip_steps(path: Path) -> int:
    """``num_timesteps`` stored in an SB3 model zip (its data read as JSON, bounded)."""
    from .serialization import zip_data
    try:
        steps = zip_data(path)["num_timesteps"]
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"num_timesteps {files.shown(steps)}")
        return steps
    except (KeyError, ValueError) as exc:
        raise RunDirError(f"cannot read the step count of {path}: not an SB3 model zip "
                          f"({' '.join(str(exc).split())})") from None


def _read_json(path: Path) -> dict:
    try:
        data = files.read_json(path) if path.is_file() else {}
    except ValueError:
        return {}
    return data if isinstance(data, dict) else {}


def _state_of_zip(zip_path: Path, run_dir: Path | None = None) -> ResumeState:
    """The state of one model zip: a checkpoint ``<prefix>_<N>_steps.zip`` with its
    ``<prefix>_vecnormalize_<N>_steps.pkl``, or any other zip (model.zip) with the
    ``vecnormalize.pkl`` / ``replay_buffer.pkl`` beside it."""
    folder = zip_path.parent
    match = _CHECKPOINT.fullmatch(zip_path.name)
    if match:
        steps = int(match["steps"])
        _, stats, buffer = checkpoint_paths(folder, match["prefix"], steps)
        default_run = folder.parent if folder.name == "checkpoints" else folder
    else:
        stats, buffer = folder / "vecnormalize.pkl", folder / "replay_buffer.npz"
        default_run = folder.parent if folder.name == "best" else folder
        info = _read_json(folder / "training.json") if zip_path.name == "model.zip" else {}
        # (a shipped folder's training.json describes the run, not its best model)
        steps = None if "shipped" in info else info.get("timesteps")
        if not isinstance(steps, int) or isinstance(steps, bool):
            steps = _zip_steps(zip_path)
    return ResumeState(model=zip_path, steps=steps, stats=_existing_stats(stats),
                       expected_stats=stats, replay_buffer=_existing_buffer(buffer),
                       run_dir=run_dir or default_run)


def run_states(run_dir, algo: str) -> list[ResumeState]:
    """Every state of a run directory that can be resumed (its checkpoints and
    model.zip; not best/), oldest first; at equal steps a checkpoint comes last."""
    run_dir = Path(run_dir)
    states = []
    if (run_dir / "model.zip").is_file():
        states.append(_state_of_zip(run_dir / "model.zip", run_dir))
    folder = run_dir / "checkpoints"
    if folder.is_dir():
        for path in folder.iterdir():
            match = _CHECKPOINT.fullmatch(path.name)
            if match and match["prefix"] == algo and path.is_file():
                states.append(_state_of_zip(path, run_dir))
    return sorted(states, key=lambda s: (s.steps, s.model.name != "model.zip"))


def find_resume_state(algo: str, path) -> ResumeState:
    """What ``--resume PATH`` continues: for a run directory its newest state, for a
    zip that model with its own statistics and replay buffer."""
    path = Path(path)
    if path.is_dir():
        states = run_states(path, algo)
        if not states:
            raise RunDirError(f"nothing to resume in {path}: no model.zip and no "
                              f"checkpoints/{algo}_<N>_steps.zip")
        return states[-1]
    if not path.is_file() and path.with_suffix(".zip").is_file():
        path = path.with_suffix(".zip")
    if not path.is_file():
        raise RunDirError(f"--resume {path}: no such run directory or model file")
    state = _state_of_zip(path)
    newest = max((s.steps for s in run_states(state.run_dir, algo)), default=state.steps)
    return dataclasses.replace(state, newest=state.steps >= newest)


def resume_config_path(state: ResumeState) -> Path | None:
    """The configuration a resumed run ran with (its config.yaml), if there is one."""
    path = state.run_dir / "config.yaml"
    return path if path.is_file() else None


# --------------------------------------------------------------------------------------
# The output directory
# --------------------------------------------------------------------------------------


def default_run_dir(algo: str, root=RUNS_ROOT) -> Path:
    """``<root>/<algo>_<N>``, N one more than the highest number already there (rl-zoo's
    numbering)."""
    root = Path(root)
    numbers = [int(m[1]) for p in (root.iterdir() if root.is_dir() else ())
               if (m := re.fullmatch(rf"{re.escape(algo)}_(\d+)", p.name))]
    return root / f"{algo}_{max(numbers, default=0) + 1}"


def _is_within(path: Path, folder: Path) -> bool:
    path, folder = path.resolve(), folder.resolve()
    return path == folder or folder in path.parents


def _ensure_writable(out: Path) -> None:
    """Create ``out`` (and its parents) and check a file can be written in it."""
    if out.exists() and not out.is_dir():
        raise RunDirError(f"run directory {out} exists and is not a directory")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise RunDirError(f"cannot create run directory {out}: {parent} is not a "
                                  f"directory")
            break
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise RunDirError(f"run directory {out} is not writable: "
                          f"{exc.strerror or exc}") from None


def _clear(out: Path) -> None:
    """Delete the contents of a previous run in ``out`` (``--force``): only a folder
    prox-env marked as its run, or one holding nothing but :data:`RUN_NAMES`."""
    if _is_within(Path.cwd(), out):
        raise RunDirError(f"--force would delete {out}, which holds the working directory")
    try:
        files.clear_run_folder(out, what="--out", known=RUN_NAMES)
    except files.InputError as exc:
        raise RunDirError(f"--force: {out} does not look like a prox-env train run directory: "
                          f"{exc}") from None


def prepare_out(algo: str, out=None, *, force: bool = False,
                state: ResumeState | None = None) -> tuple[Path, bool]:
    """(run directory, whether it continues ``state``'s own directory), created and
    checked writable; refuses a non-empty directory unless ``force`` (which deletes its
    contents) or it is the resumed run's own."""
    if out is None:
        out = state.run_dir if state is not None else default_run_dir(algo)
    out = Path(out)
    continuing = state is not None and out.resolve() == state.run_dir.resolve()
    if continuing:
        if not any((out / name).is_dir() for name in ("checkpoints", "eval")):
            raise RunDirError(f"{state.model} is not in a prox-env train run directory (no "
                              f"checkpoints/ or eval/ in {out}): pass --out NEW_DIR to "
                              f"continue it in a new one")
        if force:
            raise RunDirError(f"--force with --resume {state.model} would delete the run it "
                              f"continues; pass --out NEW_DIR to continue elsewhere")
        if not state.newest:
            raise RunDirError(f"{state.model} ({state.steps:,} steps) is not the newest state "
                              f"of {out}; continuing it there would mix two histories: pass "
                              f"--out NEW_DIR")
    elif out.is_dir() and any(out.iterdir()):
        if not force:
            raise RunDirError(f"run directory {out} exists and is not empty: continue it with "
                              f"--resume {out}, or pass --force to delete its contents")
        if state is not None and _is_within(state.model, out):
            raise RunDirError(f"--force would delete {state.model}, the model to resume")
        _clear(out)
    _ensure_writable(out)
    files.mark_run(out, "train")
    return out, continuing


# --------------------------------------------------------------------------------------
# Training
# --------------------------------------------------------------------------------------


def _seed_everything(seed: int) -> None:
    import random

    import numpy as np
    import torch
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def _write_json(path: Path, data: dict) -> None:
    files.write_json(path, data)


def save_model_files(model, train_env, folder: Path, zip_name: str, stats_stem: str,
                     algo: str, *, policy: bool) -> None:
    """A model and its statistics, each written atomically: ``zip_name`` (SB3's zip),
    ``<stats_stem>.json`` (plain numbers) and ``<stats_stem>.pkl`` (VecNormalize's
    pickle, for rl-zoo and SB3 users) when ``train_env`` normalises, and with ``policy``
    the policy format (policy.safetensors + policy.json, what evaluate loads)."""
    from stable_baselines3.common.vec_env import VecNormalize

    from .serialization import save_policy, save_stats
    folder.mkdir(parents=True, exist_ok=True)
    normalized = isinstance(train_env, VecNormalize)
    with files.atomic_write(folder / zip_name) as fh:
        model.save(fh)
    if normalized:
        with files.atomic_path(folder / f"{stats_stem}.pkl") as tmp:
            train_env.save(str(tmp))
        save_stats(train_env, folder / f"{stats_stem}.json")
    if policy:
        save_policy(model, folder, algo=algo,
                    normalization=f"{stats_stem}.json" if normalized else None)


def _callbacks(cfg: AgentConfig, out: Path, train_env, eval_env, save_replay_buffer: bool):
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback

    from .serialization import save_replay_buffer as write_buffer

    class SaveBest(BaseCallback):
        """A new best model of the evaluation: best/best_model.zip with its statistics and
        its policy files, each written atomically."""

        def _on_step(self) -> bool:
            save_model_files(self.model, train_env, out / "best", "best_model.zip",
                             "vecnormalize", cfg.algo, policy=True)
            return True

    class FixedSeedEvalCallback(EvalCallback):
        """EvalCallback on the same episodes at every evaluation: the evaluation env is
        reseeded with ``cfg.eval_seed`` first (model selection uses seeds of its own,
        disjoint from the leaderboard's 0-99 and from any held-out test set).
        evaluations.npz is written to a temporary name and renamed over the file."""

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(cfg.eval_seed)
            result = super()._on_step()
            written = Path(f"{self.log_path}.npz")
            if written.is_file():
                with files.atomic_path(out / "eval" / "evaluations.npz") as tmp:
                    os.replace(written, tmp)
            return result

    class AtomicCheckpointCallback(CheckpointCallback):
        """CheckpointCallback's files under its names, each written atomically (the
        statistics also as JSON, the replay buffer as .npz)."""

        def _on_step(self) -> bool:
            if self.n_calls % self.save_freq == 0:
                steps = self.num_timesteps
                zip_path, stats, buffer = checkpoint_paths(self.save_path, self.name_prefix,
                                                           steps)
                save_model_files(self.model, train_env, Path(self.save_path), zip_path.name,
                                 stats.stem, cfg.algo, policy=False)
                if self.save_replay_buffer and getattr(self.model, "replay_buffer", None) \
                        is not None:
                    write_buffer(self.model, buffer)
            return True

    per_env = max(cfg.n_envs, 1)
    evaluation = FixedSeedEvalCallback(
        eval_env, callback_on_new_best=SaveBest(),
        n_eval_episodes=cfg.eval_episodes, eval_freq=max(cfg.eval_freq // per_env, 1),
        log_path=str(out / "eval"), best_model_save_path=None, deterministic=True, verbose=0)
    evaluation.log_path = str(out / "eval" / f".evaluations.{os.getpid()}.tmp")
    checkpoints = AtomicCheckpointCallback(save_freq=max(cfg.checkpoint_freq // per_env, 1),
                                           save_path=str(out / "checkpoints"),
                                           name_prefix=cfg.algo, save_vecnormalize=True,
                                           save_replay_buffer=save_replay_buffer)
    return evaluation, checkpoints


def _timer():
    """A callback that times the segment from its first step (after the first env step,
    so the kernels' JIT compilation / cache load is not counted): ``.first`` is
    (time, steps) then."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Timer(BaseCallback):
        first: tuple[float, int] | None = None

        def _on_step(self) -> bool:
            if self.first is None:
                self.first = (time.perf_counter(), int(self.model.num_timesteps))
            return True

    return Timer()


def _preload_evaluations(evaluation, source: Path, upto: int) -> int:
    """Give the EvalCallback the history of ``source`` (rows up to ``upto`` steps), so
    evaluations.npz and the curve cover the whole run; returns the rows carried."""
    import numpy as np
    if not source.is_file():
        return 0
    with np.load(source) as data:
        keep = np.asarray(data["timesteps"]) <= upto
        evaluation.evaluations_timesteps = [int(t) for t in np.asarray(data["timesteps"])[keep]]
        evaluation.evaluations_results = [list(map(float, r))
                                          for r in np.asarray(data["results"])[keep]]
        evaluation.evaluations_length = [list(map(int, r))
                                         for r in np.asarray(data["ep_lengths"])[keep]]
        if "successes" in data.files and len(data["successes"]) == len(keep):
            evaluation.evaluations_successes = [list(map(bool, r))
                                                for r in np.asarray(data["successes"])[keep]]
    return len(evaluation.evaluations_timesteps)


def _carry_best(evaluation, state: ResumeState, out: Path, continuing: bool) -> None:
    """best/ is only replaced by a better model: start the callback from the best mean
    reward of the history (copying best/ to a new output directory first)."""
    import numpy as np
    best = state.run_dir / "best" / "best_model.zip"
    if not best.is_file() or not evaluation.evaluations_results:
        return
    if not continuing:
        if _zip_steps(best) > state.steps:  # a best model from after the resumed state
            return
        (out / "best").mkdir(parents=True, exist_ok=True)
        for path in (state.run_dir / "best").iterdir():
            if path.is_file():
                files.copy_file(path, out / "best" / path.name)
    evaluation.best_mean_reward = float(max(np.mean(r) for r in evaluation.evaluations_results))


def _keep_previous_model(state: ResumeState, algo: str) -> None:
    """Continuing in the run's own directory: model.zip will be overwritten, so keep it
    as a checkpoint (with its statistics and buffer) unless one of its step count exists."""
    run = state.run_dir
    if not (run / "model.zip").is_file():
        return
    steps = _state_of_zip(run / "model.zip", run).steps
    model, stats, buffer = checkpoint_paths(run / "checkpoints", algo, steps)
    if model.exists():
        return
    model.parent.mkdir(exist_ok=True)
    for src, dst in ((run / "vecnormalize.pkl", stats),
                     (run / "vecnormalize.json", stats.with_suffix(".json")),
                     (run / "replay_buffer.npz", buffer),
                     (run / "replay_buffer.pkl", buffer.with_suffix(".pkl")),
                     (run / "model.zip", model)):  # the model last: it makes the checkpoint
        if src.is_file():
            files.copy_file(src, dst)


def _check_normalisation(state: ResumeState, normalized: bool) -> None:
    """A model trained with normalisation resumes with its statistics, never fresh ones."""
    if normalized and state.stats is None:
        raise RunDirError(f"{state.model} was trained with normalisation but its statistics "
                          f"{state.expected_stats.with_suffix('.json')} (or .pkl) are missing: "
                          f"refusing to resume with fresh statistics")
    if not normalized and state.stats is not None:
        raise RunDirError(f"{state.model} was trained with normalisation ({state.stats}), but "
                          f"the config has normalize: false")


def resume_objects(cls, cfg: AgentConfig) -> dict:
    """What a resumed model's pickled SB3 entries held, rebuilt from the run's config
    (:func:`prox_env.agents.serialization.load_sb3_zip`'s ``known``): the schedules and
    the training frequency the algorithm rebuilds its own from."""
    from stable_baselines3.common.utils import ConstantSchedule
    params = inspect.signature(cls.__init__).parameters

    def value(name):
        if name in cfg.hyperparams:
            return cfg.hyperparams[name]
        return params[name].default
    known = {}
    if "learning_rate" in params:
        lr = value("learning_rate")
        known["lr_schedule"] = ConstantSchedule(float(lr)) if not callable(lr) else lr
    for name in ("clip_range", "train_freq"):
        if name in params:
            known[name] = value(name)
    return known


#: Hyperparameters a resumed model takes from the config rather than from its file, for
#: every algorithm (SB3's load keeps the saved values, and rebuilds the learning-rate
#: schedule from the saved rate); a class adds its own in ``RESUME_FROM_CONFIG``
#: (CAPSPPO: its smoothness terms).
RESUME_FROM_CONFIG = ("learning_rate",)


def resume_from_config(cls) -> tuple[str, ...]:
    """The hyperparameters a resumed ``cls`` model takes from the config:
    :data:`RESUME_FROM_CONFIG` and the class's own ``RESUME_FROM_CONFIG``."""
    own = tuple(getattr(cls, "RESUME_FROM_CONFIG", ()))
    return RESUME_FROM_CONFIG + tuple(k for k in own if k not in RESUME_FROM_CONFIG)


def _check_kept_hyperparams(model, cfg: AgentConfig, applied: dict) -> None:
    """Refuse a resume whose config sets a plain hyperparameter (a number, string or bool)
    to another value than the resumed model keeps from its file: SB3's load would keep the
    file's silently. Those the config sets anew (``applied``) are not checked."""
    for key, want in cfg.hyperparams.items():
        if key in applied or not isinstance(want, (bool, int, float, str)):
            continue
        have = getattr(model, key, None)
        if not isinstance(have, (bool, int, float, str)) \
                or isinstance(have, bool) != isinstance(want, bool) \
                or isinstance(have, str) != isinstance(want, str):
            continue  # not a plain value, or one SB3 turned into another kind ("auto")
        same = (have == want if isinstance(want, (bool, str))
                else math.isclose(float(have), float(want), rel_tol=1e-12, abs_tol=0.0))
        if not same:
            raise RunDirError(f"--resume: the config's {key} = {want!r} differs from the resumed "
                              f"model's {have!r}, which a resume keeps; use the model's value "
                              f"or train a new run (taken from the config on resume: "
                              f"{', '.join(resume_from_config(type(model)))})")


def _load_resume(cls, state: ResumeState, train_env, cfg: AgentConfig, out: Path, verbose: int):
    """The model of ``state`` on ``train_env``, with its normalisation statistics and
    replay buffer, none of them unpickled (module docstring)."""
    from stable_baselines3.common.vec_env import VecNormalize

    from .policies import PolicyLoadError, check_env_spec
    from .serialization import UnsafeModelFile, load_replay_buffer, load_sb3_zip, load_stats
    normalized = isinstance(train_env, VecNormalize)
    _check_normalisation(state, normalized)
    spec = state.run_dir / "env_spec.json"
    check_env_spec(spec if spec.is_file() else None, train_env)
    try:
        # what the config sets anew on a resume (RESUME_FROM_CONFIG), not the saved values
        overrides = {k: cfg.hyperparams[k] for k in resume_from_config(cls)
                     if k in cfg.hyperparams}
        model = load_sb3_zip(cls, state.model, env=train_env, known=resume_objects(cls, cfg),
                             device="cpu", tensorboard_log=str(out / "tb"), verbose=verbose,
                             **overrides)
    except UnsafeModelFile:
        raise
    except Exception as exc:  # SB3 raises assorted errors for a wrong or corrupt file
        raise PolicyLoadError(f"cannot load {cfg.algo.upper()} model {state.model}: "
                              f"{files.shown(' '.join(str(exc).split()), 200)}") from exc
    _check_kept_hyperparams(model, cfg, overrides)
    if model.num_timesteps != state.steps:
        raise RunDirError(f"{state.model} holds {model.num_timesteps:,} steps, not the "
                          f"{state.steps:,} its name or training.json says")
    if normalized:
        load_stats(state.stats).apply_to(train_env)
    if state.replay_buffer is not None and hasattr(model, "load_replay_buffer"):
        load_replay_buffer(model, state.replay_buffer)
        if model.replay_buffer.n_envs != train_env.num_envs:
            raise RunDirError(f"{state.replay_buffer} holds {model.replay_buffer.n_envs} envs' "
                              f"transitions, this run has n_envs {train_env.num_envs}")
    return model


def _previous_segments(state: ResumeState | None) -> list[dict]:
    """The segments of the resumed run that led to its state."""
    if state is None:
        return []
    info = _read_json(state.run_dir / "training.json")
    segments = info.get("segments")
    if not isinstance(segments, list):  # a training.json of before segments
        if not isinstance(info.get("timesteps"), int):
            return []
        segments = [{"start_steps": 0, "end_steps": info["timesteps"],
                     "wall_time_s": info.get("wall_time_s"),
                     "steps_per_s": info.get("timesteps_per_s"), "interrupted": False}]
    return [s for s in segments if isinstance(s, dict)
            and isinstance(s.get("start_steps"), int) and s["start_steps"] < state.steps]


def with_progress_discount(cfg: AgentConfig) -> AgentConfig:
    """``cfg`` with ``reward_weights.progress_discount`` set to the algorithm's γ when the
    training reward has a progress term and leaves its discount out (the shaping
    γΦ(s') − Φ(s) then matches the discounted objective the algorithm maximises; with the
    undiscounted Φ(s') − Φ(s) it adds (1 − γ)|Φ| a step). Every other config unchanged."""
    rw = cfg.env_kwargs.get("reward_weights")
    if not isinstance(rw, dict) or not rw.get("progress") or "progress_discount" in rw:
        return cfg
    gamma = cfg.hyperparams.get("gamma")
    if gamma is None:  # the SB3 class's default
        from .config import constructor_parameters
        gamma = constructor_parameters(algo_class(cfg.algo))["gamma"].default
    env_kwargs = {**cfg.env_kwargs, "reward_weights": {**rw, "progress_discount": float(gamma)}}
    return dataclasses.replace(cfg, env_kwargs=env_kwargs)


def train(cfg: AgentConfig, out_dir=None, *, resume=None, timesteps: int | None = None,
          force: bool = False, save_replay_buffer: bool | None = None, callback=None,
          progress_bar: bool = True, verbose: int = 0):
    """Train according to ``cfg`` into ``out_dir``; returns the trained model.

    ``out_dir``: a new or empty directory (``force``: delete a previous run's contents
    first); None: ``runs/<algo>_<N>``, or with ``resume`` the resumed run's directory.
    ``resume``: a run directory (its newest state), a model zip (module docstring) or
    a :class:`ResumeState`.
    ``timesteps``: the steps of this segment (default: ``cfg.n_timesteps``, resuming the
    steps left to it). ``save_replay_buffer``: save SAC's replay buffer with the
    checkpoints and the model (None: if the resumed state has one). ``callback``: more
    SB3 callbacks. Ctrl-C saves the state and raises :class:`TrainingInterrupted`.
    """
    state = resume if isinstance(resume, ResumeState) or resume is None \
        else find_resume_state(cfg.algo, resume)
    if state is not None:  # (envs.make_training_env normalises when cfg.normalize is truthy)
        _check_normalisation(state, cfg.normalizes)
    out, continuing = prepare_out(cfg.algo, out_dir, force=force, state=state)
    start = state.steps if state is not None else 0
    if timesteps is None:
        timesteps = cfg.n_timesteps - start
        if timesteps <= 0:
            raise RunDirError(f"{state.model} is at {start:,} steps, the config's n_timesteps "
                              f"({cfg.n_timesteps:,}) is reached: pass --timesteps N to train "
                              f"N more")
    if save_replay_buffer is None:
        save_replay_buffer = state is not None and state.replay_buffer is not None
    cfg = with_progress_discount(dataclasses.replace(cfg, n_timesteps=start + timesteps))
    if state is not None:
        print(state.describe())
        if not continuing:
            print(f"continuing in {out}")
    else:
        print(f"training {cfg.algo.upper()} in {out}")

    import torch
    from stable_baselines3.common.callbacks import CallbackList, ProgressBarCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(cfg.torch_threads)
    _seed_everything(cfg.seed)
    if cfg.vec_env == "subproc":  # worker processes inherit an ignored Ctrl-C and SIGTERM:
        with signals_ignored():   # the main process alone stops and saves, no tracebacks
            train_env = make_training_env(cfg)
    else:
        train_env = make_training_env(cfg)
    eval_env = make_eval_env(cfg)
    cls = algo_class(cfg.algo)
    try:
        if state is not None:
            model = _load_resume(cls, state, train_env, cfg, out, verbose)
        else:
            model = cls(cfg.policy, train_env,
                        policy_kwargs=resolve_policy_kwargs(cfg.policy_kwargs),
                        tensorboard_log=str(out / "tb"), seed=cfg.seed, verbose=verbose,
                        device="cpu", **cfg.hyperparams)
        warm = None
        if state is None and cfg.init_actor is not None:
            from .rlpd import init_actor_from
            warm = init_actor_from(model, train_env, cfg.init_actor)
        if state is None and cfg.warm_start is not None:
            from .warmstart import warm_start
            warm = warm_start(model, train_env, cfg.warm_start, seed=cfg.seed)
        save_replay_buffer = bool(save_replay_buffer and hasattr(model, "replay_buffer"))
        evaluation, checkpoints = _callbacks(cfg, out, train_env, eval_env, save_replay_buffer)
        if state is not None:
            if continuing:
                _keep_previous_model(state, cfg.algo)
            _preload_evaluations(evaluation, state.run_dir / "eval" / "evaluations.npz", start)
            _carry_best(evaluation, state, out, continuing)
            # evaluations and checkpoints stay on the run's global step grid
            for cb in (evaluation, checkpoints):
                cb.n_calls = start // max(cfg.n_envs, 1)
        files.write_text(out / "config.yaml", yaml.safe_dump(cfg.to_zoo(), sort_keys=False))
        files.write_json(out / "env_spec.json", {**env_spec_record(cfg.env_id, cfg.env_kwargs),
                                                 "normalize": cfg.normalizes})
        timer = _timer()
        callbacks = [timer, evaluation, checkpoints]
        progress = ProgressBarCallback() if progress_bar else None
        if progress is not None:
            callbacks.append(progress)
        if callback is not None:
            callbacks += list(callback) if isinstance(callback, (list, tuple)) else [callback]

        t0 = time.perf_counter()
        interrupted = terminated = False
        try:
            model.learn(total_timesteps=timesteps, callback=CallbackList(callbacks),
                        progress_bar=False, reset_num_timesteps=state is None,
                        tb_log_name=cfg.algo)
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (signals.Terminated)
            interrupted, terminated = True, isinstance(exc, Terminated)
        with signals_ignored():  # a second signal must not cut the state being written
            t1 = time.perf_counter()
            if progress is not None and getattr(progress, "pbar", None) is not None:
                progress.pbar.close()
            end = int(model.num_timesteps)
            wall = t1 - t0
            if timer.first is not None and end > timer.first[1] and t1 > timer.first[0]:
                rate = (end - timer.first[1]) / (t1 - timer.first[0])
            else:
                rate = (end - start) / wall if wall > 0 else 0.0
            segment = {"start_steps": start, "end_steps": end, "wall_time_s": wall,
                       "steps_per_s": rate, "interrupted": interrupted,
                       "resumed_from": str(state.model) if state is not None else None}
            segments = _previous_segments(state) + [segment]
            summary = {"algo": cfg.algo, "timesteps": end, "wall_time_s": wall,
                       "timesteps_per_s": rate, "interrupted": interrupted,
                       "total_timesteps": end,
                       "total_wall_time_s": sum(s.get("wall_time_s") or 0.0 for s in segments),
                       "segments": segments}
            previous = _read_json(state.run_dir / "training.json") if state is not None else {}
            if warm is not None:  # (shipped folders' "warm_start" says where a model came from)
                summary["demonstration_warm_start"] = warm
            elif "demonstration_warm_start" in previous:
                summary["demonstration_warm_start"] = previous["demonstration_warm_start"]
            checkpoint = _save_state(model, train_env, out, cfg.algo, end, interrupted,
                                     save_replay_buffer)
            _write_json(out / "training.json", summary)
            from .plots import plot_training_curve
            plot_training_curve(out / "eval" / "evaluations.npz", out / "training_curve.png",
                                title=f"{cfg.algo.upper()} on {cfg.eval_env_id}")
    finally:
        for env in (train_env, eval_env):
            try:
                env.close()
            except Exception:  # noqa: BLE001 (workers may be gone after Ctrl-C)
                pass
    if interrupted:
        raise TrainingInterrupted(cfg.algo, end, checkpoint, out, terminated=terminated)
    return model


def _save_state(model, train_env, out: Path, algo: str, steps: int, interrupted: bool,
                save_replay_buffer: bool) -> Path:
    """model.zip, its policy files and statistics (+ replay_buffer.npz), each atomically;
    interrupted, also a checkpoint named as CheckpointCallback names them. Returns the
    checkpoint (or model.zip)."""
    from .serialization import save_replay_buffer as write_buffer
    saved = out / "model.zip"
    if interrupted:
        zip_path, stats, buffer = checkpoint_paths(out / "checkpoints", algo, steps)
        save_model_files(model, train_env, zip_path.parent, zip_path.name, stats.stem, algo,
                         policy=False)
        if save_replay_buffer and model.replay_buffer is not None:
            write_buffer(model, buffer)
        saved = zip_path
    save_model_files(model, train_env, out, "model.zip", "vecnormalize", algo, policy=True)
    buffer = out / "replay_buffer.npz"
    if save_replay_buffer and model.replay_buffer is not None:
        if interrupted:
            files.copy_file(checkpoint_paths(out / "checkpoints", algo, steps)[2], buffer)
        else:
            write_buffer(model, buffer)
    else:
        for old in (buffer, buffer.with_suffix(".pkl")):  # an earlier segment's: not this model's
            old.unlink(missing_ok=True)
    return saved


def train_from_cli(algo: str, config=None, timesteps=None, seed=None, n_envs=None, out=None,
                   resume=None, progress_bar=True, force: bool = False,
                   save_replay_buffer: bool | None = None) -> Path:
    """``prox-env train``: load the config (resuming: the run's own config.yaml unless
    ``config`` is given), apply the overrides and train; returns the run directory."""
    state = find_resume_state(algo, resume) if resume is not None else None
    if config is None and state is not None:
        config = resume_config_path(state)
    cfg = load_agent_config(config, algo=algo)
    overrides = {k: v for k, v in (("seed", seed), ("n_envs", n_envs)) if v is not None}
    if timesteps is not None and state is None:
        overrides["n_timesteps"] = timesteps
    cfg = dataclasses.replace(cfg, **overrides)
    if out is None and state is None:
        out = default_run_dir(algo)
    elif out is None:
        out = state.run_dir
    if save_replay_buffer is None:
        save_replay_buffer = cfg.save_replay_buffer
    train(cfg, out, resume=state,
          timesteps=timesteps if state is not None else None, force=force,
          save_replay_buffer=save_replay_buffer, progress_bar=progress_bar)
    return Path(out)
