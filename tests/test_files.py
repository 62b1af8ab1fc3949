"""Files never half-written, run folders the tool marks, bounded inputs (issue 20):
prox_env.files and the bounded YAML loader, and what the command line makes of a full
disk (one line naming the file, exit status 1, nothing half-written that looks complete)."""

import errno
import json

import pytest
import yaml

from prox_env import files
from prox_env.cli import main
from prox_env.scenario.config import (MAX_YAML_ALIASES, MAX_YAML_NODES, ConfigError,
                                      load_scenario, safe_load_yaml)


# ------------------------------------------------------------------ atomic writes
def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "results.json"
    files.write_text(target, "old\n")
    with pytest.raises(RuntimeError):
        with files.atomic_write(target, "w") as fh:
            fh.write("new, half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def _full_disk_for(monkeypatch, name):
    """Every atomic write of a file called ``name`` fails as a full disk does."""
    real_open = open

    class Full:
        def __init__(self, fh):
            self.fh = fh

        def write(self, data):
            raise OSError(errno.ENOSPC, "No space left on device")

        def __getattr__(self, attr):
            return getattr(self.fh, attr)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

    def fake_open(path, mode="r", *args, **kwargs):
        fh = real_open(path, mode, *args, **kwargs)
        return Full(fh) if f".{name}." in str(path) and "w" in mode else fh
    monkeypatch.setattr(files, "open", fake_open, raising=False)


def test_disk_full_names_the_file(tmp_path, monkeypatch):
    _full_disk_for(monkeypatch, "results.csv")
    with pytest.raises(files.WriteFailed, match="results.csv: No space left"):
        files.write_text(tmp_path / "results.csv", "a,b\n")
    assert not list(tmp_path.iterdir())


def test_evaluate_on_a_full_disk_exits_1_naming_the_file(tmp_path, monkeypatch, capsys):
    _full_disk_for(monkeypatch, "results.csv")
    out = tmp_path / "E"
    rc = main(["evaluate", "--policy", "zero", "--no-plots", "--out", str(out),
               "--env-kwargs", '{"tf": 20.0}'])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1 and "results.csv" in err[0] and "No space" in err[0]
    left = sorted(p.name for p in out.iterdir())
    assert "results.csv" not in left and not [n for n in left if n.endswith(".tmp")]
    assert files.read_marker(out)["state"] == "failed"  # the folder says the run failed


# ------------------------------------------------------------------ run folders
def test_force_clears_only_a_folder_prox_env_marked(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    with pytest.raises(files.InputError, match="notes.txt"):
        files.clear_run_folder(mine)
    assert (mine / "notes.txt").exists()
    legacy = tmp_path / "legacy"  # an earlier version's results: only names it writes
    legacy.mkdir()
    (legacy / "results.json").write_text("{}")
    files.clear_run_folder(legacy, known=("results.json", "results.csv"))
    assert not list(legacy.iterdir())
    run = tmp_path / "run"
    run.mkdir()
    files.mark_run(run, "evaluate")
    (run / "anything.txt").write_text("from the run")
    files.clear_run_folder(run)
    assert not list(run.iterdir())


def test_the_marker_records_how_the_run_ended(tmp_path, capsys):
    out = tmp_path / "E"
    assert main(["evaluate", "--policy", "zero", "--no-plots", "--out", str(out),
                 "--env-kwargs", '{"tf": 20.0}']) == 0
    marker = files.read_marker(out)
    assert marker["command"] == "evaluate" and marker["state"] == "complete"


# ------------------------------------------------------------------ bounded inputs
def test_json_bounds_name_the_input():
    with pytest.raises(files.InputError, match="x: nested more than"):
        files.loads_json("[" * 40 + "]" * 40, "x")
    with pytest.raises(files.InputError, match="y: .*more than"):
        files.loads_json("1" * 200, "y", max_bytes=100)
    text = '{"a": "' + "[" * 40 + '"}'  # brackets inside strings do not count
    assert files.loads_json(text, "z") == {"a": "[" * 40}


def test_an_oversized_file_is_refused_before_it_is_read(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_bytes(b"#" * (files.MAX_INPUT_BYTES + 1))
    with pytest.raises(ConfigError, match="big.yaml: .*larger than"):
        load_scenario(path)


@pytest.mark.parametrize("text, words", [
    ("a: &a [1, 2]\nb: [*a, *a, *a]\n" + "c: [" + ", ".join(["*a"] * (MAX_YAML_ALIASES + 1))
     + "]\n", "alias uses"),
    ("x: &a0 [0]\n" + "".join(f"x{i}: &a{i} [*a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}]\n"
                              for i in range(1, 12)), "values once its aliases"),
    ("v: " + "[" * 40 + "]" * 40 + "\n", "nested more than"),
    ("a: &a [*a]\n", "recursive alias"),
])
def test_yaml_bounds(text, words):
    with pytest.raises(yaml.YAMLError, match=words):
        safe_load_yaml(text)


def test_yaml_below_the_bounds_is_read_as_before():
    levels = safe_load_yaml("x: &a0 [0]\n" + "".join(
        f"x{i}: &a{i} [*a{i - 1}, *a{i - 1}]\n" for i in range(1, 10)))
    assert len(levels["x9"]) == 2 and levels["x9"][0][0][0][0][0][0][0][0][0] == [0]
    assert MAX_YAML_NODES > 2 ** 10


def test_yaml_merge_keys_explicit_keys_win():
    data = safe_load_yaml("base: &b {x: 1, y: 2}\nd: {<<: *b, y: 3}\n")
    assert data["d"] == {"x": 1, "y": 3}
    with pytest.raises(yaml.YAMLError, match="duplicate key"):
        safe_load_yaml("d: {<<: {x: 1}, y: 3, y: 4}\n")


def test_a_merge_key_scenario_loads(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("base: paper_tf600\nname: m\nintegration: {<<: {tf: 30.0, dt: 0.05}, "
                    "dt: 0.1}\n")
    s = load_scenario(path)
    assert (s.integration.tf, s.integration.dt) == (30.0, 0.1)


def test_messages_quote_values_cut_short(capsys):
    assert main(["simulate", "--set", "name=" + json.dumps(list(range(1500)))]) == 2
    err = capsys.readouterr().err
    assert len(err) < 600 and "name" in err


# ------------------------------------------------------------------ prox-env optimal's folder
@pytest.mark.slow  # two cone-program solves (~10 s on an idle machine)
def test_optimal_marks_its_folder_and_a_full_disk_leaves_no_plan(tmp_path, monkeypatch, capsys):
    pytest.importorskip("clarabel")
    notes = tmp_path / "notes"  # a folder that is not a run: --force must not clear it
    notes.mkdir()
    (notes / "plan.json").write_text("{}")
    (notes / "mine.txt").write_text("keep")
    assert main(["optimal", "--node-spacing", "20", "--out", str(notes), "--force"]) == 2
    assert "mine.txt" in capsys.readouterr().err and (notes / "mine.txt").exists()
    _full_disk_for(monkeypatch, "plan.npz")
    out = tmp_path / "O"
    assert main(["optimal", "--node-spacing", "20", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "plan.npz" in err[0] and "No space" in err[0]
    assert sorted(p.name for p in out.iterdir()) == [files.RUN_MARKER]
    assert files.read_marker(out) == {**files.read_marker(out), "command": "optimal",
                                      "state": "failed"}


def test_a_refused_run_leaves_no_folder_and_a_marker_alone_is_no_result(tmp_path, capsys):
    out = tmp_path / "E"
    argv = ["evaluate", "--policy", "nope", "--no-plots", "--out", str(out),
            "--env-kwargs", '{"tf": 20.0}']
    assert main(argv) == 2 and "unknown policy 'nope'" in capsys.readouterr().err
    assert not out.exists()  # the spec is parsed before the folder is made
    out.mkdir()
    files.mark_run(out, "evaluate")  # what a run that failed at once leaves
    files.finish_run(out, "failed")
    argv[2] = "zero"
    assert main(argv) == 0  # its folder holds no results: used again without --force
    assert (out / "results.json").is_file() and files.read_marker(out)["state"] == "complete"


def test_a_full_disk_never_fails_a_run_at_numbas_cache(monkeypatch, capsys):
    import numba.core.caching as caching

    import prox_env  # noqa: F401  (installs the guard)

    calls = []

    def full(self, sig, data):
        calls.append(sig)
        raise OSError(errno.EFBIG, "File too large")
    # the guard wraps whatever save_overload it found: give it a failing one underneath
    monkeypatch.setattr(prox_env._jit_cache, "_TOLERATING", False)
    monkeypatch.setattr(caching.Cache, "save_overload", full)
    prox_env._jit_cache.tolerate_full_disk()
    caching.Cache.save_overload(None, "sig", None)  # no exception: the kernel runs from memory
    caching.Cache.save_overload(None, "sig2", None)
    err = capsys.readouterr().err.strip().splitlines()
    assert calls == ["sig", "sig2"] and len(err) == 1 and "cannot be written" in err[0]

    def broken(self, sig, data):
        raise OSError(errno.EACCES, "Permission denied")
    monkeypatch.setattr(prox_env._jit_cache, "_TOLERATING", False)
    monkeypatch.setattr(caching.Cache, "save_overload", broken)
    prox_env._jit_cache.tolerate_full_disk()
    with pytest.raises(OSError, match="Permission denied"):  # any other error as before
        caching.Cache.save_overload(None, "sig", None)
