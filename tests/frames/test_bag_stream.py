"""Bags streamed for echo and view-frames: the answers of the whole bag, a few samples per edge kept;
corrupt bags give one line on the command line."""

from __future__ import annotations

import contextlib
import io
import random
import shutil

import numpy as np
import pytest

from frames import TransformBuffer
from frames.errors import FrameError
from frames.transforms import rot_z, translation

pytest.importorskip("rosbags", reason="the ros extra (rosbags) is installed by .ci/run")


def _bag(tmp_path, storage="mcap"):
    rng = np.random.default_rng(5)
    b = TransformBuffer(cache_time=None)
    n = 300
    t = np.sort(rng.uniform(0, 30, n))
    T = translation(rng.normal(size=(n, 3))) @ rot_z(rng.uniform(-3, 3, n))
    b.set_transform("odom", "base", T, t)
    b.set_transform("base", "arm", T[::-1], t + 0.01)
    b.set_transform("map", "obj", T[:100], t[:100])  # obj on the map until ~10 s, then in the arm
    b.set_transform("arm", "obj", T[100:200], t[100:200])
    b.set_static("map", "odom", translation([1, 2, 3]))
    p = tmp_path / ("b.bag" if storage == "ros1" else "b")
    b.to_bag(p, storage)
    return p


@pytest.mark.slow
@pytest.mark.parametrize("storage", ["mcap", "ros1"])
def test_buffer_near_answers_as_the_whole_bag(tmp_path, storage):
    from frames.rosbag_stream import bag_edges, buffer_near

    p = _bag(tmp_path, storage)
    full = TransformBuffer.from_bag(p)
    for target, source in [("map", "arm"), ("obj", "odom"), ("base", "obj"), ("arm", "arm")]:
        times = [None, 0.0, 5.0, 9.99, 10.5, 17.25, 29.0, 40.0, -1.0] + full.samples("base")[0][::37].tolist()
        for time in times:
            try:
                want = full.lookup(target, source, time)
            except FrameError as exc:
                want = exc
            try:
                near, t = buffer_near(p, time, target, source)
                got = near.lookup(target, source, t)
                assert sum(e["samples"] for e in near.edges() if not e["static"]) <= 5 * 4
            except FrameError as exc:
                got = exc
            if isinstance(want, Exception):
                assert type(got) is type(want) and str(got) == str(want), (target, source, time)
            else:
                np.testing.assert_array_equal(got, want)
    want_edges = sorted(full.edges(), key=lambda e: e["child"])
    got_edges = sorted(bag_edges(p), key=lambda e: e["child"])
    assert got_edges == want_edges


@pytest.mark.slow
def test_view_frames_and_echo_on_the_command_line(tmp_path, capsys):
    from framekin.cli import main

    p = _bag(tmp_path)
    assert main(["echo", str(p), "map", "arm", "--time", "12.5", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    T = TransformBuffer.from_bag(p).lookup("map", "arm", 12.5)
    np.testing.assert_allclose(np.array(out["matrix"]), T, atol=1e-15)
    dot = tmp_path / "f.dot"
    assert main(["view-frames", str(p), "-o", str(dot)]) == 0
    text = dot.read_text()
    assert '"arm" -> "obj"' in text and '"map" -> "odom" [label="static"]' in text and "300 samples" in text


@pytest.mark.slow
def test_a_corrupt_bag_is_one_line_on_the_command_line(tmp_path):
    from framekin.cli import main

    random.seed(11)
    bad = []
    for storage in ("mcap", "sqlite3", "ros1"):
        (tmp_path / storage).mkdir()
        src = _bag(tmp_path / storage, storage)
        for k in range(8):
            dst = tmp_path / storage / f"c{k}{src.suffix}"
            if src.is_dir():
                shutil.copytree(src, dst)
                files = sorted(dst.iterdir())
            else:
                shutil.copy(src, dst)
                files = [dst]
            f = files[k % len(files)]  # metadata.yaml and the data file in turn
            data = bytearray(f.read_bytes())
            if k % 2:
                data = data[: len(data) * k // 9]
            else:
                i = len(data) * k // 9
                data[i : i + 64] = bytes(len(data[i : i + 64]))
            f.write_bytes(bytes(data))
            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                main(["echo", str(dst), "map", "arm", "--time", "10"])
            lines = err.getvalue().strip().splitlines()
            if len(lines) > 1:
                bad.append((storage, k, lines[:3]))
    assert bad == []


@pytest.mark.slow
def test_echo_follow_and_relative_against_the_whole_bag(tmp_path, capsys):
    import json

    from framekin.cli import main

    p = _bag(tmp_path)
    full = TransformBuffer.from_bag(p)
    start = min(e["first"] for e in full.edges() if not e["static"])
    assert main(["echo", str(p), "map", "base", "--follow", "--rate", "2", "--time", "3", "--relative", "--json"]) == 0
    rows = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    times = [r["time"] for r in rows]
    assert times[0] == pytest.approx(3.0) and np.allclose(np.diff(times), 0.5)  # every 1/rate s of bag time
    last = min(e["last"] for e in full.edges() if e["child"] in ("base", "odom") and not e["static"])
    assert start + times[-1] <= last < start + times[-1] + 0.5  # through the end of the data
    for r in rows:  # each print is the whole bag's answer at that time
        np.testing.assert_allclose(np.array(r["matrix"]), full.lookup("map", "base", start + r["time"]), atol=1e-12)
    assert main(["echo", str(p), "map", "arm", "--time", "2.5", "--relative", "--json"]) == 0
    one = json.loads(capsys.readouterr().out)
    assert one["time"] == pytest.approx(2.5)
    np.testing.assert_allclose(np.array(one["matrix"]), full.lookup("map", "arm", start + 2.5), atol=1e-12)
