"""The vector env's batched reset (task.episode.sample_episodes / episode_arrays_batch on
the rows' PCG64 streams) against its row path (sample_episode / episode_arrays on a NumPy
generator per row): every array of every row equal bit for bit, on many seeds, across
autoresets and at the randomisation ranges' extremes; and the inertia-box proof that lets
both paths skip the per-draw check."""

import itertools

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import prox_env  # noqa: F401  (registers the ids)
from prox_env.envs.vector_env import ProxOpsVectorEnv
from prox_env.scenario.config import MAX_UNCERTAINTY_FACTOR, MIN_UNCERTAINTY_FACTOR
from prox_env.task.episode import (RandomizationRanges, inertia_box_always_physical,
                                   inertia_is_physical, scaled_inertia)

ARRAYS = ("_xs", "_ps", "_obs", "_outs", "_accs", "_ks", "_status", "_streams", "_has_stream")


def pair(n, **kwargs):
    """(batched, row path) vector envs with the same options."""
    fast = ProxOpsVectorEnv(n, **kwargs)
    slow = ProxOpsVectorEnv(n, **kwargs)
    assert fast._batched, "these settings must take the batched path"
    slow._batched = False  # the row path, as for settings batch_draw_supported refuses
    return fast, slow


def assert_rows_equal(fast, slow, where=""):
    for name in ARRAYS:
        a, b = getattr(fast, name), getattr(slow, name)
        if a.dtype.kind == "f":  # bits, so that -0.0 / 0.0 and NaN payloads count
            a, b = a.view(np.uint8), b.view(np.uint8)
        bad = np.flatnonzero((a != b).reshape(len(a), -1).any(axis=1))
        assert bad.size == 0, f"{where}{name}: rows {bad.tolist()} differ"
    assert fast.conditions == slow.conditions, where
    assert fast.np_random_seed == slow.np_random_seed, where


@pytest.mark.parametrize("version", [{}, {"stepping": "budgeted", "info": "lean"}])
def test_batched_reset_equals_row_path_on_many_seeds(version):
    fast, slow = pair(64, **version)
    for seed in (0, 1, 2_010_000, 2**32 - 40, 2**63, 2**64 - 64):
        fast.reset(seed=seed)
        slow.reset(seed=seed)
        assert_rows_equal(fast, slow, f"seed {seed}: ")
    # one seed per row, mixed: small, past 2**64 (NumPy's own SeedSequence), and None
    # (the row's own generator, as after the resets above)
    seeds = [None if i % 5 == 0 else (2**64 + i if i % 7 == 0 else 2_010_100 + i)
             for i in range(64)]
    fast.reset(seed=seeds)
    slow.reset(seed=seeds)
    assert_rows_equal(fast, slow, "mixed seeds: ")
    mask = np.arange(64) % 3 == 0
    fast.reset(options={"reset_mask": mask})
    slow.reset(options={"reset_mask": mask})
    assert_rows_equal(fast, slow, "reset_mask: ")


def test_batched_reset_from_os_entropy_keeps_its_seed():
    fast = ProxOpsVectorEnv(3)
    fast.reset()  # SeedSequence() entropy, as the row path
    slow = ProxOpsVectorEnv(3)
    slow._batched = False
    slow.reset(seed=list(fast.np_random_seed))
    fast.reset(seed=list(fast.np_random_seed))
    assert_rows_equal(fast, slow)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_batched_autoresets_equal_row_path(mode):
    # short episodes leaving the range at different steps: autoresets in most steps
    kw = dict(tf=8.0, max_range=900.0, **prox_env.REGISTERED_TIMING, autoreset_mode=mode,
              randomization=RandomizationRanges(position_offset_m=50.0,
                                                velocity_offset_mps=30.0))
    fast, slow = pair(16, **kw)
    fast.reset(seed=2_010_200)
    slow.reset(seed=2_010_200)
    rng = np.random.default_rng(2_010_201)
    resets = 0
    for t in range(25):
        a = rng.uniform(-1, 1, (16, 6)).astype(np.float32)
        out_f, out_s = fast.step(a), slow.step(a)
        for x, y in zip(out_f[:4], out_s[:4]):
            np.testing.assert_array_equal(x, y)
        resets += int((out_f[2] | out_f[3]).sum())
        assert_rows_equal(fast, slow, f"step {t}: ")
    assert resets >= 16  # the autoresets were exercised


EXTREMES = [
    dict(position_offset_m=0.0, velocity_offset_mps=0.0, angular_velocity_offset_radps=0.0,
         attitude_angle_deg=(0.0, 0.0), inertia_factor=(1.0, 1.0), mass_factor=(1.0, 1.0),
         disturbance_phase_s=(0.0, 0.0)),
    dict(position_offset_m=200.0, velocity_offset_mps=1e4, angular_velocity_offset_radps=10.0,
         attitude_angle_deg=(180.0, 180.0), mass_factor=(MIN_UNCERTAINTY_FACTOR,
                                                          MAX_UNCERTAINTY_FACTOR),
         disturbance_phase_s=(-1e9, 1e9)),
    dict(attitude_angle_deg=(0.0, 180.0), inertia_factor=(0.9, 1.1),
         mass_factor=(MAX_UNCERTAINTY_FACTOR, MAX_UNCERTAINTY_FACTOR),
         disturbance_phase_s=(1e9, 1e9)),
    dict(attitude_angle_deg=(179.999, 180.0), inertia_factor=(0.6, 1.13)),  # near the boundary
]


@pytest.mark.parametrize("ranges", EXTREMES)
def test_batched_reset_equals_row_path_at_range_extremes(ranges):
    fast, slow = pair(32, randomization=RandomizationRanges(**ranges), max_range=1e5)
    for seed in (0, 2_010_300):
        fast.reset(seed=seed)
        slow.reset(seed=seed)
        assert_rows_equal(fast, slow, f"{ranges}, seed {seed}: ")


def test_batched_reset_with_navigation_errors_equals_row_path():
    fast, slow = pair(8, scenario_overrides={"navigation.scale": 1.0})
    fast.reset(seed=2_010_400)
    slow.reset(seed=2_010_400)
    assert_rows_equal(fast, slow)
    assert len(set(fast._ps[:, -1].tolist())) > 1  # per-row keys (P_NAV_KEY is last)


def test_settings_the_batch_does_not_reproduce_take_the_row_path():
    wide = RandomizationRanges(inertia_factor=(MIN_UNCERTAINTY_FACTOR, MAX_UNCERTAINTY_FACTOR))
    assert not ProxOpsVectorEnv(2, randomization=wide)._batched  # rejections possible
    assert not ProxOpsVectorEnv(2, randomization=None)._batched  # the paper case
    pinned = ProxOpsVectorEnv(2, scenario_overrides={"follower.mass_factor": 1.05})
    assert not pinned._batched
    assert not ProxOpsVectorEnv(
        2, scenario_overrides={"initial_relative.frame": "lvlh"})._batched


J_PAPER = ((4.85, 0.0, 0.0), (0.0, 4.76, 0.0), (0.0, 0.0, 5.10))


def test_inertia_box_proof_agrees_with_the_check():
    rng = np.random.default_rng(2_010_500)
    J = np.asarray(J_PAPER)
    for low, high in [(0.7, 1.3), (0.5, 1.5), (0.3, 1.7), (0.1, 2.0), (0.01, 100.0),
                      (1.0, 1.0), (0.9, 1.0)]:
        proven = inertia_box_always_physical(J_PAPER, low, high)
        corners = [np.array(c) for c in itertools.product((low, high), repeat=3)]
        draws = corners + list(rng.uniform(low, high, (2000, 3)))
        physical = [inertia_is_physical(scaled_inertia(J, f)) for f in draws]
        if proven:
            assert all(physical), (low, high)
        # the margin refuses only boxes within 1e-9 of the boundary: a refused box
        # here has a corner that the check rejects
        else:
            assert not all(physical[:8]), (low, high)
    assert inertia_box_always_physical(J_PAPER, 0.7, 1.3)  # the default ranges
    off_diagonal = ((4.85, 0.1, 0.0), (0.1, 4.76, 0.0), (0.0, 0.0, 5.10))
    assert not inertia_box_always_physical(off_diagonal, 0.7, 1.3)  # checked per draw
