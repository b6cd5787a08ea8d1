"""The command line: published UR values through fk/ik, lookups from files, one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

from framekin.cli import main
from frames import FrameTree, translation


def test_fk_json_matches_published_value(capsys):
    assert main(["fk", "ur5e", "0", "0", "0", "0", "0", "0", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(d["pose"], [-0.8172, -0.2329, 0.0628, np.pi / 2, 0, 0], atol=1e-12)


def test_ik_round_trip(capsys):
    q = [0.3, -1.2, 1.4, -0.8, 1.1, 0.4]
    assert main(["fk", "ur10e", *map(str, q), "--json"]) == 0
    pose = json.loads(capsys.readouterr().out)["pose"]
    assert main(["ik", "ur10e", *map(repr, pose), "--json"]) == 0
    sols = np.array(json.loads(capsys.readouterr().out)["solutions"])
    assert np.abs(sols - q).max(axis=1).min() < 1e-8


def test_lookup_from_file(tmp_path, capsys):
    t = FrameTree()
    t.add_frame("a", "world", translation([1, 2, 3]))
    t.save(tmp_path / "t.json")
    assert main(["lookup", str(tmp_path / "t.json"), "world", "a", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["matrix"][0][3] == 1.0 and d["translation"] == [1.0, 2.0, 3.0] and d["quaternion_xyzw"] == [0, 0, 0, 1]


def test_errors_are_one_line(capsys, tmp_path):
    assert main(["fk", "ur5f", "0", "0", "0", "0", "0", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "unknown UR model 'ur5f'" in err and "ur5e" in err
    assert main(["lookup", str(tmp_path / "missing.json"), "a", "b"]) == 2
    assert "cannot read" in capsys.readouterr().err


@pytest.mark.slow
def test_python_dash_m_entry_point():
    out = subprocess.run([sys.executable, "-m", "framekin", "models"], capture_output=True, text=True, check=True)
    assert "ur5e" in out.stdout and "0.1625" in out.stdout


def test_workspace_command(tmp_path, capsys):
    from kinematics.workspace import ReachabilityMap

    out = tmp_path / "ws.npz"
    assert main(["workspace", "ur3e", "--samples", "20000", "--voxel", "0.1", "--chunk", "5000", "-o", str(out)]) == 0
    m = ReachabilityMap.load(out)
    assert m.counts.sum() + m.outside == 20000
    assert "voxels of 0.1 m reached" in capsys.readouterr().out


def _png(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def _has_orange(img):  # the arm's links (#f0a030) under shading: red and green well above blue
    return bool(np.any((img[..., 0] > img[..., 2] + 60) & (img[..., 1] > img[..., 2] + 20)))


@pytest.mark.slow
def test_render_command(tmp_path, capsys):
    import pytest

    pytest.importorskip("pyvista", reason="pictures need the viz extra")
    out = tmp_path / "arm.png"
    assert main(["render", "ur5e", "0", "-1.57", "1.57", "0", "0", "0", "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    img = _png(out)
    assert img.std() > 5 and _has_orange(img)


@pytest.mark.slow
def test_demo_end_to_end(tmp_path):
    import pytest

    pytest.importorskip("pyvista", reason="pictures need the viz extra")
    out = subprocess.run(
        [sys.executable, "-m", "framekin", "demo", "--out", str(tmp_path)], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    assert "(-0.8172, -0.2329, 0.0628)" in out.stdout and "-0.8172 -0.2329  0.0628" in out.stdout
    assert "8 of 8 solutions" in out.stdout and "success=True" in out.stdout
    for name in ("ur5e.png", "world.png"):
        img = _png(tmp_path / name)
        assert img.std() > 5 and _has_orange(img), name


@pytest.mark.slow
def test_packages_import_without_optional_dependencies():
    code = (
        "import sys\n"
        "for m in ('pyvista', 'vtk', 'rtde_receive', 'rtde_control', 'dask', 'distributed'):\n"
        "    sys.modules[m] = None\n"
        "import frames, kinematics, drivers, framekin.cli\n"
        "from kinematics import ur\n"
        "ur.model('ur5e').fk([0] * 6)\n"
        "from frames.viz.plot import plot_tree, RenderingUnavailable\n"
        "try:\n"
        "    plot_tree(frames.FrameTree())\n"
        "except RenderingUnavailable as e:\n"
        "    print('viz:', e)\n"
        "from drivers.ur import URDriver\n"
        "try:\n"
        "    URDriver('127.0.0.1').read_joints()\n"
        "except ImportError as e:\n"
        "    print('ur:', e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert 'viz: pictures need pyvista: pip install "framekin[viz]"' in out.stdout
    assert 'ur: reading a UR robot needs ur_rtde: pip install "framekin[ur]"' in out.stdout


def test_workspace_command_with_directions(tmp_path, capsys):
    import pytest

    from kinematics import ur
    from kinematics.workspace import ReachabilityMap, reachability

    out = tmp_path / "d.npz"
    assert (
        main(["workspace", "ur3e", "--samples", "20000", "--voxel", "0.1", "--directions", "30", "-o", str(out)]) == 0
    )
    m = ReachabilityMap.load(out)
    ref = reachability(ur.model("ur3e"), samples=20000, voxel=0.1, directions=30)  # the same call in Python
    assert m.n_directions == 30 and np.array_equal(m.directions, ref.directions)
    assert "tool directions: of 30" in capsys.readouterr().out
    for bad in ("5000", "-3", "x"):
        with pytest.raises(SystemExit) as e:
            main(["workspace", "ur3e", "--samples", "100", "--directions", bad, "-o", str(out)])
        assert e.value.code == 2
    assert "0..4096" in capsys.readouterr().err


@pytest.mark.slow
def test_workspace_on_a_scheduler(tmp_path, capsys):
    distributed = __import__("pytest").importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        out = tmp_path / "ws.npz"
        assert (
            main(
                [
                    "workspace",
                    "ur3e",
                    "--samples",
                    "8000",
                    "--chunk",
                    "2000",
                    "--voxel",
                    "0.1",
                    "--scheduler",
                    c.scheduler_address,
                    "-o",
                    str(out),
                ]
            )
            == 0
        )
    from kinematics import ur
    from kinematics.workspace import ReachabilityMap, reachability

    ref = reachability(ur.model("ur3e"), samples=8000, chunk=2000, voxel=0.1)
    assert (ReachabilityMap.load(out).counts == ref.counts).all()


# ------------------------------------------------------------- as a new user meets it
def test_version(capsys):
    from importlib.metadata import version

    import pytest

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"framekin {version('framekin')}"


def test_fk_of_a_urdf_path_and_degrees(tmp_path, capsys):
    from kinematics.ur.ros_urdf import ros_urdf

    p = tmp_path / "ur5e.urdf"
    p.write_text(ros_urdf("ur5e"))
    assert main(["fk", str(p), "0", "-90", "90", "0", "0", "0", "--deg", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    ref = main(["fk", "ur5e", "0", repr(-np.pi / 2), repr(np.pi / 2), "0", "0", "0", "--json", "--base", "base_link"])
    assert ref == 0
    # the URDF's base is base_link and its default tool tool0: the same pose as the catalog arm in base_link
    np.testing.assert_allclose(d["matrix"], json.loads(capsys.readouterr().out)["matrix"], atol=1e-12)
    assert d["frame"] == "tool0"


def test_wrong_joint_count_and_unknown_frame_say_what_is_expected(capsys):
    assert main(["fk", "ur5e", "0", "0", "0"]) == 2
    err = capsys.readouterr().err
    assert "has 6 joints" in err and "got 3 values" in err
    assert main(["fk", "ur5e", "0", "0", "0", "0", "0", "0", "--frame", "flang"]) == 2
    err = capsys.readouterr().err
    assert "unknown frame 'flang'" in err and "flange" in err and "tool0" in err


def test_ik_labels_branches_and_exits_1_without_solution_json_or_not(capsys):
    assert main(["ik", "ur5e", "5", "5", "5", "0", "0", "0"]) == 1
    assert "no solution" in capsys.readouterr().out
    assert main(["ik", "ur5e", "5", "5", "5", "0", "0", "0", "--json"]) == 1
    d = json.loads(capsys.readouterr().out)
    assert d["solutions"] == [] and len(d["branches"]) == 8 and not any(b["valid"] for b in d["branches"])
    q = [0.3, -1.2, 1.4, -0.8, 1.1, 0.4]
    main(["fk", "ur5e", *map(repr, q), "--json"])
    pose = json.loads(capsys.readouterr().out)["pose"]
    assert main(["ik", "ur5e", *map(repr, pose)]) == 0
    out = capsys.readouterr().out
    assert out.count("valid   ") >= 1 and "shoulder" in out


def test_lookup_prints_quaternion_and_rpy(tmp_path, capsys):
    from frames import rot_z

    t = FrameTree()
    t.add_frame("a", "world", translation([1, 2, 3]) @ rot_z(np.pi / 2))
    t.save(tmp_path / "t.json")
    assert main(["lookup", str(tmp_path / "t.json"), "world", "a"]) == 0
    out = capsys.readouterr().out
    # 90° about z: quaternion (0, 0, sin 45°, cos 45°), yaw π/2, worked by hand
    assert "0.707107" in out and "1.570796" in out and "quaternion" in out and "rpy" in out


def test_workspace_rejects_bad_numbers_and_names_the_real_file(tmp_path, capsys):
    import pytest

    for bad in (["--samples", "-5"], ["--chunk", "0"], ["--voxel", "-0.1"]):
        with pytest.raises(SystemExit) as e:
            main(["workspace", "ur3e", *bad])
        assert e.value.code == 2
    out = tmp_path / "ws"
    assert main(["workspace", "ur3e", "--samples", "2000", "--voxel", "0.2", "-o", str(out)]) == 0
    assert f"wrote {out}.npz" in capsys.readouterr().out and (tmp_path / "ws.npz").exists()


def test_device_file_is_refused(capsys):
    assert main(["lookup", "/dev/zero", "a", "b"]) == 2
    assert "not a regular file" in capsys.readouterr().err


@pytest.mark.slow
def test_render_prints_no_vtk_noise(tmp_path):
    import os

    import pytest

    pytest.importorskip("pyvista", reason="pictures need the viz extra")
    env = dict(os.environ, DISPLAY=":99")  # a display that is not there: VTK would complain about it
    out = subprocess.run(
        [sys.executable, "-m", "framekin", "render", "ur3e", "-o", str(tmp_path / "a.png")],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert out.returncode == 0 and out.stderr == "", out.stderr


def _bag(tmp_path):
    import pytest

    pytest.importorskip("rosbags", reason="the ros extra is installed by .ci/run")
    from frames import TransformBuffer, rot_z

    b = TransformBuffer(cache_time=None)
    b.set_static("world", "odom", translation([1, 0, 0]))
    t = np.linspace(0, 2, 21)
    b.set_transform("odom", "base", translation(np.c_[t, 0 * t, 0 * t]) @ rot_z(t), t)
    p = tmp_path / "tf_bag"
    b.to_bag(p, "mcap")
    return p


@pytest.mark.slow
def test_echo_a_bag_like_tf2_echo(tmp_path, capsys):
    p = _bag(tmp_path)
    assert main(["echo", str(p), "world", "base", "--time", "0.5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    # at 0.5 s base is at x = 0.5 in odom, turned 0.5 rad: worked by hand
    np.testing.assert_allclose(d["translation"], [1.5, 0, 0], atol=1e-9)
    np.testing.assert_allclose(d["quaternion_xyzw"], [0, 0, np.sin(0.25), np.cos(0.25)], atol=1e-9)
    np.testing.assert_allclose(d["rpy"], [0, 0, 0.5], atol=1e-9)
    assert main(["echo", str(p), "world", "base"]) == 0  # latest common time: 2 s
    assert "[3. 0. 0.]" in capsys.readouterr().out


def test_view_frames(tmp_path, capsys):
    import shutil

    p = _bag(tmp_path)
    assert main(["view-frames", str(p), "-o", str(tmp_path / "f.dot")]) == 0
    text = (tmp_path / "f.dot").read_text()
    assert '"world" -> "odom" [label="static"]' in text and "10 Hz" in text and "(21 samples)" in text
    if shutil.which("dot"):  # .ci/run installs graphviz
        assert main(["view-frames", str(p), "-o", str(tmp_path / "f.png")]) == 0
        assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    else:
        assert main(["view-frames", str(p), "-o", str(tmp_path / "f.png")]) == 2
        assert "apt-get install graphviz" in capsys.readouterr().err


def test_cli_lookup_after_reparent(tmp_path, capsys):
    t = FrameTree("world")
    t.add_frame("camera", "world", translation([0, 0, 1]))
    t.add_frame("robot", "world", translation([1, 0, 0]))
    t.reparent("camera", "robot")
    p = tmp_path / "t.json"
    t.save(p)
    assert main(["lookup", str(p), "world", "camera", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert np.allclose(np.array(out["matrix"])[:3, 3], [1, 0, 1])  # camera 1 m up in robot, 1 m along x


def test_check_path_names_the_pair_and_the_place(tmp_path, capsys):
    import numpy as np

    from frames import translation
    from kinematics import ur
    from kinematics.collision import Scene, Sphere

    s = Scene.from_robot(ur.model("ur5e"))
    s.add_obstacle("ball", Sphere(0.05), pose=translation([0.0, 0.3, 0.1625]))
    s.save(tmp_path / "cell.json")
    q = np.zeros((3, 6))
    q[2, 0] = -np.pi / 2  # the stretched arm swings into the ball in the second segment
    np.savetxt(tmp_path / "q.csv", q, delimiter=",", header="q1,q2,q3,q4,q5,q6", comments="")
    assert main(["check-path", str(tmp_path / "cell.json"), str(tmp_path / "q.csv")]) == 1
    out = capsys.readouterr().out
    assert "link2 vs ball" in out and "segment 2" in out
    np.savetxt(tmp_path / "free.csv", q[:2], delimiter=",")
    assert main(["check-path", str(tmp_path / "cell.json"), str(tmp_path / "free.csv")]) == 0
    assert "free" in capsys.readouterr().out
    np.savetxt(tmp_path / "short.csv", q[:, :5], delimiter=",")
    assert main(["check-path", str(tmp_path / "cell.json"), str(tmp_path / "short.csv")]) == 2
    assert "6 joint values" in capsys.readouterr().err


def test_a_closed_pipe_is_quiet():
    import subprocess
    import sys

    p = subprocess.Popen([sys.executable, "-m", "framekin", "models"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # the reader is gone before the first line (`| head -0`)
    err = p.stderr.read().decode()
    assert p.wait(timeout=60) == 0 and err == ""


def test_check_path_reads_npy_waypoints_too(tmp_path, capsys):
    import numpy as np

    from kinematics import ur
    from kinematics.collision import Scene

    Scene.from_robot(ur.model("ur5e")).save(tmp_path / "cell.json")
    np.save(tmp_path / "q.npy", np.zeros((2, 6)))
    assert main(["check-path", str(tmp_path / "cell.json"), str(tmp_path / "q.npy")]) == 0
    assert "free" in capsys.readouterr().out


def test_ik_with_frame_and_mask(capsys):
    # --frame puts another frame at the pose; --mask 1 1 1 0 0 0 asks for the position only.
    from framekin.cli import main
    from kinematics import ur

    r = ur.model("ur5e")
    q = np.array([0.3, -1.2, 1.4, -0.8, 1.1, 0.2])
    from frames.rotations import matrix_to_pose

    p = matrix_to_pose(r.fk(q, frame="link5"))
    assert main(["ik", "ur5e", *map(str, p), "--frame", "link5", "--json"]) == 0
    got = np.array(json.loads(capsys.readouterr().out)["solutions"][0])
    np.testing.assert_allclose(r.fk(got, frame="link5"), r.fk(q, frame="link5"), atol=1e-9)
    far = matrix_to_pose(r.fk(q))
    far[3:] = [0.0, 0.0, 0.0]  # an orientation the arm may not take there: position only still solves
    assert main(["ik", "ur5e", *map(str, far), "--mask", "1", "1", "1", "0", "0", "0", "--json"]) == 0
    got = np.array(json.loads(capsys.readouterr().out)["solutions"][0])
    np.testing.assert_allclose(r.fk(got)[:3, 3], r.fk(q)[:3, 3], atol=1e-9)
    assert main(["ik", "ur5e", *map(str, far), "--frame", "nope"]) == 2
    assert "unknown frame 'nope'" in capsys.readouterr().err
