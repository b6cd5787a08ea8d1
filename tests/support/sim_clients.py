"""A plain dashboard client for the simulator's tests (what ur_rtde's ``DashboardClient`` does:
read the welcome line, send one command line, read one reply line)."""

from __future__ import annotations

import socket


def ask_dashboard(host: str, command: str, timeout: float = 5.0) -> str:
    """The dashboard server's reply to one command, on a connection of its own."""
    with socket.create_connection((host, 29999), timeout=timeout) as s:
        f = s.makefile("rw")
        f.readline()
        f.write(command + "\n")
        f.flush()
        return f.readline().strip()
