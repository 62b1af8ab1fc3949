"""NumPy's ``Generator(PCG64(SeedSequence(seed)))`` streams as arrays, drawn in compiled code.

The randomised episodes draw from one ``np.random.Generator`` per episode (Gymnasium's
``seeding.np_random(seed)``: ``PCG64`` seeded by ``SeedSequence(seed)``). A vector env
resetting hundreds of rows spends most of its reset creating those objects and calling
their methods from Python. This module holds each row's generator as its PCG64 state,
four ``uint64`` words ``[state_hi, state_lo, inc_hi, inc_lo]`` (:data:`STREAM_WORDS`),
and reproduces, bit for bit, what NumPy does with it:

* :func:`seed_streams`: ``SeedSequence(seed).generate_state(4, uint64)`` and
  ``pcg64_set_seed`` (NumPy ``bit_generator.pyx``, ``pcg64.c``) for integer seeds
  0 <= seed < 2**64 (one or two 32-bit entropy words, no spawn key);
* :func:`next_uint64` (PCG64 XSL-RR 128/64: step, then output), :func:`next_double`
  (the top 53 bits / 2**53), :func:`uniform` (``low + (high - low) * next_double``,
  NumPy's ``random_uniform``) and :func:`standard_normal` (NumPy's 256-layer ziggurat,
  ``random_standard_normal``, with its tables as numba ships them);
* :func:`to_generator` / :func:`from_generator`: the same state as a NumPy
  ``Generator`` and back (the rows that must go through Python).

Only the draws above are reproduced: nothing here touches PCG64's buffered 32-bit
output (``has_uint32``), which no episode draw uses; :func:`from_generator` refuses a
generator whose buffer is in use. ``tests/test_streams.py`` compares every function with
NumPy's own on many seeds.
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

try:  # NumPy's ziggurat tables as numba ships them (a private module of numba)
    from numba.np.random._constants import (fi_double, ki_double, wi_double,
                                            ziggurat_nor_inv_r, ziggurat_nor_r)
    _TABLES = True
except ImportError:  # a numba without them: the callers keep NumPy's own generators
    fi_double = ki_double = wi_double = np.zeros(256)
    ziggurat_nor_inv_r = ziggurat_nor_r = 0.0
    _TABLES = False

#: Words of one stream's state: [state_hi, state_lo, inc_hi, inc_lo] (uint64).
STREAM_WORDS = 4
#: Largest seed (exclusive) :func:`seed_streams` reproduces: two 32-bit entropy words.
MAX_COMPILED_SEED = 2 ** 64

_U64 = np.uint64
_MASK32 = _U64(0xFFFFFFFF)
_S32 = _U64(32)
# PCG_DEFAULT_MULTIPLIER_128 (pcg64.h), high and low words
_MULT_HI = _U64(2549297995355413924)
_MULT_LO = _U64(4865540595714422341)
# SeedSequence's hash constants (numpy/random/bit_generator.pyx); its uint32 arithmetic is
# done here in uint64 words masked to 32 bits (numba widens uint32 products)
_INIT_A = _U64(0x43b0d7e5)
_MULT_A = _U64(0x931e8875)
_INIT_B = _U64(0x8b51f9dd)
_MULT_B = _U64(0x58f38ded)
_MIX_MULT_L = _U64(0xca01f9dd)
_MIX_MULT_R = _U64(0x4973f715)
_XSHIFT = _U64(16)
_POOL_SIZE = 4
_TWO_M53 = 1.0 / 9007199254740992.0


@njit(cache=True)
def _mul64(a, b):
    """The 128-bit product of two uint64 as (high, low) words."""
    a_lo, a_hi = a & _MASK32, a >> _S32
    b_lo, b_hi = b & _MASK32, b >> _S32
    p0, p1, p2, p3 = a_lo * b_lo, a_lo * b_hi, a_hi * b_lo, a_hi * b_hi
    mid = (p0 >> _S32) + (p1 & _MASK32) + (p2 & _MASK32)
    return p3 + (p1 >> _S32) + (p2 >> _S32) + (mid >> _S32), (p0 & _MASK32) | (mid << _S32)


@njit(cache=True)
def _step(s):
    """One LCG step of the stream ``s`` (4,) in place: state = state * MULT + inc."""
    hi, lo = _mul64(s[1], _MULT_LO)
    hi = hi + s[1] * _MULT_HI + s[0] * _MULT_LO
    new_lo = lo + s[3]
    carry = _U64(1) if new_lo < lo else _U64(0)
    s[0] = hi + s[2] + carry
    s[1] = new_lo


@njit(cache=True)
def next_uint64(s) -> np.uint64:
    """NumPy's ``pcg64_next64``: step the stream ``s`` (4,), then the XSL-RR output."""
    _step(s)
    v = s[0] ^ s[1]
    rot = s[0] >> _U64(58)
    return (v >> rot) | (v << ((_U64(64) - rot) & _U64(63)))


@njit(cache=True)
def next_double(s) -> float:
    """NumPy's ``next_double`` of PCG64: (next_uint64 >> 11) / 2**53, in [0, 1)."""
    return float(next_uint64(s) >> _U64(11)) * _TWO_M53


@njit(cache=True)
def uniform(s, low: float, high: float) -> float:
    """``Generator.uniform(low, high)``: low + (high - low) * next_double."""
    return low + (high - low) * next_double(s)


@njit(cache=True)
def standard_normal(s) -> float:
    """``Generator.standard_normal()``: NumPy's ziggurat (``random_standard_normal``)."""
    while True:
        r = next_uint64(s)
        idx = np.intp(r & _U64(0xff))
        r = r >> _U64(8)
        sign = r & _U64(1)
        rabs = (r >> _U64(1)) & _U64(0x000fffffffffffff)
        x = float(rabs) * wi_double[idx]
        if sign & _U64(1):
            x = -x
        if rabs < ki_double[idx]:
            return x
        if idx == 0:
            while True:
                xx = -ziggurat_nor_inv_r * np.log1p(-next_double(s))
                yy = -np.log1p(-next_double(s))
                if yy + yy > xx * xx:
                    if (rabs >> _U64(8)) & _U64(1):
                        return -(ziggurat_nor_r + xx)
                    return ziggurat_nor_r + xx
        else:
            if ((fi_double[idx - 1] - fi_double[idx]) * next_double(s)
                    + fi_double[idx]) < np.exp(-0.5 * x * x):
                return x


@njit(cache=True)
def _hashmix(value, hash_const):
    """SeedSequence's ``hashmix`` (32-bit words); ``hash_const`` (1,) advances in place."""
    value = (value ^ hash_const[0]) & _MASK32
    hash_const[0] = (hash_const[0] * _MULT_A) & _MASK32
    value = (value * hash_const[0]) & _MASK32
    return value ^ (value >> _XSHIFT)


@njit(cache=True)
def _mix(x, y):
    """SeedSequence's ``mix`` (32-bit words)."""
    result = (_MIX_MULT_L * x - _MIX_MULT_R * y) & _MASK32
    return result ^ (result >> _XSHIFT)


@njit(cache=True)
def _seed_stream(seed, s):
    """``PCG64(SeedSequence(seed))``'s state into ``s`` (4,); 0 <= seed < 2**64."""
    entropy = np.zeros(2, dtype=np.uint64)  # the seed's 32-bit words, little end first
    entropy[0] = seed & _MASK32
    entropy[1] = seed >> _S32
    n_entropy = 2 if entropy[1] != 0 else 1
    hash_const = np.array([_INIT_A], dtype=np.uint64)
    pool = np.zeros(_POOL_SIZE, dtype=np.uint64)
    for i in range(_POOL_SIZE):
        pool[i] = _hashmix(entropy[i] if i < n_entropy else _U64(0), hash_const)
    for i_src in range(_POOL_SIZE):
        for i_dst in range(_POOL_SIZE):
            if i_src != i_dst:
                pool[i_dst] = _mix(pool[i_dst], _hashmix(pool[i_src], hash_const))
    seed64 = np.zeros(4, dtype=np.uint64)  # generate_state(4, uint64): 8 words, in pairs
    hc = _INIT_B
    for i in range(8):
        v = (pool[i % _POOL_SIZE] ^ hc) & _MASK32
        hc = (hc * _MULT_B) & _MASK32
        v = (v * hc) & _MASK32
        v = v ^ (v >> _XSHIFT)
        seed64[i // 2] |= v << _U64(32 * (i % 2))
    # pcg64_set_seed: initstate = seed[0]:seed[1], initseq = seed[2]:seed[3];
    # state = 0, inc = initseq << 1 | 1, step, state += initstate, step
    s[0] = _U64(0)
    s[1] = _U64(0)
    s[2] = (seed64[2] << _U64(1)) | (seed64[3] >> _U64(63))
    s[3] = (seed64[3] << _U64(1)) | _U64(1)
    _step(s)
    lo = s[1] + seed64[1]
    carry = _U64(1) if lo < s[1] else _U64(0)
    s[0] = s[0] + seed64[0] + carry
    s[1] = lo
    _step(s)


@njit(cache=True)
def seed_streams(seeds, streams):
    """Row i of ``streams`` (n, 4) set to ``PCG64(SeedSequence(seeds[i]))`` (uint64 seeds)."""
    for i in range(seeds.shape[0]):
        _seed_stream(seeds[i], streams[i])


#: Seeds of :func:`matches_numpy`'s self-check: one and two entropy words.
_CHECK_SEEDS = (0, 1, 123_456_789, 2 ** 40 + 7, 2 ** 64 - 1)
#: Draws of each kind per seed in that check.
_CHECK_DRAWS = 64


@functools.cache
def matches_numpy() -> bool:
    """Whether this process's compiled streams give NumPy's numbers (checked once, cached):
    the tables are importable and, for :data:`_CHECK_SEEDS`, the seeding and
    :data:`_CHECK_DRAWS` uniform and standard-normal draws equal those of
    ``np.random.Generator(np.random.PCG64(seed))`` bit for bit. NumPy does not promise its
    distributions' streams across versions; where they differ, the callers keep the
    per-row path with NumPy's own generators, so the numbers stay NumPy's."""
    return _TABLES and _check_against_numpy()


def _check_against_numpy() -> bool:
    """The comparison of :func:`matches_numpy`."""
    seeds = np.array(_CHECK_SEEDS, dtype=np.uint64)
    rows = np.zeros((seeds.size, STREAM_WORDS), dtype=np.uint64)
    seed_streams(seeds, rows)
    for seed, row in zip(_CHECK_SEEDS, rows):
        rng = np.random.Generator(np.random.PCG64(seed))
        want_u = rng.uniform(-1.0, 2.0, _CHECK_DRAWS)
        want_n = rng.standard_normal(_CHECK_DRAWS)
        got = _draw_check(row, _CHECK_DRAWS)
        if not (np.array_equal(got[0], want_u) and np.array_equal(got[1], want_n)):
            return False
    return True


@njit(cache=True)
def _draw_check(s, n):
    """``n`` uniform(-1, 2) draws, then ``n`` standard normals, from the stream ``s``."""
    out = np.empty((2, n))
    for i in range(n):
        out[0, i] = uniform(s, -1.0, 2.0)
    for i in range(n):
        out[1, i] = standard_normal(s)
    return out


def to_generator(stream: np.ndarray) -> np.random.Generator:
    """A new NumPy ``Generator(PCG64)`` in the state of ``stream`` (4,)."""
    bg = np.random.PCG64()
    bg.state = {"bit_generator": "PCG64",
                "state": {"state": (int(stream[0]) << 64) | int(stream[1]),
                          "inc": (int(stream[2]) << 64) | int(stream[3])},
                "has_uint32": 0, "uinteger": 0}
    return np.random.Generator(bg)


def from_generator(rng: np.random.Generator, stream: np.ndarray) -> None:
    """``stream`` (4,) set to the state of the NumPy PCG64 generator ``rng``."""
    st = rng.bit_generator.state
    if st["bit_generator"] != "PCG64" or st["has_uint32"]:
        raise ValueError(f"a stream holds a PCG64 state without a buffered 32-bit output, "
                         f"got {st['bit_generator']} (has_uint32={st['has_uint32']})")
    mask = (1 << 64) - 1
    s, inc = st["state"]["state"], st["state"]["inc"]
    stream[:] = np.array([s >> 64, s & mask, inc >> 64, inc & mask], dtype=np.uint64)
