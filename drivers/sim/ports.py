"""The simulated controller's text ports: the dashboard server (29999) and the script ports (30001–30003).

Each is a session of :class:`~drivers.sim.event_loop.EventLoop`: ``feed`` takes the bytes as
they come, keeps the unfinished line in a bounded buffer and looks at each complete line once
(never the whole buffer again); what a client sends wrong raises, which ends only its connection.
"""

from __future__ import annotations

import logging
import re

from drivers.sim.dashboard import WELCOME, dashboard_reply
from drivers.sim.urscript import ControlScript

__all__ = ["DashboardSession", "ScriptSession", "run_program"]

_LOG = logging.getLogger("framekin.sim")
_HEADER = re.compile(r"def\s+(\w+)\s*\(\s*\)\s*:\s*")  # a program's first line (at column 0)
_END = re.compile(r"end\s*")  # its last: ``end`` at column 0 (nested blocks' ends are indented)
_MAX_LINE = 65536
_MAX_SCRIPT = 4_000_000


class _Lines:
    """Complete lines out of the bytes as they come; the unfinished one kept, at most ``_MAX_LINE``."""

    def __init__(self, what: str) -> None:
        self.what = what
        self.partial = b""

    def split(self, data: bytes) -> list[bytes]:
        *lines, self.partial = (self.partial + data).split(b"\n") if self.partial else data.split(b"\n")
        if len(self.partial) > _MAX_LINE:  # only the unfinished line counts
            raise ValueError(f"a {self.what} line longer than {_MAX_LINE} bytes")
        return lines


class DashboardSession:
    """One dashboard client: the welcome line, then a reply line to every command line (pipelined
    commands answered in order, whatever their total).

    Parameters
    ----------
    conn : drivers.sim.event_loop.Connection
    ctrl : Controller
    """

    def __init__(self, conn, ctrl) -> None:
        self.conn, self.ctrl = conn, ctrl
        self.lines = _Lines("dashboard")

    def opened(self) -> None:
        self.conn.reply((WELCOME + "\n").encode())

    def feed(self, data: bytes) -> None:
        if self.conn.closing:  # after quit: nothing more is read
            return
        out = []
        for line in self.lines.split(data):
            self.conn.pause()
            text = line.decode("utf-8", "replace")
            reply, close = dashboard_reply(self.ctrl, text)
            _LOG.debug("%s: dashboard %r -> %r", self.conn.peer, text.strip(), reply)
            out.append(reply + "\n")
            if close:
                self.conn.closing = True
                break
        if out:
            self.conn.reply("".join(out).encode())

    def closed(self) -> None:
        pass


class ScriptSession:
    """One script client: every complete ``def name(): ... end`` program it sends is run.

    Lines are looked at once each as they complete: outside a program only a ``def`` line counts,
    inside one the lines are kept until ``end`` at column 0 (the program's size bounded).

    Parameters
    ----------
    conn : drivers.sim.event_loop.Connection
    ctrl : Controller
    """

    def __init__(self, conn, ctrl) -> None:
        self.conn, self.ctrl = conn, ctrl
        self.lines = _Lines("script")
        self.name: str | None = None
        self.body: list[str] = []
        self.size = 0

    def opened(self) -> None:
        pass

    def feed(self, data: bytes) -> None:
        for raw in self.lines.split(data):
            self.conn.pause()
            line = raw.decode("utf-8", "replace").rstrip("\r")
            if self.name is None:
                m = _HEADER.fullmatch(line)
                if m is not None:
                    self.name, self.body, self.size = m.group(1), [line], len(line)
                continue
            self.body.append(line)
            self.size += len(line) + 1
            if self.size > _MAX_SCRIPT:
                raise ValueError(f"a script larger than {_MAX_SCRIPT} bytes")
            if _END.fullmatch(line):
                run_program(self.ctrl, self.name, "\n".join(self.body), self.conn.peer)
                self.name = None
        partial = self.lines.partial
        if self.name is not None and _END.fullmatch(partial.decode("utf-8", "replace").rstrip("\r")):
            # a program's last line need not end in a newline: a client may send "...\nend" and wait
            run_program(self.ctrl, self.name, "\n".join([*self.body, "end"]), self.conn.peer)
            self.name, self.lines.partial = None, b""

    def closed(self) -> None:
        pass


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
