"""TransformBuffer against tf2's semantics (the behaviours tf2's own test_cache and BufferCore tests
check), scipy's Slerp, hand-worked poses and the robot's FK."""

import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

from frames import (
    ConnectivityError,
    CycleError,
    ExtrapolationError,
    FrameTree,
    InvalidTransformError,
    LookupTimeoutError,
    TransformBuffer,
    UnknownFrameError,
    rot_x,
    rot_z,
    translation,
)


def _pose(rng):
    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=rng.integers(1 << 30)).as_matrix()
    T[:3, 3] = rng.normal(size=3)
    return T


# ------------------------------------------------------------------ one edge (tf2's TimeCache tests)
def test_repeatability_exact_samples_come_back(rng):
    b = TransformBuffer(cache_time=None)
    poses = np.array([_pose(rng) for _ in range(20)])
    stamps = np.arange(20) * 0.1
    b.set_transform("p", "c", poses, stamps)
    for T, t in zip(poses, stamps):
        np.testing.assert_allclose(b.lookup("p", "c", float(t)), T, atol=2e-16)


def test_one_sample_answers_only_at_its_stamp():
    b = TransformBuffer()
    b.set_transform("p", "c", translation([1, 2, 3]), 5.0)
    np.testing.assert_array_equal(b.lookup("p", "c", 5.0)[:3, 3], [1, 2, 3])
    with pytest.raises(ExtrapolationError, match=r"requested time 5\.100000.*only data is at time 5\.000000") as e:
        b.lookup("p", "c", 5.1)
    assert e.value.direction == "future"
    with pytest.raises(ExtrapolationError) as e:
        b.lookup("p", "c", 4.9)
    assert e.value.direction == "past" and "past" in str(e.value)


def test_translation_linear_rotation_slerp_against_scipy(rng):
    b = TransformBuffer()
    R0, R1 = Rotation.random(random_state=1), Rotation.random(random_state=2)
    T0, T1 = np.eye(4), np.eye(4)
    T0[:3, :3], T1[:3, :3] = R0.as_matrix(), R1.as_matrix()
    T0[:3, 3], T1[:3, 3] = [0, 0, 0], [1, -2, 4]
    b.set_transform("p", "c", np.stack([T0, T1]), [10.0, 12.0])
    slerp = Slerp([10.0, 12.0], Rotation.concatenate([R0, R1]))
    times = np.linspace(10, 12, 17)
    got = b.lookup("p", "c", times)
    np.testing.assert_allclose(got[:, :3, :3], slerp(times).as_matrix(), atol=1e-14)
    np.testing.assert_allclose(got[:, :3, 3], np.outer((times - 10) / 2, [1, -2, 4]), atol=1e-15)
    for t, G in zip(times, got):  # the scalar path gives the same numbers
        np.testing.assert_allclose(b.lookup("p", "c", float(t)), G, atol=1e-15)


def test_slerp_takes_the_short_way():
    b = TransformBuffer()
    b.set_transform("p", "c", np.stack([rot_z(3.0), rot_z(-3.0)]), [0.0, 1.0])
    # from +3 rad to -3 rad the short way passes through π (not through 0)
    np.testing.assert_allclose(b.lookup("p", "c", 0.5), rot_z(np.pi), atol=1e-12)


def test_parent_change_is_not_interpolated():
    b = TransformBuffer()
    b.set_static("world", "a", translation([1, 0, 0]))
    b.set_static("world", "b", translation([0, 5, 0]))
    b.set_transform("a", "c", translation([0, 0, 1]), 0.0)
    b.set_transform("b", "c", translation([0, 0, 2]), 1.0)
    # before the change the parent of the earlier sample holds: a, with its own pose
    np.testing.assert_allclose(b.lookup("world", "c", 0.5)[:3, 3], [1, 0, 1])
    np.testing.assert_allclose(b.lookup("world", "c", 1.0)[:3, 3], [0, 5, 2])
    got = b.lookup("world", "c", np.array([0.0, 0.5, 1.0]))  # one call across the change: split by parent
    np.testing.assert_allclose(got[:, :3, 3], [[1, 0, 1], [1, 0, 1], [0, 5, 2]])


def test_out_of_order_repeated_and_old_samples():
    b = TransformBuffer(cache_time=2.0)
    for t in (3.0, 1.0, 2.0, 5.0, 4.0):
        b.set_transform("p", "c", translation([t, 0, 0]), t)
    assert b.set_transform("p", "c", translation([99, 0, 0]), 4.0) == 0  # repeated stamp: ignored
    assert b.set_transform("p", "c", translation([0, 0, 0]), 2.5) == 0  # older than newest − cache_time
    stamps, _, _ = b.samples("c")
    np.testing.assert_array_equal(stamps, [3.0, 4.0, 5.0])  # sorted, 1 and 2 pruned
    np.testing.assert_allclose(b.lookup("p", "c", 3.5)[0, 3], 3.5)
    with pytest.raises(ExtrapolationError) as e:
        b.lookup("p", "c", 2.0)
    assert e.value.direction == "past" and "3.000000 to 5.000000" in str(e.value)


# --------------------------------------------------------------------------- trees in time
def _robot_world():
    """world -> odom (static) -> base (moves along x at 1 m/s) -> camera (static); world -> map."""
    b = TransformBuffer(cache_time=None)
    b.set_static("world", "odom", translation([10, 0, 0]))
    t = np.linspace(0, 10, 101)
    b.set_transform("odom", "base", translation(np.c_[t, 0 * t, 0 * t]), t)
    b.set_static("base", "camera", translation([0, 0, 1]) @ rot_x(np.pi / 2))
    b.set_transform("world", "marker", translation([[1, 1, 0], [1, 1, 0]]), np.array([0.0, 4.0]))
    return b


def test_lookup_through_static_and_dynamic_edges_by_hand():
    b = _robot_world()
    # at t = 2.5 base is at x = 12.5 in world; the camera 1 m above it
    np.testing.assert_allclose(b.lookup("world", "camera", 2.5)[:3, 3], [12.5, 0, 1], atol=1e-12)
    # the other way round is the inverse
    np.testing.assert_allclose(
        b.lookup("camera", "world", 2.5) @ b.lookup("world", "camera", 2.5), np.eye(4), atol=1e-12
    )
    # target an ancestor of the source, and the source an ancestor of the target
    np.testing.assert_allclose(b.lookup("odom", "camera", 1.0)[:3, 3], [1, 0, 1], atol=1e-12)
    np.testing.assert_allclose(
        b.lookup("camera", "odom", 1.0), np.linalg.inv(b.lookup("odom", "camera", 1.0)), atol=1e-12
    )
    np.testing.assert_array_equal(b.lookup("camera", "camera", 3.0), np.eye(4))


def test_latest_common_time_and_time_none():
    b = _robot_world()
    assert b.latest_common_time("world", "camera") == 10.0  # the statics do not limit it
    assert b.latest_common_time("camera", "marker") == 4.0  # the older of the two dynamic edges
    assert b.latest_common_time("odom", "world") == 0.0  # static only: holds at every time
    np.testing.assert_allclose(b.lookup("world", "camera")[:3, 3], [20, 0, 1], atol=1e-12)
    np.testing.assert_allclose(b.lookup("marker", "camera")[:3, 3], b.lookup("marker", "camera", 4.0)[:3, 3])


def test_edges_above_the_common_ancestor_do_not_matter():
    b = _robot_world()
    # camera and base meet at base: the odom -> base edge is not used, at any time
    np.testing.assert_allclose(b.lookup("base", "camera", 1e6)[:3, 3], [0, 0, 1])


def test_errors_unknown_disconnected():
    b = _robot_world()
    b.set_static("elsewhere", "thing", np.eye(4))
    with pytest.raises(UnknownFrameError, match="camra.*closest: 'camera'"):
        b.lookup("world", "camra", 1.0)
    with pytest.raises(ConnectivityError, match="not connected"):
        b.lookup("world", "thing", 1.0)
    with pytest.raises(ConnectivityError):
        b.latest_common_time("thing", "camera")
    assert not b.can_transform("world", "thing") and b.can_transform("world", "camera", 3.0)
    assert not b.can_transform("world", "camera", 11.0)


def test_time_travel_by_hand():
    b = _robot_world()
    # A point seen 2 m in front of the camera (its z... here its +z is world -y) at t = 2, where is it
    # in the camera's frame at t = 5? The world does not move: the base went 3 m along x.
    T = b.lookup("camera", "camera", 5.0, source_time=2.0, fixed="world")
    np.testing.assert_allclose(T[:3, 3], b.lookup("camera", "world", 5.0)[:3, :3] @ [-3, 0, 0], atol=1e-12)
    T2 = b.lookup("camera", "world", 5.0) @ b.lookup("world", "camera", 2.0)
    np.testing.assert_allclose(T, T2, atol=1e-15)


@settings(max_examples=40)
@given(times=st.lists(st.floats(0.0, 10.0), min_size=1, max_size=30))
def test_batched_times_equal_one_by_one(times):
    b = _robot_world()
    t = np.array(times)
    got = b.lookup("marker", "camera", np.clip(t, 0, 4))
    for ti, G in zip(np.clip(t, 0, 4), got):
        np.testing.assert_allclose(G, b.lookup("marker", "camera", float(ti)), atol=1e-14)


def test_array_of_times_keeps_its_shape_and_reports_extrapolation():
    b = _robot_world()
    t = np.linspace(0, 4, 12).reshape(3, 4)
    assert b.lookup("world", "camera", t).shape == (3, 4, 4, 4)
    with pytest.raises(ExtrapolationError) as e:
        b.lookup("world", "camera", np.array([1.0, 11.0]))
    assert e.value.direction == "future" and "11.000000" in str(e.value)


# ---------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "T, stamp, err",
    [
        (np.eye(4), np.nan, InvalidTransformError),
        (np.eye(4), np.inf, InvalidTransformError),
        (np.eye(4), "soon", InvalidTransformError),
        (np.diag([1, 1, 2, 1.0]), 1.0, InvalidTransformError),
        (np.diag([1, 1, -1, 1.0]), 1.0, InvalidTransformError),
        (np.eye(4)[:3], 1.0, InvalidTransformError),
        (np.stack([np.eye(4)] * 2), [1.0], InvalidTransformError),
    ],
)
def test_bad_samples_store_nothing(T, stamp, err):
    b = TransformBuffer()
    with pytest.raises(err):
        b.set_transform("p", "c", T, stamp)
    assert "c" not in b or not b.can_transform("p", "c", 1.0)


def test_a_frame_that_would_be_its_own_ancestor():
    b = TransformBuffer()
    b.set_transform("a", "b", np.eye(4), 1.0)
    b.set_transform("b", "c", np.eye(4), 1.0)
    with pytest.raises(CycleError, match="'a' would be its own ancestor at time 1.000000"):
        b.set_transform("c", "a", np.eye(4), 1.0)
    with pytest.raises(CycleError):
        b.set_static("c", "a", np.eye(4))
    with pytest.raises(CycleError):
        b.set_transform("x", "x", np.eye(4), 1.0)
    # b's newest parent holds on until another sample says otherwise: a loop at 5 is one too
    with pytest.raises(CycleError, match="at time 5.000000"):
        b.set_transform("c", "a", np.eye(4), 5.0)
    with pytest.raises(CycleError, match="at time 1.000000"):  # a under c from 0.5 on meets b under a at 1
        b.set_transform("c", "a", np.eye(4), 0.5)
    assert b.edges()[-1]["samples"] == 1 and "a" not in [e["child"] for e in b.edges()]


def test_loops_are_checked_over_the_whole_time_line():
    # The review's case: b under a from 10, c under b from 0, then a under b at 20 (worked by hand:
    # at t = 20, a -> b -> a). Stored, lookups at 20 disagreed on the error; now it is refused.
    b = TransformBuffer()
    b.set_transform("a", "b", np.eye(4), 10.0)
    b.set_transform("b", "c", np.eye(4), 0.0)
    with pytest.raises(CycleError, match="'a' would be its own ancestor at time 20.0"):
        b.set_transform("b", "a", np.eye(4), 20.0)
    # A parent that changes: x under y from 0, under root from 10. y under x is a loop before 10, not after.
    b2 = TransformBuffer(cache_time=None)
    b2.set_transform("y", "x", np.eye(4), 0.0)
    b2.set_transform("root", "x", translation([1, 0, 0]), 10.0)
    with pytest.raises(CycleError, match="at time 5.0"):
        b2.set_transform("x", "y", np.eye(4), 5.0)
    assert b2.set_transform("x", "y", translation([0, 2, 0]), 20.0) == 1
    b2.set_transform("root", "x", translation([1, 0, 0]), 25.0)
    np.testing.assert_allclose(b2.lookup("root", "y", 20.0)[:3, 3], [1, 2, 0])
    # ...but a sample of x under y at 30 would now close it (y is under x from 20 on)
    with pytest.raises(CycleError, match="at time 30.0"):
        b2.set_transform("y", "x", np.eye(4), 30.0)
    with pytest.raises(CycleError, match="at time 20.0"):
        b2.set_static("y", "root", np.eye(4))  # root under y: a loop once y hangs under x under root
    with pytest.raises(CycleError, match="at every time"):
        b2.set_static("s1", "s2", np.eye(4)) or b2.set_static("s2", "s1", np.eye(4))
    assert b2.snapshot(20.0, root="root").lookup("root", "y")[1, 3] == 2.0


# ------------------------------------------------------------------------------- threads
def test_wait_for_wakes_on_new_data_and_honours_its_timeout():
    b = TransformBuffer()
    b.set_transform("p", "c", np.eye(4), 0.0)
    with pytest.raises(LookupTimeoutError, match="within 0.2 s"):
        b.wait_for("p", "c", 1.0, timeout=0.2)

    def later():
        time.sleep(0.1)
        b.set_transform("p", "c", translation([2, 0, 0]), 2.0)

    th = threading.Thread(target=later)
    t0 = time.monotonic()
    th.start()
    T = b.wait_for("p", "c", 1.0, timeout=5.0)
    th.join()
    assert time.monotonic() - t0 < 4.0 and T[0, 3] == 1.0


@pytest.mark.slow
def test_many_readers_and_two_writers():
    b = TransformBuffer(cache_time=5.0)
    b.set_static("world", "odom", np.eye(4))
    errors = []
    stop = threading.Event()

    def writer(child, speed):
        t = 0.0
        while not stop.is_set():
            b.set_transform("odom", child, translation([speed * t, 0, 0]), t)
            t += 0.01

    def reader():
        try:
            for _ in range(500):
                for child, speed in (("a", 1.0), ("b", 2.0)):
                    if b.can_transform("world", child):
                        t = b.latest_common_time("world", child)
                        x = b.lookup("world", child, t)[0, 3]
                        assert abs(x - speed * t) < 1e-9
        except Exception as exc:  # pragma: no cover - what the test looks for
            errors.append(exc)

    ws = [threading.Thread(target=writer, args=a) for a in (("a", 1.0), ("b", 2.0))]
    rs = [threading.Thread(target=reader) for _ in range(3)]
    for th in ws + rs:
        th.start()
    for th in rs:
        th.join()
    stop.set()
    for th in ws:
        th.join()
    assert not errors


# ---------------------------------------------------------------------- trees, robots, snapshots
def test_add_tree_and_snapshot():
    t = FrameTree("base")
    t.add_frame("table", "base", translation([1, 0, 0]))
    t.add_frame("cup", "table", translation([0, 0, 0.8]))
    b = _robot_world()
    b.add_tree(t)  # its root is "base", which moves in odom
    np.testing.assert_allclose(b.lookup("world", "cup", 2.0)[:3, 3], [13, 0, 0.8], atol=1e-12)
    snap = b.snapshot(2.0)
    assert snap.root == "world" and {"cup", "camera", "base", "odom", "marker"} <= set(snap.names)
    np.testing.assert_allclose(snap.lookup("world", "cup"), b.lookup("world", "cup", 2.0), atol=1e-12)
    assert "marker" not in b.snapshot(7.0).names  # no data at 7 s


def test_robot_state_publisher_matches_fk(rng):
    from kinematics import ur

    r = ur.model("ur5e")
    b = TransformBuffer(cache_time=None)
    b.add_robot(r, parent="world", pose=translation([0, 0, 0.7]))
    q = rng.uniform(-3, 3, (5, 6))
    stamps = np.arange(5.0)
    b.set_joints(r, q, stamps)
    for i in range(5):
        for f in ("tool0", "link3", "flange"):
            np.testing.assert_allclose(b.lookup("base", f, stamps[i]), r.fk(q[i], frame=f), atol=1e-12)
        np.testing.assert_allclose(
            b.lookup("world", "tool0", stamps[i])[:3, 3], r.fk(q[i])[:3, 3] + [0, 0, 0.7], atol=1e-12
        )
    # between two stamps each link frame is interpolated on its own edge
    assert b.can_transform("world", "tool0", 2.5) and not b.can_transform("world", "tool0", 4.5)


# ------------------------------------------------------------------------------------- bags
rosbags = pytest.importorskip("rosbags", reason="the ros extra (rosbags) is installed by .ci/run")


def _write_with_rosbags(path, storage):
    """A bag written by rosbags' own writer (not framekin's): /tf at 3 stamps, one /tf_static."""
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Vec, Quat, Tr = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Transform"]
    TS, TF = T["geometry_msgs/msg/TransformStamped"], T["tf2_msgs/msg/TFMessage"]

    def msg(parent, child, sec, x, qz, qw):
        return TF(
            transforms=[
                TS(
                    header=Header(stamp=Time(sec=sec, nanosec=500_000_000), frame_id=parent),
                    child_frame_id=child,
                    transform=Tr(translation=Vec(x=x, y=0.0, z=0.0), rotation=Quat(x=0.0, y=0.0, z=qz, w=qw)),
                )
            ]
        )

    from rosbags.rosbag2 import StoragePlugin, Writer

    w = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3)
    with w:
        c1 = w.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=ts)
        c2 = w.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=ts)
        w.write(c2, 1, ts.serialize_cdr(msg("map", "odom", 0, 5.0, 0.0, 1.0), "tf2_msgs/msg/TFMessage"))
        for k in range(3):
            s = np.sin(0.25 * k)
            w.write(
                c1,
                (k + 1) * 10**9,
                ts.serialize_cdr(msg("odom", "base", k, float(k), s, np.cos(0.25 * k)), "tf2_msgs/msg/TFMessage"),
            )


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_read_a_bag_written_by_rosbags(tmp_path, storage):
    p = tmp_path / f"b_{storage}"
    _write_with_rosbags(p, storage)
    b = TransformBuffer.from_bag(p)
    # stamps are the headers' k + 0.5 s; at 1.0 s base is half way from x=0 to x=1, rotated by 0.25 rad
    T = b.lookup("map", "base", 1.0)
    np.testing.assert_allclose(T[:3, 3], [5.5, 0, 0], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], rot_z(0.25)[:3, :3], atol=1e-12)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3", "ros1"])
def test_written_bags_read_back_with_rosbags_reader(tmp_path, storage):
    from rosbags.highlevel import AnyReader

    b = _robot_world()
    p = tmp_path / ("w.bag" if storage == "ros1" else "w")
    b.to_bag(p, storage)
    with AnyReader([p]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/tf"] == 101 + 2 and counts["/tf_static"] == 1
    back = TransformBuffer.from_bag(p)
    t = np.linspace(0, 4, 9)
    np.testing.assert_allclose(back.lookup("marker", "camera", t), b.lookup("marker", "camera", t), atol=1e-9)


def test_corrupt_and_missing_bags(tmp_path):
    from frames.errors import FrameFileError

    p = tmp_path / "bad.bag"
    p.write_bytes(b"#ROSBAG V2.0\n" + bytes(range(256)))
    with pytest.raises(FrameFileError, match="cannot read bag"):
        TransformBuffer.from_bag(p)
    with pytest.raises(FrameFileError, match="no bag"):
        TransformBuffer.from_bag(tmp_path / "nope")


def test_one_sample_at_a_time_equals_the_batched_insert(rng):
    poses = np.array([_pose(rng) for _ in range(50)])
    poses[:5, :3, :3] = (
        np.diag([1.0, -1, -1]),
        np.diag([-1.0, 1, -1]),
        np.diag([-1.0, -1, 1]),
        np.eye(3),
        rot_x(np.pi)[:3, :3],
    )  # the branches of Shepperd's method, and angles of π
    stamps = rng.permutation(50) * 0.1
    one, many = TransformBuffer(), TransformBuffer()
    for T, t in zip(poses, stamps):
        assert one.set_transform("p", "c", T, float(t)) == 1
    many.set_transform("p", "c", poses, stamps)
    s1, _, T1 = one.samples("c")
    s2, _, T2 = many.samples("c")
    np.testing.assert_array_equal(s1, s2)
    np.testing.assert_allclose(T1, T2, atol=1e-15)
    np.testing.assert_allclose(T1[np.argsort(np.argsort(stamps))], poses, atol=1e-15)


def test_compiled_and_numpy_paths_agree(rng):
    from frames.backend import numpy_backend

    b = _robot_world()
    b.set_transform("camera", "tool", np.array([_pose(rng) for _ in range(30)]), np.linspace(0, 9, 30))
    t = rng.uniform(0, 4, 5000)
    fast = b.lookup("marker", "tool", t)
    with numpy_backend():
        slow = b.lookup("marker", "tool", t)
    np.testing.assert_allclose(fast, slow, atol=1e-14)
    for i in (0, 1, 4999):  # and both equal the one-time path
        np.testing.assert_allclose(fast[i], b.lookup("marker", "tool", float(t[i])), atol=1e-14)


def test_one_time_lookups_give_the_same_bits_on_every_path(rng):
    """A lookup at one time answers through the compiled core once an edge has settled (the
    second lookup after a change), through plain floats before, and as a row of a batched lookup:
    the same formula, so the same bits; and within 1e-15 of the numpy path."""
    from frames.backend import numpy_backend

    b = _robot_world()
    b.set_transform("camera", "tool", np.array([_pose(rng) for _ in range(30)]), np.linspace(0, 9, 30))
    t = np.sort(rng.uniform(0, 4, 50))
    first = [b.lookup("marker", "tool", float(x)) for x in t]  # the first walks build the views
    again = [b.lookup("marker", "tool", float(x)) for x in t]
    batch = b.lookup("marker", "tool", t)
    with numpy_backend():
        plain = [b.lookup("marker", "tool", float(x)) for x in t]
        cols = b.lookup("marker", "tool", t)
    for i in range(len(t)):
        np.testing.assert_array_equal(first[i], again[i])
        np.testing.assert_array_equal(again[i], plain[i])
        np.testing.assert_array_equal(again[i], batch[i])
    np.testing.assert_allclose(cols, batch, atol=1e-15)
    assert np.array_equal(b.lookup("tool", "tool", 1.0), np.eye(4))
    b.set_transform("camera", "tool", _pose(rng), 9.5)  # a change: the plain path again, then the core
    for _ in range(3):
        np.testing.assert_array_equal(b.lookup("marker", "tool", float(t[3])), again[3])
    with pytest.raises(ExtrapolationError):
        b.lookup("marker", "tool", 11.0)  # past the data: the core declines, the walk words the error
