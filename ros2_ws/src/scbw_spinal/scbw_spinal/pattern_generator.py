"""The five-pulse spinal pattern generator (Eq. 13, Table 2) and its synergies W_PG (Eq. 14)."""
from __future__ import annotations

import math

import numpy as np

from scbw_core.jit import njit


@njit
def pattern_pulses(t, f_PG, m_PG, leg_phase0, phi, h, u_PG):
    """Eq. 13 at times t (n,): u_PG (n, legs, 5).

    u_PG,i = m_PG 1[cos(2 pi (f_PG t + s_leg - phi_i)) - h_i]_+ for i = 1..4 (phi_i in
    cycles, choice C11; s_leg the leg's phase at t = 0), u_PG,5 = m_PG 1[1 - sum_i u_PG,i]_+.
    leg_phase0 may be (legs,) or, per sample, (n, legs).
    """
    per_sample = leg_phase0.ndim == 2
    for k in range(t.shape[0]):
        for leg in range(leg_phase0.shape[-1]):
            s0 = leg_phase0[k, leg] if per_sample else leg_phase0[leg]
            total = 0.0
            for i in range(4):
                on = math.cos(2.0 * math.pi * (f_PG * t[k] + s0 - phi[i])) - h[i] > 0.0
                u_PG[k, leg, i] = m_PG if on else 0.0
                total += u_PG[k, leg, i]
            u_PG[k, leg, 4] = m_PG if 1.0 - total > 0.0 else 0.0


@njit
def spinal_activation(u_PG, W_PG, u_SP):
    """Eq. 14 into u_SP (n, legs, 9): u_SP = W_PG u_PG, row i of W_PG (5, 9) distributing u_PG,i."""
    for k in range(u_PG.shape[0]):
        for leg in range(u_PG.shape[1]):
            for m in range(W_PG.shape[1]):
                total = 0.0
                for i in range(W_PG.shape[0]):
                    total += u_PG[k, leg, i] * W_PG[i, m]
                u_SP[k, leg, m] = total


class PatternGenerator:
    """The legs run half a cycle apart (Section 2.2.1: "180 degrees phase different"): the
    left leg starts at `leading_leg_phase`, the right leg half a cycle later (choice C12)."""

    def __init__(self, params):
        pg = params.pattern_generator
        self.f_PG, self.m_PG = pg.f_PG, pg.m_PG
        self.reset_on_contact = pg.reset_on_contact          # addition A2 (switchable)
        self.reset_phase = pg.reset_phase
        self.phi = pg.phi.copy()
        self.h = np.cos(np.pi * pg.h_arccos_over_pi)
        self.leg_phase0 = np.array([pg.leading_leg_phase + 0.5, pg.leading_leg_phase])  # [right, left]
        self.W_PG = pg.W_PG.copy()          # (5, 9): row i distributes u_PG,i to the nine muscles

    def take_state(self, other: "PatternGenerator", t: float) -> None:
        """Go on at time t (s) from `other`'s phases: each leg's phase at t is other's, f_PG t + s_leg
        (Eq. 13), and advances at this generator's f_PG from there, so a changed f_PG changes the rhythm
        without a jump in it (s_leg moved by (other's f_PG - f_PG) t; the same when f_PG is other's);
        and addition A2's last contacts and resets (times in s, so the same at any step)."""
        self.leg_phase0 = other.leg_phase0 + (other.f_PG - self.f_PG) * t
        for name in ("_last_contact", "_last_reset"):
            if hasattr(other, name):
                setattr(self, name, np.copy(getattr(other, name)))

    def phase(self, t) -> np.ndarray:
        """(n, 2) gait-cycle phase in [0, 1) of [right, left] at times t (s)."""
        t = np.asarray(t, dtype=float).reshape(-1, 1)
        return np.mod(self.f_PG * t + self.leg_phase0, 1.0)

    def forward_end_phase(self) -> float:
        """The phase (cycles, in [0, 1)) at which the epoch FOW (u_PG,5, swing-leg extension) ends
        and LOA, weight acceptance, begins (Section 2.2.1): where the gait's heel strike belongs.
        FOW is the longest stretch of the cycle with none of pulses 1-4 on (Eq. 13 taken literally
        also switches u_PG,5 on for 3.8 ms inside stance; choice C11); its end is the onset of the
        pulse that follows it."""
        merged: list[list[float]] = []
        for a, b in sorted(iv for pulse in self.on_intervals() for iv in pulse):
            if merged and a <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], b)
            else:
                merged.append([a, b])
        if not merged or (len(merged) == 1 and merged[0][1] - merged[0][0] >= 1.0):
            raise ValueError("the pattern generator has no FOW epoch (pulses 1-4 leave no gap)")
        # gap k runs from the end of interval k to the start of interval k + 1 (around the cycle)
        gaps = [((merged[(k + 1) % len(merged)][0] - merged[k][1]) % 1.0, merged[(k + 1) % len(merged)][0])
                for k in range(len(merged))]
        return float(max(gaps)[1] % 1.0)

    def pulses(self, t, contact=None) -> np.ndarray:
        """u_PG (n, 2, 5) at times t (s): Eq. 13.

        With reset_on_contact (addition A2) and the afferent contact signals `contact` (n, 2)
        of the same samples, a leg's phase restarts at reset_phase where its contact rises
        (touch-down); the rhythm keeps f_PG in between."""
        t = np.ascontiguousarray(np.atleast_1d(t), dtype=float)
        u = np.empty((t.shape[0], 2, 5))
        phase0 = self.leg_phase0
        if self.reset_on_contact and contact is not None:
            phase0 = self._reset_phases(t, contact)
        pattern_pulses(t, self.f_PG, self.m_PG, np.ascontiguousarray(phase0), self.phi, self.h, u)
        return u

    def _reset_phases(self, t, contact) -> np.ndarray:
        """Per-sample leg_phase0 (n, 2) after the resets at touch-downs; remembers the last."""
        if not hasattr(self, "_last_contact"):
            self._last_contact = np.asarray(contact[0], dtype=float).copy()
            self._last_reset = np.full(2, -np.inf)
        out = np.empty((len(t), 2))
        s0 = self.leg_phase0.copy()
        prev = self._last_contact
        for k in range(len(t)):
            for leg in range(2):
                # a touch-down at least half a cycle after the last reset (a chattering foot is one step)
                if (contact[k, leg] > 0.5 and prev[leg] <= 0.5
                        and self.f_PG * (t[k] - self._last_reset[leg]) >= 0.5):
                    s0[leg] = self.reset_phase - self.f_PG * t[k]
                    self._last_reset[leg] = t[k]
            out[k] = s0
            prev = contact[k]
        self.leg_phase0 = s0
        self._last_contact = np.asarray(prev, dtype=float).copy()
        return out

    def spinal_activation(self, u_PG: np.ndarray) -> np.ndarray:
        """u_SP = W_PG u_PG (Eq. 14): (n, 2, 9) from (n, 2, 5)."""
        u_PG = np.asarray(u_PG, dtype=float)
        u_SP = np.empty(u_PG.shape[:2] + (self.W_PG.shape[1],))
        spinal_activation(u_PG, self.W_PG, u_SP)
        return u_SP

    def onset_phase(self, i: int) -> float:
        """The phase (cycles, in [0, 1)) at which pulse u_PG,i+1 (i = 0..3) switches on: where
        Eq. 13's cosine rises through h_i, phi_i - arccos(h_i) / (2 pi). Raises ValueError for a
        pulse that never switches on (h_i = 1)."""
        intervals = self.on_intervals()[i]
        if not intervals:
            raise ValueError(f"u_PG,{i + 1} never switches on (h = 1)")
        return float(intervals[0][0])          # a wrapped pulse's first interval starts at its onset

    def next_onset_time(self, i: int, leg: int, t_from: float) -> float:
        """The first time (s) at or after t_from at which pulse u_PG,i+1 (i = 0..3) switches on in
        leg (0 right, 1 left), with the phases as they now are (a phase reset of addition A2 before
        then would move it)."""
        s_from = float(self.phase([t_from])[0, leg])
        return t_from + ((self.onset_phase(i) - s_from) % 1.0) / self.f_PG

    def on_intervals(self) -> list[list[tuple[float, float]]]:
        """Analytic on-intervals of pulses 1-4 in cycles, within [0, 1) (for tests and figures)."""
        out = []
        half = np.arccos(self.h) / (2.0 * np.pi)
        for i in range(4):
            if half[i] <= 0.0:                       # h_i = 1: the pulse never switches on
                out.append([])
                continue
            a, b = (self.phi[i] - half[i]) % 1.0, (self.phi[i] + half[i]) % 1.0
            out.append([(a, b)] if a < b else [(a, 1.0), (0.0, b)])
        return out
