"""CDR (ROS 2 wire format) of the windowed scbw_msgs messages, encoded and decoded with numpy.

A window message is `std_msgs/Header header; uint64 first_step; [float64 dt;]` followed by
one or more sequences of fixed-size samples made only of 8-byte-aligned fields. Building
hundreds of nested rclpy message objects per window would cost milliseconds; here a window
is one numpy structured array written out in a single copy. The bytes are exactly those
rclpy's serialize_message produces for the same message (tests/test_cdr.py checks every
type), so any ROS 2 tool, rosbag2 and Foxglove read them with the scbw_msgs definitions.

Plain CDR, little endian (encapsulation 00 01 00 00); alignment is relative to the end of
the 4-byte encapsulation header.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

ENCAPSULATION = b"\x00\x01\x00\x00"

F8 = "<f8"
JOINTS = [("ankle", F8), ("knee", F8), ("hip", F8)]
CONTACT = [("horizontal", F8), ("vertical", F8)]
LEG = [("angle", JOINTS), ("velocity", JOINTS), ("contact", F8), ("heel", CONTACT), ("toe", CONTACT)]
MUSCLES = ("ip", "gm", "bfs", "va", "ta", "so", "rf", "bfl", "gc")
MUSCLE_SET = [(m, F8) for m in MUSCLES]
PULSE_SET = [("u1", F8), ("u2", F8), ("u3", F8), ("u4", F8), ("u5", F8), ("voluntary", F8)]

BODY_SAMPLE = np.dtype([("step", "<u8"), ("sec", "<i4"), ("nanosec", "<u4"),
                        ("hip_x", F8), ("hip_z", F8), ("hip_x_velocity", F8), ("hip_z_velocity", F8),
                        ("trunk_pitch", F8), ("trunk_pitch_rate", F8), ("right", LEG), ("left", LEG)])
MUSCLE_SAMPLE = np.dtype([("step", "<u8"), ("right", MUSCLE_SET), ("left", MUSCLE_SET)])
SPINAL_SAMPLE = np.dtype([("step", "<u8"), ("right", PULSE_SET), ("left", PULSE_SET)])


@dataclass(frozen=True)
class WindowType:
    """Layout of one windowed message type: name, whether it carries dt, and its sequences."""

    name: str                      # ROS type, e.g. "scbw_msgs/msg/BodyState"
    has_dt: bool                   # float64 dt and bool last_window follow first_step
    sequences: tuple[tuple[str, np.dtype], ...]


BODY_STATE = WindowType("scbw_msgs/msg/BodyState", True, (("samples", BODY_SAMPLE),))
MUSCLE_COMMAND = WindowType("scbw_msgs/msg/MuscleCommand", False, (("samples", MUSCLE_SAMPLE),))
MUSCLE_STATE = WindowType("scbw_msgs/msg/MuscleState", False, (("activation", MUSCLE_SAMPLE),
                                                                 ("force", MUSCLE_SAMPLE)))
SPINAL_STATE = WindowType("scbw_msgs/msg/SpinalState", False, (("samples", SPINAL_SAMPLE),))


class CdrError(ValueError):
    """Bytes that are not a well-formed message of the expected type."""


def _pad(n: int, align: int) -> int:
    return (-n) % align


def stamp(ns: int) -> tuple[int, int]:
    """(sec, nanosec) of a non-negative time in integer nanoseconds."""
    return ns // 1_000_000_000, ns % 1_000_000_000


def encode(kind: WindowType, stamp_ns: int, first_step: int, arrays: dict, dt: float = 0.0,
           frame_id: str = "", last_window: bool = False) -> bytes:
    """CDR bytes of a window message; arrays[name] is a structured array of the sequence's dtype."""
    sec, nsec = stamp(stamp_ns)
    fid = frame_id.encode() + b"\x00"
    parts = [struct.pack("<iII", sec, nsec, len(fid)), fid]
    pos = 12 + len(fid)
    pad = _pad(pos, 8)
    parts.append(b"\x00" * pad)
    pos += pad
    parts.append(struct.pack("<Q", first_step))
    pos += 8
    if kind.has_dt:
        parts.append(struct.pack("<d?", dt, bool(last_window)))
        pos += 9
    for name, dtype in kind.sequences:
        arr = arrays[name]
        if arr.dtype != dtype:
            raise TypeError(f"{kind.name}.{name}: expected dtype {dtype}, got {arr.dtype}")
        pad = _pad(pos, 4)
        parts.append(b"\x00" * pad + struct.pack("<I", len(arr)))
        pos += pad + 4
        if len(arr):
            pad = _pad(pos, 8)
            parts.append(b"\x00" * pad)
            pos += pad
            data = np.ascontiguousarray(arr).tobytes()
            parts.append(data)
            pos += len(data)
    return ENCAPSULATION + b"".join(parts)


def decode(kind: WindowType, data: bytes) -> dict:
    """{'sec', 'nanosec', 'frame_id', 'first_step', ['dt'], <sequence name>: structured array}."""
    try:
        if bytes(data[:4]) != ENCAPSULATION:
            raise CdrError(f"{kind.name}: not little-endian plain CDR (header {bytes(data[:4]).hex()})")
        body = memoryview(data)[4:]
        sec, nsec, flen = struct.unpack_from("<iII", body, 0)
        pos = 12
        frame_id = bytes(body[pos:pos + flen - 1]).decode() if flen else ""
        pos += flen
        pos += _pad(pos, 8)
        out = {"sec": sec, "nanosec": nsec, "frame_id": frame_id}
        (out["first_step"],) = struct.unpack_from("<Q", body, pos)
        pos += 8
        if kind.has_dt:
            out["dt"], out["last_window"] = struct.unpack_from("<d?", body, pos)
            pos += 9
        for name, dtype in kind.sequences:
            pos += _pad(pos, 4)
            (count,) = struct.unpack_from("<I", body, pos)
            pos += 4
            if count:
                pos += _pad(pos, 8)
            size = count * dtype.itemsize
            if pos + size > len(body):
                raise CdrError(f"{kind.name}.{name}: {count} samples do not fit in {len(body)} bytes")
            out[name] = np.frombuffer(body, dtype=dtype, count=count, offset=pos).copy()
            pos += size
        return out
    except struct.error as exc:
        raise CdrError(f"{kind.name}: truncated message ({exc})") from None


def muscle_samples(first_step: int, values: np.ndarray) -> np.ndarray:
    """MuscleSample array from per-muscle values (n, 2, 9) of [right, left] in Table 1 order."""
    n = values.shape[0]
    out = np.empty(n, dtype=MUSCLE_SAMPLE)
    out["step"] = first_step + np.arange(n)
    for leg, name in enumerate(("right", "left")):
        for m, muscle in enumerate(MUSCLES):
            out[name][muscle] = values[:, leg, m]
    return out


def muscle_values(samples: np.ndarray) -> np.ndarray:
    """(n, 2, 9) per-muscle values from a MuscleSample array (inverse of muscle_samples)."""
    out = np.empty((len(samples), 2, 9))
    for leg, name in enumerate(("right", "left")):
        for m, muscle in enumerate(MUSCLES):
            out[:, leg, m] = samples[name][muscle]
    return out
