"""The monitor loop of :meth:`drivers.ur.URDriver.monitor` and reading its files back."""

from __future__ import annotations

import csv
import math
import os
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from .errors import DriverConnectionError, DriverDataError

__all__ = ["Comparison", "MonitorSummary", "COLUMNS", "run_monitor", "read_monitor", "summarize"]


@dataclass
class Comparison:
    """One reading of the robot beside the model's prediction."""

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
    """What :meth:`URDriver.monitor` measured."""

    rows: int = 0
    rejected: int = 0
    gaps: int = 0
    reconnects: int = 0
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


def run_monitor(driver, duration: float, rate: float, out, max_retries: int, backoff, stale_after: float):
    """The loop behind :meth:`drivers.ur.URDriver.monitor` (see there); returns its :class:`MonitorSummary`."""
    csv_path, final = _open(out)
    summary = MonitorSummary(path=final)
    period = 1.0 / rate
    fh = open(csv_path, "w", newline="", encoding="utf-8")  # noqa: SIM115 (closed in the finally below)
    w = csv.writer(fh)
    w.writerow(COLUMNS)
    fh.flush()
    nan_row = [float("nan")] * (len(COLUMNS) - 3)
    last_ts, last_change = None, time.monotonic()
    t0 = time.monotonic()
    next_t = t0
    try:
        while time.monotonic() - t0 < duration:
            now = time.monotonic()
            try:
                r = driver.receive
                connected = bool(r.isConnected()) if hasattr(r, "isConnected") else True
                ts = float(r.getTimestamp())
                if ts != last_ts:
                    last_ts, last_change = ts, now
                stale = now - last_change > stale_after
                if not connected or stale:
                    why = (
                        "disconnected"
                        if not connected
                        else f"stale: timestamp {ts} unchanged for {now - last_change:.2f} s"
                    )
                    w.writerow([now - t0, f"gap ({why})", ts, *nan_row])
                    fh.flush()
                    summary.gaps += 1
                    _reconnect(driver, max_retries, backoff, summary)
                    last_change = time.monotonic()
                    continue
                c = driver.compare()
                w.writerow([now - t0, "ok", *c.row()])
                summary.rows += 1
            except DriverDataError as exc:
                w.writerow([now - t0, f"rejected ({exc})", float("nan"), *nan_row])
                summary.rejected += 1
            except DriverConnectionError:
                w.writerow([now - t0, "gap (connection error)", float("nan"), *nan_row])
                fh.flush()
                summary.gaps += 1
                _reconnect(driver, max_retries, backoff, summary)
                continue
            fh.flush()  # every row reaches the disk before the next reading
            next_t += period
            time.sleep(max(0.0, next_t - time.monotonic()))
    finally:
        fh.close()
        data = read_monitor(csv_path)
        summarize(data, summary)
        if final != csv_path:
            np.savez(final, **data)  # type: ignore[arg-type]  # numpy's stub mistypes **arrays
            os.unlink(csv_path)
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
    path = os.fspath(path)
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
