"""The model's window arrays <-> the wire samples of scbw_msgs (see cdr.py).

One place converts, for the ROS nodes and for the headless recorder alike, so the same
window gives the same bytes whichever process produced it.
"""
from __future__ import annotations

import numpy as np

from . import cdr

# generalised coordinates q (scbw_body.kinematics): x, z, pitch, then hip, knee, ankle per leg
_LEG_Q = {"right": 3, "left": 6}


def time_ns(step, dt_ns: int):
    """Simulated time of a step (integer ns)."""
    return np.asarray(step, dtype=np.int64) * dt_ns


def dt_ns_of(dt: float) -> int:
    ns = round(dt * 1e9)
    if abs(ns - dt * 1e9) > 1e-3:
        raise ValueError(f"dt = {dt} s is not a whole number of nanoseconds")
    return int(ns)


def body_samples(first_step: int, dt_ns: int, q, qd, grf_x, grf_y, R_t) -> np.ndarray:
    """BodySample array of a window: q, qd (n, 9); grf_x, grf_y (n, 4) [R heel, R toe, L heel, L toe];
    R_t (n, 2)."""
    n = len(q)
    s = np.empty(n, dtype=cdr.BODY_SAMPLE)
    steps = first_step + np.arange(n)
    t = time_ns(steps, dt_ns)
    s["step"] = steps
    s["sec"] = t // 1_000_000_000
    s["nanosec"] = t % 1_000_000_000
    s["hip_x"], s["hip_z"], s["trunk_pitch"] = q[:, 0], q[:, 1], q[:, 2]
    s["hip_x_velocity"], s["hip_z_velocity"], s["trunk_pitch_rate"] = qd[:, 0], qd[:, 1], qd[:, 2]
    for leg, (name, b) in enumerate(_LEG_Q.items()):
        L = s[name]
        for arr, field in ((q, "angle"), (qd, "velocity")):
            L[field]["hip"], L[field]["knee"], L[field]["ankle"] = arr[:, b], arr[:, b + 1], arr[:, b + 2]
        L["contact"] = R_t[:, leg]
        L["heel"]["horizontal"], L["heel"]["vertical"] = grf_x[:, 2 * leg], grf_y[:, 2 * leg]
        L["toe"]["horizontal"], L["toe"]["vertical"] = grf_x[:, 2 * leg + 1], grf_y[:, 2 * leg + 1]
    return s


def body_arrays(s: np.ndarray) -> dict:
    """The signals the neural nodes use, from a BodySample array: theta, theta_dot (n, 2, 3)
    [ankle, knee, hip] of [right, left]; theta_tr, theta_tr_dot (n,); R_t (n, 2); and q, qd,
    grf_x, grf_y as the body produced them."""
    n = len(s)
    q, qd = np.empty((n, 9)), np.empty((n, 9))
    grf_x, grf_y = np.empty((n, 4)), np.empty((n, 4))
    q[:, 0], q[:, 1], q[:, 2] = s["hip_x"], s["hip_z"], s["trunk_pitch"]
    qd[:, 0], qd[:, 1], qd[:, 2] = s["hip_x_velocity"], s["hip_z_velocity"], s["trunk_pitch_rate"]
    R_t = np.empty((n, 2))
    for leg, (name, b) in enumerate(_LEG_Q.items()):
        L = s[name]
        for arr, field in ((q, "angle"), (qd, "velocity")):
            arr[:, b], arr[:, b + 1], arr[:, b + 2] = L[field]["hip"], L[field]["knee"], L[field]["ankle"]
        R_t[:, leg] = L["contact"]
        grf_x[:, 2 * leg], grf_y[:, 2 * leg] = L["heel"]["horizontal"], L["heel"]["vertical"]
        grf_x[:, 2 * leg + 1], grf_y[:, 2 * leg + 1] = L["toe"]["horizontal"], L["toe"]["vertical"]
    idx = [b + j for b in _LEG_Q.values() for j in (2, 1, 0)]      # [ankle, knee, hip] per leg
    return {"q": q, "qd": qd, "grf_x": grf_x, "grf_y": grf_y, "R_t": R_t,
            "theta": q[:, idx].reshape(n, 2, 3), "theta_dot": qd[:, idx].reshape(n, 2, 3),
            "theta_tr": q[:, 2], "theta_tr_dot": qd[:, 2]}


def spinal_samples(first_step: int, u_PG: np.ndarray, u_p: np.ndarray) -> np.ndarray:
    """SpinalSample array from u_PG (n, 2, 5) and the cortical voluntary pulse u_p (n, 2)."""
    n = len(u_PG)
    s = np.empty(n, dtype=cdr.SPINAL_SAMPLE)
    s["step"] = first_step + np.arange(n)
    for leg, name in enumerate(("right", "left")):
        for i in range(5):
            s[name][f"u{i + 1}"] = u_PG[:, leg, i]
        s[name]["voluntary"] = u_p[:, leg]
    return s


def window_bytes(kind: cdr.WindowType, first_step: int, dt_ns: int, arrays: dict, dt: float = 0.0,
                 last_window: bool = False) -> bytes:
    """A window message stamped with the simulated time of its first sample."""
    return cdr.encode(kind, int(first_step) * dt_ns, int(first_step), arrays, dt=dt, last_window=last_window)


def body_state_bytes(first_step: int, dt: float, q, qd, grf_x, grf_y, R_t, last_window: bool = False) -> bytes:
    dt_ns = dt_ns_of(dt)
    return window_bytes(cdr.BODY_STATE, first_step, dt_ns,
                        {"samples": body_samples(first_step, dt_ns, q, qd, grf_x, grf_y, R_t)}, dt=dt,
                        last_window=last_window)


def muscle_state_bytes(first_step: int, dt: float, act, force) -> bytes:
    return window_bytes(cdr.MUSCLE_STATE, first_step, dt_ns_of(dt),
                        {"activation": cdr.muscle_samples(first_step, act),
                         "force": cdr.muscle_samples(first_step, force)})


def muscle_command_bytes(first_step: int, dt: float, u) -> bytes:
    """u_alpha or u_desc (n, 2, 9) as a MuscleCommand window."""
    return window_bytes(cdr.MUSCLE_COMMAND, first_step, dt_ns_of(dt), {"samples": cdr.muscle_samples(first_step, u)})


def spinal_state_bytes(first_step: int, dt: float, u_PG, u_p) -> bytes:
    return window_bytes(cdr.SPINAL_STATE, first_step, dt_ns_of(dt), {"samples": spinal_samples(first_step, u_PG, u_p)})


def clock_bytes(t_ns: int) -> bytes:
    """rosgraph_msgs/Clock."""
    sec, nsec = cdr.stamp(int(t_ns))
    return cdr.ENCAPSULATION + np.array([sec], "<i4").tobytes() + np.array([nsec], "<u4").tobytes()


class Batcher:
    """Joins consecutive windows of recording-only topics (muscle state, spinal state, /clock)
    into one message every `every` windows, which spares the graph two thirds of its
    publications; flush() at the run's end sends the rest."""

    EVERY = 4

    def __init__(self, every: int = EVERY):
        self.every = every
        self.first: int | None = None
        self.parts: list[tuple] = []

    def add(self, first_step: int, *arrays) -> tuple | None:
        """Add a window; returns (first step, concatenated arrays) when a batch is complete."""
        if self.first is None:
            self.first = first_step
        self.parts.append(arrays)
        if len(self.parts) >= self.every:
            return self.flush()
        return None

    def flush(self) -> tuple | None:
        if not self.parts:
            return None
        out = (self.first, *[np.concatenate(a) for a in zip(*self.parts)])
        self.first, self.parts = None, []
        return out


def muscle_batch(batcher: Batcher, k0, dt, act, force, last: bool):
    """MuscleState bytes and stamp when the batch (of Batcher.EVERY windows) is complete, else None."""
    b = batcher.add(k0, act, force)
    if b is None and last:
        b = batcher.flush()
    return None if b is None else (muscle_state_bytes(b[0], dt, b[1], b[2]), b[0] * dt_ns_of(dt))


def spinal_batch(batcher: Batcher, k0, dt, u_PG, u_p, last: bool):
    b = batcher.add(k0, u_PG, u_p)
    if b is None and last:
        b = batcher.flush()
    return None if b is None else (spinal_state_bytes(b[0], dt, b[1], b[2]), b[0] * dt_ns_of(dt))


def clock_batch(batcher: Batcher, k0, dt, last: bool):
    """/clock once per batch of windows, at the batch's first step."""
    b = batcher.add(k0, np.zeros(1))
    if b is None and last:
        b = batcher.flush()
    return None if b is None else (clock_bytes(b[0] * dt_ns_of(dt)), b[0] * dt_ns_of(dt))
