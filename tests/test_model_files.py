"""Model files are data: loading one never runs code that came with it (issue 20).

Crafted files whose pickles would write a marker file (``os.system("touch ...")``): an SB3
zip with such an entry in ``data``, a ``vecnormalize.pkl``, a pickled replay buffer, a
``policy.pth`` that is not plain tensors. The marker never appears unless the user passes
``--trust-pickle`` (then it does: the flag does what the README warns of). The shipped
agents and ``prox-env train`` outputs load without any unpickling at all.
"""

import importlib.util
import json
import pickle
import shutil
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from prox_env.agents import serialization as ser  # noqa: E402
from prox_env.agents.policies import SHIPPED_MODELS, SB3Policy, load_model  # noqa: E402
from prox_env.cli import main  # noqa: E402

SHIPPED = ("ppo", "residual", "sac", "ppo_v0", "guidance")


# The crafted files are the audit tool's (tools/audit.py: its model-file cases build the same
# ones): a pickle that runs ``touch marker`` when loaded, and an SB3 zip carrying one.
_spec = importlib.util.spec_from_file_location(
    "audit", Path(__file__).resolve().parents[1] / "tools" / "audit.py")
audit = sys.modules.setdefault("audit", importlib.util.module_from_spec(_spec))
if audit.__spec__ is _spec:  # first to load it (test_audit_cases may have)
    _spec.loader.exec_module(audit)
payload, crafted_zip = audit.pickled_payload, audit.crafted_model_zip


@pytest.fixture
def no_trust(monkeypatch):
    monkeypatch.delenv(ser.TRUST_PICKLE_ENV, raising=False)


@pytest.fixture
def run_copy(tmp_path):
    """A copy of the shipped ppo folder without its policy files: the zip path."""
    run = tmp_path / "run"
    shutil.copytree(SHIPPED_MODELS / "ppo", run)
    for name in ("policy.json", "policy.safetensors"):
        (run / name).unlink()
    return run


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_agents_are_plain_data_and_load_without_unpickling(name, monkeypatch, no_trust):
    folder = SHIPPED_MODELS / name
    assert not list(folder.glob("*.pkl"))
    assert all((folder / f).is_file() for f in ("policy.json", "policy.safetensors",
                                                "vecnormalize.json"))

    def forbidden(*args, **kwargs):
        raise AssertionError("a pickle was read")
    import cloudpickle
    import torch
    monkeypatch.setattr(pickle, "load", forbidden)
    monkeypatch.setattr(pickle, "loads", forbidden)
    monkeypatch.setattr(cloudpickle, "loads", forbidden)
    monkeypatch.setattr(ser._RestrictedUnpickler, "load", forbidden)
    monkeypatch.setattr(torch, "load", forbidden)
    record = json.loads((folder / "policy.json").read_text())
    model, stats = load_model(record["algo"], folder)
    obs = np.zeros((4, model.observation_space.shape[0]), dtype=np.float32)
    action = SB3Policy(model, stats).predict(obs)[0]
    assert action.shape == (4, 6) and np.all(np.abs(action) <= 1.0)


def test_policy_format_round_trip_gives_identical_actions(tmp_path, no_trust):
    from stable_baselines3 import SAC
    model = ser.load_sb3_zip(SAC, SHIPPED_MODELS / "sac" / "model.zip", device="cpu")
    ser.save_policy(model, tmp_path, algo="sac", normalization=None)
    policy, stats = ser.load_policy(tmp_path / "policy.json", algo="sac")
    assert stats is None
    obs = np.random.default_rng(2_000_000).standard_normal((300, 13)).astype(np.float32)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0],
                                  policy.predict(obs, deterministic=True)[0])


def test_statistics_json_normalise_exactly_as_vecnormalize(tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
    import gymnasium as gym
    vn = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), clip_obs=3.0)
    rng = np.random.default_rng(2_000_001)
    vn.obs_rms.update(rng.standard_normal((50, 3)) * 7.0)
    ser.save_stats(vn, tmp_path / "s.json")
    stats = ser.load_stats(tmp_path / "s.json")
    obs = rng.standard_normal((200, 3)).astype(np.float32) * 20
    np.testing.assert_array_equal(vn.normalize_obs(obs), stats.normalize_obs(obs))


def test_a_zip_whose_known_entry_is_a_payload_loads_and_runs_nothing(run_copy, tmp_path,
                                                                     no_trust):
    marker = tmp_path / "PWNED"
    crafted_zip(SHIPPED_MODELS / "ppo" / "model.zip", run_copy / "model.zip", marker,
                "lr_schedule")
    model, stats = load_model("ppo", run_copy)
    assert model.predict(np.zeros((1, 19), np.float32))[0].shape == (1, 6)
    assert not marker.exists()


def test_a_zip_with_an_unknown_pickled_entry_is_refused_naming_it(run_copy, tmp_path,
                                                                   capsys, no_trust):
    marker = tmp_path / "PWNED"
    crafted_zip(SHIPPED_MODELS / "ppo" / "model.zip", run_copy / "model.zip", marker,
                "my_extra")
    assert main(["evaluate", "--policy", f"ppo:{run_copy}", "--no-plots", "--out",
                 str(tmp_path / "E")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "my_extra" in err[0] and "--trust-pickle" in err[0]
    assert not marker.exists()


def test_trust_pickle_does_unpickle(run_copy, tmp_path, capsys, monkeypatch):
    """--trust-pickle lets SB3 unpickle as it would: the payload runs (what the README
    warns of), so the flag is never a default."""
    monkeypatch.delenv(ser.TRUST_PICKLE_ENV, raising=False)
    marker = tmp_path / "PWNED"
    crafted_zip(SHIPPED_MODELS / "ppo" / "model.zip", run_copy / "model.zip", marker,
                "my_extra")
    main(["evaluate", "--policy", f"ppo:{run_copy}", "--no-plots", "--trust-pickle",
          "--out", str(tmp_path / "E")])
    monkeypatch.delenv(ser.TRUST_PICKLE_ENV, raising=False)
    assert marker.exists()


def test_a_crafted_vecnormalize_pkl_is_refused_before_anything_runs(run_copy, tmp_path,
                                                                    capsys, no_trust):
    marker = tmp_path / "PWNED"
    (run_copy / "vecnormalize.json").unlink()
    (run_copy / "vecnormalize.pkl").write_bytes(payload(marker))
    assert main(["evaluate", "--policy", f"ppo:{run_copy}", "--no-plots", "--out",
                 str(tmp_path / "E")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "vecnormalize.pkl" in err[0] and "system" in err[0]
    assert not marker.exists()


def test_a_genuine_vecnormalize_pkl_still_loads_through_the_restricted_unpickler(tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
    import gymnasium as gym
    vn = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    vn.obs_rms.update(np.random.default_rng(0).standard_normal((10, 3)))
    vn.save(str(tmp_path / "vecnormalize.pkl"))
    stats = ser.load_stats(tmp_path / "vecnormalize.pkl")
    np.testing.assert_array_equal(stats.obs_mean, vn.obs_rms.mean)


def test_a_pickled_replay_buffer_is_refused_and_an_npz_one_round_trips(tmp_path, no_trust):
    from stable_baselines3 import SAC
    model = ser.load_sb3_zip(SAC, SHIPPED_MODELS / "sac" / "model.zip", device="cpu")
    marker = tmp_path / "PWNED"
    (tmp_path / "replay_buffer.pkl").write_bytes(payload(marker))
    with pytest.raises(ser.UnsafeModelFile, match="replay_buffer.pkl"):
        ser.load_replay_buffer(model, tmp_path / "replay_buffer.pkl")
    assert not marker.exists()
    from stable_baselines3.common.buffers import ReplayBuffer
    model.replay_buffer = ReplayBuffer(50, model.observation_space, model.action_space,
                                       n_envs=1)
    rng = np.random.default_rng(1)
    for _ in range(7):
        model.replay_buffer.add(rng.standard_normal((1, 13)), rng.standard_normal((1, 13)),
                                rng.uniform(-1, 1, (1, 6)), np.ones(1), np.zeros(1), [{}])
    ser.save_replay_buffer(model, tmp_path / "b.npz")
    saved = model.replay_buffer.observations.copy()
    model.replay_buffer = ReplayBuffer(50, model.observation_space, model.action_space,
                                       n_envs=1)
    ser.load_replay_buffer(model, tmp_path / "b.npz")
    assert model.replay_buffer.size() == 7
    np.testing.assert_array_equal(model.replay_buffer.observations, saved)


def test_a_tensor_file_holding_a_pickle_is_refused(run_copy, tmp_path, no_trust):
    marker = tmp_path / "PWNED"
    src = SHIPPED_MODELS / "ppo" / "model.zip"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(run_copy / "model.zip", "w") as zout:
        for item in zin.infolist():
            blob = zin.read(item.filename)
            if item.filename == "policy.pth":
                import io
                import torch
                buf = io.BytesIO()
                torch.save({"x": audit._Payload(marker)}, buf)
                blob = buf.getvalue()
            zout.writestr(item, blob)
    with pytest.raises(ValueError, match="policy|pickled|Weights"):
        load_model("ppo", run_copy)
    assert not marker.exists()


def test_a_bare_pickle_file_is_never_a_model(tmp_path, no_trust, monkeypatch):
    marker = tmp_path / "PWNED"
    (tmp_path / "model.pkl").write_bytes(payload(marker))
    for trust in (False, True):
        if trust:
            ser.allow_pickle()
        with pytest.raises(ValueError, match="model.pkl"):
            load_model("ppo", tmp_path / "model.pkl")
        monkeypatch.delenv(ser.TRUST_PICKLE_ENV, raising=False)
    assert not marker.exists()


def test_an_env_spec_naming_a_module_env_id_is_refused_without_importing_it(tmp_path, capsys):
    """env_spec.json is part of the model folder: an env id of gym's ``module:Env`` form
    (gym.make would import the module) is refused in one line (exit 2) naming the file's
    field, and the module is never imported."""
    import sys

    module = "prox_env_test_env_spec_side_effect"
    (tmp_path / f"{module}.py").write_text(f"open({str(tmp_path / 'marker')!r}, 'w').close()\n")
    folder = tmp_path / "ppo"
    shutil.copytree(SHIPPED_MODELS / "ppo", folder)
    spec = json.loads((folder / "env_spec.json").read_text())
    spec["env_id"] = f"{module}:Env"
    (folder / "env_spec.json").write_text(json.dumps(spec))
    sys.path.insert(0, str(tmp_path))
    try:
        code = main(["evaluate", "--policy", f"ppo:{folder}", "--episodes", "1", "--no-yardstick",
                     "--out", str(tmp_path / "out")])
    finally:
        sys.path.remove(str(tmp_path))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "env_id must be a prox_env env id" in err[0], err
    assert module not in sys.modules and not (tmp_path / "marker").exists()
