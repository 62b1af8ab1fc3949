"""Copy a training run's deliverables into ``agents/models/<algo>/`` (what ships).

    python -m agents.ship runs/ppo agents/models/ppo [--final]

By default the shipped model is the evaluation callback's best on
ProxOpsPaper-v0 (``best/best_model.zip`` with ``best/vecnormalize.pkl``);
``--final`` ships the last model instead. Also copied: ``config.yaml``,
``env_spec.json``, ``training.json``, ``training_curve.png`` and the evaluation
history (of the whole run: a run continued with ``prox-env train --resume`` keeps one
directory); not the checkpoints, replay buffers or TensorBoard logs. The shipped
training.json says which model it is and at how many steps (``shipped_timesteps``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import zipfile
from pathlib import Path

KEEP = ("config.yaml", "env_spec.json", "training.json", "training_curve.png")


def _model_timesteps(zip_path: Path):
    """The steps an SB3 model zip was saved at (None if it does not say)."""
    try:
        with zipfile.ZipFile(zip_path) as zf:
            return int(json.loads(zf.read("data"))["num_timesteps"])
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def ship(run_dir, dest, final: bool = False) -> Path:
    run, dest = Path(run_dir), Path(dest)
    src = run if final else run / "best"
    model = src / ("model.zip" if final else "best_model.zip")
    if not model.is_file():
        raise FileNotFoundError(f"no model to ship: {model}")
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(model, dest / "model.zip")
    shutil.copy2(src / "vecnormalize.pkl", dest / "vecnormalize.pkl")
    for name in KEEP:
        shutil.copy2(run / name, dest / name)
    shutil.copy2(run / "eval" / "evaluations.npz", dest / "evaluations.npz")
    info = json.loads((dest / "training.json").read_text())
    info["shipped"] = "final model" if final else "best model of the evaluation callback"
    info["shipped_timesteps"] = _model_timesteps(model)
    (dest / "training.json").write_text(json.dumps(info, indent=2))
    return dest


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir")
    parser.add_argument("dest")
    parser.add_argument("--final", action="store_true", help="ship the last model, not the best")
    args = parser.parse_args(argv)
    print(f"shipped to {ship(args.run_dir, args.dest, final=args.final)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
