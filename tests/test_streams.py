"""scenario.streams against NumPy: the compiled PCG64 / SeedSequence / uniform / ziggurat
reproduce ``seeding.np_random(seed)``'s generator bit for bit."""

import numpy as np
import pytest
from gymnasium.utils import seeding

from prox_env.scenario import streams

SEEDS = ([0, 1, 2, 3, 7, 255, 256, 12345, 2**31 - 1, 2**31, 2**32 - 1, 2**32, 2**32 + 1,
          2**40 + 3, 2**63 - 1, 2**63, 2**64 - 1]
         + list(range(1_000_000, 1_000_050)) + list(range(8_000_000, 8_000_050)))


def seeded(seeds):
    st = np.zeros((len(seeds), streams.STREAM_WORDS), dtype=np.uint64)
    streams.seed_streams(np.array(seeds, dtype=np.uint64), st)
    return st


def test_seeding_equals_seed_sequence_pcg64():
    for seed, row in zip(SEEDS, seeded(SEEDS)):
        rng, _ = seeding.np_random(seed)
        assert streams.to_generator(row).bit_generator.state == rng.bit_generator.state, seed


def test_draws_equal_numpy_generator_bit_for_bit():
    # 400 normals a seed: ~0.7 % of ziggurat draws leave the fast path (tail, wedge),
    # so these ~47,000 draws take every branch
    for seed, row in zip(SEEDS, seeded(SEEDS)):
        rng, _ = seeding.np_random(seed)
        s = row.copy()
        got = ([streams.uniform(s, -3.5, 200.0) for _ in range(7)]
               + [streams.standard_normal(s) for _ in range(400)]
               + [streams.uniform(s, 0.7, 1.3) for _ in range(3)] + [streams.next_double(s)])
        want = (rng.uniform(-3.5, 200.0, 7).tolist() + rng.standard_normal(400).tolist()
                + rng.uniform(0.7, 1.3, 3).tolist() + [rng.random()])
        assert np.array_equal(np.array(got).view(np.uint64), np.array(want).view(np.uint64)), seed
        back = np.zeros(streams.STREAM_WORDS, dtype=np.uint64)
        streams.from_generator(rng, back)
        assert np.array_equal(back, s), seed


def test_standard_normal_tail_branch_is_reproduced():
    # a stream whose draws hit idx == 0 (the tail beyond r = 3.65): found by search
    rng = np.random.default_rng(2_000_000)
    x = rng.standard_normal(200_000)
    assert (np.abs(x) > 3.6541528853610087).sum() > 10  # the tail is exercised
    s = np.zeros(streams.STREAM_WORDS, dtype=np.uint64)
    streams.from_generator(np.random.default_rng(2_000_000), s)
    got = np.array([streams.standard_normal(s) for _ in range(200_000)])
    assert np.array_equal(got.view(np.uint64), x.view(np.uint64))


def test_from_generator_refuses_a_buffered_32_bit_output():
    rng = np.random.default_rng(1)
    rng.integers(0, 10, dtype=np.uint32)  # PCG64 buffers the other half
    assert rng.bit_generator.state["has_uint32"] == 1
    with pytest.raises(ValueError, match="has_uint32=1"):
        streams.from_generator(rng, np.zeros(streams.STREAM_WORDS, dtype=np.uint64))


def test_matches_numpy_holds_here_and_a_mismatch_keeps_the_row_path(monkeypatch):
    """The once-per-process self-check passes on this install; where it fails (another
    NumPy's distributions, a numba without the tables) the vector env keeps NumPy's
    per-row generators instead of drawing other numbers."""
    from prox_env.envs.vector_env import ProxOpsVectorEnv

    assert streams.matches_numpy()
    assert ProxOpsVectorEnv(2)._batched
    monkeypatch.setattr(streams, "matches_numpy", lambda: False)
    assert not ProxOpsVectorEnv(2)._batched


def test_the_self_check_fails_when_numpy_draws_differ(monkeypatch):
    """The check compares with NumPy's numbers: another stream (here each seed's
    neighbour's) makes it fail."""
    real = np.random.PCG64
    monkeypatch.setattr(np.random, "PCG64", lambda seed=None: real(seed + 1))
    assert not streams._check_against_numpy()
    monkeypatch.setattr(np.random, "PCG64", real)
    assert streams._check_against_numpy()
