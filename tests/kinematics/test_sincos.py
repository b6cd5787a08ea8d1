"""The compiled core's own sine and cosine (core/fmath.hpp): within an ulp of the C library and
numpy over the polynomial's range, exact at the multiples of π/2 where the C library is, and the
one-step reduction the kernels take where it is exact enough giving the three-part reduction's
bits."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frames.backend import core

pytestmark = pytest.mark.skipif(core() is None, reason="the compiled core is switched off (FRAMEKIN_BACKEND=numpy)")
BIG = 1e5  # core/fmath.hpp's SINCOS_BIG: beyond it the C library's sine serves


def sincos_array(v, c, s):
    core().sincos(np.ascontiguousarray(v), c, s)


def test_sincos_within_an_ulp_of_numpy(rng):
    quarter = np.arange(-400, 401) * (np.pi / 4)  # every quadrant's edges and middles, signs of both
    v = np.concatenate(
        [
            rng.uniform(-100, 100, 200_000),
            rng.uniform(-1e4, 1e4, 1000),
            rng.uniform(BIG * 0.99, BIG, 1000) * rng.choice([-1.0, 1.0], 1000),
            quarter,
            np.nextafter(quarter, np.inf),
            np.nextafter(quarter, -np.inf),
            [0.0, -0.0, np.pi, -np.pi / 2],
        ]
    )
    c, s = np.empty_like(v), np.empty_like(v)
    sincos_array(v, c, s)
    assert np.abs(c - np.cos(v)).max() <= 2.3e-16 and np.abs(s - np.sin(v)).max() <= 2.3e-16


def test_sincos_is_within_one_ulp_of_the_c_library_and_exact_where_it_is(rng):
    """Against the C library (math.cos/sin, one value at a time: numpy may use its own SIMD sine),
    in units in the last place, over the polynomial's whole range; exact at 0 and at the multiples
    of π/2 where the C library is (cos 0 = 1, sin 0 = 0, cos π = −1, sin(π/2) = 1)."""
    import math

    v = np.concatenate([rng.uniform(-BIG, BIG, 20_000), rng.uniform(-4, 4, 20_000), np.arange(-64, 65) * (np.pi / 2)])
    c, s = np.empty_like(v), np.empty_like(v)
    sincos_array(v, c, s)
    lc = np.array([math.cos(x) for x in v])
    ls = np.array([math.sin(x) for x in v])
    tiny = np.finfo(float).tiny
    assert (np.abs(c - lc) / np.spacing(np.maximum(np.abs(lc), tiny))).max() <= 1.0
    assert (np.abs(s - ls) / np.spacing(np.maximum(np.abs(ls), tiny))).max() <= 1.0
    x = np.array([0.0, np.pi / 2, np.pi, -np.pi / 2])
    c, s = np.empty(4), np.empty(4)
    sincos_array(x, c, s)
    assert c[0] == 1.0 and s[0] == 0.0 and c[2] == -1.0 and s[1] == 1.0 and s[3] == -1.0


def test_the_one_step_reduction_gives_the_bits_of_the_three_part_one(rng):
    """The kernels reduce by π/2 in one step where that is exact enough and in three parts
    elsewhere (fmath.hpp's sincos_fast and sincos_poly): the results must be those of the three-part
    reduction alone, bit for bit, on random angles of every range a joint takes, on every multiple
    of π/2 up to 20,000 turns and on its neighbours (where the second pass serves)."""
    quarter = np.arange(-40_000, 40_001) * (np.pi / 2)
    v = np.concatenate(
        [
            rng.uniform(-2 * np.pi, 2 * np.pi, 500_000),
            rng.uniform(-110, 110, 300_000),
            rng.uniform(-BIG, BIG, 20_000),
            quarter,
            np.nextafter(quarter, np.inf),
            np.nextafter(quarter, -np.inf),
            quarter + 1e-9,
            quarter - 3e-7,
            [0.0, 1e-300, -5e-324],
        ]
    )
    c, s, c3, s3 = (np.empty_like(v) for _ in range(4))
    sincos_array(v, c, s)
    core().sincos_precise(v, c3, s3)
    assert np.array_equal(c.view(np.int64), c3.view(np.int64))
    assert np.array_equal(s.view(np.int64), s3.view(np.int64))
    # one difference, for the better: sin(-0) is -0 as in the C library (the three-part sum gives +0)
    c, s = np.empty(1), np.empty(1)
    sincos_array(np.array([-0.0]), c, s)
    assert c[0] == 1.0 and s[0] == 0.0 and np.signbit(s[0])


@settings(max_examples=60, deadline=None)
@given(st.floats(-200.0, 200.0, allow_nan=False, allow_subnormal=True))
def test_the_one_step_reduction_holds_for_any_angle(x):
    v = np.array([x, np.nextafter(x, np.inf), x * (2 / np.pi)])
    v = v[v != 0.0]  # -0: see above
    c, s, c3, s3 = (np.empty_like(v) for _ in range(4))
    sincos_array(v, c, s)
    core().sincos_precise(v, c3, s3)
    assert np.array_equal(c.view(np.int64), c3.view(np.int64)) and np.array_equal(s.view(np.int64), s3.view(np.int64))
