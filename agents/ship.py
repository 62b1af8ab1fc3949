"""Copy a training run's deliverables into ``agents/models/<algo>/`` (what ships).

    python -m agents.ship runs/ppo agents/models/ppo [--final] [--capture AGENT_FOLDER]

By default the shipped model is the evaluation callback's best on
ProxOpsPaper-v0 (``best/best_model.zip`` with its statistics); ``--final`` ships the last
model instead. What ships is plain data, never a pickle
(:mod:`prox_env.agents.serialization`): ``policy.safetensors`` + ``policy.json`` (what
``evaluate`` loads) and ``vecnormalize.json``, written from the run's own policy files
or, for a run of an earlier version, converted from its model zip and statistics (read
without unpickling); ``model.zip`` ships too (fine-tuning resumes from it, also without
unpickling). Also copied: ``config.yaml``,
``env_spec.json``, ``training.json``, ``training_curve.png`` and the evaluation
history (of the whole run: a run continued with ``prox-env train --resume`` keeps one
directory; a behaviour-cloned run folder of :mod:`.warmstart` has none and no curve, and
ships with ``--final``); not the checkpoints, replay buffers or TensorBoard logs. The shipped
training.json says which model it is and at how many steps (``shipped_timesteps``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from prox_env import files

KEEP = ("config.yaml", "env_spec.json", "training.json", "training_curve.png")


def _model_timesteps(zip_path: Path):
    """The steps an SB3 model zip was saved at (None if it does not say)."""
    from .serialization import zip_data
    try:
        return int(zip_data(zip_path)["num_timesteps"])
    except (KeyError, ValueError, TypeError):
        return None


def reference_return(run_dir, reference: str = "avftc") -> float:
    """The mean evaluation return of the controller ``reference`` on the run's own
    selection episodes (the evaluation callback's env, seeds and reward), flown on the
    task without the run's interface (its action path and observation are the agent's,
    not the controller's)."""
    import dataclasses

    from stable_baselines3.common.evaluation import evaluate_policy

    from prox_env.baselines import make_controller
    from prox_env.envs.policy_adapter import ControllerPolicy

    from .config import load_agent_config
    from .evaluate import PAPER_ENV, RANDOM_ENV
    from .envs import INTERFACE_KEYS, is_fixed_case, make_eval_env
    cfg = load_agent_config(Path(run_dir) / "config.yaml")
    kwargs = {k: v for k, v in cfg.env_kwargs.items() if k not in INTERFACE_KEYS}
    task = PAPER_ENV if is_fixed_case(cfg.eval_env_id) else RANDOM_ENV
    cfg = dataclasses.replace(cfg, eval_env_id=task, env_kwargs=kwargs,
                              capture_option=None)  # the controller flies it all
    env = make_eval_env(cfg)
    env.seed(cfg.eval_seed)  # what FixedSeedEvalCallback does before every evaluation
    policy = ControllerPolicy(make_controller(reference, env.venv.envs[0].unwrapped.scenario),
                              env.venv)
    returns, _ = evaluate_policy(policy, env, n_eval_episodes=cfg.eval_episodes,
                                 deterministic=True, return_episode_rewards=True)
    env.close()
    return float(np.mean(returns))


def time_to_beat(run_dir, reference: str = "avftc") -> dict:
    """When the run's evaluation return first beat ``reference``'s on the same episodes:
    ``{"reference_return", "first_timestep", "wall_time_s"}`` (None where it never did);
    the wall time from the training segments' steps/s (compilation excluded)."""
    run = Path(run_dir)
    ref = reference_return(run, reference)
    data = np.load(run / "eval" / "evaluations.npz")
    means = data["results"].mean(axis=1)
    beat = np.flatnonzero(means > ref)
    out = {"reference": reference, "reference_return": ref, "first_timestep": None,
           "wall_time_s": None}
    if beat.size:
        step = int(data["timesteps"][beat[0]])
        out["first_timestep"] = step
        info = files.read_json(run / "training.json")
        wall = 0.0
        for seg in info.get("segments", []):
            if step <= seg["end_steps"]:
                wall += (step - seg["start_steps"]) / seg["steps_per_s"]
                out["wall_time_s"] = wall
                break
            wall += seg["wall_time_s"]
    return out


#: What of a capture agent's folder ships in a guidance agent's ``capture/``
#: (:mod:`.phased`): its policy files, statistics and records.
CAPTURE_KEEP = ("policy.json", "policy.safetensors", "vecnormalize.json", "env_spec.json",
                "training.json", "config.yaml")


def ship_capture(agent_folder, dest) -> Path:
    """Copy the shipped agent ``agent_folder`` (e.g. ``agents/models/residual``) into
    ``dest/capture/``: the network that flies a guidance agent's capture phase
    (:mod:`.phased`), checked against the guidance agent's env when it loads."""
    from .phased import CAPTURE_FOLDER
    src, out = Path(agent_folder), Path(dest) / CAPTURE_FOLDER
    missing = [n for n in ("policy.json", "policy.safetensors", "env_spec.json")
               if not (src / n).is_file()]
    if missing:
        raise FileNotFoundError(f"{src} is not a shipped agent's folder (no {', '.join(missing)})")
    out.mkdir(parents=True, exist_ok=True)
    for name in CAPTURE_KEEP:
        if (src / name).is_file():
            files.copy_file(src / name, out / name)
    return out


def retarget_env_spec(run_dir, env_id: str) -> dict:
    """The ``env_spec.json`` record of the run ``run_dir`` for another registered id
    ``env_id`` (:func:`~.envs.env_spec_record` with the run's env kwargs): a model trained on
    one guidance env and shipped for a sibling that differs only in its hand-over rules
    (e.g. ``ProxOpsGuidance-v1`` -> ``-v2``). The observation layout and the action shape
    must be the run's (else ``ValueError``, naming what differs)."""
    from .envs import check_task_id, env_spec_record
    check_task_id(env_id, "--env-id")
    old = files.read_json(Path(run_dir) / "env_spec.json")
    new = env_spec_record(env_id, dict(old.get("env_kwargs") or {}))
    for key in ("observation_layout", "action_shape"):
        if new[key] != old.get(key):
            raise ValueError(f"--env-id {env_id}: its {key} is not the run's "
                             f"({old.get('env_id')}); a model ships only for an env it can fly")
    return new


def ship(run_dir, dest, final: bool = False, capture=None, env_id: str | None = None) -> Path:
    """Copy the deliverables of ``run_dir`` into ``dest`` (module docstring); with
    ``capture`` (a shipped agent's folder) also that agent as the capture network
    (:func:`ship_capture`); with ``env_id``, the env spec names that id instead of the
    run's (:func:`retarget_env_spec`); returns ``dest``."""
    run, dest = Path(run_dir), Path(dest)
    spec = None if env_id is None else retarget_env_spec(run, env_id)
    src = run if final else run / "best"
    model = src / ("model.zip" if final else "best_model.zip")
    if not model.is_file():
        raise FileNotFoundError(f"no model to ship: {model}")
    dest.mkdir(parents=True, exist_ok=True)
    write_policy_files(model, src, dest)
    files.copy_file(model, dest / "model.zip")
    for name in KEEP:
        if (run / name).is_file() or name != "training_curve.png":
            files.copy_file(run / name, dest / name)
    history = run / "eval" / "evaluations.npz"
    if history.is_file():
        files.copy_file(history, dest / "evaluations.npz")
    elif not final:
        raise FileNotFoundError(f"no evaluation history to ship: {history}")
    info = files.read_json(dest / "training.json")
    info["shipped"] = "final model" if final else "best model of the evaluation callback"
    info["shipped_timesteps"] = _model_timesteps(model)
    # a run folder of behaviour cloning alone (prox_env.agents.warmstart) has no
    # evaluation history: nothing says when it beat AVFTC's selection return
    info["time_to_beat_avftc"] = time_to_beat(run) if history.is_file() else None
    if spec is not None:
        files.write_json(dest / "env_spec.json", spec)
        info["trained_on"] = files.read_json(run / "env_spec.json").get("env_id")
    if capture is not None:
        ship_capture(capture, dest)
        info["capture_agent"] = str(capture)
    files.write_json(dest / "training.json", info)
    return dest


def write_policy_files(model_zip, folder, dest) -> None:
    """``dest``'s policy.safetensors, policy.json and vecnormalize.json for the model
    ``model_zip`` of ``folder``: its own policy files when the run wrote them (and they are
    this model's), else converted from the zip and its statistics, neither unpickled
    (:func:`prox_env.agents.serialization.load_sb3_zip`, :func:`load_stats`)."""
    from .config import algo_class
    from .policies import saved_algo
    from .serialization import (POLICY_RECORD, POLICY_WEIGHTS, find_stats, load_sb3_zip,
                                load_stats, read_policy_record, save_policy)
    folder, dest = Path(folder), Path(dest)
    record = folder / POLICY_RECORD
    if record.is_file() and read_policy_record(record).get("num_timesteps") == \
            _model_timesteps(model_zip):
        for name in (POLICY_WEIGHTS, POLICY_RECORD, "vecnormalize.json"):
            if (folder / name).is_file():
                files.copy_file(folder / name, dest / name)
        return
    algo = saved_algo(model_zip)
    model = load_sb3_zip(algo_class(algo), model_zip, device="cpu")
    stats_path = find_stats(folder)
    if stats_path is not None:
        files.write_json(dest / "vecnormalize.json", load_stats(stats_path).to_json())
    save_policy(model, dest, algo=algo,
                normalization="vecnormalize.json" if stats_path is not None else None)


def main(argv=None) -> int:
    """``python -m prox_env.agents.ship RUN_DIR DEST [--final]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir")
    parser.add_argument("dest")
    parser.add_argument("--final", action="store_true", help="ship the last model, not the best")
    parser.add_argument("--capture", metavar="AGENT_FOLDER", default=None,
                        help="a shipped agent's folder that flies the capture phase of a "
                             "guidance agent (copied into DEST/capture/)")
    parser.add_argument("--env-id", default=None,
                        help="ship for this registered id instead of the run's (same "
                             "observation layout and action shape, e.g. a guidance env "
                             "with other hand-over rules)")
    args = parser.parse_args(argv)
    dest = ship(args.run_dir, args.dest, final=args.final, capture=args.capture,
                env_id=args.env_id)
    print(f"shipped to {dest}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
