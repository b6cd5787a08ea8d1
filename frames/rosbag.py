"""ROS bags in and out of a :class:`~frames.buffer.TransformBuffer` (extra ``ros``: the ``rosbags`` package).

Reads ``/tf`` and ``/tf_static`` (``tf2_msgs/msg/TFMessage``) from ROS 2 bags
(MCAP or sqlite3 storage) and ROS 1 ``.bag`` files, pure Python, no ROS install;
writes a buffer back the same way. A sample's time is its header stamp, not the time the bag
recorded it, kept in integer nanoseconds (``sec·10⁹ + nanosec``): what a bag holds comes back
from :func:`write_bag` to the nanosecond, ``/tf_static`` stamps included.

A bag is written under a temporary name beside ``path`` and renamed when complete; every stamp is
checked against what the format holds first, so a failure leaves nothing behind.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from frames.errors import FrameError, FrameFileError

__all__ = ["read_bag", "write_bag", "iter_transforms", "pose_of", "MissingRosbags"]

TOPICS = ("/tf", "/tf_static")
MSGTYPE = "tf2_msgs/msg/TFMessage"


class MissingRosbags(FrameError, ImportError):
    """The ``rosbags`` package is not installed."""


def _rosbags():
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise MissingRosbags('ROS bags need the rosbags package: pip install "framekin[ros]"') from None


def pose_of(tr) -> np.ndarray:
    """The 4×4 of a ``geometry_msgs/Transform`` (its quaternion normalized).

    Parameters
    ----------
    tr : geometry_msgs/Transform

    Returns
    -------
    ndarray, shape (4, 4)
    """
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


def _stamp_ns(header) -> int:
    s = header.stamp
    return int(s.sec) * 1_000_000_000 + int(getattr(s, "nanosec", getattr(s, "nsec", 0)))


def _first_line(exc: Exception, limit: int = 200) -> str:
    """The first line of a library's message, cut to ``limit`` characters: rosbags quotes whole
    message definitions and YAML context, dozens of lines, when a file is damaged."""
    line = (str(exc).strip().splitlines() or [""])[0].strip()
    return line if len(line) <= limit else line[: limit - 1] + "…"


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
    dynamic: dict[tuple[str, str], tuple[list[int], list[np.ndarray]]] = {}
    for static, parent, child, ns, tr in iter_transforms(path):
        if static:
            buffer.set_static(parent, child, pose_of(tr), stamp_ns=ns)
        else:
            st, Ts = dynamic.setdefault((parent, child), ([], []))
            st.append(ns)
            Ts.append(pose_of(tr))
    for (parent, child), (st, Ts) in dynamic.items():
        buffer.set_transform(parent, child, np.array(Ts), stamp_ns=np.array(st, dtype=np.int64))
    return buffer


def iter_transforms(path: Any) -> Iterator[tuple[bool, str, str, int, Any]]:
    """Every transform of the bag at ``path`` in the bag's order, one at a time (memory independent
    of the bag's length): ``(static, parent, child, stamp in ns, geometry_msgs/Transform)``.

    Raises
    ------
    FrameFileError
        A missing, corrupt or unreadable bag, or one without ``/tf`` / ``/tf_static``.

    Parameters
    ----------
    path : str or path-like

    Yields
    ------
    tuple
        ``(static, parent, child, stamp_ns, transform)``.
    """
    _rosbags()
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    p = Path(os.fspath(path))
    if not p.exists():
        raise FrameFileError(f"no bag at {str(p)!r}")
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
                static = conn.topic == "/tf_static"
                for ts in msg.transforms:
                    parent, child = ts.header.frame_id.lstrip("/"), ts.child_frame_id.lstrip("/")
                    yield static, parent, child, _stamp_ns(ts.header), ts.transform
    except FrameError:
        raise
    except Exception as exc:  # rosbags raises its own error types for every kind of damage
        raise FrameFileError(f"cannot read bag {str(p)!r}: {type(exc).__name__}: {_first_line(exc)}") from None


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
    if p.exists():
        raise FrameFileError(f"bag {str(p)!r} exists already: write_bag makes a new one")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise FrameFileError(f"cannot write bag {str(p)!r}: folder {str(parent)!r} does not exist")
    msgs = _messages(buffer, store, ros1, storage)
    work = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".partial", dir=parent))
    try:
        _write(work / p.name, msgs, store, storage)
        os.replace(work / p.name, p)  # a ROS 2 bag is a folder: the same rename, its files keep their names
    except FrameError:
        raise
    except Exception as exc:
        raise FrameFileError(f"cannot write bag {str(p)!r}: {type(exc).__name__}: {exc}") from None
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _write(p: Path, msgs: list, store, storage: str) -> None:
    if storage == "ros1":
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


_SEC_LIMIT = {"ros1": 2**31, "mcap": 2**31, "sqlite3": 2**31}  # int32 seconds (rosbags' ROS 1 Time too)


def _check_stamp(ns: int, storage: str, what: str) -> tuple[int, int]:
    """``(sec, nanosec)`` of a stamp the bag format can hold; FrameFileError naming the edge otherwise
    (bags keep no time before 1970: their record times are unsigned)."""
    sec, nsec = divmod(ns, 1_000_000_000)
    if not 0 <= sec < _SEC_LIMIT[storage]:
        raise FrameFileError(
            f"{what}: stamp {ns} ns ({ns / 1e9:.9g} s) is outside what a {storage} bag holds "
            f"(0 to {_SEC_LIMIT[storage]} s); nothing was written"
        )
    return sec, nsec


def _messages(buffer, store, ros1: bool, storage: str) -> list[tuple[str, int, Any]]:
    """``(topic, time in ns, TFMessage)``: the statics first, then one message per dynamic sample in
    time order; every stamp checked (:func:`_check_stamp`) before any message is made."""
    from frames.rotations import matrix_to_quat

    ty = store.types
    Time, Header, Vec, Quat = (
        ty["builtin_interfaces/msg/Time"],
        ty["std_msgs/msg/Header"],
        ty["geometry_msgs/msg/Vector3"],
        ty["geometry_msgs/msg/Quaternion"],
    )
    Tr, TS, TF = ty["geometry_msgs/msg/Transform"], ty["geometry_msgs/msg/TransformStamped"], ty[MSGTYPE]

    def stamped(parent: str, child: str, T: np.ndarray, sec_nsec: tuple[int, int]):
        sec, nsec = sec_nsec
        h = (
            Header(seq=0, stamp=Time(sec=sec, nanosec=nsec), frame_id=parent)
            if ros1
            else Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=parent)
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

    statics = [
        (p, c, T, _check_stamp(ns, storage, f"static {p!r} -> {c!r}")) for p, c, T, ns in buffer.statics(ns=True)
    ]
    dynamic = []
    for e in buffer.edges():
        if not e["static"]:
            stamps, parents, Ts = buffer.samples(e["child"], ns=True)
            checked = [
                _check_stamp(n, storage, f"{par!r} -> {e['child']!r}") for n, par in zip(stamps.tolist(), parents)
            ]
            dynamic.append((e["child"], stamps.tolist(), parents, Ts, checked))
    out: list[tuple[str, int, Any]] = []
    if statics:
        t0 = min(ns for *_, ns in buffer.statics(ns=True))
        out.append(("/tf_static", t0, TF(transforms=[stamped(p, c, T, sn) for p, c, T, sn in statics])))
    for child, stamps, parents, Ts, checked in dynamic:
        for n, parent, T, sn in zip(stamps, parents, Ts, checked):
            out.append(("/tf", n, TF(transforms=[stamped(parent, child, T, sn)])))
    out.sort(key=lambda m: m[1])
    return out
