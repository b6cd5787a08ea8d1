"""The parts of Universal Robots' RTDE protocol (version 2) that the emulator speaks.

Every message is big-endian: ``uint16 size`` (including this 3-byte header),
``uint8 type``, then the payload. The types are :class:`MessageType`, named as
UR's RTDE guide names them (``RTDE_REQUEST_PROTOCOL_VERSION`` = ``'V'`` ...).
"""

from __future__ import annotations

import struct
from enum import IntEnum


class MessageType(IntEnum):
    """RTDE package types (the guide's ``RTDE_*`` names; the value is the ASCII letter on the wire)."""

    REQUEST_PROTOCOL_VERSION = ord("V")
    GET_URCONTROL_VERSION = ord("v")
    TEXT_MESSAGE = ord("M")
    DATA_PACKAGE = ord("U")
    CONTROL_PACKAGE_SETUP_OUTPUTS = ord("O")
    CONTROL_PACKAGE_SETUP_INPUTS = ord("I")
    CONTROL_PACKAGE_START = ord("S")
    CONTROL_PACKAGE_PAUSE = ord("P")


# RTDE type name -> struct format of one field
TYPE_FORMATS = {
    "VECTOR6D": "6d",
    "VECTOR3D": "3d",
    "VECTOR6INT32": "6i",
    "VECTOR6UINT32": "6I",
    "DOUBLE": "d",
    "UINT64": "Q",
    "UINT32": "I",
    "INT32": "i",
    "BOOL": "?",
    "UINT8": "B",
}

# The controller's output variables (RTDE guide), name -> type.
OUTPUTS = {
    "timestamp": "DOUBLE",
    "target_q": "VECTOR6D",
    "target_qd": "VECTOR6D",
    "target_qdd": "VECTOR6D",
    "target_current": "VECTOR6D",
    "target_moment": "VECTOR6D",
    "actual_q": "VECTOR6D",
    "actual_qd": "VECTOR6D",
    "actual_current": "VECTOR6D",
    "joint_control_output": "VECTOR6D",
    "actual_TCP_pose": "VECTOR6D",
    "actual_TCP_speed": "VECTOR6D",
    "actual_TCP_force": "VECTOR6D",
    "target_TCP_pose": "VECTOR6D",
    "target_TCP_speed": "VECTOR6D",
    "actual_digital_input_bits": "UINT64",
    "joint_temperatures": "VECTOR6D",
    "actual_execution_time": "DOUBLE",
    "robot_mode": "INT32",
    "joint_mode": "VECTOR6INT32",
    "safety_mode": "INT32",
    "safety_status": "INT32",
    "actual_tool_accelerometer": "VECTOR3D",
    "speed_scaling": "DOUBLE",
    "target_speed_fraction": "DOUBLE",
    "actual_momentum": "DOUBLE",
    "actual_main_voltage": "DOUBLE",
    "actual_robot_voltage": "DOUBLE",
    "actual_robot_current": "DOUBLE",
    "actual_joint_voltage": "VECTOR6D",
    "actual_digital_output_bits": "UINT64",
    "runtime_state": "UINT32",
    "robot_status_bits": "UINT32",
    "safety_status_bits": "UINT32",
    "standard_analog_input0": "DOUBLE",
    "standard_analog_input1": "DOUBLE",
    "standard_analog_output0": "DOUBLE",
    "standard_analog_output1": "DOUBLE",
    "payload": "DOUBLE",
    "payload_cog": "VECTOR3D",
    "payload_inertia": "VECTOR6D",
    "ft_raw_wrench": "VECTOR6D",
    "tcp_offset": "VECTOR6D",
    "speed_scaling_combined": "DOUBLE",
}
for _i in range(48):
    OUTPUTS[f"output_int_register_{_i}"] = "INT32"
    OUTPUTS[f"output_double_register_{_i}"] = "DOUBLE"
    OUTPUTS[f"output_bit_register_{64 + _i}"] = "BOOL"
OUTPUTS["output_bit_registers0_to_31"] = "UINT32"
OUTPUTS["output_bit_registers32_to_63"] = "UINT32"
for _i in range(48):
    OUTPUTS[f"input_int_register_{_i}"] = "INT32"  # the controller echoes its input registers too
    OUTPUTS[f"input_double_register_{_i}"] = "DOUBLE"

# The controller's input variables (RTDE guide), name -> type.
INPUTS = {
    "speed_slider_mask": "UINT32",
    "speed_slider_fraction": "DOUBLE",
    "standard_digital_output_mask": "UINT8",
    "standard_digital_output": "UINT8",
    "configurable_digital_output_mask": "UINT8",
    "configurable_digital_output": "UINT8",
    "tool_digital_output_mask": "UINT8",
    "tool_digital_output": "UINT8",
    "standard_analog_output_mask": "UINT8",
    "standard_analog_output_type": "UINT8",
    "standard_analog_output_0": "DOUBLE",
    "standard_analog_output_1": "DOUBLE",
    "input_bit_registers0_to_31": "UINT32",
    "input_bit_registers32_to_63": "UINT32",
    "external_force_torque": "VECTOR6D",
}
for _i in range(48):
    INPUTS[f"input_int_register_{_i}"] = "INT32"
    INPUTS[f"input_double_register_{_i}"] = "DOUBLE"
    INPUTS[f"input_bit_register_{64 + _i}"] = "BOOL"


def pack(kind: int, payload: bytes = b"") -> bytes:
    """One message: header (size, type) + payload.

    Parameters
    ----------
    kind : int or MessageType
    payload : bytes

    Returns
    -------
    bytes
    """
    return struct.pack(">HB", 3 + len(payload), kind) + payload


def unpack_header(buf) -> tuple[int, int]:
    """A message's size (header included) and type, from its first three bytes.

    Parameters
    ----------
    buf : bytes or bytearray
        At least 3 bytes.

    Returns
    -------
    (int, int)

    Raises
    ------
    ValueError
        A size under 3 (the header's own).
    """
    size, kind = struct.unpack_from(">HB", buf)
    if size < 3:
        raise ValueError(f"RTDE message with impossible size {size}")
    return size, kind


def read_message(sock) -> tuple[int, bytes] | None:
    """Read one whole message; ``None`` when the peer closed the connection.

    Parameters
    ----------
    sock : socket.socket

    Returns
    -------
    (int, bytes) or None
    """
    head = _read_exact(sock, 3)
    if head is None:
        return None
    size, kind = unpack_header(head)
    body = _read_exact(sock, size - 3)
    if body is None:
        return None
    return kind, body


def _read_exact(sock, n: int) -> bytes | None:
    buf = b""
    while len(buf) < n:
        chunk = sock.recv(n - len(buf))
        if not chunk:
            return None
        buf += chunk
    return buf


def field_bytes(rtde_type: str, value) -> bytes:
    """One field of a data package, big-endian, as the RTDE type names it (``VECTOR6D`` ...).

    Parameters
    ----------
    rtde_type : str
        ``"VECTOR6D"``, ``"DOUBLE"``, ...
    value : float, int, bool or sequence

    Returns
    -------
    bytes
    """
    fmt = TYPE_FORMATS[rtde_type]
    if fmt[0].isdigit():
        return struct.pack(">" + fmt, *value)
    return struct.pack(">" + fmt, value)


def fields_size(types: list[str]) -> int:
    """Bytes of one data package's fields of these RTDE types."""
    return struct.calcsize(">" + "".join(TYPE_FORMATS[t] for t in types))


def unpack_fields(types: list[str], payload: bytes) -> list:
    """The fields of a data package's payload (after the recipe id), as the RTDE types name them.

    Parameters
    ----------
    types : list of str
    payload : bytes

    Returns
    -------
    list
        Scalars, or lists for vector types.

    Raises
    ------
    ValueError
        When the payload is shorter or longer than the types say.
    """
    fmt = ">" + "".join(TYPE_FORMATS[t] for t in types)
    size = struct.calcsize(fmt)
    if len(payload) != size:
        raise ValueError(f"a data package of {len(payload)} bytes for a recipe of {size} ({','.join(types)})")
    flat = list(struct.unpack(fmt, payload))
    out, i = [], 0
    for t in types:
        f = TYPE_FORMATS[t]
        n = int(f[0]) if f[0].isdigit() else 1
        out.append(flat[i] if n == 1 else flat[i : i + n])
        i += n
    return out
