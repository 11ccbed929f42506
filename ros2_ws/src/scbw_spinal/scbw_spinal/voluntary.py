"""Voluntary pulse commands superposed on the spinal pattern: Eqs. 27-28, Sections 3.2.1-3.2.2."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

LEG_INDEX = {"right": 0, "left": 1}


class PulseError(ValueError):
    """A voluntary pulse command is malformed; the message says why."""


@dataclass(frozen=True)
class VoluntaryPulse:
    """u_p(t) = amplitude for onset <= t < onset + duration (s), else 0, distributed to each
    leg's nine muscles by W_V (Eq. 27). While it is on, theta_th of the listed legs may be
    replaced (Section 3.2.2: the stepping-over threshold)."""

    onset: float
    duration: float
    amplitude: float
    W_V: dict = field(default_factory=dict)                 # leg name -> 9 weights
    theta_th: dict = field(default_factory=dict)            # leg name -> [ankle, knee, hip] rad

    def __post_init__(self):
        for name, v in (("onset", self.onset), ("duration", self.duration), ("amplitude", self.amplitude)):
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise PulseError(f"{name} must be a finite number, got {v!r}")
        if self.onset < 0.0:
            raise PulseError(f"onset must be >= 0 s, got {self.onset}")
        if self.duration <= 0.0:
            raise PulseError(f"duration must be > 0 s, got {self.duration}")
        if not self.W_V:
            raise PulseError("a pulse needs W_V for at least one leg")
        for table, n in ((self.W_V, 9), (self.theta_th, 3)):
            for leg, w in table.items():
                if leg not in LEG_INDEX:
                    raise PulseError(f"unknown leg '{leg}' (expected 'right' or 'left')")
                if len(w) != n:
                    raise PulseError(f"{leg} leg: expected {n} values, got {len(w)}")
                if not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in w):
                    raise PulseError(f"{leg} leg: every value must be a finite number, got {list(w)!r}")

    def u_p(self, t: np.ndarray) -> np.ndarray:
        return np.where((t >= self.onset) & (t < self.onset + self.duration), self.amplitude, 0.0)

    def weights(self) -> np.ndarray:
        """(2, 9) W_V of [right, left]."""
        W = np.zeros((2, 9))
        for leg, w in self.W_V.items():
            W[LEG_INDEX[leg]] = w
        return W
