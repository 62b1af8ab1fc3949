"""prox-env train's run directories: never overwritten or mixed, Ctrl-C saves a state
that --resume continues exactly (model, normalisation, replay buffer, evaluation
history), resume picks the newest state, and training.json's throughput."""

import dataclasses
import functools
import json
import os
import pickle
import shutil

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from prox_env.agents import train as train_module  # noqa: E402
from prox_env.agents.config import load_agent_config  # noqa: E402
from prox_env.agents.train import (RunDirError, TrainingInterrupted,  # noqa: E402
                                   default_run_dir, find_resume_state, prepare_out, train)
from prox_env.cli import main  # noqa: E402

#: tiny runs (as tests/test_agents.py): a few hundred steps of 20 s episodes, [16, 16]
TINY = {
    "ppo": dict(n_timesteps=256, n_envs=2, eval_freq=128, checkpoint_freq=128,
                hyperparams={"n_steps": 64, "batch_size": 64, "n_epochs": 1}),
    "sac": dict(n_timesteps=200, n_envs=2, eval_freq=100, checkpoint_freq=100,
                hyperparams={"learning_starts": 50, "buffer_size": 1000, "batch_size": 32}),
}
INTERRUPT_AT = 200  # not a multiple of the checkpoint period: the interrupt's own checkpoint
LONG = 10**7  # n_timesteps of the interrupted runs: only the interrupt ends them


def tiny_config(algo, **extra):
    cfg = load_agent_config(algo=algo)
    small = dict(TINY[algo])
    small["hyperparams"] = {**cfg.hyperparams, **small["hyperparams"]}
    small["policy_kwargs"] = {**cfg.policy_kwargs, "net_arch": [16, 16]}
    small["env_kwargs"] = {**cfg.env_kwargs, "tf": 20.0}
    return dataclasses.replace(cfg, **{**small, **extra})


def config_file(folder, algo, **extra):
    path = folder / f"{algo}_tiny.yaml"
    path.write_text(yaml.safe_dump(tiny_config(algo, **extra).to_zoo(), sort_keys=False))
    return str(path)


def interrupt_after(steps):
    """A callback that presses Ctrl-C once the model has taken ``steps`` steps."""
    from stable_baselines3.common.callbacks import BaseCallback

    class CtrlC(BaseCallback):
        def _on_step(self):
            if self.model.num_timesteps >= steps:
                raise KeyboardInterrupt
            return True

    return CtrlC()


def record_training_start(record):
    """A callback noting what the model starts ``learn`` with."""
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

    class Record(BaseCallback):
        def _on_training_start(self):
            record["num_timesteps"] = self.model.num_timesteps
            evals = [cb for cb in self.locals["callback"].callbacks
                     if isinstance(cb, EvalCallback)]
            record["best_mean_reward"] = evals[0].best_mean_reward
            record["evaluations"] = list(evals[0].evaluations_timesteps)

        def _on_step(self):
            return True

    return Record()


@pytest.fixture
def loaded(monkeypatch):
    """What the resumed model and training env hold right after the resume loaded them
    (before ``learn`` resets the env)."""
    seen = {}
    original = train_module._load_resume

    def spy(cls, state, train_env, cfg, out, verbose):
        model = original(cls, state, train_env, cfg, out, verbose)
        seen["state"] = state
        if hasattr(train_env, "obs_rms"):
            seen["obs_count"] = float(train_env.obs_rms.count)
            seen["obs_mean"] = np.array(train_env.obs_rms.mean)
        if getattr(model, "replay_buffer", None) is not None:
            seen["buffer_size"] = model.replay_buffer.size()
        return model

    monkeypatch.setattr(train_module, "_load_resume", spy)
    return seen


def with_callback(monkeypatch, callback):
    """Make the CLI's train() run with ``callback`` too."""
    monkeypatch.setattr(train_module, "train", functools.partial(train, callback=callback))


def nothing_built(monkeypatch):
    def fail(*args, **kwargs):
        raise AssertionError("the env was built before the output was checked")
    monkeypatch.setattr(train_module, "make_training_env", fail)


def one_line(err):
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    return lines[0]


# ------------------------------------------------------------------ the output directory

@pytest.mark.slow  # trains
def test_an_existing_run_is_refused_and_force_starts_clean(tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    conf = config_file(tmp_path, "ppo")
    args = ["train", "--algo", "ppo", "--config", conf, "--out", str(out), "--no-progress"]
    assert main(args) == 0
    first = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    capsys.readouterr()

    with monkeypatch.context() as m:
        nothing_built(m)
        assert main(args) == 2
    line = one_line(capsys.readouterr().err)
    assert f"--resume {out}" in line and "--force" in line
    assert first == {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}

    (out / "best" / "stale.txt").write_text("from the first run")
    (out / "checkpoints" / "ppo_999999_steps.zip").write_text("from the first run")
    assert main(args + ["--force"]) == 0
    after = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    assert not (out / "best" / "stale.txt").exists()
    assert not (out / "checkpoints" / "ppo_999999_steps.zip").exists()
    assert all(after[p] > first[p] for p in first if p in after)  # every file is new
    assert (out / "model.zip").is_file() and (out / "best" / "best_model.zip").is_file()


def test_force_deletes_only_a_run_directory(tmp_path, monkeypatch):
    nothing_built(monkeypatch)
    folder = tmp_path / "notes"
    folder.mkdir()
    (folder / "thesis.tex").write_text("keep me")
    with pytest.raises(RunDirError, match="does not look like a prox-env train run"):
        prepare_out("ppo", folder, force=True)
    assert (folder / "thesis.tex").is_file()


@pytest.mark.slow  # trains
def test_default_out_is_a_fresh_numbered_directory(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert default_run_dir("ppo") == train_module.RUNS_ROOT / "ppo_1"
    for name in ("ppo_1", "ppo_3", "sac_7", "ppo_x"):
        (tmp_path / "runs" / name).mkdir(parents=True)
    (tmp_path / "runs" / "ppo_1" / "model.zip").write_text("an earlier run")
    assert default_run_dir("ppo").name == "ppo_4" and default_run_dir("sac").name == "sac_8"
    assert main(["train", "--algo", "ppo", "--config", config_file(tmp_path, "ppo"),
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "runs/ppo_4" in out.splitlines()[0]
    assert (tmp_path / "runs" / "ppo_4" / "model.zip").is_file()
    assert (tmp_path / "runs" / "ppo_1" / "model.zip").read_text() == "an earlier run"


def test_an_unwritable_out_is_refused_at_once(tmp_path, capsys, monkeypatch):
    nothing_built(monkeypatch)
    conf = config_file(tmp_path, "ppo")
    (tmp_path / "a_file").write_text("")
    assert main(["train", "--algo", "ppo", "--config", conf,
                 "--out", str(tmp_path / "a_file" / "run")]) == 2
    assert "is not a directory" in one_line(capsys.readouterr().err)
    if os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o500)
        try:
            assert main(["train", "--algo", "ppo", "--config", conf,
                         "--out", str(locked / "run")]) == 2
            assert "not writable" in one_line(capsys.readouterr().err)
        finally:
            locked.chmod(0o700)


# ------------------------------------------------------------------ Ctrl-C and resume

@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """A PPO run stopped by Ctrl-C at INTERRUPT_AT steps through the CLI: (run, config,
    exit status, stderr)."""
    root = tmp_path_factory.mktemp("interrupted")
    out = root / "run"
    conf = config_file(root, "ppo", n_timesteps=LONG)
    mp = pytest.MonkeyPatch()
    import io
    import sys
    err = io.StringIO()
    try:
        with_callback(mp, interrupt_after(INTERRUPT_AT))
        mp.setattr(sys, "stderr", err)
        rc = main(["train", "--algo", "ppo", "--config", conf, "--out", str(out),
                   "--no-progress"])
    finally:
        mp.undo()
    return out, conf, rc, err.getvalue()


def copy_run(run, tmp_path):
    dest = tmp_path / "copy"
    shutil.copytree(run, dest)
    return dest


@pytest.mark.slow  # trains (the interrupted fixture)
def test_ctrl_c_saves_a_checkpoint_and_exits_130(interrupted):
    out, _, rc, err = interrupted
    n = INTERRUPT_AT
    assert rc == 130
    assert one_line(err) == (f"prox-env train: interrupted at {n} steps; saved "
                             f"{out}/checkpoints/ppo_{n}_steps.zip; continue with: "
                             f"prox-env train --algo ppo --resume {out}")
    for name in (f"checkpoints/ppo_{n}_steps.zip", f"checkpoints/ppo_vecnormalize_{n}_steps.pkl",
                 "model.zip", "vecnormalize.pkl", "config.yaml", "env_spec.json"):
        assert (out / name).is_file(), name
    info = json.loads((out / "training.json").read_text())
    assert info["interrupted"] is True and info["timesteps"] == n
    assert info["segments"] == [dict(info["segments"][0], start_steps=0, end_steps=n,
                                     interrupted=True)]
    state = find_resume_state("ppo", out)
    assert state.steps == n and state.model.name == f"ppo_{n}_steps.zip"


@pytest.mark.slow  # trains (the interrupted fixture)
def test_training_json_steps_per_s_counts_the_steps_taken(interrupted):
    info = json.loads((interrupted[0] / "training.json").read_text())
    for key in ("algo", "timesteps", "wall_time_s", "timesteps_per_s"):  # public keys
        assert key in info
    segment = info["segments"][-1]
    assert segment["end_steps"] - segment["start_steps"] == INTERRUPT_AT
    # LONG / wall would be the configured steps over the wall time: orders of magnitude more
    assert 0 < info["timesteps_per_s"] == segment["steps_per_s"]
    assert info["timesteps_per_s"] < 1e-3 * LONG / info["wall_time_s"]
    assert info["total_timesteps"] == INTERRUPT_AT
    assert info["total_wall_time_s"] == pytest.approx(info["wall_time_s"])


@pytest.mark.slow  # trains
def test_resume_continues_the_interrupted_run(interrupted, tmp_path, capsys, monkeypatch,
                                              loaded):
    run = copy_run(interrupted[0], tmp_path)
    n = INTERRUPT_AT
    saved = pickle.loads((run / "checkpoints" / f"ppo_vecnormalize_{n}_steps.pkl").read_bytes())
    first_evals = dict(np.load(run / "eval" / "evaluations.npz"))
    assert len(first_evals["timesteps"]) >= 1
    start = {}
    with_callback(monkeypatch, record_training_start(start))
    assert main(["train", "--algo", "ppo", "--resume", str(run), "--timesteps", "128",
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0] == (
        f"resuming from {run}/checkpoints/ppo_{n}_steps.zip at {n} steps (normalisation "
        f"{run}/checkpoints/ppo_vecnormalize_{n}_steps.json, replay buffer none)")
    # the model and its normalisation statistics continue; obs_rms.count does not restart
    assert start["num_timesteps"] == n
    assert loaded["obs_count"] == saved.obs_rms.count > n
    np.testing.assert_array_equal(loaded["obs_mean"], saved.obs_rms.mean)
    # the evaluation history and the best reward carried on, on the run's step grid
    assert start["evaluations"] == list(first_evals["timesteps"])
    assert start["best_mean_reward"] == pytest.approx(first_evals["results"].mean(axis=1).max())
    evals = np.load(run / "eval" / "evaluations.npz")
    k = len(first_evals["timesteps"])
    np.testing.assert_array_equal(evals["timesteps"][:k], first_evals["timesteps"])
    np.testing.assert_array_equal(evals["results"][:k], first_evals["results"])
    assert len(evals["timesteps"]) > k and all(t % 128 == 0 for t in evals["timesteps"])
    info = json.loads((run / "training.json").read_text())
    assert info["interrupted"] is False and info["timesteps"] >= n + 128
    assert [(s["start_steps"], s["end_steps"], s["interrupted"]) for s in info["segments"]] \
        == [(0, n, True), (n, info["timesteps"], False)]
    assert info["total_wall_time_s"] == pytest.approx(sum(s["wall_time_s"]
                                                          for s in info["segments"]))
    # new checkpoints beside the old ones, the interrupted state kept
    assert (run / "checkpoints" / f"ppo_{n}_steps.zip").is_file()
    assert (run / "checkpoints" / "ppo_256_steps.zip").is_file()
    newest = find_resume_state("ppo", run)
    assert (newest.model, newest.steps) == (run / "model.zip", info["timesteps"])
    # the config's n_timesteps is now this segment's target
    assert load_agent_config(run / "config.yaml", algo="ppo").n_timesteps == n + 128


@pytest.mark.slow  # trains
def test_resume_from_a_checkpoint_takes_its_own_statistics(interrupted, tmp_path, capsys,
                                                           loaded):
    run = interrupted[0]
    ckpt = run / "checkpoints" / "ppo_128_steps.zip"
    stats = run / "checkpoints" / "ppo_vecnormalize_128_steps.json"  # (beside its .pkl twin)
    state = find_resume_state("ppo", ckpt)
    assert (state.steps, state.stats, state.run_dir, state.newest) == (128, stats, run, False)
    assert find_resume_state("ppo", run / "checkpoints" / "ppo_128_steps").model == ckpt
    # an older state continued in its own run would mix two histories
    with pytest.raises(RunDirError, match="not the newest state"):
        train(tiny_config("ppo"), run, resume=ckpt, timesteps=128, progress_bar=False)
    out = tmp_path / "branch"
    model = train(tiny_config("ppo"), out, resume=ckpt, timesteps=128, progress_bar=False)
    assert loaded["obs_count"] == pickle.loads(stats.with_suffix(".pkl").read_bytes()).obs_rms.count
    assert model.num_timesteps == 256
    evals = np.load(out / "eval" / "evaluations.npz")["timesteps"]
    assert list(evals) == [128, 256]  # the history up to the checkpoint, then this segment
    assert f"normalisation {stats}" in capsys.readouterr().out


@pytest.mark.slow  # trains (the interrupted fixture)
def test_resume_refuses_a_normalised_model_without_its_statistics(interrupted, tmp_path,
                                                                 monkeypatch):
    nothing_built(monkeypatch)
    run = copy_run(interrupted[0], tmp_path)
    for suffix in (".pkl", ".json"):
        (run / "checkpoints" / f"ppo_vecnormalize_128_steps{suffix}").unlink()
    with pytest.raises(RunDirError, match="statistics .*ppo_vecnormalize_128_steps.json "
                                          r"\(or .pkl\) are missing"):
        train(tiny_config("ppo"), tmp_path / "new", resume=run / "checkpoints" /
              "ppo_128_steps.zip", timesteps=128, progress_bar=False)
    assert not (tmp_path / "new").exists()  # refused before anything was made


def test_resume_picks_the_newest_state_never_best(tmp_path):
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "best").mkdir()
    for steps in (100, 300):
        for name in (f"ppo_{steps}_steps.zip", f"ppo_vecnormalize_{steps}_steps.pkl"):
            (run / "checkpoints" / name).write_text("")
    (run / "checkpoints" / "sac_900_steps.zip").write_text("")  # another algorithm's
    for name in ("model.zip", "vecnormalize.pkl", "best/best_model.zip", "best/vecnormalize.pkl"):
        (run / name).write_text("")

    def newest():
        s = find_resume_state("ppo", run)
        return s.model.relative_to(run).as_posix(), s.steps, s.stats.relative_to(run).as_posix()

    (run / "training.json").write_text(json.dumps({"timesteps": 500}))
    assert newest() == ("model.zip", 500, "vecnormalize.pkl")
    (run / "training.json").write_text(json.dumps({"timesteps": 200}))
    assert newest() == ("checkpoints/ppo_300_steps.zip", 300,
                        "checkpoints/ppo_vecnormalize_300_steps.pkl")
    (run / "training.json").write_text(json.dumps({"timesteps": 300}))  # a tie: the checkpoint
    assert newest()[0] == "checkpoints/ppo_300_steps.zip"
    with pytest.raises(RunDirError, match="nothing to resume"):
        find_resume_state("ppo", run / "best")


@pytest.mark.slow  # trains (the interrupted fixture)
def test_resume_output_rules(interrupted, tmp_path):
    run = interrupted[0]
    state = find_resume_state("ppo", run)
    with pytest.raises(RunDirError, match="--force with --resume"):
        prepare_out("ppo", None, force=True, state=state)
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "config.yaml").write_text("")
    with pytest.raises(RunDirError, match="exists and is not empty"):
        prepare_out("ppo", taken, state=state)
    with pytest.raises(RunDirError, match="would delete .*the model to resume"):
        prepare_out("ppo", run.parent, force=True, state=state)


@pytest.mark.slow  # trains (the interrupted fixture)
def test_resume_at_the_configs_steps_asks_for_timesteps(interrupted, tmp_path):
    run = copy_run(interrupted[0], tmp_path)
    with pytest.raises(RunDirError, match="pass --timesteps N"):
        train(tiny_config("ppo", n_timesteps=INTERRUPT_AT), run, resume=run, progress_bar=False)


# ------------------------------------------------------------------ SAC's replay buffer

def _buffer_size(path):
    """Transitions in a replay buffer file (.npz: prox_env.agents.serialization)."""
    import json as json_
    with np.load(path, allow_pickle=False) as data:
        meta = json_.loads(str(data["__meta__"]))
    return meta["buffer_size"] if meta["full"] else meta["pos"]


@pytest.mark.slow  # trains
def test_sac_replay_buffer_is_saved_and_resumed(tmp_path, capsys, loaded):
    run = tmp_path / "sac"
    cfg = tiny_config("sac", n_timesteps=LONG)
    n = 150
    with pytest.raises(TrainingInterrupted) as exc:
        train(cfg, run, save_replay_buffer=True, callback=interrupt_after(n), progress_bar=False)
    assert exc.value.steps == n and exc.value.checkpoint == run / "checkpoints" / \
        f"sac_{n}_steps.zip"
    buffer = run / "checkpoints" / f"sac_replay_buffer_{n}_steps.npz"
    assert buffer.is_file() and (run / "replay_buffer.npz").is_file()
    assert (run / "checkpoints" / "sac_replay_buffer_100_steps.npz").is_file()  # periodic
    saved = _buffer_size(buffer)
    assert saved >= n // cfg.n_envs - 1  # (the step being taken when Ctrl-C came may be lost)
    capsys.readouterr()
    model = train(cfg, None, resume=run, timesteps=50, progress_bar=False)
    assert f"replay buffer {buffer})" in capsys.readouterr().out
    assert loaded["buffer_size"] == saved
    assert model.replay_buffer.size() == saved + 50 // cfg.n_envs  # a true continuation
    # the replay buffer is kept saving (as the resumed run did), for the next resume
    assert _buffer_size(run / "replay_buffer.npz") == model.replay_buffer.size()


# ------------------------------------------------------------------ issue 20: SIGTERM
def terminate_after(steps):
    """A callback that sends this process SIGTERM (what timeout / a scheduler sends) once
    the model has taken ``steps`` steps."""
    import signal

    from stable_baselines3.common.callbacks import BaseCallback

    class Term(BaseCallback):
        def _on_step(self):
            if self.model.num_timesteps >= steps:
                os.kill(os.getpid(), signal.SIGTERM)
            return True

    return Term()


def test_sigterm_saves_like_ctrl_c_exits_143_and_resumes(tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    conf = config_file(tmp_path, "ppo", n_timesteps=LONG)
    with_callback(monkeypatch, terminate_after(INTERRUPT_AT))
    rc = main(["train", "--algo", "ppo", "--config", conf, "--out", str(out), "--no-progress"])
    assert rc == 143
    assert one_line(capsys.readouterr().err).startswith(
        f"prox-env train: terminated at {INTERRUPT_AT} steps; saved {out}/checkpoints/")
    for name in ("model.zip", "policy.safetensors", "policy.json", "vecnormalize.json",
                 "training.json", f"checkpoints/ppo_{INTERRUPT_AT}_steps.zip"):
        assert (out / name).is_file(), name
    assert json.loads((out / "training.json").read_text())["interrupted"] is True
    from prox_env import files
    assert files.read_marker(out)["state"] == "interrupted"
    monkeypatch.setattr(train_module, "train", train)
    assert main(["train", "--algo", "ppo", "--resume", str(out), "--timesteps", "64",
                 "--no-progress"]) == 0
    info = json.loads((out / "training.json").read_text())
    assert info["interrupted"] is False and info["timesteps"] >= INTERRUPT_AT + 64
