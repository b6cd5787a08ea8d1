"""The driver's own RTDE handshake, with one deadline for the whole exchange.

Before ur_rtde is handed a host, the driver asks for protocol version 2 and the
controller version itself. A per-``recv`` timeout would never fire on a server that
trickles one byte a second, so every read here counts against one total deadline; a
refused protocol version, a malformed header or an unexpected reply is named.
"""

from __future__ import annotations

import socket
import struct
import time

from drivers import rtde_protocol as rp
from drivers.errors import DriverConnectionError
from drivers.rtde_protocol import MessageType as MT

__all__ = ["probe", "RTDE_PORT"]

RTDE_PORT = 30004


def _recv_exact(sock: socket.socket, n: int, deadline: float, where: str, step: str, timeout: float) -> bytes:
    buf = b""
    while len(buf) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise DriverConnectionError(
                f"{where} did not answer the RTDE handshake ({step}) within {timeout:g} s: "
                "is it a UR controller, and is it responsive?"
            )
        sock.settimeout(left)
        try:
            chunk = sock.recv(n - len(buf))
        except TimeoutError:
            continue  # the loop re-checks the total deadline
        if not chunk:
            raise DriverConnectionError(f"{where} closed the connection during the RTDE handshake ({step})")
        buf += chunk
    return buf


def _reply(sock: socket.socket, want: MT, deadline: float, where: str, timeout: float) -> bytes:
    """The body of the next reply of type ``want`` (text messages in between are skipped)."""
    step = want.name.lower().replace("_", " ")
    for _ in range(16):
        size, kind = struct.unpack(">HB", _recv_exact(sock, 3, deadline, where, step, timeout))
        if size < 3:
            raise DriverConnectionError(f"{where} sent a malformed RTDE message (size {size} < 3) during {step}")
        body = _recv_exact(sock, size - 3, deadline, where, step, timeout)
        if kind == MT.TEXT_MESSAGE:
            continue
        if kind != want:
            raise DriverConnectionError(
                f"{where} answered {step} with an unexpected RTDE message type {kind} "
                f"({bytes([kind])!r}): not an RTDE server, or a confused one"
            )
        return body
    raise DriverConnectionError(f"{where} sent nothing but text messages during {step}")


def probe(host: str, port: int = RTDE_PORT, timeout: float = 2.0) -> tuple[int, int, int, int]:
    """Check that an RTDE server answers at ``host:port``; returns its controller version.

    Parameters
    ----------
    host : str
    port : int
    timeout : float
        Seconds for the whole exchange (connect, protocol version, controller version).

    Raises
    ------
    DriverConnectionError
        Nothing listening, no answer in time, a refused protocol version, or a malformed reply.
    """
    where = f"{host}:{port}"
    deadline = time.monotonic() + timeout
    try:
        s = socket.create_connection((host, port), timeout=timeout)
    except ConnectionRefusedError:
        raise DriverConnectionError(
            f"nothing is listening at {where} (connection refused): check that the robot "
            "is on, the IP address is right and RTDE is enabled"
        ) from None
    except TimeoutError:
        raise DriverConnectionError(
            f"no answer from {where} within {timeout} s: check the IP address and the network route to the robot"
        ) from None
    except OSError as exc:
        raise DriverConnectionError(f"cannot reach {where}: {exc.strerror or exc}") from None
    try:
        s.sendall(rp.pack(MT.REQUEST_PROTOCOL_VERSION, struct.pack(">H", 2)))
        body = _reply(s, MT.REQUEST_PROTOCOL_VERSION, deadline, where, timeout)
        if len(body) != 1 or body[0] != 1:
            raise DriverConnectionError(f"{where} refused RTDE protocol version 2 (reply {body!r})")
        s.sendall(rp.pack(MT.GET_URCONTROL_VERSION))
        body = _reply(s, MT.GET_URCONTROL_VERSION, deadline, where, timeout)
        if len(body) != 16:
            raise DriverConnectionError(f"{where} sent a malformed controller version ({len(body)} bytes, expected 16)")
        return struct.unpack(">IIII", body)
    except DriverConnectionError:
        raise
    except OSError as exc:
        raise DriverConnectionError(f"RTDE handshake with {where} failed: {exc}") from None
    finally:
        s.close()
