"""TransformBuffer data that never goes quietly wrong: loops over the whole time line, exact
nanosecond stamps, bags written whole or not at all, timeouts that hold, named errors for edge
numbers. Each checked against something independent: a brute-force parent walk, the stamps
rosbags' own reader finds in the file, the wall clock, values worked by hand."""

from __future__ import annotations

import math
import os
import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frames import CycleError, InvalidTimeError, LookupTimeoutError, TransformBuffer
from frames.errors import FrameError, FrameFileError
from frames.stamps import ns_to_seconds, ns_to_seconds_array, seconds_to_ns, seconds_to_ns_array
from frames.transforms import translation

# ------------------------------------------------------------------ loops over the time line
NAMES = ["a", "b", "c", "d", "e"]


def _parent_at(samples: dict, static: dict, f: str, t: float):
    """Brute force from the definition: a static parent always; else the newest sample at or before t."""
    if f in static:
        return static[f]
    best = None
    for s, p in samples.get(f, []):
        if s <= t and (best is None or s >= best[0]):
            best = (s, p)
    return None if best is None else best[1]


def _has_loop(samples: dict, static: dict) -> bool:
    times = sorted({s for v in samples.values() for s, _ in v} | {0.0})  # parents change only at stamps
    for t in times:
        for f in NAMES:
            seen, g = set(), f
            while g is not None:
                if g in seen:
                    return True
                seen.add(g)
                g = _parent_at(samples, static, g, t)
    return False


ops = st.lists(st.tuples(st.sampled_from(NAMES), st.sampled_from(NAMES), st.integers(0, 6), st.booleans()), max_size=14)


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(ops)
def test_a_sample_is_refused_exactly_when_it_closes_a_loop_at_some_time(seq):
    b = TransformBuffer(cache_time=None)
    samples: dict[str, list] = {}
    static: dict[str, str] = {}
    for parent, child, k, is_static in seq:
        if parent == child or (is_static and child in samples) or (not is_static and child in static):
            continue
        trial_samples = {f: list(v) for f, v in samples.items()}
        trial_static = dict(static)
        if is_static:
            trial_static[child] = parent
        else:
            trial_samples.setdefault(child, [])
            if all(s != float(k) for s, _ in trial_samples[child]):
                trial_samples[child].append((float(k), parent))
        loop = _has_loop(trial_samples, trial_static)
        try:
            if is_static:
                b.set_static(parent, child, np.eye(4))
            else:
                b.set_transform(parent, child, np.eye(4), float(k))
        except CycleError:
            assert loop, (seq, parent, child, k)
            continue
        assert not loop, (seq, parent, child, k)
        samples, static = trial_samples, trial_static
    # whatever was stored, every lookup path agrees: the batch equals the one-time answers
    for t in (0.0, 2.5, 6.0):
        for f in b.frames:
            try:
                one = b.lookup("a", f, t) if "a" in b else None
            except FrameError as exc:
                one = type(exc)
            try:
                many = b.lookup("a", f, np.array([t, t]))[0] if "a" in b else None
            except FrameError as exc:
                many = type(exc)
            if isinstance(one, np.ndarray):
                np.testing.assert_array_equal(one, many)
            else:
                assert one == many


# ------------------------------------------------------------------------- exact stamps
def test_the_conversion_rule_worked_by_hand():
    assert seconds_to_ns(0.1) == 100_000_000  # 0.1 is 0.1000000000000000055…: nearest ns
    assert seconds_to_ns(1.7e9 + 0.5) == 1_700_000_000_500_000_000
    assert seconds_to_ns(-0.25) == -250_000_000
    assert seconds_to_ns(2.9999999999) == 3_000_000_000  # 0.9999999999 s rounds up to the next second
    assert ns_to_seconds(1_700_000_000_000_000_007) == 1.7e9 + 7e-9  # the float nearest 1.7e9 s + 7 ns
    t = np.array([0.1, 1.7e9 + 0.5, -0.25, 2.9999999999, 123.456789])
    assert seconds_to_ns_array(t).tolist() == [seconds_to_ns(x) for x in t.tolist()]
    ns = np.array([1_700_000_000_000_000_007, -3, 5, 10**18])
    assert ns_to_seconds_array(ns).tolist() == [ns_to_seconds(n) for n in ns.tolist()]


@pytest.mark.slow
@pytest.mark.parametrize("storage", ["mcap", "sqlite3", "ros1"])
def test_bag_round_trip_keeps_every_nanosecond(tmp_path, storage):
    pytest.importorskip("rosbags", reason="the ros extra (rosbags) is installed by .ci/run")
    from rosbags.highlevel import AnyReader

    base = 1_700_000_000_123_456_789
    ns = base + 7 * np.arange(400, dtype=np.int64)  # 7 ns apart: one float64 ulp at 1.7e9 s is 238 ns
    b = TransformBuffer(cache_time=None)
    T = translation(np.stack([np.arange(400.0), np.zeros(400), np.zeros(400)], axis=1))
    assert b.set_transform("odom", "base", T, stamp_ns=ns) == 400
    b.set_static("map", "odom", np.eye(4))  # stamp 0, as a ROS static publisher leaves it
    b.set_static("base", "laser", translation([0, 0, 0.3]), stamp_ns=base - 10**9)
    p = tmp_path / ("t.bag" if storage == "ros1" else "t")
    b.to_bag(p, storage)
    found: dict[str, list[int]] = {}
    with AnyReader([p]) as reader:  # the file itself, read by rosbags
        for conn, _, raw in reader.messages():
            for tr in reader.deserialize(raw, conn.msgtype).transforms:
                s = tr.header.stamp
                found.setdefault(tr.child_frame_id, []).append(s.sec * 10**9 + s.nanosec)
    assert found["base"] == ns.tolist()
    assert found["odom"] == [0] and found["laser"] == [base - 10**9]
    back = TransformBuffer.from_bag(p)
    assert back.samples("base", ns=True)[0].tolist() == ns.tolist()
    assert sorted(s[3] for s in back.statics(ns=True)) == [0, base - 10**9]
    again = tmp_path / ("u.bag" if storage == "ros1" else "u")
    back.to_bag(again, storage)
    assert TransformBuffer.from_bag(again).samples("base", ns=True)[0].tolist() == ns.tolist()


@pytest.mark.parametrize(
    "stamp_ns,why",
    [(2**31 * 10**9, "outside what a mcap bag holds"), (-1, "outside what a mcap bag holds")],
)
def test_a_stamp_the_format_cannot_hold_leaves_nothing_behind(tmp_path, stamp_ns, why):
    pytest.importorskip("rosbags", reason="the ros extra (rosbags) is installed by .ci/run")
    b = TransformBuffer(cache_time=None)
    b.set_transform("p", "c", np.eye(4), 5.0)
    b.set_transform("p", "c", np.eye(4), stamp_ns=stamp_ns)
    with pytest.raises(FrameFileError, match=why):
        b.to_bag(tmp_path / "x", "mcap")
    assert os.listdir(tmp_path) == []
    b2 = TransformBuffer()
    b2.set_transform("p", "c", np.eye(4), 2.0**31 + 5)  # beyond int32 seconds (January 2038)
    with pytest.raises(FrameFileError, match="sqlite3"):
        b2.to_bag(tmp_path / "y", "sqlite3")
    with pytest.raises(FrameFileError, match="ros1"):
        b2.to_bag(tmp_path / "y.bag", "ros1")
    assert os.listdir(tmp_path) == []
    b2.set_transform("p", "c", np.eye(4), 2.0**31 - 1)
    TransformBuffer().to_bag(tmp_path / "y.bag", "ros1")
    assert os.listdir(tmp_path) == ["y.bag"]
    with pytest.raises(FrameFileError, match="exists already"):
        b2.to_bag(tmp_path / "y.bag", "ros1")


# --------------------------------------------------------------------------- edge numbers
@pytest.mark.parametrize("stamp", [True, np.bool_(False), 1e300, -1e308, math.inf, math.nan, 10**400, "3"])
def test_stamps_that_are_no_time_are_named_errors(stamp):
    b = TransformBuffer()
    with pytest.raises(InvalidTimeError, match="stamp"):
        b.set_transform("p", "c", np.eye(4), stamp)
    with pytest.raises(ValueError):
        b.set_transform("p", "c", np.eye(4)[None], [stamp])
    assert "c" not in b.frames or not b.edges()


@pytest.mark.parametrize("t", [10**400, math.nan, -math.inf, 1e300, True, "now"])
def test_lookup_times_that_are_no_time_are_named_errors(t):
    b = TransformBuffer()
    b.set_transform("p", "c", np.eye(4), 0.0)
    b.set_transform("p", "c", np.eye(4), 1.0)
    with pytest.raises(InvalidTimeError, match="lookup time"):
        b.lookup("p", "c", t)
    if not isinstance(t, bool):  # (numpy makes [0.5, True] a float array: as 1.0 s)
        with pytest.raises(InvalidTimeError, match="lookup time"):
            b.lookup("p", "c", [0.5, t])


def test_far_apart_stamps_cannot_make_nan():
    b = TransformBuffer(cache_time=None)
    with pytest.raises(InvalidTimeError):
        b.set_transform("p", "c", np.eye(4)[None].repeat(2, 0), [-1e308, 1e308])
    b.set_transform("p", "c", translation([[0, 0, 0], [2, 0, 0]]), [-9e9, 9e9])  # the widest span allowed
    assert b.lookup("p", "c", 0.0)[0, 3] == 1.0


@pytest.mark.parametrize("cache_time", [True, 0, -1, math.nan, math.inf, "10"])
def test_cache_time_must_be_positive_seconds(cache_time):
    with pytest.raises(FrameError, match="cache_time"):
        TransformBuffer(cache_time=cache_time)


# ----------------------------------------------------------------------- threads and time
@pytest.mark.parametrize("timeout", [math.nan, math.inf, -0.1, True, "1"])
def test_wait_for_refuses_a_timeout_that_is_no_time(timeout):
    b = TransformBuffer()
    with pytest.raises(ValueError, match="timeout"):
        b.wait_for("p", "c", 0.0, timeout=timeout)


def _wait_for_while(b, work) -> float:
    """Seconds a wait_for(timeout=0.2) for a missing frame takes while ``work`` runs in another thread."""
    started = threading.Event()

    def other():
        started.set()
        work()

    th = threading.Thread(target=other)
    th.start()
    started.wait()
    t0 = time.monotonic()
    with pytest.raises(LookupTimeoutError):
        b.wait_for("p", "missing", 0.5, timeout=0.2)
    took = time.monotonic() - t0
    th.join()
    return took


@pytest.mark.slow
def test_wait_for_returns_on_time_while_a_huge_batched_lookup_runs():
    b = TransformBuffer(cache_time=None)
    b.set_transform("p", "c", translation([[0, 0, 0], [1, 0, 0]]), [0.0, 1.0])
    times = np.random.default_rng(1).uniform(0, 1, 3_000_000)
    took = _wait_for_while(b, lambda: [b.lookup("p", "c", times) for _ in range(3)])
    assert took < 0.2 + 0.25, took  # the bound is 50 ms; the margin covers a loaded CI machine


def test_edges_is_a_snapshot_list():
    b = TransformBuffer()
    b.set_transform("p", "c", np.eye(4), 0.0)
    b.set_static("p", "s", np.eye(4))
    edges = b.edges()
    assert isinstance(edges, list) and len(edges) == 2
    for _ in edges:  # adding frames while reading the list is fine, and no lock is held
        b.set_transform("p", f"n{len(b.frames)}", np.eye(4), 0.0)
    done = threading.Event()
    threading.Thread(target=lambda: (b.set_transform("p", "other", np.eye(4), 0.0), done.set())).start()
    assert done.wait(2.0)


@pytest.mark.slow
def test_wait_for_returns_on_time_while_a_huge_batch_is_inserted():
    b = TransformBuffer(cache_time=None)
    n = 1_000_000  # under the lock before: ~1 s of building Python lists
    T = np.broadcast_to(np.eye(4), (n, 4, 4))
    took = _wait_for_while(b, lambda: b.set_transform("p", "c", T, np.arange(n) * 1e-3))
    assert took < 0.2 + 0.25, took
    assert b.edges()[0]["samples"] == n
