"""ROS bags in and out of a :class:`~frames.buffer.TransformBuffer` (extra ``ros``: the ``rosbags`` package).

Reads ``/tf`` and ``/tf_static`` (``tf2_msgs/msg/TFMessage``) from ROS 2 bags
(MCAP or sqlite3 storage) and ROS 1 ``.bag`` files, pure Python, no ROS install;
writes a buffer back the same way. A sample's time is its header stamp
(``sec + nanosec·1e-9``), not the time the bag recorded it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from frames.errors import FrameError, FrameFileError

__all__ = ["read_bag", "write_bag", "MissingRosbags"]

TOPICS = ("/tf", "/tf_static")
MSGTYPE = "tf2_msgs/msg/TFMessage"


class MissingRosbags(FrameError, ImportError):
    """The ``rosbags`` package is not installed."""


def _rosbags():
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise MissingRosbags('ROS bags need the rosbags package: pip install "framekin[ros]"') from None


def _pose(tr) -> np.ndarray:
    t, r = tr.translation, tr.rotation
    x, y, z, w = r.x, r.y, r.z, r.w
    n = (x * x + y * y + z * z + w * w) ** 0.5
    if not n > 0:
        raise FrameFileError(f"a transform in the bag has a zero quaternion ({x}, {y}, {z}, {w})")
    x, y, z, w = x / n, y / n, z / n, w / n  # bags hold float32-rounded quaternions now and then
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    T[:3, 3] = t.x, t.y, t.z
    return T


def _stamp(header) -> float:
    s = header.stamp
    return float(s.sec) + float(getattr(s, "nanosec", getattr(s, "nsec", 0))) * 1e-9


def read_bag(path: Any, buffer):
    """Fill ``buffer`` with the transforms of the bag at ``path``; returns the buffer.

    Raises
    ------
    FrameFileError
        A missing, corrupt or unreadable bag, or one without ``/tf`` / ``/tf_static``.

    Parameters
    ----------
    path : str or path-like
        A ROS 2 bag folder (MCAP or sqlite3) or a ROS 1 ``.bag`` file.
    buffer : TransformBuffer
        Filled in place.

    Returns
    -------
    TransformBuffer
    """
    _rosbags()
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    p = Path(os.fspath(path))
    if not p.exists():
        raise FrameFileError(f"no bag at {str(p)!r}")
    dynamic: dict[tuple[str, str], tuple[list[float], list[np.ndarray]]] = {}
    try:
        with AnyReader([p], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            conns = [c for c in reader.connections if c.topic in TOPICS]
            if not conns:
                raise FrameFileError(
                    f"bag {str(p)!r} has no /tf or /tf_static topic "
                    f"(topics: {sorted({c.topic for c in reader.connections})})"
                )
            for conn, _, raw in reader.messages(connections=conns):
                msg: Any = reader.deserialize(raw, conn.msgtype)
                for ts in msg.transforms:
                    parent, child = ts.header.frame_id.lstrip("/"), ts.child_frame_id.lstrip("/")
                    if conn.topic == "/tf_static":
                        buffer.set_static(parent, child, _pose(ts.transform))
                    else:
                        st, Ts = dynamic.setdefault((parent, child), ([], []))
                        st.append(_stamp(ts.header))
                        Ts.append(_pose(ts.transform))
    except FrameError:
        raise
    except Exception as exc:  # rosbags raises its own error types for every kind of damage
        raise FrameFileError(f"cannot read bag {str(p)!r}: {type(exc).__name__}: {exc}") from None
    for (parent, child), (st, Ts) in dynamic.items():
        buffer.set_transform(parent, child, np.array(Ts), np.array(st))
    return buffer


def write_bag(buffer, path: Any, storage: str = "mcap") -> None:
    """Write ``buffer`` to a new bag: ``storage`` ``"mcap"`` or ``"sqlite3"`` (ROS 2), or ``"ros1"``.

    Parameters
    ----------
    buffer : TransformBuffer
    path : str or path-like
        A new bag (it must not exist).
    storage : str
        ``"mcap"``, ``"sqlite3"`` or ``"ros1"``.
    """
    _rosbags()
    from rosbags.typesys import Stores, get_typestore

    if storage not in ("mcap", "sqlite3", "ros1"):
        raise FrameError(f"storage must be 'mcap', 'sqlite3' or 'ros1', got {storage!r}")
    p = Path(os.fspath(path))
    ros1 = storage == "ros1"
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if MSGTYPE not in store.types:  # ROS 1's store lacks tf2_msgs: its one-line definition is public
        from rosbags.typesys import get_types_from_msg

        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", MSGTYPE))
    msgs = _messages(buffer, store, ros1)
    if ros1:
        from rosbags.rosbag1 import Writer as Writer1

        w1 = Writer1(p)
        with w1:
            conns = {t: w1.add_connection(t, MSGTYPE, typestore=store) for t in TOPICS}
            for topic, ns, msg in msgs:
                w1.write(conns[topic], ns, store.serialize_ros1(msg, MSGTYPE))
        return
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    w2 = Writer(p, version=9, storage_plugin=plugin)
    with w2:
        conns = {t: w2.add_connection(t, MSGTYPE, typestore=store) for t in TOPICS}
        for topic, ns, msg in msgs:
            w2.write(conns[topic], ns, store.serialize_cdr(msg, MSGTYPE))


def _messages(buffer, store, ros1: bool) -> list[tuple[str, int, Any]]:
    """``(topic, time in ns, TFMessage)``: the statics first, then one message per dynamic sample in time order."""
    from frames.rotations import matrix_to_quat

    ty = store.types
    Time, Header, Vec, Quat = (
        ty["builtin_interfaces/msg/Time"],
        ty["std_msgs/msg/Header"],
        ty["geometry_msgs/msg/Vector3"],
        ty["geometry_msgs/msg/Quaternion"],
    )
    Tr, TS, TF = ty["geometry_msgs/msg/Transform"], ty["geometry_msgs/msg/TransformStamped"], ty[MSGTYPE]

    def stamped(parent: str, child: str, T: np.ndarray, t: float):
        sec = int(np.floor(t))
        ns = int(round((t - sec) * 1e9))
        if ns >= 1_000_000_000:
            sec, ns = sec + 1, ns - 1_000_000_000
        h = (
            Header(seq=0, stamp=Time(sec=sec, nanosec=ns), frame_id=parent)
            if ros1
            else Header(stamp=Time(sec=sec, nanosec=ns), frame_id=parent)
        )
        q = matrix_to_quat(T)
        return TS(
            header=h,
            child_frame_id=child,
            transform=Tr(
                translation=Vec(x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
                rotation=Quat(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])),
            ),
        )

    out: list[tuple[str, float, Any]] = []
    starts = [e["first"] for e in buffer.edges() if not e["static"] and e["first"] is not None]
    t0 = min(starts) if starts else 0.0
    statics = [stamped(p, c, T, t0) for p, c, T in buffer.statics()]
    if statics:
        out.append(("/tf_static", t0, TF(transforms=statics)))
    for e in buffer.edges():
        if e["static"]:
            continue
        stamps, parents, Ts = buffer.samples(e["child"])
        for t, parent, T in zip(stamps.tolist(), parents, Ts):
            out.append(("/tf", t, TF(transforms=[stamped(parent, e["child"], T, t)])))
    out.sort(key=lambda m: m[1])
    return [(topic, max(0, int(round(t * 1e9))), msg) for topic, t, msg in out]
