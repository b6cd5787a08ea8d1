"""The dashboard server (port 29999) of the simulated controller: one command per line, one reply line.

The replies are the ones UR's dashboard server gives (and ur_rtde's ``DashboardClient`` parses):
``"Robotmode: RUNNING"``, ``"Safetystatus: PROTECTIVE_STOP"``, ``"Program running: true"``,
``"Protective stop releasing"`` ...; a command it does not know is answered
``could not understand: '<command>'``, as the real server does.
"""

from __future__ import annotations

from drivers.sim.controller import IDLE, NORMAL, POWER_OFF, PROTECTIVE_STOP, RUNNING

__all__ = ["WELCOME", "dashboard_reply", "POLYSCOPE_VERSION"]

WELCOME = "Connected: Universal Robots Dashboard Server"
POLYSCOPE_VERSION = "URSoftware 5.15.0.0 (framekin sim)"
_MODES = {POWER_OFF: "POWER_OFF", 4: "POWER_ON", IDLE: "IDLE", RUNNING: "RUNNING"}
_SAFETY = {NORMAL: "NORMAL", PROTECTIVE_STOP: "PROTECTIVE_STOP"}


# The queries' answers, each computed only when asked (a client may pipeline thousands).
_QUERIES = {
    "polyscopeversion": lambda c, v: v,
    "robotmode": lambda c, v: f"Robotmode: {_MODES.get(c.robot_mode, c.robot_mode)}",
    "safetymode": lambda c, v: f"Safetymode: {_SAFETY.get(c.safety_mode, c.safety_mode)}",
    "safetystatus": lambda c, v: f"Safetystatus: {_SAFETY.get(c.safety_mode, c.safety_mode)}",
    "running": lambda c, v: f"Program running: {'true' if c.program_running else 'false'}",
    "programstate": lambda c, v: f"{'PLAYING' if c.program_running else 'STOPPED'} {c.program_name}",
    "is in remote control": lambda c, v: "true",
    "get serial number": lambda c, v: f"20235500{sum(map(ord, c.robot.model_name)):04d}",
    "get robot model": lambda c, v: c.robot.model_name.upper().rstrip("E"),
    "get loaded program": lambda c, v: f"Loaded program: {c.program_name}",
    "isprogramsaved": lambda c, v: f"true {c.program_name}",
    "close popup": lambda c, v: "closing popup",
    "close safety popup": lambda c, v: "closing safety popup",
    "restart safety": lambda c, v: "Restarting safety",
    "get operational mode": lambda c, v: "NONE",
    "clear operational mode": lambda c, v: (
        "No longer controlling the operational mode. Current operational mode: 'AUTOMATIC'."
    ),
    "version": lambda c, v: v,
}


def dashboard_reply(ctrl, line: str, version: str = POLYSCOPE_VERSION) -> tuple[str, bool]:
    """The server's answer to one command line, and whether it closes the connection.

    Parameters
    ----------
    ctrl : drivers.sim.controller.Controller
    line : str
        The command without its newline.
    version : str
        What ``PolyscopeVersion`` answers.

    Returns
    -------
    (str, bool)
    """
    cmd = line.strip()
    low = cmd.lower()
    with ctrl.lock:
        query = _QUERIES.get(low)
        if query is not None:
            return query(ctrl, version), False
        if low == "power on":
            ctrl.power_on()
            return "Powering on", False
        if low == "power off":
            ctrl.power_off()
            return "Powering off", False
        if low == "brake release":
            ctrl.brake_release()
            return "Brake releasing", False
        if low == "unlock protective stop":
            return ctrl.unlock_protective_stop(), False
        if low == "stop":
            ctrl.stop_program("dashboard stop")
            return "Stopped", False
        if low == "pause":
            return ("Pausing program", False) if ctrl.program_running else ("Failed to execute: pause", False)
        if low == "play":
            return ("Starting program", False) if ctrl.program_running else ("Failed to execute: play", False)
        if low == "quit":
            return "Disconnected", True
        if low == "shutdown":
            return "Shutting down", True
        if low.startswith("popup "):
            return "showing popup", False
        if low.startswith("addtolog "):
            return "Added log message", False
        if low.startswith("load "):
            return f"File not found: {cmd[5:]}", False
        if low.startswith("setuserrole "):
            return "Setting user role: " + cmd.split(None, 1)[1], False
        if low == "generate flight report":
            return "Flight Report generated with id: 0", False
    return f"could not understand: '{cmd}'", False
