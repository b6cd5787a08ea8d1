"""Each printed matrix of the seed chapter, entry by entry, and against the column form."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from frames import textbook as tb
from frames import transforms as tf
from frames.errors import InvalidTransformError

angles = st.floats(-2 * np.pi, 2 * np.pi, allow_nan=False)
coords = st.floats(-10, 10, allow_nan=False)
vec = st.tuples(coords, coords, coords)
nonzero_vec = vec.filter(lambda v: np.linalg.norm(v) > 1e-3)


def test_translation_printed():
    M = tb.T(1.5, -2.0, 3.0)
    assert M.tolist() == [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [1.5, -2.0, 3.0, 1]]
    # (x' y' z' 1) = (x y z 1) M  gives x' = x + tx ...
    assert np.allclose(np.array([1.0, 1.0, 1.0, 1.0]) @ M, [2.5, -1.0, 4.0, 1.0])
    np.testing.assert_array_equal(M, tf.translation([1.5, -2.0, 3.0]).T)


def test_scaling_printed_and_fixed_point_closed_form():
    assert tb.S(2, 3, 4).tolist() == [[2, 0, 0, 0], [0, 3, 0, 0], [0, 0, 4, 0], [0, 0, 0, 1]]
    prod = tb.S_fixed_product(2, 3, 4, 1, -1, 0.5)
    closed = tb.S_fixed(2, 3, 4, 1, -1, 0.5)
    # Printed last row: ((1-sx)xf, (1-sy)yf, (1-sz)zf, 1) worked by hand: (-1, 2, -1.5, 1)
    assert closed[3].tolist() == [-1.0, 2.0, -1.5, 1.0]
    np.testing.assert_allclose(prod, closed, atol=1e-15)
    np.testing.assert_allclose(tf.scaling([2, 3, 4], fixed_point=[1, -1, 0.5]).T, closed, atol=1e-15)
    # The fixed point itself does not move.
    np.testing.assert_allclose(np.array([1, -1, 0.5, 1]) @ closed, [1, -1, 0.5, 1])


@given(angles)
def test_axis_rotations_printed(a):
    c, s = np.cos(a), np.sin(a)
    np.testing.assert_array_equal(tb.Rz(a), [[c, s, 0, 0], [-s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_array_equal(tb.Rx(a), [[1, 0, 0, 0], [0, c, s, 0], [0, -s, c, 0], [0, 0, 0, 1]])
    np.testing.assert_array_equal(tb.Ry(a), [[c, 0, -s, 0], [0, 1, 0, 0], [s, 0, c, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(tf.rot_x(a).T, tb.Rx(a), atol=1e-15)
    np.testing.assert_allclose(tf.rot_y(a).T, tb.Ry(a), atol=1e-15)
    np.testing.assert_allclose(tf.rot_z(a).T, tb.Rz(a), atol=1e-15)


def test_right_hand_rule_quarter_turns():
    # 7.2.1: positive is counter-clockwise looking from the positive half-axis; x→y→z→x.
    e = np.eye(3)
    np.testing.assert_allclose(tf.apply(tf.rot_z(np.pi / 2), e[0]), e[1], atol=1e-15)
    np.testing.assert_allclose(tf.apply(tf.rot_x(np.pi / 2), e[1]), e[2], atol=1e-15)
    np.testing.assert_allclose(tf.apply(tf.rot_y(np.pi / 2), e[2]), e[0], atol=1e-15)


@given(angles, coords, coords)
def test_rotation_about_line_parallel_to_x(a, y0, z0):
    M = tb.R_parallel_x(a, y0, z0)
    # Points on the line stay put; the column form is the transpose.
    np.testing.assert_allclose(np.array([3.0, y0, z0, 1.0]) @ M, [3.0, y0, z0, 1.0], atol=1e-12)
    np.testing.assert_allclose(tf.axis_angle([1, 0, 0], a, point=[0, y0, z0]).T, M, atol=1e-12)


def test_A_V_worked_example():
    a, b, c = 1.0, 2.0, 2.0
    rx = tb.Rx_alpha_of_V(a, b, c)
    # sinα = b/√(b²+c²) = 2/√8, cosα = c/√(b²+c²): printed in rows 1 and 2.
    np.testing.assert_allclose(rx[1, 1:3], [2 / np.sqrt(8), 2 / np.sqrt(8)])
    np.testing.assert_allclose(rx[2, 1:3], [-2 / np.sqrt(8), 2 / np.sqrt(8)])
    v1 = np.array([a, b, c, 1.0]) @ rx
    np.testing.assert_allclose(v1, [a, 0, np.sqrt(b * b + c * c), 1], atol=1e-15)  # V' = (a, 0, √(b²+c²))
    v2 = np.array([a, b, c, 1.0]) @ tb.A_V(a, b, c)
    np.testing.assert_allclose(v2, [0, 0, 3.0, 1], atol=1e-15)  # |V| = 3 on +z
    np.testing.assert_allclose(tf.align_z([a, b, c]).T, tb.A_V(a, b, c), atol=1e-15)


@given(nonzero_vec.filter(lambda v: np.hypot(v[1], v[2]) > 1e-3))
def test_align_z_maps_V_to_z(v):
    n = np.linalg.norm(v)
    np.testing.assert_allclose(tf.apply(tf.align_z(v), v), [0, 0, n], atol=1e-9 * max(1, n))
    np.testing.assert_allclose(tf.align_z(v).T, tb.A_V(*v), atol=1e-12)


def test_align_z_along_x_where_the_formula_divides_by_zero():
    with pytest.raises(InvalidTransformError, match="b = c = 0"):
        tb.A_V(2.0, 0.0, 0.0)
    for a in (2.0, -0.5):
        A = tf.align_z([a, 0, 0])
        np.testing.assert_allclose(tf.apply(A, [a, 0, 0]), [0, 0, abs(a)], atol=1e-15)
        np.testing.assert_allclose(A[:3, :3] @ A[:3, :3].T, np.eye(3), atol=1e-15)
    with pytest.raises(InvalidTransformError, match="zero-length"):
        tf.align_z([0, 0, 0])


def test_exercise_7_1_orders_differ_and_match_hand_forms():
    a, b = 0.4, -1.1
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    # (1) about x by α, then about y by β: row form Rx(α)·Ry(β), multiplied out by hand.
    hand1 = np.array([[cb, 0, -sb, 0], [sa * sb, ca, sa * cb, 0], [ca * sb, -sa, ca * cb, 0], [0, 0, 0, 1]])
    # (2) about y by β, then about x by α: Ry(β)·Rx(α).
    hand2 = np.array([[cb, sa * sb, -ca * sb, 0], [0, ca, sa, 0], [sb, -sa * cb, ca * cb, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(tb.Rx(a) @ tb.Ry(b), hand1, atol=1e-15)
    np.testing.assert_allclose(tb.Ry(b) @ tb.Rx(a), hand2, atol=1e-15)
    assert not np.allclose(hand1, hand2)  # the answer to 7-1: no, they differ
    # Column form: first x then y is Ry @ Rx.
    np.testing.assert_allclose((tf.rot_y(b) @ tf.rot_x(a)).T, hand1, atol=1e-15)


@given(vec, nonzero_vec.filter(lambda v: np.hypot(v[1], v[2]) > 1e-2), angles)
def test_exercise_7_2_composite_equals_simple(p1, d, theta):
    p1 = np.array(p1)
    p2 = p1 + np.array(d)
    comp = tb.R_arbitrary_composite(p1, p2, theta)
    simple = tb.R_arbitrary_simple(p1, p2, theta)
    np.testing.assert_allclose(comp, simple, atol=1e-10)
    np.testing.assert_allclose(tf.rotation_about_line(p1, p2, theta).T, simple, atol=1e-10)


def test_simple_algorithm_parts_printed():
    ax, ay, az = 2 / 7, 3 / 7, 6 / 7
    assert tb.A_star(ax, ay, az).tolist() == [[0, -az, ay], [az, 0, -ax], [-ay, ax, 0]]
    np.testing.assert_allclose(tb.A_hat(ax, ay, az), np.outer([ax, ay, az], [ax, ay, az]))
    # θ = 90° about z: M must be the 3×3 of Rz(90°) in column form.
    M = tb.M_simple((0, 0, 1), np.pi / 2)
    np.testing.assert_allclose(M, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    P = np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(P @ M.T, [0, 1, 0], atol=1e-15)  # P' = P·Mᵀ


def test_blocks_partition():
    M = np.arange(16.0).reshape(4, 4)
    b = tb.blocks(M)
    c = tf.blocks(M.T)
    np.testing.assert_array_equal(b["linear"], c.linear.T)
    np.testing.assert_array_equal(b["translation"], c.translation)
    np.testing.assert_array_equal(b["perspective"], c.perspective)
    assert b["scale"] == c.scale == 15.0
    T = tf.translation([1, 2, 3]) @ tf.rot_z(0.2)
    assert tf.blocks(T).translation.tolist() == [1, 2, 3]
    assert tf.blocks(T).perspective.tolist() == [0, 0, 0] and tf.blocks(T).scale == 1


def _random_frame(rng, left_handed):
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if (np.linalg.det(Q) < 0) != left_handed:
        Q[:, 2] *= -1
    return rng.normal(size=3), Q


@pytest.mark.parametrize("left", [False, True])
def test_coordinate_change_7_3(rng, left):
    o, Q = _random_frame(rng, left)
    ux, uy, uz = Q[:, 0], Q[:, 1], Q[:, 2]
    M = tb.coordinate_change(o, ux, uy, uz)
    R = tb.R_axes(ux, uy, uz)
    # R turns the unit vectors u'x, u'y, u'z onto the x, y, z axes (row form).
    for i, u in enumerate((ux, uy, uz)):
        np.testing.assert_allclose(np.append(u, 0) @ R, np.eye(4)[i], atol=1e-12)
    # The new origin goes to 0, and a point o + 2u'x + 3u'y − u'z gets coordinates (2, 3, −1).
    np.testing.assert_allclose(np.append(o, 1) @ M, [0, 0, 0, 1], atol=1e-12)
    p = o + 2 * ux + 3 * uy - uz
    np.testing.assert_allclose(np.append(p, 1) @ M, [2, 3, -1, 1], atol=1e-12)
    T = tf.coordinate_change(o, ux, uy, uz)
    np.testing.assert_allclose(T.T, M, atol=1e-12)
    assert np.sign(np.linalg.det(T[:3, :3])) == (-1 if left else 1)
