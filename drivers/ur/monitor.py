"""The monitor loop of :meth:`drivers.ur.URDriver.monitor` and reading its files back."""

from __future__ import annotations

import csv
import math
import os
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from drivers.errors import DriverConnectionError, DriverDataError

__all__ = ["Comparison", "MonitorSummary", "COLUMNS", "run_monitor", "read_monitor", "summarize"]


@dataclass
class Comparison:
    """One reading of the robot beside the model's prediction.

    Attributes
    ----------
    timestamp : float
        : controller time (s)
    q : ndarray
        : measured joints (rad)
    measured : ndarray
        : the controller's TCP pose, UR pose vector
    predicted : ndarray
        : framekin FK of ``q``, UR pose vector
    position_error : float
        : metres
    rotation_error : float
        : radians (compared as matrices)
    """

    timestamp: float  #: controller time (s)
    q: np.ndarray  #: measured joints (rad)
    measured: np.ndarray  #: the controller's TCP pose, UR pose vector
    predicted: np.ndarray  #: framekin FK of ``q``, UR pose vector
    position_error: float  #: metres
    rotation_error: float  #: radians (compared as matrices)

    def row(self) -> list[float]:
        """The CSV row (after ``time`` and ``status``): timestamp, q, measured, predicted, errors."""
        return [self.timestamp, *self.q, *self.measured, *self.predicted, self.position_error, self.rotation_error]


@dataclass
class MonitorSummary:
    """What :meth:`URDriver.monitor` measured.

    Attributes
    ----------
    rows : int
        : ok rows: one per controller package received
    stale : int
        : readings of a package already received
    backward : int
        : readings whose timestamp ran backwards
    bad : int
        : non-finite or absurd readings
    gaps : int
        : outages (each one gap row, with its duration)
    lost : int
        : scheduled readings that fell into outages
    reconnects : int
    interrupted : bool
    position_error_max, position_error_mean, position_error_p95 : float
    rotation_error_max, rotation_error_mean, rotation_error_p95 : float
    path : str
    notes : list[str]
    """

    rows: int = 0  #: ok rows: one per controller package received
    stale: int = 0  #: readings of a package already received
    backward: int = 0  #: readings whose timestamp ran backwards
    bad: int = 0  #: non-finite or absurd readings
    gaps: int = 0  #: outages (each one gap row, with its duration)
    lost: int = 0  #: scheduled readings that fell into outages
    reconnects: int = 0
    interrupted: bool = False
    position_error_max: float = math.nan
    position_error_mean: float = math.nan
    position_error_p95: float = math.nan
    rotation_error_max: float = math.nan
    rotation_error_mean: float = math.nan
    rotation_error_p95: float = math.nan
    path: str = ""
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        """Plain data (for JSON)."""
        return asdict(self)


COLUMNS = (
    ["time", "status", "timestamp"]
    + [f"q{i}" for i in range(1, 7)]
    + [f"measured_{k}" for k in ("x", "y", "z", "rx", "ry", "rz")]
    + [f"predicted_{k}" for k in ("x", "y", "z", "rx", "ry", "rz")]
    + ["position_error", "rotation_error"]
)


def _open(out) -> tuple[str, str]:
    """The CSV path rows stream into, and the final path (NPZ is written from it at the end)."""
    if out is None:
        out = f"monitor-{time.strftime('%Y%m%d-%H%M%S')}.csv"
    out = os.fspath(out)
    if out.endswith(".npz"):
        return out[:-4] + ".partial.csv", out
    return out, out


def _status_and_row(driver, pkg: dict, last_ts: float | None, restarted: bool = False) -> tuple[str, list]:
    """``ok``, or why the reading is not one — ``stale`` (a package already received), ``backward``,
    ``bad`` (non-finite or absurd values) — and its CSV columns; the comparison is made once.
    ``restarted``: the first reading after an outage, when a restarted controller's clock may have
    begun again (an earlier timestamp is then ``ok``; the same one is still ``stale``)."""
    ts = float(pkg["timestamp"])
    status = "ok"
    if last_ts is not None and ts == last_ts:
        status = f"stale (timestamp {ts} already received)"
    elif last_ts is not None and ts < last_ts and not restarted:
        status = f"backward (timestamp {ts} < {last_ts})"
    try:
        return status, driver.compare(pkg).row()
    except DriverDataError as exc:
        nan = float("nan")
        q = list(pkg.get("actual_q") or [nan] * 6)[:6]
        q = [float(x) for x in q] + [nan] * (6 - len(q))
        return (f"bad ({exc})" if status == "ok" else status), [ts, *q, *([nan] * (len(COLUMNS) - 3 - 6))]


def run_monitor(driver, duration: float, rate: float, out, max_retries: int, backoff, stale_after: float):
    """The loop behind :meth:`drivers.ur.URDriver.monitor` (see there); returns its :class:`MonitorSummary`.

    One ``ok`` row per controller package received (a package read twice is a ``stale`` row, not
    data), one ``gap`` row per outage with its duration, rows with backward timestamps or absurd
    values marked as such. After a reconnect the schedule resumes from the wall clock: no catch-up
    burst. The summary is written beside the file (``.summary.json``) however the loop ends,
    SIGINT and SIGTERM included.

    Parameters
    ----------
    driver : URDriver
    duration, rate : float
        Seconds and readings per second.
    out : str or path-like
        ``.csv`` or ``.npz``.
    max_retries : int
    backoff : (float, float)
        First and longest wait between reconnect attempts (s).
    stale_after : float
        Seconds without a new package that count as an outage.

    Returns
    -------
    MonitorSummary
    """
    import json
    import signal
    import threading

    csv_path, final = _open(out)
    summary = MonitorSummary(path=final)
    period = 1.0 / rate
    fh = open(csv_path, "w", newline="", encoding="utf-8")  # noqa: SIM115 (closed in the finally below)
    w = csv.writer(fh)
    w.writerow(COLUMNS)
    fh.flush()
    nan_row = [float("nan")] * (len(COLUMNS) - 3)
    last_ts: float | None = None
    restarted = False  # after an outage, until the next ok row
    last_new = time.monotonic()
    t0 = time.monotonic()
    next_t = t0
    old_term = None
    if threading.current_thread() is threading.main_thread():  # SIGTERM ends the loop like Ctrl-C does

        def _term(signum, frame):
            raise KeyboardInterrupt

        old_term = signal.signal(signal.SIGTERM, _term)

    def outage(why: str) -> None:
        nonlocal restarted, last_new, next_t
        start = time.monotonic()
        try:
            _reconnect(driver, max_retries, backoff, summary)
        finally:
            lost = time.monotonic() - start
            summary.gaps += 1
            summary.lost += int(lost / period)
            w.writerow([start - t0, f"gap ({why}; {lost:.3f} s)", float("nan"), *nan_row])
            fh.flush()
        # The last package read before the outage stays known: read again, it is stale, not a second
        # ok row; a restarted controller may start its clock again (an earlier stamp is then ok).
        restarted, last_new = True, time.monotonic()
        next_t = time.monotonic()  # resume on the wall clock: no burst of catch-up readings

    try:
        while time.monotonic() - t0 < duration:
            now = time.monotonic()
            try:
                pkg = driver.read_package()
            except DriverDataError as exc:
                w.writerow([now - t0, f"bad ({exc})", float("nan"), *nan_row])
                summary.bad += 1
            except DriverConnectionError as exc:
                outage(f"connection error: {exc}")
                continue
            else:
                if not pkg.get("connected", True):
                    outage("disconnected")
                    continue
                status, row = _status_and_row(driver, pkg, last_ts, restarted)
                if status.startswith("stale") and now - last_new > stale_after:
                    outage(f"no new package for {now - last_new:.2f} s")
                    continue
                w.writerow([now - t0, status, *row])
                if status == "ok":
                    summary.rows += 1
                    last_ts, last_new, restarted = float(pkg["timestamp"]), now, False
                elif status.startswith("stale"):
                    summary.stale += 1
                elif status.startswith("backward"):
                    summary.backward += 1
                else:
                    summary.bad += 1
            fh.flush()  # every row reaches the disk before the next reading
            next_t += period
            late = time.monotonic() - next_t
            if late > period:  # a slow reading: skip the missed ticks rather than burst to catch up
                next_t += period * math.floor(late / period)
            time.sleep(max(0.0, next_t - time.monotonic()))
    except KeyboardInterrupt:
        summary.notes.append("interrupted")
        summary.interrupted = True
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        fh.close()
        data = read_monitor(csv_path)
        summarize(data, summary)
        if final != csv_path:
            np.savez(final, **data)  # type: ignore[arg-type]  # numpy's stub mistypes **arrays
            os.unlink(csv_path)
        with open(os.path.splitext(final)[0] + ".summary.json", "w", encoding="utf-8") as sf:
            json.dump(summary.as_dict(), sf, indent=1, default=float)
    return summary


def _reconnect(driver, max_retries: int, backoff, summary: MonitorSummary) -> None:
    delay, cap = backoff
    last = None
    for _ in range(max_retries):
        time.sleep(delay)
        try:
            driver.reconnect()
            summary.reconnects += 1
            return
        except DriverConnectionError as exc:
            last = exc
            delay = min(cap, delay * 2)
    summary.notes.append(f"gave up after {max_retries} reconnect attempts: {last}")
    raise DriverConnectionError(
        f"lost {driver.host}:{driver.port} and {max_retries} reconnect attempts failed "
        f"({last}); the rows measured so far are in {summary.path}"
    )


def read_monitor(path) -> dict[str, np.ndarray]:
    """Columns of a monitor file (CSV or NPZ) as arrays; ``status`` as strings.

    Parameters
    ----------
    path : str or path-like
        A CSV or NPZ written by :meth:`URDriver.monitor`.

    Returns
    -------
    dict of str to ndarray
    """
    from frames.checks import check_input_file

    path = check_input_file(path, DriverDataError, "monitor")
    if path.endswith(".npz"):
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    head, body = rows[0], rows[1:]
    out: dict[str, np.ndarray] = {}
    for i, name in enumerate(head):
        col = [r[i] for r in body]
        out[name] = np.array(col, dtype=str) if name == "status" else np.array(col, dtype=float)
    return out


def summarize(data: dict, summary: MonitorSummary | None = None) -> MonitorSummary:
    """Max, mean and 95th percentile of the errors of the ``ok`` rows.

    Parameters
    ----------
    data : dict
        Columns as from :func:`read_monitor`.
    summary : MonitorSummary, optional
        Filled in place.

    Returns
    -------
    MonitorSummary
    """
    s = summary or MonitorSummary()
    ok = (
        np.char.startswith(np.asarray(data.get("status", []), dtype=str), "ok")
        if len(data.get("status", []))
        else np.zeros(0, bool)
    )
    for key in ("position_error", "rotation_error"):
        v = np.asarray(data.get(key, []), float)[ok] if ok.size else np.zeros(0)
        if v.size:
            setattr(s, f"{key}_max", float(v.max()))
            setattr(s, f"{key}_mean", float(v.mean()))
            setattr(s, f"{key}_p95", float(np.percentile(v, 95)))
    if summary is None:
        s.rows = int(ok.sum())
    return s
