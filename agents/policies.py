"""Everything that can fly the follower, behind one ``predict`` interface.

Policy specs (``prox-env evaluate --policy ...``)::

    zero | random | tsmc | avftc     the baselines, through prox_env.policy_adapter
    ppo | sac                        the shipped models (agents/models/<algo>/)
    ppo:PATH | sac:PATH              a trained run directory or model .zip

Each resolves to an object with SB3's ``predict(observation, state=None,
episode_start=None, deterministic=True) -> (action, state)``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .config import ALGOS

SHIPPED_MODELS = Path(__file__).resolve().parent / "models"


class PolicyLoadError(ValueError):
    """A policy spec or model file that cannot be used; the message says why."""


def _run_files(path: Path):
    """(model zip, vecnormalize.pkl or None, env_spec.json or None) of a run dir or zip."""
    path = Path(path)
    if path.is_dir():
        for name in ("model.zip", "best/best_model.zip", "best_model.zip"):
            if (path / name).is_file():
                zip_path = path / name
                break
        else:
            raise PolicyLoadError(f"no model.zip in {path}")
    elif path.is_file():
        zip_path = path
    elif path.with_suffix(".zip").is_file():
        zip_path = path.with_suffix(".zip")
    else:
        raise PolicyLoadError(f"model file not found: {path}")
    stats = spec = None
    for folder in (zip_path.parent, zip_path.parent.parent):
        if stats is None and (folder / "vecnormalize.pkl").is_file():
            stats = folder / "vecnormalize.pkl"
        if spec is None and (folder / "env_spec.json").is_file():
            spec = folder / "env_spec.json"
    return zip_path, stats, spec


def check_env_spec(spec_path, env) -> None:
    """Refuse a model trained on a different observation layout than ``env`` has."""
    if spec_path is None:
        return
    from prox_env import observation
    spec = json.loads(Path(spec_path).read_text())
    layout = list(observation.OBSERVATION_LAYOUT)
    shape = list(env.observation_space.shape)
    if spec.get("observation_layout") != layout or spec.get("observation_shape") != shape:
        raise PolicyLoadError(
            f"model was trained on observation layout {spec.get('observation_layout')} "
            f"(shape {spec.get('observation_shape')}), but this env has {layout} (shape {shape}); "
            f"retrain it with the current prox_env ({spec_path})")


def load_model(algo: str, path, env=None):
    """(SB3 model, VecNormalize statistics or None) from a run directory or zip."""
    from .config import algo_class
    cls = algo_class(algo)  # a missing [rl] extra fails here, before any file is read
    from stable_baselines3.common.vec_env import VecNormalize

    zip_path, stats_path, spec_path = _run_files(path)
    if env is not None:
        check_env_spec(spec_path, env)
    try:
        model = cls.load(str(zip_path), device="cpu")
    except Exception as exc:  # SB3 raises assorted errors for a wrong or corrupt file
        raise PolicyLoadError(f"cannot load {algo.upper()} model {zip_path}: {exc}") from exc
    stats = None
    if stats_path is not None:
        import pickle
        with open(stats_path, "rb") as fh:
            stats = pickle.load(fh)
        if not isinstance(stats, VecNormalize):
            raise PolicyLoadError(f"{stats_path} is not a VecNormalize file")
    return model, stats


class SB3Policy:
    """A trained SB3 model plus the observation normalisation it was trained with."""

    def __init__(self, model, stats=None, name: str = ""):
        self.model, self.stats, self.name = model, stats, name

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32)
        if self.stats is not None and self.stats.norm_obs:
            obs = self.stats.normalize_obs(obs).astype(np.float32)
        action, _ = self.model.predict(obs, deterministic=deterministic)
        return action, state


def make_policy(spec: str, env, seed: int | None = None):
    """The policy named by ``spec`` for ``env`` (a single, unwrapped-accessible env)."""
    from prox_env import baselines
    algo, _, path = spec.partition(":")
    if algo in baselines.controller_names() and not path:
        from prox_env.policy_adapter import ControllerPolicy
        controller = baselines.make_controller(algo, env.unwrapped.scenario, seed=seed)
        return ControllerPolicy(controller, env)
    if algo in ALGOS:
        path = path or SHIPPED_MODELS / algo
        model, stats = load_model(algo, path, env=env)
        return SB3Policy(model, stats, name=spec)
    raise PolicyLoadError(f"unknown policy {spec!r}; use one of "
                          f"{', '.join(baselines.controller_names())}, "
                          f"ppo, sac, ppo:PATH or sac:PATH")
