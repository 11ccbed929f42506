"""The numpy CDR codec writes the bytes rclpy writes for the same scbw_msgs message.

rclpy (Fast CDR) leaves whatever was in memory in the alignment padding, so its bytes are
not even repeatable there; the codec writes zeros. Everything else is compared exactly:
same length, rclpy decodes our bytes to an equal message, we decode rclpy's to equal arrays."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_core import cdr

rclpy_serialization = pytest.importorskip("rclpy.serialization")
msgs = pytest.importorskip("scbw_msgs.msg")


def fill(arr, rng):
    """Random values in every float field, consecutive steps."""
    for name in arr.dtype.names:
        sub = arr[name]
        if sub.dtype.names:
            fill(sub, rng)
        elif sub.dtype.kind == "f":
            arr[name] = rng.normal(size=len(arr))
    if "step" in arr.dtype.names:
        arr["step"] = 1000 + np.arange(len(arr))
    if "sec" in arr.dtype.names:
        arr["sec"] = 3
        arr["nanosec"] = 500000 * np.arange(len(arr))
    return arr


def to_ros(struct_value, ros_obj):
    for name in struct_value.dtype.names:
        v = struct_value[name]
        if name in ("sec", "nanosec"):
            setattr(ros_obj.stamp, name, int(v))
        elif v.dtype.names:
            to_ros(v, getattr(ros_obj, name))
        else:
            setattr(ros_obj, name, int(v) if v.dtype.kind == "u" else float(v))


CASES = [
    (cdr.BODY_STATE, msgs.BodyState, msgs.BodySample),
    (cdr.MUSCLE_COMMAND, msgs.MuscleCommand, msgs.MuscleSample),
    (cdr.MUSCLE_STATE, msgs.MuscleState, msgs.MuscleSample),
    (cdr.SPINAL_STATE, msgs.SpinalState, msgs.SpinalSample),
]


@pytest.mark.parametrize("kind, msg_cls, sample_cls", CASES, ids=lambda c: getattr(c, "name", ""))
@pytest.mark.parametrize("n, frame_id", [(30, ""), (1, "x"), (0, "abc"), (7, "scbw")])
def test_bytes_equal_rclpy(kind, msg_cls, sample_cls, n, frame_id):
    rng = np.random.default_rng(n)
    arrays = {name: fill(np.zeros(n, dtype=dt), rng) for name, dt in kind.sequences}
    data = cdr.encode(kind, 12_345_678_900, 1000, arrays, dt=0.0005, frame_id=frame_id, last_window=n == 7)
    msg = msg_cls()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345_678_900
    msg.header.frame_id = frame_id
    msg.first_step = 1000
    if kind.has_dt:
        msg.dt = 0.0005
        msg.last_window = n == 7
    for name, _ in kind.sequences:
        seq = []
        for row in arrays[name]:
            s = sample_cls()
            to_ros(row, s)
            seq.append(s)
        setattr(msg, name, seq)
    theirs = rclpy_serialization.serialize_message(msg)
    assert len(theirs) == len(data)
    assert rclpy_serialization.deserialize_message(data, msg_cls) == msg
    from_theirs = cdr.decode(kind, theirs)
    for name, _ in kind.sequences:
        assert from_theirs[name].tobytes() == arrays[name].tobytes()
    assert cdr.encode(kind, 12_345_678_900, 1000, {k: from_theirs[k] for k, _ in kind.sequences}, dt=0.0005,
                      frame_id=frame_id, last_window=n == 7) == data     # and ours are repeatable
    back = cdr.decode(kind, data)
    assert back["first_step"] == 1000 and back["frame_id"] == frame_id
    for name, _ in kind.sequences:
        assert back[name].tobytes() == arrays[name].tobytes()


def test_decode_rejects_damaged_bytes():
    arrays = {"samples": np.zeros(30, dtype=cdr.MUSCLE_SAMPLE)}
    data = cdr.encode(cdr.MUSCLE_COMMAND, 0, 0, arrays)
    with pytest.raises(cdr.CdrError):
        cdr.decode(cdr.MUSCLE_COMMAND, data[:100])
    with pytest.raises(cdr.CdrError):
        cdr.decode(cdr.MUSCLE_COMMAND, b"\x01\x00\x00\x00" + data[4:])


def test_muscle_values_round_trip():
    v = np.random.default_rng(0).normal(size=(30, 2, 9))
    assert np.array_equal(cdr.muscle_values(cdr.muscle_samples(5, v)), v)
