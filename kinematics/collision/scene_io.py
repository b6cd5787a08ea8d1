"""Scene files: JSON with the world's own frames, the robots, the shapes and the pair rules.

``{"format": "framekin-scene", "version": 1, "root", "frames": [{name, parent, pose}],
"robots": [{prefix, parent, pose, "ur": model, "tcp_offset"} or {..., "robot": Robot.to_dict()}],
"shapes": [{name, frame, pose, shape}], "allowed": [[a, b]], "forbidden": [[a, b]],
"srdf_disabled": [[a, b]] or null}``. Meshes are stored by path. Written atomically, read with the
tree files' checks (:func:`frames.tree_io.load_json`); a bad file is a :class:`CollisionError`
naming what is wrong, and nothing half-built is returned.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from frames.errors import FramekinError
from frames.tree_io import load_json, save_json
from kinematics.collision.shapes import CollisionError, shape_from_dict

__all__ = ["load_scene", "save_scene", "scene_from_dict", "scene_to_dict"]

FORMAT = "framekin-scene"


def _robot_entry(m) -> dict[str, Any]:
    r = m.robot
    entry: dict[str, Any] = {"prefix": m.prefix, "parent": m.parent}
    if getattr(r, "model_name", None) and getattr(r, "calibration", None) is None:
        entry["ur"] = r.model_name
        entry["tcp_offset"] = None if r.tcp_offset is None else [float(v) for v in r.tcp_offset]
    else:
        entry["robot"] = r.to_dict()
    return entry


def scene_to_dict(scene) -> dict[str, Any]:
    """Plain data of ``scene`` (see the module docstring).

    Parameters
    ----------
    scene : kinematics.collision.Scene
        The cell.

    Returns
    -------
    dict[str, Any]
    """
    tree = scene.tree
    robot_frames = {r.prefix + n for r in scene.robots for n in r.robot.tree.names}
    frames = [
        {"name": n, "parent": tree.parent(n), "pose": tree.pose(n).tolist()}
        for n in tree.parent_first()
        if n not in robot_frames
    ]
    robots = []
    for m in scene.robots:
        e = _robot_entry(m)
        root = m.prefix + m.robot.tree.root
        e["pose"] = None if root == m.parent else tree.pose(root).tolist()
        robots.append(e)
    return {
        "format": FORMAT,
        "version": 1,
        "root": scene.root,
        "frames": frames,
        "robots": robots,
        "shapes": [
            {"name": g.name, "frame": g.frame, "pose": g.pose.tolist(), "shape": g.shape.to_dict()}
            for g in scene.geometry
        ],
        "allowed": sorted(sorted(p) for p in scene._allowed),
        "forbidden": sorted(sorted(p) for p in scene._forbidden),
        "srdf_disabled": None if scene._srdf is None else sorted(sorted(p) for p in scene._srdf),
    }


def scene_from_dict(cls, d: Any):
    """A scene from :func:`scene_to_dict` data; every defect is a CollisionError.

    Parameters
    ----------
    d : Any
    """
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise CollisionError(f"not a framekin scene (expected format {FORMAT!r})")
    try:
        scene = cls(d["root"])
        pending_frames, pending_robots = list(d["frames"]), list(d["robots"])
        # frames and robots in an order where each parent exists (a robot may stand on a table,
        # a frame may hang from a robot's flange)
        while pending_frames or pending_robots:
            progress = False
            for f in list(pending_frames):
                if f["parent"] in scene.tree:
                    scene.tree.add_frame(f["name"], f["parent"], np.array(f["pose"], dtype=float))
                    pending_frames.remove(f)
                    progress = True
            for e in list(pending_robots):
                if e["parent"] in scene.tree:
                    scene.add_robot(
                        _robot(e),
                        e["parent"],
                        None if e["pose"] is None else np.array(e["pose"]),
                        e["prefix"],
                        geometry="none",
                    )
                    pending_robots.remove(e)
                    progress = True
            if not progress:
                missing = sorted({x["parent"] for x in pending_frames + pending_robots})
                raise CollisionError(f"scene file: parents {missing} are in no frame or robot of the file")
        for s in d["shapes"]:
            scene.add_geometry(s["frame"], shape_from_dict(s["shape"]), np.array(s["pose"], dtype=float), s["name"])
        for a, b in d.get("allowed", []):
            scene.allow(a, b)
        for a, b in d.get("forbidden", []):
            scene.forbid(a, b)
        srdf = d.get("srdf_disabled")
        scene._srdf = None if srdf is None else {frozenset(p) for p in srdf}
        scene._changed()
    except CollisionError:
        raise
    except FramekinError as e:
        raise CollisionError(f"scene file: {e}") from None
    except (KeyError, TypeError, ValueError) as e:
        raise CollisionError(f"scene file: malformed entry ({type(e).__name__}: {e})") from None
    return scene


def _robot(e: dict):
    if "ur" in e:
        from kinematics.ur import model

        return model(e["ur"], tcp_offset=e.get("tcp_offset"))
    from kinematics.robot import Robot

    return Robot.from_dict(e["robot"])


def save_scene(scene, path) -> None:
    """Write ``scene`` as JSON at ``path`` (atomically).

    Parameters
    ----------
    scene : kinematics.collision.Scene
        The cell.
    path : str or path-like
        A file name.
    """
    save_json(scene_to_dict(scene), path)


def load_scene(cls, path):
    """Read a scene file written by :func:`save_scene`.

    Parameters
    ----------
    path : str or path-like
        A file name.
    """
    try:
        d = load_json(path)
    except FramekinError as e:
        raise CollisionError(str(e)) from None
    return scene_from_dict(cls, d)
