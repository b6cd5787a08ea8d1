"""The simulated controller's text ports: the dashboard server (29999) and the script ports (30001–30003).

Each function serves one accepted connection until the client closes it or ``stop`` is set; what
a client sends wrong raises (and ends only that connection, see ``RTDESimulator._guard``).
Connections wait on ``poll`` (``select()`` cannot take descriptors of 1024 and more), keep their
own bounded buffers and parse what arrives once: a line at a time, never the whole buffer again.
"""

from __future__ import annotations

import logging
import re
import select
import socket
import threading

from drivers.sim.dashboard import WELCOME, dashboard_reply
from drivers.sim.urscript import ControlScript

__all__ = ["serve_dashboard", "serve_script", "run_program"]

_LOG = logging.getLogger("framekin.sim")
_HEADER = re.compile(r"def\s+(\w+)\s*\(\s*\)\s*:\s*")  # a program's first line (at column 0)
_END = re.compile(r"end\s*")  # its last: ``end`` at column 0 (nested blocks' ends are indented)
_MAX_LINE = 65536
_MAX_SCRIPT = 4_000_000


def readable(conn: socket.socket):
    """A function ``wait(seconds) -> bool``: whether ``conn`` has data (or was closed) within the time."""
    p = select.poll()
    p.register(conn, select.POLLIN | select.POLLPRI)
    return lambda seconds: bool(p.poll(max(0.0, seconds * 1000.0)))  # ms; Python rounds up


def _chunks(conn: socket.socket, stop: threading.Event):
    """What the client sends, as it comes; ends when it closes the connection or ``stop`` is set."""
    wait = readable(conn)
    while not stop.is_set():
        if not wait(1.0):  # stop() shuts every connection down: that wakes it at once
            continue
        chunk = conn.recv(65536)
        if not chunk:
            return
        yield chunk


def serve_dashboard(conn: socket.socket, ctrl, stop: threading.Event, peer: str = "?") -> None:
    """One dashboard client: the welcome line, then a reply line to every command line.

    Parameters
    ----------
    conn : socket.socket
    ctrl : Controller
    stop : threading.Event
    peer : str, optional
    """
    conn.sendall((WELCOME + "\n").encode())
    buf = b""
    for chunk in _chunks(conn, stop):
        *lines, buf = (buf + chunk).split(b"\n")  # pipelined commands: each complete line answered
        for line in lines:
            text = line.decode("utf-8", "replace")
            reply, close = dashboard_reply(ctrl, text)
            _LOG.debug("%s: dashboard %r -> %r", peer, text.strip(), reply)
            conn.sendall((reply + "\n").encode())
            if close:
                return
        if len(buf) > _MAX_LINE:  # only the unfinished line counts
            raise ValueError(f"a dashboard line longer than {_MAX_LINE} bytes")


def serve_script(conn: socket.socket, peer: str, ctrl, stop: threading.Event) -> None:
    """One script client: every complete ``def name(): ... end`` program it sends is run.

    Lines are looked at once each as they complete: outside a program only a ``def`` line counts,
    inside one the lines are kept until ``end`` at column 0 (the program's size bounded).

    Parameters
    ----------
    conn : socket.socket
    peer : str
    ctrl : Controller
    stop : threading.Event
    """
    partial = b""
    name: str | None = None
    body: list[str] = []
    size = 0
    for chunk in _chunks(conn, stop):
        *lines, partial = (partial + chunk).split(b"\n")
        if len(partial) > _MAX_LINE:
            raise ValueError(f"a script line longer than {_MAX_LINE} bytes")
        for raw in lines:
            line = raw.decode("utf-8", "replace").rstrip("\r")
            if name is None:
                m = _HEADER.fullmatch(line)
                if m is not None:
                    name, body, size = m.group(1), [line], len(line)
                continue
            body.append(line)
            size += len(line) + 1
            if size > _MAX_SCRIPT:
                raise ValueError(f"a script larger than {_MAX_SCRIPT} bytes")
            if _END.fullmatch(line):
                run_program(ctrl, name, "\n".join(body), peer)
                name = None
        if name is not None and _END.fullmatch(partial.decode("utf-8", "replace").rstrip("\r")):
            # a program's last line need not end in a newline: a client may send "...\nend" and wait
            run_program(ctrl, name, "\n".join([*body, "end"]), peer)
            name, partial = None, b""


_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1


def run_program(ctrl, name: str, text: str, peer: str) -> None:
    """Start a program on the controller, replacing the one running.

    ur_rtde's control script is carried out by :class:`~drivers.sim.urscript.ControlScript`. Of any
    other program only the ``write_output_integer_register`` calls are done (ur_rtde's custom
    scripts signal through them); its motions are not simulated, which the log says.

    Parameters
    ----------
    ctrl : Controller
    name : str
        A name.
    text, peer : str
    """
    _LOG.debug("%s: program %s, %d lines", peer, name, text.count("\n") + 1)
    with ctrl.lock:
        ctrl.stop_program(f"a new program from {peer}")
        if "read_input_integer_reg" in text and "signal_done_with_cmd" in text:
            ctrl.script = ControlScript(ctrl, text)
            ctrl.program_running = True
            ctrl.program_name = name
            _LOG.info("%s: program %s (ur_rtde's control script) running", peer, name)
            return
        for reg, value in re.findall(r"write_output_integer_register\(\s*(\d+)[^,]*,\s*(-?\d+)\s*\)", text):
            k, v = int(reg), int(value)
            if not (0 <= k < len(ctrl.out_int)) or not (_INT32_MIN <= v <= _INT32_MAX):
                # the controller's registers are 32-bit (RTDE packs them as int32): refused, not wrapped
                _LOG.info(
                    "%s: program %s: write_output_integer_register(%s, %s) refused: register 0..%d, 32-bit value",
                    peer,
                    name,
                    reg,
                    value,
                    len(ctrl.out_int) - 1,
                )
                continue
            ctrl.out_int[k] = v
    _LOG.info("%s: program %s received; framekin runs ur_rtde's control script only, not URScript", peer, name)
