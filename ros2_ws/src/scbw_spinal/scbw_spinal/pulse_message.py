"""scbw_msgs/VoluntaryPulse <-> VoluntaryPulse (the spinal cord's object), with validation."""
from __future__ import annotations

import math

from .voluntary import PulseError, VoluntaryPulse

MUSCLE_FIELDS = ("ip", "gm", "bfs", "va", "ta", "so", "rf", "bfl", "gc")
ONSET_AT_TIME, ONSET_NEXT_SWING_RIGHT, ONSET_NEXT_SWING_LEFT = 0, 1, 2     # VoluntaryPulse.onset_mode
SWING_PULSE = 2              # u_PG,3 (IP, BFS, TA, RF: swing flexion): its onset begins a leg's swing


def swing_onset(cord, leg: int, t_from: float) -> float:
    """The first time (s) from t_from on at which u_PG,3 switches on in leg (0 right, 1 left) of
    `cord`'s pattern generator: where a preset starts (choice C23), in the graph's spinal node and
    in a headless run alike. Raises PulseError for a run whose phase restarts at touch-down
    (addition A2), where a touch-down before then would move it."""
    if cord.pg.reset_on_contact:
        raise PulseError("onset at the next swing: this run's pattern generator restarts its phase at "
                         "touch-down (addition A2), so the next swing onset is not known ahead; give an onset")
    return cord.pg.next_onset_time(SWING_PULSE, leg, t_from)


def from_message(msg, default_onset: float, cord=None) -> VoluntaryPulse:
    """A validated pulse. default_onset (s) is the spinal cord's next window: onset < 0 means it,
    and an onset before it is refused (that part of the pulse could no longer be applied). With
    onset_mode ONSET_NEXT_SWING_*, the pulse starts at that leg's first swing onset (u_PG,3 on)
    from default_onset on, in `cord`'s pattern generator (choice C23). Raises PulseError."""
    weights, thresholds = {}, {}
    for leg in ("right", "left"):
        if getattr(msg, f"{leg}_active"):
            weights[leg] = [getattr(getattr(msg, f"{leg}_weights"), m) for m in MUSCLE_FIELDS]
        if getattr(msg, f"{leg}_threshold_override"):
            th = getattr(msg, f"{leg}_threshold")
            thresholds[leg] = [th.ankle, th.knee, th.hip]
    mode = getattr(msg, "onset_mode", ONSET_AT_TIME)
    if mode in (ONSET_NEXT_SWING_RIGHT, ONSET_NEXT_SWING_LEFT):
        if cord is None:
            raise PulseError("onset at the next swing: the run has not started")
        onset = swing_onset(cord, mode - ONSET_NEXT_SWING_RIGHT, default_onset)
    elif mode != ONSET_AT_TIME:
        raise PulseError(f"onset_mode must be {ONSET_AT_TIME} (at onset), {ONSET_NEXT_SWING_RIGHT} (the right "
                         f"leg's next swing) or {ONSET_NEXT_SWING_LEFT} (the left leg's), got {mode}")
    else:
        onset = msg.onset
        if not math.isfinite(onset):
            raise PulseError(f"onset must be a finite number, got {onset!r}")
        if onset < 0:
            onset = default_onset
        elif onset < default_onset:
            raise PulseError(f"onset {onset:.4f} s is already past: the spinal cord has computed up to "
                             f"{default_onset:.4f} s")
    return VoluntaryPulse(onset=onset, duration=msg.duration,
                          amplitude=msg.amplitude, W_V=weights, theta_th=thresholds)


def to_message(pulse: VoluntaryPulse, msg_cls, pulse_id: str = ""):
    msg = msg_cls()
    msg.id = pulse_id
    msg.onset_mode = ONSET_AT_TIME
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
