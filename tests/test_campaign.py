"""Campaigns: identical rows whatever the backend and the number of workers, a killed
Ray worker's task retried with no episode lost or duplicated, Ctrl-C keeps the finished
chunks and --resume runs only the missing ones."""

import os
import signal
import threading
import time

import numpy as np
import pytest

from prox_env.agents import campaign as camp
from prox_env.agents.campaign import Campaign, load_campaign, run_campaign
from prox_env.scenario.validation import ConfigError

SMALL = dict(name="small", policies=("avftc", "zero"), episodes=4, seed=3,
             grid={"disturbance.scale": [0.0, 3.0]},
             env_kwargs={"tf": 120.0, "scenario_overrides": {"controllers.gamma_schedule.mode": "fixed"}})
KEYS = ("policy", "cell", "episode", "seed", "status", "success", "return", "pos_err_m",
        "att_err_deg", "delta_v_mps", "sign_flip_rate", "min_separation_m")


def table(result):
    return [tuple(r[k] for k in KEYS) for r in result["rows"]]


@pytest.fixture(scope="module")
def local_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    return table(run_campaign(Campaign(**SMALL), out, progress=False, plots=False))


@pytest.mark.slow  # a campaign
def test_rows_are_deterministic_and_complete(local_rows, tmp_path):
    assert len(local_rows) == 2 * 2 * 4
    assert len({(r[0], r[1], r[2]) for r in local_rows}) == len(local_rows)  # no duplicate
    # the same seeds for every policy in a cell, different ones across cells
    seeds = {(r[1], r[2]): r[3] for r in local_rows if r[0] == "avftc"}
    assert seeds == {(r[1], r[2]): r[3] for r in local_rows if r[0] == "zero"}
    assert len(set(seeds.values())) == len(seeds)
    # smaller chunks: the same rows (a chunk's rows depend on the chunk alone)
    again = run_campaign(Campaign(**{**SMALL, "chunk_episodes": 1}), tmp_path, progress=False,
                         plots=False)
    assert table(again) == local_rows


@pytest.mark.slow  # a campaign on worker processes
def test_local_worker_processes_give_the_same_rows(local_rows, tmp_path):
    result = run_campaign(Campaign(**SMALL), tmp_path, workers=2, progress=False, plots=False)
    assert table(result) == local_rows


@pytest.mark.slow  # a campaign on worker processes
def test_an_interrupted_local_pool_stops_its_workers():
    import multiprocessing

    def interrupt(chunk, rows):  # Ctrl-C in the parent as the first chunk comes back
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        camp.run_local(Campaign(**SMALL), camp.plan(Campaign(**SMALL)), interrupt, workers=2)
    assert not multiprocessing.active_children()  # none left running the other chunks
    with pytest.raises(ConfigError, match="--workers"):
        run_campaign(Campaign(**SMALL), "unused", workers=0)


@pytest.mark.slow  # a campaign on Ray
@pytest.mark.xdist_group("ray")
def test_ray_backend_gives_the_same_rows_with_a_killed_worker(local_rows, ray_cluster, tmp_path):
    pid_dir = ray_cluster  # the shared Ray's tasks write their pid here (conftest)
    for stale in pid_dir.glob("*.pid"):  # an earlier Ray test's: never a pid to kill
        stale.unlink()
    killed = []

    def killer():  # kill the first worker that starts a chunk, once, mid-chunk
        deadline = time.time() + 120
        while time.time() < deadline and not killed:
            pids = list(pid_dir.glob("*.pid"))
            if pids:
                time.sleep(0.3)
                pid = int(pids[0].read_text())
                try:
                    os.kill(pid, signal.SIGKILL)
                    killed.append((pids[0].name, pid))
                except ProcessLookupError:
                    pass
            time.sleep(0.05)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    result = run_campaign(Campaign(**SMALL), tmp_path / "ray", backend="ray", workers=2,
                          progress=False, plots=False)
    thread.join(timeout=5)
    assert killed, "no worker was killed: the fault was not exercised"
    assert table(result) == local_rows  # nothing lost, nothing duplicated, same values


@pytest.mark.slow  # a campaign
def test_ctrl_c_keeps_finished_chunks_and_resume_runs_the_rest(local_rows, tmp_path, monkeypatch):
    calls = []
    real = camp.run_chunk

    def interrupting(campaign, chunk):
        calls.append(chunk.key)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(campaign, chunk)

    monkeypatch.setattr(camp, "run_chunk", interrupting)
    out = tmp_path / "c"
    with pytest.raises(camp.CampaignInterrupted, match="--resume"):
        run_campaign(Campaign(**SMALL), out, progress=False, plots=False)
    assert len(list((out / "chunks").glob("*.csv"))) == 2
    monkeypatch.setattr(camp, "run_chunk", real)
    ran = []
    monkeypatch.setattr(camp, "run_chunk", lambda c, k: ran.append(k.key) or real(c, k))
    result = run_campaign(Campaign(**SMALL), out, resume=True, progress=False, plots=False)
    assert len(ran) == len(camp.plan(Campaign(**SMALL))) - 2  # only the missing ones
    assert table(result) == local_rows
    with pytest.raises(ConfigError, match="another campaign"):
        run_campaign(Campaign(**{**SMALL, "seed": 4}), out, resume=True, progress=False)


def test_campaign_files_are_checked_before_running(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("policies: [avftc]\ngrid: {no.such.field: [1]}\nepisodes: 2\n")
    with pytest.raises(ConfigError, match="no.such.field"):
        load_campaign(bad)
    bad.write_text("policies: [pid]\ngrid: {}\nepisodes: 2\n")
    with pytest.raises(ValueError, match="unknown policy 'pid'"):
        load_campaign(bad)
    bad.write_text("policies: [avftc]\ngrid: {disturbance.scale: [-1.0]}\nepisodes: 2\n")
    with pytest.raises(ConfigError, match="disturbance.scale"):
        load_campaign(bad)
    assert load_campaign("robustness_grid").episodes * 16 * 3 >= 10_000
    assert camp.wilson_interval(0, 10)[0] == pytest.approx(0.0, abs=1e-12)
    assert camp.wilson_interval(10, 10)[1] == pytest.approx(1.0)
    lo, hi = camp.wilson_interval(50, 100)
    assert lo < 0.5 < hi and hi - lo == pytest.approx(0.19, abs=0.01)


# ------------------------------------------------------------------ issue 20: fingerprints
TINY = dict(name="tiny", policies=("zero",), episodes=4, chunk_episodes=2, seed=0,
            grid={"disturbance.scale": [0.0, 1.0]}, env_kwargs={"tf": 20.0})


@pytest.fixture(scope="module")
def tiny_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny")
    result = run_campaign(Campaign(**TINY), out, progress=False, plots=False)
    return out, table(result)


def _damage(path, how, other):
    text = path.read_text()
    if how == "empty":
        path.write_text("")
    elif how == "header only":
        path.write_text(text.splitlines()[0] + "\n")
    elif how == "cut short":
        path.write_text(text[: len(text) * 2 // 3])
    elif how == "a row lost":
        path.write_text("\n".join(text.splitlines()[:-1]) + "\n")
    elif how == "swapped":
        path.write_text(other.read_text())
    elif how == "another policy":
        path.write_text(text.replace("zero", "avftc"))
    elif how == "another campaign":
        path.write_text(text.replace(Campaign(**TINY).digest(), "0" * 16))
    elif how == "garbage":
        path.write_bytes(b"\xff\xfe\x00 not a chunk")


@pytest.mark.parametrize("how", ["empty", "header only", "cut short", "a row lost", "swapped",
                                 "another policy", "another campaign", "garbage"])
def test_resume_reruns_a_bad_chunk_naming_it(how, tiny_folder, tmp_path):
    import io
    import shutil
    src, rows = tiny_folder
    out = tmp_path / "c"
    shutil.copytree(src, out)
    chunks = sorted((out / "chunks").glob("*.csv"))
    _damage(chunks[0], how, chunks[-1])
    log = io.StringIO()
    result = run_campaign(Campaign(**TINY), out, resume=True, progress=False, plots=False,
                          log=log)
    assert table(result) == rows  # never the damaged rows
    assert result["rerun"] == [str(chunks[0])] and result["episodes_run"] == 2
    assert chunks[0].name in log.getvalue() and "running that chunk again" in log.getvalue()


def test_a_corrupt_campaign_record_fails_naming_the_file(tiny_folder, tmp_path):
    import shutil
    src, _ = tiny_folder
    out = tmp_path / "c"
    shutil.copytree(src, out)
    (out / "campaign.json").write_text('{"name": ')
    with pytest.raises(ValueError, match="campaign.json: not valid JSON"):
        run_campaign(Campaign(**TINY), out, resume=True, progress=False, plots=False)


def test_force_replaces_another_campaigns_folder(tiny_folder, tmp_path, capsys):
    import shutil

    from prox_env.cli import main
    src, _ = tiny_folder
    out = tmp_path / "c"
    shutil.copytree(src, out)
    from prox_env import files
    files.mark_run(out, "campaign")
    other = tmp_path / "b.yaml"
    other.write_text("name: b\ntask: prox_env/ProxOps-v0\nenv_kwargs: {tf: 20.0}\n"
                     "policies: [zero]\ngrid: {disturbance.scale: [0.0, 3.0]}\nepisodes: 2\n"
                     "seed: 9\n")
    assert main(["campaign", str(other), "--out", str(out), "--force", "--no-progress",
                 "--no-plots"]) == 0
    rows = (out / "episodes.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 2  # campaign b's 4 episodes, none of a's 8
    assert len(list((out / "chunks").glob("*.csv"))) == 2


@pytest.mark.parametrize("change, words", [
    ({"task": "CartPole-v1"}, "task must be a prox_env env id"),
    ({"policies": ("zero", "zero")}, "more than once"),
    ({"policies": "avftc"}, "policies must be a list"),
    ({"grid": []}, "grid must be a mapping"),
    ({"grid": {"disturbance.scale": [1.0, 1.0]}}, "more than once"),
    ({"name": "../x"}, "name must be a plain name"),
    ({"episodes": 10**12}, "episodes must be an integer in"),
    ({"episodes": 10**6, "grid": {"disturbance.scale": [0.0, 1.0]}}, "more than the"),
    ({"chunk_episodes": 10**8}, "chunk_episodes"),
])
def test_campaign_values_are_bounded(change, words):
    with pytest.raises(ConfigError, match=words):
        camp.check_campaign(Campaign(**{**TINY, **change}))


def test_an_unreachable_ray_address_fails_at_once():
    import time
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="127.0.0.1:1: no Ray cluster"):
        camp.check_ray_address("127.0.0.1:1")
    assert time.perf_counter() - t0 < camp.RAY_CONNECT_TIMEOUT_S + 1
    with pytest.raises(ConfigError, match="--address must be"):
        camp.check_ray_address("nowhere")
