"""scbw_msgs/VoluntaryPulse <-> VoluntaryPulse (the spinal cord's object), with validation."""
from __future__ import annotations

import math

from .voluntary import PulseError, VoluntaryPulse

MUSCLE_FIELDS = ("ip", "gm", "bfs", "va", "ta", "so", "rf", "bfl", "gc")


def from_message(msg, default_onset: float) -> VoluntaryPulse:
    """A validated pulse; onset < 0 means `default_onset` (the next window). Raises PulseError."""
    weights, thresholds = {}, {}
    for leg in ("right", "left"):
        if getattr(msg, f"{leg}_active"):
            weights[leg] = [getattr(getattr(msg, f"{leg}_weights"), m) for m in MUSCLE_FIELDS]
        if getattr(msg, f"{leg}_threshold_override"):
            th = getattr(msg, f"{leg}_threshold")
            thresholds[leg] = [th.ankle, th.knee, th.hip]
    onset = msg.onset
    if not math.isfinite(onset):
        raise PulseError(f"onset must be a finite number, got {onset!r}")
    return VoluntaryPulse(onset=default_onset if onset < 0 else onset, duration=msg.duration,
                          amplitude=msg.amplitude, W_V=weights, theta_th=thresholds)


def to_message(pulse: VoluntaryPulse, msg_cls, pulse_id: str = ""):
    msg = msg_cls()
    msg.id = pulse_id
    msg.onset, msg.duration, msg.amplitude = float(pulse.onset), float(pulse.duration), float(pulse.amplitude)
    for leg, w in pulse.W_V.items():
        setattr(msg, f"{leg}_active", True)
        for m, v in zip(MUSCLE_FIELDS, w):
            setattr(getattr(msg, f"{leg}_weights"), m, float(v))
    for leg, th in pulse.theta_th.items():
        setattr(msg, f"{leg}_threshold_override", True)
        t = getattr(msg, f"{leg}_threshold")
        t.ankle, t.knee, t.hip = (float(v) for v in th)
    return msg
