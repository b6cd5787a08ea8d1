"""Mesh files: a size limit like URDF files' (lifted by FRAMEKIN_MAX_MESH_MB) and errors that say
what is wrong with the file (not "needs pycollada" when pycollada is there)."""

import os

import pytest

from frames.checks import MAX_MESH_BYTES, mesh_limit
from kinematics.collision import CollisionError, Mesh

pytest.importorskip("trimesh", reason="the viz and collision extras (trimesh) are installed by .ci/run")


def _big(tmp_path, size):
    p = tmp_path / "big.stl"
    with open(p, "wb") as fh:  # sparse: no disk or memory is spent on the zeros
        fh.truncate(size)
    return p


def test_a_mesh_over_the_limit_is_refused_before_it_is_read(tmp_path, monkeypatch):
    monkeypatch.delenv("FRAMEKIN_MAX_MESH_MB", raising=False)
    p = _big(tmp_path, MAX_MESH_BYTES + 1)
    with pytest.raises(CollisionError, match=r"the limit is 67,108,864 \(FRAMEKIN_MAX_MESH_MB lifts it\)"):
        Mesh(str(p))
    monkeypatch.setenv("FRAMEKIN_MAX_MESH_MB", "65")
    assert mesh_limit() == 65 * 2**20
    with pytest.raises(CollisionError) as e:  # read now, and found to be no mesh: a different error
        Mesh(str(p))
    assert "the limit is" not in str(e.value)
    for bad in ("lots", "-1", "0"):
        monkeypatch.setenv("FRAMEKIN_MAX_MESH_MB", bad)
        with pytest.raises(ValueError, match="FRAMEKIN_MAX_MESH_MB"):
            mesh_limit()


def test_a_corrupt_dae_says_what_is_wrong(tmp_path):
    pytest.importorskip("collada", reason="the viz extra (pycollada) is installed by .ci/run")
    p = tmp_path / "part.dae"
    p.write_text("<?xml version='1.0'?><COLLADA><library_geometries><geometry>")
    with pytest.raises(CollisionError) as e:
        Mesh(str(p))
    msg = str(e.value)
    assert "not a readable COLLADA file" in msg and "needs pycollada" not in msg and "\n" not in msg


def test_a_corrupt_dae_in_a_picture_says_what_is_wrong(tmp_path):
    pytest.importorskip("pyvista", reason="the viz extra (pyvista) is installed by .ci/run")
    pytest.importorskip("collada", reason="the viz extra (pycollada) is installed by .ci/run")
    from frames.viz.plot import RenderingUnavailable
    from kinematics.viz.shapes import load_mesh

    p = tmp_path / "part.dae"
    p.write_bytes(os.urandom(300))
    with pytest.raises(RenderingUnavailable, match="not a readable COLLADA file") as e:
        load_mesh(p)
    assert "needs pycollada" not in str(e.value)
