"""The simulated controller's RTDE server (port 30004): recipes, input packages, and the stream.

Each connection is an :class:`RtdeClient` session of the simulator's event loop, which parses the
messages its client sends (protocol version, recipes, start and pause, input packages) as they
arrive. The data packages of every streaming client are sent by the controller's clock thread
right after it steps (:meth:`RtdeService._send_due`): one snapshot of the controller per tick, one
package per distinct recipe, written to each client without blocking (a client that stops reading
misses packages; it never holds up the others). So the package period stays the controller's
whatever the number of clients, and a package always carries the newest controller time.
"""

from __future__ import annotations

import logging
import struct
import threading
import time
from typing import Any

from drivers import rtde_protocol as rp
from drivers.rtde_protocol import MessageType as MT
from drivers.sim.event_loop import Connection

__all__ = ["RtdeClient", "RtdeService"]

_LOG = logging.getLogger("framekin.sim")


class RtdeClient:
    """One RTDE connection: its recipes, its stream's schedule, and the messages it sends, framed
    as they arrive (a message is at most 65,535 bytes: its size field's range).

    Parameters
    ----------
    conn : Connection
    service : RtdeService
        Who handles its messages.
    """

    def __init__(self, conn: Connection, service: RtdeService) -> None:
        self.conn, self.peer, self.service = conn, conn.peer, service
        self.buf = bytearray()
        self.recipe: list[str] = []
        self.inputs: dict[int, tuple[list[str], list[str]]] = {}
        self.period = 1 / 125.0
        self.streaming = False
        self.next_t = 0.0
        self.sent = 0
        self.skipped = 0

    def opened(self) -> None:
        self.service._clients.add(self)

    def feed(self, data: bytes) -> None:
        buf = self.buf
        buf += data
        while len(buf) >= 3:
            size, kind = rp.unpack_header(buf)
            if len(buf) < size:
                return
            body = bytes(buf[3:size])
            del buf[:size]
            self.conn.pause()
            if not self.service.silent:
                self.service._handle(self, kind, body)

    def closed(self) -> None:
        self.streaming = False
        self.service._release(self)


class RtdeService:
    """The RTDE half of :class:`~drivers.sim.simulator.RTDESimulator` (a mixin: the simulator holds
    the controller, the faults and the stop event)."""

    controller: Any
    silent: bool
    max_frequency: float
    controller_version: tuple
    drop_after: int | None
    stall_after: int | None
    malformed_after: int | None
    trajectory: Any
    demo: bool
    time_scale: float
    packages_sent: int
    _stop: threading.Event
    _t0: float
    _log: Any
    _owners: dict
    _warned: set
    _clients: set[RtdeClient]
    _plans: dict[tuple, tuple[struct.Struct, list]]  # recipe -> how its packages are packed

    def _values(self, t: float) -> dict:  # the simulator's
        raise NotImplementedError

    def _release(self, client: RtdeClient) -> None:
        """A connection ended: its input fields are free again; a control client gone stops the
        program and the arm, as the controller's RTDE watchdog does."""
        self._clients.discard(client)
        owned = [n for n, c in self._owners.items() if c is client]
        for name in owned:
            del self._owners[name]
        if "input_int_register_0" in owned or "input_int_register_24" in owned:
            ctrl = self.controller
            with ctrl.lock:
                if ctrl.program_running:
                    _LOG.info("%s: the control client disconnected: the program stops, the arm too", client.peer)
                    ctrl.stop_motion(10.0)
                    ctrl.stop_program("its control client disconnected")

    def _handle(self, client: RtdeClient, kind: int, body: bytes) -> None:
        if kind == MT.DATA_PACKAGE:
            self._apply_input(client.inputs, body, client.peer)
        elif kind == MT.REQUEST_PROTOCOL_VERSION:
            client.conn.reply(rp.pack(MT.REQUEST_PROTOCOL_VERSION, b"\x01"))
        elif kind == MT.GET_URCONTROL_VERSION:
            client.conn.reply(rp.pack(MT.GET_URCONTROL_VERSION, struct.pack(">IIII", *self.controller_version)))
        elif kind == MT.CONTROL_PACKAGE_SETUP_OUTPUTS:
            if len(body) < 8:
                raise ValueError(f"output setup of {len(body)} bytes, expected a frequency and names")
            freq = struct.unpack(">d", body[:8])[0]
            recipe = [n for n in body[8:].decode().split(",") if n]
            if not (0 < freq <= self.max_frequency):  # the controller refuses such a recipe
                _LOG.info("%s: refused output frequency %g Hz (1..%g)", client.peer, freq, self.max_frequency)
                client.recipe = []
                client.conn.reply(rp.pack(MT.CONTROL_PACKAGE_SETUP_OUTPUTS, b"\x00"))
                return
            client.recipe, client.period = recipe, 1.0 / freq
            types = [rp.OUTPUTS.get(n, "NOT_FOUND") for n in recipe]
            _LOG.debug("%s: RTDE outputs at %g Hz: %s", client.peer, freq, ", ".join(recipe))
            client.conn.reply(rp.pack(MT.CONTROL_PACKAGE_SETUP_OUTPUTS, b"\x01" + ",".join(types).encode()))
        elif kind == MT.CONTROL_PACKAGE_SETUP_INPUTS:
            client.conn.reply(rp.pack(MT.CONTROL_PACKAGE_SETUP_INPUTS, self._input_setup(client, body)))
        elif kind == MT.CONTROL_PACKAGE_START:
            ok = bool(client.recipe) and all(n in rp.OUTPUTS for n in client.recipe)
            client.conn.reply(rp.pack(MT.CONTROL_PACKAGE_START, b"\x01" if ok or client.inputs else b"\x00"))
            client.next_t = time.monotonic()
            client.streaming = ok  # after the reply: the first package follows it on the wire
        elif kind == MT.CONTROL_PACKAGE_PAUSE:
            client.streaming = False
            client.conn.reply(rp.pack(MT.CONTROL_PACKAGE_PAUSE, b"\x01"))

    # ------------------------------------------------------------ the stream
    def _send_due(self, now: float) -> None:
        """Send every package due by ``now`` (wall clock): one controller snapshot, one package per recipe."""
        due = [c for c in list(self._clients) if c.streaming and c.next_t <= now]
        if not due:
            return
        t_pkg = self.controller.t
        if self.trajectory is not None or self.demo:
            t_pkg = (now - self._t0) * self.time_scale
        vals = self._values(t_pkg)
        t_pkg = vals["timestamp"]
        built: dict[tuple, bytes] = {}
        for c in due:
            c.next_t += c.period
            if c.next_t <= now:  # fell behind (a paused process): resume on the clock, no burst
                c.next_t = now + c.period
            try:
                self._send_one(c, vals, t_pkg, built)
            except OSError as exc:
                _LOG.info("%s: RTDE stream ended (%s)", c.peer, exc)
                self._drop(c)

    def _send_one(self, c: RtdeClient, vals: dict, t_pkg: float, built: dict) -> None:
        if self.drop_after is not None and c.sent >= self.drop_after:
            self._drop(c)
            return
        if self.stall_after is not None and c.sent >= self.stall_after:
            c.streaming = False  # keep the socket open, send nothing more
            return
        if self.malformed_after is not None and c.sent == self.malformed_after:
            c.conn.push(struct.pack(">HB", 3 + 5, MT.DATA_PACKAGE) + b"\x01\xff\xff\xff\xff")
            c.sent += 1
            return
        key = tuple(c.recipe)
        data = built.get(key)
        if data is None:
            data = built[key] = self._package(c.recipe, vals)
        if self._log is not None:  # before sending: a kill between the two then never hides a sent one
            self._log.write(f"{t_pkg!r}\n")
            self._log.flush()
        if c.conn.push(data):
            c.sent += 1
            self.packages_sent += 1
        else:
            c.skipped += 1

    @staticmethod
    def _drop(c: RtdeClient) -> None:
        c.streaming = False
        c.conn.shutdown()  # the event loop sees the end and releases it

    # ------------------------------------------------------------ inputs
    def _input_setup(self, client: RtdeClient, body: bytes) -> bytes:
        """An input recipe: its id and types, ``IN_USE`` where another client's recipe holds a field."""
        names = [n for n in body.decode().split(",") if n]
        types = [rp.INPUTS.get(n, "NOT_FOUND") for n in names]
        for i, n in enumerate(names):
            owner = self._owners.get(n)
            if owner is not None and owner is not client:
                types[i] = "IN_USE"
        inputs = client.inputs
        rid = len(inputs) + 1
        if all(t not in ("IN_USE", "NOT_FOUND") for t in types):
            inputs[rid] = (names, types)
            for n in names:
                self._owners[n] = client
        else:
            inputs[rid] = ([], [])  # refused: its packages are ignored, as the controller does
            bad = [f"{n} ({t})" for n, t in zip(names, types, strict=True) if t in ("IN_USE", "NOT_FOUND")]
            _LOG.info("input recipe %d refused: %s", rid, ", ".join(bad))
        return bytes([rid]) + ",".join(types).encode()

    def _apply_input(self, inputs: dict, body: bytes, peer: str) -> None:
        if not body:
            raise ValueError("an empty data package")
        names, types = inputs.get(body[0], (None, None))
        if names is None:
            raise ValueError(f"a data package for recipe {body[0]}, which was never set up")
        if not names:
            return
        size = rp.fields_size(types)
        if len(body) - 1 != size:
            key = (peer, body[0])
            if key not in self._warned:
                self._warned.add(key)
                _LOG.info(
                    "%s: a package of %d bytes for input recipe %d of %d bytes: %s",
                    peer,
                    len(body) - 1,
                    body[0],
                    size,
                    "its recipe's fields are read, the rest ignored" if len(body) - 1 > size else "ignored",
                )
            if len(body) - 1 < size:
                return
        fields = rp.unpack_fields(types, body[1 : 1 + size])
        self.controller.apply_inputs(dict(zip(names, fields, strict=True)))

    def _package(self, recipe: list[str], vals: dict) -> bytes:
        """One data package of ``recipe`` from the snapshot ``vals`` (registers read from the
        controller; a variable the simulation does not model is zero)."""
        key = tuple(recipe)
        plan = self._plans.get(key)
        if plan is None:
            plan = self._plans[key] = self._plan(recipe, vals)
        fmt, fields = plan
        flat: list = []
        ctrl = self.controller
        for name, n, source in fields:
            if source == "vals":
                v = vals[name]
                if n == 1:
                    flat.append(v)
                else:
                    flat.extend(v.tolist() if hasattr(v, "tolist") else v)
            elif source == "register":
                flat.append(ctrl.register(name))
            else:
                flat.extend(source)
        return rp.pack(MT.DATA_PACKAGE, b"\x01" + fmt.pack(*flat))

    def _plan(self, recipe: list[str], vals: dict) -> tuple[struct.Struct, list]:
        """How to fill a recipe's package: one struct for all its fields, and per field where its
        value comes from (the snapshot, a register, or zeros), decided once per recipe."""
        fmts: list[str] = []
        fields: list[tuple[str, int, Any]] = []
        for name in recipe:
            typ = rp.OUTPUTS[name]
            f = rp.TYPE_FORMATS[typ]
            n = int(f[0]) if f[0].isdigit() else 1
            fmts.append(f)
            if name in vals:
                fields.append((name, n, "vals"))
            elif self.controller.register(name) is not None:
                fields.append((name, n, "register"))
            else:  # a variable the simulation does not model: zero
                fields.append((name, n, [False] if typ == "BOOL" else [0] * n))
        return struct.Struct(">" + "".join(fmts)), fields
