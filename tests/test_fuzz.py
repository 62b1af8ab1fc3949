"""A small budget of the fuzzing of tools/fuzz.py (``make fuzz`` runs a large one):
random-action vector-env episodes, random scenario overrides, mutated campaign and sweep
files."""

import importlib.util
from pathlib import Path

import pytest

spec = importlib.util.spec_from_file_location(
    "fuzz", Path(__file__).resolve().parents[1] / "tools" / "fuzz.py")
fuzz = importlib.util.module_from_spec(spec)
spec.loader.exec_module(fuzz)


def test_vector_env_random_actions():
    counts = fuzz.fuzz_vector_env(episodes=96, seed=1)
    assert counts["episodes"] >= 96


@pytest.mark.parametrize("seed", [0, 1])
def test_scenario_overrides_accepted_run_finite_rejected_name_the_field(seed):
    counts = fuzz.fuzz_scenarios(60, seed=seed)
    assert counts["accepted"] > 5 and counts["rejected"] > 5, counts


@pytest.mark.parametrize("kind", ["campaign", "sweep"])
def test_mutated_files_are_accepted_or_refused_in_one_line_naming_the_file(kind):
    pytest.importorskip("stable_baselines3")
    counts = fuzz.fuzz_files(40, seed=3, kind=kind)
    assert counts["refused"] > 5, counts
