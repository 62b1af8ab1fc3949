"""The flat array layouts (prox_env.physics.layout.Layout): every layout of the env
library is contiguous, its module constants are its offsets, pack and unpack are
inverse, bad values are refused naming the field, and numba compiles the offsets in as
constants."""

import io
import math
import re

import numba
import numpy as np
import pytest

from prox_env.physics import layout as physics_layout
from prox_env.physics.layout import Layout
from prox_env.task import kernel, laws, safety, scoring
from prox_env.task.kernel import LAYOUTS

#: The modules that declare the layouts (where each field's constant must be).
DECLARING = (physics_layout, laws, scoring, safety, kernel)


def _constant(name):
    for module in DECLARING:
        if name in vars(module):
            return vars(module)[name]
    raise AssertionError(f"no module defines {name}")


def _random_values(layout, rng):
    """A value of every field: floats, arrays of each field's shape, nested dicts."""
    values = {}
    for f in layout.fields:
        if f.layout is not None:
            values[f.name] = _random_values(f.layout, rng)
        elif f.shape == ():
            values[f.name] = float(rng.normal())
        else:
            values[f.name] = rng.normal(size=f.shape)
    return values


def _assert_same(a, b):
    assert type(a) is type(b) or (isinstance(a, float) and isinstance(b, float))
    if isinstance(a, dict):
        assert list(a) == list(b)
        for k in a:
            _assert_same(a[k], b[k])
    elif isinstance(a, np.ndarray):
        assert a.shape == b.shape
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b or (math.isnan(a) and math.isnan(b))


@pytest.mark.parametrize("layout", LAYOUTS, ids=lambda lay: lay.title)
def test_fields_are_contiguous_and_constants_are_offsets(layout):
    stop = 0
    for f in layout.fields:
        assert f.offset == stop, f"{layout.title}: {f.name} leaves a gap or overlaps"
        assert f.size >= 1
        if f.layout is not None:
            assert f.size == f.layout.size
        assert _constant(layout.constant(f.name)) == f.offset
        stop = f.stop
    assert stop == layout.size


def test_the_sizes_the_kernels_allocate():
    assert physics_layout.STATE_SIZE == 36 and physics_layout.BODY_SIZE == 18
    assert physics_layout.PARAM_SIZE == physics_layout.PARAM_LAYOUT.size
    assert kernel.CFG_SIZE == kernel.CFG_LAYOUT.size
    assert kernel.OUT_SIZE == kernel.RECORD_LAYOUT.size
    assert kernel.ACC_SIZE == kernel.ACC_LAYOUT.size
    assert scoring.RW_SIZE == len(scoring.RewardWeights().to_array())
    assert laws.LAW_PARAMS_SIZE == max(laws.AV_SIZE, laws.TS_SIZE) + laws.LAW_STATE_SIZE


@pytest.mark.parametrize("layout", LAYOUTS, ids=lambda lay: lay.title)
def test_unpack_inverts_pack_and_back(layout):
    rng = np.random.default_rng(2_000_001)
    values = _random_values(layout, rng)
    packed = layout.pack(**values)
    assert packed.shape == (layout.size,) and packed.dtype == np.float64
    _assert_same(layout.unpack(packed), values)
    x = rng.normal(size=layout.size)
    np.testing.assert_array_equal(layout.pack(**layout.unpack(x)), x)
    # each field sits at its slice
    for f in layout.fields:
        if f.layout is None:
            np.testing.assert_array_equal(packed[f.slice], np.ravel(values[f.name]))
    # leading axes: a batch of arrays unpacks field by field
    batch = rng.normal(size=(4, layout.size))
    unpacked = layout.unpack(batch)
    for i in range(4):
        _assert_same(_row(unpacked, i), layout.unpack(batch[i]))


def _row(unpacked, i):
    """Row i of a batch's unpacked dict."""
    return {k: _row(v, i) if isinstance(v, dict) else v[i] for k, v in unpacked.items()}


def test_reward_weights_follow_the_dataclass():
    weights = scoring.RewardWeights(position=3.0, fuel=0.5, progress_horizon_s=20.0)
    arr = weights.to_array()
    for name, value in scoring.RW_LAYOUT.unpack(arr).items():
        assert value == getattr(weights, name)
    assert arr[scoring.RW_POSITION] == 3.0 and arr[scoring.RW_FUEL] == 0.5
    assert arr[scoring.RW_PROGRESS_HORIZON_S] == 20.0


def test_the_record_readers_come_from_the_declaration():
    info_keys = [k for k, _ in kernel.INFO_COLUMNS]
    assert info_keys == ["t", "pos_err_m", "att_err_deg", "vel_err_mps", "angvel_err_radps",
                         "delta_v_mps", "torque_impulse_Nms", "min_separation_m", "safety_code",
                         "safety_interventions", "safety_delta_u", "safety_relaxed",
                         "safety_uncertified"]
    assert [k for k, _ in kernel.REWARD_COLUMNS] == list(scoring.REWARD_TERM_KEYS)
    assert [c for _, c in kernel.REWARD_COLUMNS] == list(
        range(kernel.O_TERMS, kernel.O_TERMS + len(scoring.REWARD_TERM_KEYS)))
    assert [k for k, _ in kernel.STEP_VECTORS] == ["u_cmd", "u_applied", "u_law"]
    assert dict(kernel.STEP_VECTORS)["u_law"] == slice(kernel.O_U_LAW, kernel.O_U_LAW + 6)
    assert [k for k, _ in kernel.METRIC_COLUMNS] == list(scoring.METRIC_KEYS)
    assert dict(kernel.METRIC_COLUMNS)["att_err_deg"] == kernel.O_ATT_ERR


def test_law_blocks_pack_their_gains_first_and_the_state_last():
    gains = _random_values(laws.TSMC_LAYOUT, np.random.default_rng(2_000_002))
    block = laws.pack_law(laws.TSMC_LAYOUT, **gains)
    assert block.shape == (laws.LAW_PARAMS_SIZE,)
    assert block[laws.TS_M] == gains["m"]
    np.testing.assert_array_equal(block[laws.TS_J:laws.TS_J + 9], gains["j"].ravel())
    np.testing.assert_array_equal(block[laws.TS_SIZE:], 0.0)  # padding and no state
    av = _random_values(laws.AVFTC_LAYOUT, np.random.default_rng(2_000_003))
    block = laws.pack_law(laws.AVFTC_LAYOUT, dict(k1=1.0, k2=2.0, c1=3.0, c2=4.0), **av)
    assert block[laws.AV_UNIT] == av["unit"]
    np.testing.assert_array_equal(block[laws.AV_SIZE:laws.LAW_STATE0], 0.0)
    np.testing.assert_array_equal(block[laws.LAW_STATE0:], [1.0, 2.0, 3.0, 4.0])


def test_pack_refuses_bad_values_naming_the_field():
    lay = physics_layout.PARAM_LAYOUT
    good = _random_values(lay, np.random.default_rng(2_000_004))
    with pytest.raises(ValueError, match="missing mu"):
        lay.pack(**{k: v for k, v in good.items() if k != "mu"})
    with pytest.raises(ValueError, match="unknown typo"):
        lay.pack(**good, typo=1.0)
    with pytest.raises(ValueError, match=r"leader_j must have shape \(3, 3\)"):
        lay.pack(**{**good, "leader_j": np.zeros(8)})
    with pytest.raises(ValueError, match="mu must be a real number"):
        lay.pack(**{**good, "mu": "3.9e14"})
    with pytest.raises(ValueError, match="mu must be a real number"):
        lay.pack(**{**good, "mu": np.zeros(2)})
    with pytest.raises(ValueError, match="leader_j must be real numbers"):
        lay.pack(**{**good, "leader_j": [["1"] * 3] * 3})
    with pytest.raises(ValueError, match=f"expected an array of {lay.size} entries"):
        lay.unpack(np.zeros(lay.size - 1))


def test_declaring_a_layout():
    lay = Layout("demo", "D_")
    D_A = lay.add("a", 1, "a scalar")
    D_B = lay.add("b", (2, 2), "a matrix")
    D_C = lay.add("c", 3, "a vector", key=("x", "y", "z"), tag="info")
    assert (D_A, D_B, D_C) == (0, 1, 5)
    assert lay.close({"D_A": 0, "D_B": 1, "D_C": 5}) == 8
    assert lay.columns("info") == (("x", 5), ("y", 6), ("z", 7))
    assert lay["b"].slice == slice(1, 5)
    with pytest.raises(RuntimeError, match="after close"):
        lay.add("d", 1, "too late")
    swapped = Layout("demo", "D_", fields=[("a", 1, ""), ("b", 1, "")])
    with pytest.raises(ValueError, match="constant D_A must be the int 0"):
        swapped.close({"D_A": 1, "D_B": 0})
    with pytest.raises(ValueError, match="not a new identifier"):
        Layout("demo", "D_", fields=[("a", 1, ""), ("a", 1, "")])
    with pytest.raises(ValueError, match="2 entries but 3 keys"):
        Layout("demo", "D_").add("v", 2, "", key=("x", "y", "z"))


def test_docs_tables_list_every_field():
    for lay in LAYOUTS:
        table = lay.table()
        for f in lay.fields:
            assert f"| {f.offset} | `{lay.constant(f.name)}` |" in table


def test_numba_compiles_the_offsets_in_as_constants():
    """A kernel recompiled from its source types each offset as a literal integer: it
    is frozen into the machine code, not looked up when the kernel runs."""
    fresh = numba.njit(scoring.terminal_penalty.py_func)
    fresh.compile((numba.float64[::1], numba.float64))
    buf = io.StringIO()
    fresh.inspect_types(file=buf)
    typed = buf.getvalue()
    for name in ("RW_POSITION", "RW_EFFORT", "RW_TERMINAL", "RW_TIME_SCALE_S"):
        value = getattr(scoring, name)
        assert re.search(rf"global\({name}: {value}\)\s+:: Literal\[int\]\({value}\)", typed)
    first = numba.njit(kernel.first_bad_action.py_func)
    first.compile((numba.float64[:, ::1], numba.bool_[::1], numba.float64[::1]))
    buf = io.StringIO()
    first.inspect_types(file=buf)
    c = kernel.C_LIMITS
    assert re.search(rf"global\(C_LIMITS: {c}\)\s+:: Literal\[int\]\({c}\)", buf.getvalue())
