"""tools/plot_rlpd_curve.py (issue 17 item 2's learning curve): it reads a run's
evaluations, prints them as it plots them, draws the --level references, and refuses a
malformed --level or --run with one line and exit 2."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")
ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("plot_rlpd_curve",
                                                  ROOT / "tools" / "plot_rlpd_curve.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _run(folder: Path, steps, returns, successes):
    (folder / "eval").mkdir(parents=True)
    np.savez(folder / "eval" / "evaluations.npz", timesteps=np.asarray(steps),
             results=np.asarray(returns, dtype=float),
             ep_lengths=np.ones_like(np.asarray(returns)),
             successes=np.asarray(successes, dtype=float))


def test_the_curve_prints_every_evaluation_and_writes_the_figure(tmp_path, capsys):
    tool = _tool()
    _run(tmp_path / "a", [5000, 10000], [[-1000.0, -1100.0], [-900.0, -950.0]],
         [[1, 0], [1, 1]])
    out = tmp_path / "curve.png"
    rc = tool.main(["--run", f"A={tmp_path / 'a'}", "--run", f"B={tmp_path / 'none'}",
                    "--level", "clone=-1050,0.5", "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == 0 and out.is_file() and out.stat().st_size > 0
    assert "return    -1050.0  success  50%" in text  # the mean over the episodes
    assert "return     -925.0  success 100%" in text
    assert "B: no evaluations" in text


@pytest.mark.parametrize("level", ["clone", "clone=abc", "clone=-1,2", "=-1", "c=1,0.5,3",
                                   "c=nan"])
def test_a_malformed_level_is_refused_with_exit_2(tmp_path, capsys, level):
    tool = _tool()
    _run(tmp_path / "a", [5000], [[-1000.0]], [[1]])
    rc = tool.main(["--run", f"A={tmp_path / 'a'}", "--level", level,
                    "--out", str(tmp_path / "c.png")])
    assert rc == 2 and "--level must be LABEL=RETURN[,SUCCESS]" in capsys.readouterr().err
    assert not (tmp_path / "c.png").exists()
