"""β-mixture DAgger (``prox-env demos --expert C --expert-fraction β``, agents/demos.py):
each step is flown by the expert's label with probability β, else by the policy; the labels
are the expert's throughout; bad fractions are refused."""

import numpy as np
import pytest

import prox_env  # noqa: F401

pytest.importorskip("minari")

from prox_env.agents.demos import (EXPERT_FRACTION_SEED_OFFSET, DemoError,  # noqa: E402
                                   load_demos, record_demos)

SEED = 2_020_900  # analysis seeds (caps2's block)
SHORT = {"control_period": 2.0}  # 300 steps (AVFTC's gains hold at t_f = 600 s)


def _episode(out, name, fraction):
    r = record_demos("zero", 1, out, env_id="prox_env/ProxOps-v1", env_kwargs=SHORT, seed=SEED,
                     name=name, expert="avftc", expert_fraction=fraction, progress=False)
    return next(load_demos(r.path).iterate_episodes()), load_demos(r.path).storage.metadata


def test_beta_one_flies_the_expert_and_beta_half_mixes(tmp_path):
    """β = 1: every flown action is the expert's label (the policy, zero control, never
    flies); β = 0.5: the steps drawn by the episode's generator (seed + offset) fly the
    label, the others the policy's action (zero control through v1's inverted filter, not
    the label), and the draws repeat with the seed; β = 0 is the plain DAgger recording."""
    ep1, meta1 = _episode(tmp_path, "b1", 1.0)
    labels = ep1.infos["expert_action"][:-1]
    np.testing.assert_array_equal(ep1.actions, labels)
    assert np.abs(labels).max() > 0.1
    assert meta1["prox_env_expert_fraction"] == 1.0
    half, _ = _episode(tmp_path, "b05", 0.5)
    n = len(half.actions)
    drawn = np.random.default_rng(SEED + EXPERT_FRACTION_SEED_OFFSET).random(n) < 0.5
    assert 0.35 < drawn.mean() < 0.65
    mixed_labels = half.infos["expert_action"][:-1]
    np.testing.assert_array_equal(half.actions[drawn], mixed_labels[drawn])
    differs = np.any(half.actions[~drawn] != mixed_labels[~drawn], axis=1)
    assert differs.mean() > 0.9, differs.mean()  # the policy flew those
    again, _ = _episode(tmp_path, "b05_again", 0.5)
    np.testing.assert_array_equal(again.actions, half.actions)
    zero, meta0 = _episode(tmp_path, "b0", 0.0)
    plain = record_demos("zero", 1, tmp_path, env_id="prox_env/ProxOps-v1", env_kwargs=SHORT,
                         seed=SEED, name="plain", progress=False)
    np.testing.assert_array_equal(zero.actions,
                                  next(load_demos(plain.path).iterate_episodes()).actions)
    assert meta0["prox_env_expert_fraction"] == 0.0


@pytest.mark.parametrize("fraction", [-0.1, 1.5, float("nan"), True, "0.5"])
def test_bad_fractions_are_refused(tmp_path, fraction):
    """A fraction outside [0, 1] (or not a number) is one clear error naming the flag."""
    with pytest.raises(DemoError, match=r"--expert-fraction must be a number in \[0, 1\]"):
        _episode(tmp_path, "bad", fraction)


def test_a_fraction_needs_an_expert(tmp_path):
    """--expert-fraction without --expert is refused (there is no label to fly)."""
    with pytest.raises(DemoError, match="--expert-fraction needs --expert"):
        record_demos("zero", 1, tmp_path, env_id="prox_env/ProxOps-v1", env_kwargs=SHORT,
                     seed=SEED, name="noexp", expert_fraction=0.3, progress=False)
