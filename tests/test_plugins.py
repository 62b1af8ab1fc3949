"""Plugins reach every process: a controller in a user's module, brought in by
``--import MODULE`` or by an entry point of group ``prox_env.controllers``, flies in
``evaluate``, in a campaign's worker processes (and their ``--resume``, which imports only
what its own ``--import`` names) and in Ray tasks;
a bad module, a module that raises, and a name clashing with a built-in are one line.

The example plugin is ``examples/pd_controller_plugin/`` (a module registering ``pd``
and a ``pyproject.toml`` declaring it as an entry point); the entry-point route is tested
with a fake distribution (a ``.dist-info`` folder on ``sys.path``), not a pip install.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from prox_env.agents.campaign import Campaign, recorded_imports, run_campaign
from prox_env.baselines import PluginError, import_plugins, plugin_names
from prox_env.cli import main

REPO = Path(__file__).resolve().parent.parent
PLUGIN_DIR = REPO / "examples" / "pd_controller_plugin"
PLUGIN = "pd_controller_plugin"
#: Short episodes, the Γ schedule fixed (AVFTC's estimates stay bounded at short t_f).
SHORT = {"tf": 60.0, "scenario_overrides": {"controllers.gamma_schedule.mode": "fixed"}}
CAMPAIGN = dict(name="pd_small", policies=("pd", "avftc"), grid={"disturbance.scale": [1.0, 3.0]},
                episodes=2, seed=2_000_000, env_kwargs=SHORT)
KEYS = ("policy", "cell", "episode", "seed", "status", "success", "return", "pos_err_m",
        "delta_v_mps")


def _table(result):
    return [tuple(r[k] for k in KEYS) for r in result["rows"]]


@pytest.fixture
def fresh(monkeypatch):
    """A registry and module table as before the test (plugins register at import), the
    example plugin's folder on sys.path (what PYTHONPATH does)."""
    from prox_env.baselines import registry
    saved = dict(registry._REGISTRY)
    monkeypatch.syspath_prepend(str(PLUGIN_DIR))
    before = set(sys.modules)
    yield monkeypatch
    registry._REGISTRY.clear()
    registry._REGISTRY.update(saved)
    for name in set(sys.modules) - before:
        if name.startswith(("pd_controller_plugin", "plugin_")):
            del sys.modules[name]


def _one_line_error(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    return err


def test_import_flag_brings_a_controller_to_evaluate(fresh, capsys, tmp_path):
    argv = ["evaluate", "--policy", "pd", "--policy", "zero", "--json", "--no-plots",
            "--env-kwargs", json.dumps(SHORT), "--out", str(tmp_path / "e")]
    assert "unknown policy 'pd'" in _one_line_error(capsys, argv)  # not without the import
    assert main(["evaluate", "--import", PLUGIN, *argv[1:]]) == 0
    summaries = json.loads(capsys.readouterr().out)
    assert set(summaries) == {"pd", "zero"}
    assert summaries["pd"]["pos_err_m"] < summaries["zero"]["pos_err_m"]  # it does control
    # simulate flies it too, and its scenario section is checked like a baseline's
    assert main(["simulate", "--import", PLUGIN, "--controller", "pd", "--json", "--set",
                 "tf=20"]) == 0
    capsys.readouterr()
    err = _one_line_error(capsys, ["scenario", "--import", PLUGIN, "--set",
                                   "controllers.pd.k_bta=1"])
    assert "controllers.pd.k_bta" in err


def _write_module(folder: Path, name: str, text: str) -> None:
    (folder / f"{name}.py").write_text(text, encoding="utf-8")


@pytest.mark.parametrize("module, text, words", [
    ("plugin_missing_module", None, "--import plugin_missing_module: no module named"),
    ("plugin_raises", "raise RuntimeError('boom at import')",
     "--import plugin_raises: importing it raised RuntimeError: boom at import"),
    ("plugin_clash", "from prox_env.baselines import register_controller\n"
                     "register_controller('avftc', lambda scenario, seed: None)\n",
     "--import plugin_clash: importing it raised ValueError: controller 'avftc' is built in"),
    ("plugin_bad_dep", "import plugin_no_such_dependency\n",
     "--import plugin_bad_dep: importing it failed: ModuleNotFoundError"),
    ("../plugin.py", None, "not a module name"),
])
def test_a_bad_plugin_is_one_line_naming_it(fresh, capsys, tmp_path, module, text, words):
    if text is not None:
        _write_module(tmp_path, module, text)
        fresh.syspath_prepend(str(tmp_path))
    err = _one_line_error(capsys, ["evaluate", "--import", module, "--policy", "zero", "--json",
                                   "--out", str(tmp_path / "out")])
    assert words in err
    assert not (tmp_path / "out").exists()  # nothing ran, nothing written
    with pytest.raises(PluginError, match=module.replace(".", r"\.")):
        import_plugins([module])  # the Python route says the same


def _fake_distribution(folder: Path, entry_points: str, name: str = "fake_plugin") -> None:
    """A distribution's metadata as pip would install it: what importlib.metadata reads."""
    info = folder / f"{name}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[prox_env.controllers]\n{entry_points}\n")


def test_an_entry_point_is_loaded_by_name_on_first_use(fresh, tmp_path, capsys):
    from prox_env.agents.policies import Policy
    from prox_env.baselines import controller_names
    _fake_distribution(tmp_path, f"pd = {PLUGIN}")
    fresh.syspath_prepend(str(tmp_path))
    assert "pd" not in controller_names() and plugin_names() == ("pd",)
    assert PLUGIN not in sys.modules  # listed from the metadata, not imported
    assert Policy.parse("pd").batched_kind == "controller per row"  # loaded here
    assert PLUGIN in sys.modules and "pd" in controller_names()
    assert main(["evaluate", "--policy", "pd", "--json", "--no-plots", "--env-kwargs",
                 json.dumps(SHORT), "--out", str(tmp_path / "e")]) == 0  # no --import
    assert "pd" in json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("entry, text, policy, words", [
    # a built-in name would never be loaded (the built-in wins): refused when the plugins
    # are scanned, i.e. when a name is not registered (here: pd) or they are listed
    ("avftc = plugin_ep_builtin", "", "pd", "'avftc' is a built-in controller"),
    ("other = plugin_ep_silent", "", "other", "did not register a controller named 'other'"),
    ("boom = plugin_ep_boom:register", "def register():\n    raise ValueError('no gains')\n",
     "boom", "entry point boom = 'plugin_ep_boom:register' (distribution fake_plugin): "
             "loading it raised ValueError: no gains"),
])
def test_a_bad_entry_point_is_one_line_naming_it(fresh, tmp_path, capsys, entry, text, policy,
                                                 words):
    value = entry.partition("=")[2].strip()
    _write_module(tmp_path, value.split(":")[0], text)
    _fake_distribution(tmp_path, f"{entry}\npd = {PLUGIN}")
    fresh.syspath_prepend(str(tmp_path))
    err = _one_line_error(capsys, ["evaluate", "--policy", policy, "--json",
                                   "--out", str(tmp_path / "out")])
    assert words in err


def test_campaign_workers_import_the_plugins_and_resume_imports_them_again(fresh, tmp_path):
    """``--workers 2``: spawned worker processes, each importing the plugin before its
    first chunk (a registration made in this process alone does not reach them); the rows
    equal those of this process; campaign.json records the import."""
    from prox_env.baselines import register_controller
    import_plugins([PLUGIN])
    campaign = Campaign(**CAMPAIGN)
    here = run_campaign(campaign, tmp_path / "here", progress=False, plots=False)
    workers = run_campaign(campaign, tmp_path / "workers", workers=2, imports=[PLUGIN],
                           progress=False, plots=False)
    assert _table(workers) == _table(here)
    assert recorded_imports(tmp_path / "workers") == (PLUGIN,)
    assert {r["policy"] for r in workers["rows"]} == {"pd", "avftc"}

    register_controller("local_only", sys.modules[PLUGIN].build_pd)  # this process only
    with pytest.raises(ValueError, match="in a campaign worker process"):
        run_campaign(Campaign(**{**CAMPAIGN, "policies": ("local_only",)}), tmp_path / "lo",
                     workers=2, imports=[PLUGIN], progress=False, plots=False)


#: A one-trial sweep of the plugin's gains (what `prox-env tune --import ...` runs).
PD_SWEEP = dict(name="pd_sweep", kind="controller", policy="pd", episodes=1, seed=2_000_000,
                trials=1, space={"controllers.pd.k_beta": {"low": 5e-4, "high": 2e-3}},
                objective={"minimize": "pos_err_m"})


def test_a_sweep_tunes_a_plugins_gains(fresh, tmp_path):
    pytest.importorskip("optuna")
    from prox_env.agents.tune import Sweep, run_sweep
    with pytest.raises(ValueError, match="unknown policy 'pd'"):  # parsed before any trial
        run_sweep(Sweep(**PD_SWEEP), tmp_path / "none")
    result = run_sweep(Sweep(**PD_SWEEP), tmp_path / "local", imports=[PLUGIN])
    assert len(result["trials"]) == 1 and result["best_value"] > 0.0


def test_resume_never_imports_a_module_the_campaign_folder_names(fresh, tmp_path, capsys):
    """A campaign folder is untrusted input: a ``campaign.json`` naming a module whose
    import has a side effect makes ``--resume`` without ``--import`` refuse in one line
    (exit 2) naming the module and the flag, and the module is never imported; with
    ``--import`` it resumes (the missing chunk run again, the rows unchanged)."""
    import yaml
    marker = tmp_path / "imported.txt"
    _write_module(tmp_path, "plugin_side_effect",
                  f"open({str(marker)!r}, 'a').write('imported\\n')\n")
    fresh.syspath_prepend(str(tmp_path))
    tiny = dict(name="tiny_resume", policies=["zero"], episodes=2, chunk_episodes=1, seed=0,
                grid={"disturbance.scale": [0.0]}, env_kwargs={"tf": 20.0}, yardstick=False)
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(tiny))
    out = tmp_path / "run"
    argv = ["campaign", str(path), "--no-progress", "--no-plots", "--out", str(out)]
    assert main(argv) == 0
    whole = (out / "episodes.csv").read_text()
    record = json.loads((out / "campaign.json").read_text())
    (out / "campaign.json").write_text(json.dumps({**record, "imports": ["plugin_side_effect"]}))
    sorted((out / "chunks").glob("*.csv"))[0].unlink()  # as after Ctrl-C
    capsys.readouterr()
    err = _one_line_error(capsys, [*argv, "--resume"])
    assert "plugin_side_effect" in err and "--import plugin_side_effect" in err, err
    assert not marker.exists() and "plugin_side_effect" not in sys.modules
    with pytest.raises(ValueError, match="--import plugin_side_effect"):  # the Python route
        run_campaign(Campaign(**tiny), out, resume=True, progress=False, plots=False)
    assert not marker.exists()
    assert len(list((out / "chunks").glob("*.csv"))) == 1  # nothing ran
    assert main([*argv, "--resume", "--import", "plugin_side_effect"]) == 0
    assert marker.read_text() == "imported\n"
    assert (out / "episodes.csv").read_text() == whole
    assert json.loads((out / "campaign.json").read_text())["imports"] == ["plugin_side_effect"]


@pytest.mark.slow
def test_resume_in_a_new_process_needs_the_recorded_plugins_passed(tmp_path):
    """``prox-env campaign --resume`` in a fresh process: without ``--import`` it refuses
    in one line naming the plugin recorded in campaign.json (a folder never makes it
    import anything); with it, the resumed workers import it and the rows are those of an
    uninterrupted run."""
    path = tmp_path / "pd_small.yaml"
    import yaml
    path.write_text(yaml.safe_dump({**CAMPAIGN, "policies": list(CAMPAIGN["policies"]),
                                    "grid": {k: list(v) for k, v in CAMPAIGN["grid"].items()}}))
    env = {**os.environ, "PYTHONPATH": str(PLUGIN_DIR), "NUMBA_NUM_THREADS": "1"}
    cli = [sys.executable, "-m", "prox_env.cli", "campaign", str(path), "--no-progress",
           "--no-plots", "--workers", "2"]
    out = tmp_path / "run"
    first = subprocess.run([*cli, "--import", PLUGIN, "--out", str(out)], env=env,
                           capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr[-2000:]
    whole = (out / "episodes.csv").read_text()
    for chunk in sorted((out / "chunks").glob("*.csv"))[:2]:
        chunk.unlink()  # as after Ctrl-C
    refused = subprocess.run([*cli, "--resume", "--out", str(out)], env=env,
                             capture_output=True, text=True, timeout=600)
    assert refused.returncode == 2, refused.stderr[-2000:]
    assert len(refused.stderr.strip().splitlines()) == 1, refused.stderr
    assert f"--import {PLUGIN}" in refused.stderr
    again = subprocess.run([*cli, "--resume", "--import", PLUGIN, "--out", str(out)], env=env,
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-2000:]
    assert (out / "episodes.csv").read_text() == whole
    assert json.loads((out / "campaign.json").read_text())["imports"] == [PLUGIN]
    bare = subprocess.run([*cli, "--out", str(tmp_path / "bare")], env=env,
                          capture_output=True, text=True, timeout=600)
    assert bare.returncode == 2 and "unknown policy 'pd'" in bare.stderr


@pytest.mark.slow
@pytest.mark.xdist_group("ray")
def test_ray_tasks_import_the_plugins(fresh, tmp_path, ray_cluster):
    """The Ray backend: every task imports the plugin (its folder on the workers'
    PYTHONPATH: the shared Ray's, conftest.ray_cluster); the rows equal the local
    backend's, and without the import the tasks say why they fail. A Ray Tune sweep's
    trials import it too. The run without the import goes first: the shared Ray's
    workers stay up between runs, and one that has imported the plugin keeps it."""
    import_plugins([PLUGIN])
    campaign = Campaign(**CAMPAIGN)
    here = run_campaign(campaign, tmp_path / "here", progress=False, plots=False)
    with pytest.raises(ValueError, match="in a campaign worker process"):  # not forwarded
        run_campaign(campaign, tmp_path / "bare", backend="ray", workers=2, progress=False,
                     plots=False)
    ray = run_campaign(campaign, tmp_path / "ray", backend="ray", workers=2, imports=[PLUGIN],
                       progress=False, plots=False)
    assert _table(ray) == _table(here)
    pytest.importorskip("optuna")
    from prox_env.agents.tune import Sweep, run_sweep
    tuned = run_sweep(Sweep(**PD_SWEEP), tmp_path / "tune", backend="ray", imports=[PLUGIN])
    assert len(tuned["trials"]) == 1  # a Ray Tune trial imported the plugin and flew pd
