"""One thread serves every connection of the simulated controller, on ``selectors`` (epoll on Linux).

Each accepted socket is a :class:`Connection` (its peer, its unsent bytes, the one lock its writers
take) with a session: an object whose ``feed(data)`` parses what arrives, once, and answers through
:meth:`Connection.reply` (see :mod:`drivers.sim.ports` and :mod:`drivers.sim.rtde_service`). No
write ever blocks the loop: what the socket does not take waits in the connection's buffer and goes
out when the socket is writable; a client that sends commands without reading their answers is not
read from until it has read them (TCP's own flow control, as a blocking server gives), and one over
:data:`MAX_PENDING` behind, or one that reads none of its answers for :data:`STALL_TIMEOUT`, is
dropped. A finished connection is unregistered and forgotten at once.

The session protocol::

    opened()      # after accept (the dashboard's welcome line)
    feed(data)    # bytes as they come; raises ValueError for a bad client message
    closed()      # once, however the connection ended
"""

from __future__ import annotations

import contextlib
import logging
import selectors
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

__all__ = ["Connection", "EventLoop", "MAX_PENDING", "STALL_TIMEOUT"]

_LOG = logging.getLogger("framekin.sim")
# Bytes of answers a client may leave unread before it is dropped: reading stops at _READ_PAUSE,
# and one _RECV read of one-byte dashboard commands adds at most ~110 KB of answers, so a client
# the flow control holds never comes near it; it guards against a session that answers without
# reading.
MAX_PENDING = 1 << 22
_READ_PAUSE = 1 << 18  # unsent answers beyond which a client's next commands wait
_ACCEPTS_PER_EVENT = 64  # a connect storm on one port leaves the others served
_RETRY_ACCEPT = 0.5  # s: a listener paused when the process is out of descriptors
_RECV = 4096  # bytes read a turn: a flood of commands is served in slices, the clock between them
STALL_TIMEOUT = 10.0  # s: a client whose answers wait this long without a byte read is dropped


class Connection:
    """One accepted socket: the peer, the bytes not yet sent, and the lock its writers take (the
    loop's replies and the clock thread's data packages never interleave on the wire).

    Parameters
    ----------
    sock : socket.socket
        Non-blocking.
    peer : str
    port : int
        The controller port it came in on.
    loop : EventLoop
        The loop serving it (its sessions pause for the clock through it).
    """

    def __init__(self, sock: socket.socket, peer: str, port: int, loop: EventLoop) -> None:
        self.sock, self.peer, self.port, self.loop = sock, peer, port, loop
        self.lock = threading.Lock()
        self.pending = b""
        self.closing = False  # close once the pending bytes are sent (the dashboard's quit)
        self.session: Any = None
        self.events = 0  # what the selector watches for
        self.stuck_since: float | None = None  # since when unsent bytes have not moved

    def reply(self, data: bytes) -> None:
        """Send ``data`` after whatever is still unsent, without blocking (the rest waits).

        Parameters
        ----------
        data : bytes

        Raises
        ------
        OSError
            The client is more than :data:`MAX_PENDING` bytes behind.
        """
        with self.lock:
            buf = self.pending + data if self.pending else data
            self.pending = buf[self._write(buf) :]
            if len(self.pending) > MAX_PENDING:
                raise OSError(f"{self.peer}: does not read its answers ({len(self.pending)} bytes behind)")

    def push(self, data: bytes) -> bool:
        """A data package, without blocking; False where the client is behind (the package is skipped).

        Parameters
        ----------
        data : bytes

        Returns
        -------
        bool
        """
        with self.lock:
            if self.sock.fileno() < 0:  # the loop closed it after the clock thread took its list
                return False
            if self.pending:
                self.pending = self.pending[self._write(self.pending) :]
                if self.pending:
                    return False
            n = self._write(data)
            if n < len(data):
                self.pending = data[n:]
            return True

    def flush(self) -> None:
        """Send what the socket takes of the unsent bytes."""
        with self.lock:
            if self.pending:
                self.pending = self.pending[self._write(self.pending) :]

    def _write(self, data: bytes) -> int:
        try:
            n = self.sock.send(data)
        except BlockingIOError:
            n = 0
        if n == len(data):
            self.stuck_since = None
        elif n or self.stuck_since is None:  # bytes left over: the wait starts (again) now
            self.stuck_since = time.monotonic()
        return n

    def pause(self) -> None:
        """Between two commands of one read: let the clock thread run where it is due."""
        self.loop.pause_if_due()

    def shutdown(self) -> None:
        """End the connection from any thread: the loop sees the end and releases it."""
        with contextlib.suppress(OSError):
            self.sock.shutdown(socket.SHUT_RDWR)


class EventLoop:
    """The accept, read and write loop of every port (one thread; :meth:`run` is its target).

    Parameters
    ----------
    stop : threading.Event
        Set to end :meth:`run`; it then closes every connection.
    """

    def __init__(self, stop: threading.Event) -> None:
        self.stop = stop
        self.selector = selectors.DefaultSelector()
        self.open: set[Connection] = set()
        self.accepted = 0
        self._listeners: dict[socket.socket, Callable[[Connection], Any]] = {}
        self._paused: dict[socket.socket, float] = {}  # listener -> when to accept again
        # The clock thread's handshake: when it next wants to run, and a count of its ticks. Python
        # locks are not fair, so a loop that answers a flood of commands under the controller's
        # lock could re-take it (and the interpreter's) tick after tick; it pauses instead.
        self.clock_due = float("inf")
        self.ticks = 0
        self.stall_timeout = STALL_TIMEOUT
        self._behind: set[Connection] = set()  # connections whose answers wait for the socket
        self._next_scan = 0.0

    def listen(self, sock: socket.socket, make_session: Callable[[Connection], Any]) -> None:
        """Serve a listening socket: each connection gets ``make_session(connection)``.

        Parameters
        ----------
        sock : socket.socket
        make_session : callable
        """
        sock.setblocking(False)
        self._listeners[sock] = make_session
        self.selector.register(sock, selectors.EVENT_READ, None)

    def run(self) -> None:
        """Serve until ``stop`` is set, then close every connection."""
        try:
            while not self.stop.is_set():
                for key, mask in self.selector.select(timeout=0.2):
                    if key.data is None:
                        self._accept(key.fileobj)  # type: ignore[arg-type]
                    else:
                        self._serve(key.data, mask)
                    self.pause_if_due()
                if self._paused:
                    self._resume_listeners()
                if self._behind and time.monotonic() >= self._next_scan:
                    self._drop_stalled()
        finally:
            for conn in list(self.open):
                self._close(conn)
            self.selector.close()

    def pause_if_due(self) -> None:
        """Where the clock thread is due, pause until it has stepped and sent its packages (at most
        2 ms); sessions call it between the commands of one read, the loop between events."""
        if time.monotonic() < self.clock_due:
            return
        seen, end = self.ticks, time.monotonic() + 0.002
        while self.ticks == seen and time.monotonic() < end:
            time.sleep(0.00005)

    # ------------------------------------------------------------ accept
    def _accept(self, listener: socket.socket) -> None:
        make_session = self._listeners[listener]
        port = listener.getsockname()[1]
        for _ in range(_ACCEPTS_PER_EVENT):
            try:
                sock, addr = listener.accept()
            except BlockingIOError:
                return
            except OSError as exc:  # out of descriptors: stop watching this port for a moment
                _LOG.warning("port %d: cannot accept a connection (%s); retrying in %g s", port, exc, _RETRY_ACCEPT)
                self.selector.unregister(listener)
                self._paused[listener] = time.monotonic() + _RETRY_ACCEPT
                return
            self.accepted += 1
            _LOG.debug("port %d: connection %d accepted", port, self.accepted)
            sock.setblocking(False)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            conn = Connection(sock, f"{addr[0]}:{addr[1]}", port, self)
            self.open.add(conn)
            conn.session = make_session(conn)
            conn.events = selectors.EVENT_READ
            self.selector.register(sock, conn.events, conn)
            self._guarded(conn, conn.session.opened)

    def _resume_listeners(self) -> None:
        now = time.monotonic()
        for listener, when in list(self._paused.items()):
            if now >= when:
                del self._paused[listener]
                self.selector.register(listener, selectors.EVENT_READ, None)

    def _drop_stalled(self) -> None:
        """End the connections that have read none of their answers for ``stall_timeout`` (a
        blocking server's send timeout): each holds up to a few hundred KiB here."""
        now = time.monotonic()
        self._next_scan = now + min(1.0, self.stall_timeout / 4)
        for conn in list(self._behind):
            since = conn.stuck_since
            if since is not None and now - since > self.stall_timeout:
                _LOG.info("%s: closed, read none of its answers for %g s", conn.peer, self.stall_timeout)
                self._close(conn)

    # ------------------------------------------------------------ serve
    def _serve(self, conn: Connection, mask: int) -> None:
        if mask & selectors.EVENT_WRITE:
            self._guarded(conn, conn.flush)
        if mask & selectors.EVENT_READ and conn in self.open:
            try:
                data = conn.sock.recv(_RECV)
            except BlockingIOError:
                return
            except OSError as exc:
                _LOG.debug("%s: connection ended (%s)", conn.peer, exc)
                self._close(conn)
                return
            if not data:
                self._close(conn)
                return
            self._guarded(conn, conn.session.feed, data)
        if conn in self.open:
            self._watch(conn)

    def _guarded(self, conn: Connection, call: Callable, *args: Any) -> None:
        """Run a session's step; whatever the client did wrong ends only its connection."""
        try:
            call(*args)
        except OSError as exc:
            _LOG.debug("%s: connection ended (%s)", conn.peer, exc)
            self._close(conn)
        except Exception as exc:  # noqa: BLE001 - a malformed client message: one line, this client only
            _LOG.warning("%s: closed, bad client message (%s: %s)", conn.peer, type(exc).__name__, exc)
            self._close(conn)

    def _watch(self, conn: Connection) -> None:
        """Watch for what the connection needs: reading while its answers keep up, writing while
        bytes wait; a closing connection ends once they are out."""
        pending = len(conn.pending)
        if conn.closing and not pending:
            self._close(conn)
            return
        want = selectors.EVENT_WRITE if pending else 0
        if not conn.closing and pending < _READ_PAUSE:
            want |= selectors.EVENT_READ
        if want != conn.events:
            conn.events = want
            self.selector.modify(conn.sock, want, conn)
            if pending:
                self._behind.add(conn)
            else:
                self._behind.discard(conn)

    def _close(self, conn: Connection) -> None:
        if conn not in self.open:
            return
        self.open.discard(conn)
        self._behind.discard(conn)
        with contextlib.suppress(KeyError, ValueError):
            self.selector.unregister(conn.sock)
        try:
            conn.session.closed()
        except Exception:  # noqa: BLE001 - releasing one client must not stop the loop
            _LOG.exception("%s: releasing the connection failed", conn.peer)
        with conn.lock:  # the clock thread may be writing a package to it
            conn.sock.close()
