"""The simulated controller's text ports: the dashboard server (29999) and the script ports (30001–30003).

Each function serves one accepted connection until the client closes it or ``stop`` is set; what
a client sends wrong raises (and ends only that connection, see ``RTDESimulator._guard``).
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
_PROGRAM = re.compile(r"^def\s+(\w+)\s*\(\s*\)\s*:\s*$(.*?)^end\s*$", re.M | re.S)
_MAX_LINE = 65536
_MAX_SCRIPT = 4_000_000


def _chunks(conn: socket.socket, stop: threading.Event):
    """What the client sends, as it comes; ends when it closes the connection or ``stop`` is set."""
    while not stop.is_set():
        ready, _, _ = select.select([conn], [], [], 0.25)
        if not ready:
            continue
        chunk = conn.recv(65536)
        if not chunk:
            return
        yield chunk


def serve_dashboard(conn: socket.socket, ctrl, stop: threading.Event) -> None:
    """One dashboard client: the welcome line, then a reply line to every command line."""
    conn.sendall((WELCOME + "\n").encode())
    buf = b""
    for chunk in _chunks(conn, stop):
        buf += chunk
        if len(buf) > _MAX_LINE:
            raise ValueError(f"a dashboard line longer than {_MAX_LINE} bytes")
        while b"\n" in buf:
            line, buf = buf.split(b"\n", 1)
            reply, close = dashboard_reply(ctrl, line.decode("utf-8", "replace"))
            conn.sendall((reply + "\n").encode())
            if close:
                return


def serve_script(conn: socket.socket, peer: str, ctrl, stop: threading.Event) -> None:
    """One script client: every complete ``def name(): ... end`` program it sends is run."""
    buf = ""
    for chunk in _chunks(conn, stop):
        buf += chunk.decode("utf-8", "replace")
        if len(buf) > _MAX_SCRIPT:
            raise ValueError(f"a script larger than {_MAX_SCRIPT} bytes")
        m = _PROGRAM.search(buf)
        while m is not None:
            run_program(ctrl, m.group(1), m.group(0), peer)
            buf = buf[m.end() :]
            m = _PROGRAM.search(buf)


_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1


def run_program(ctrl, name: str, text: str, peer: str) -> None:
    """Start a program on the controller, replacing the one running.

    ur_rtde's control script is carried out by :class:`~drivers.sim.urscript.ControlScript`. Of any
    other program only the ``write_output_integer_register`` calls are done (ur_rtde's custom
    scripts signal through them); its motions are not simulated, which the log says.
    """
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
