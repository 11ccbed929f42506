"""The spinal cord of both legs: alpha-motor summation (Eqs. 26, 28) of the pattern generator
(Eqs. 13-14), the segmental reflex (Eq. 15), the descending command u_desc (Eq. 25) and
voluntary pulses (Eq. 27), with the transmission delays T_pr and T_sp it receives through.
"""
from __future__ import annotations

import numpy as np

from scbw_core.delay_line import DelayLine, window_steps
from scbw_core.jit import njit

from .pattern_generator import PatternGenerator
from .reflex import SegmentalReflex
from .voluntary import LEG_INDEX, VoluntaryPulse


@njit
def alpha_motor(u_desc, u_SP, u_reflex, u_v, lo, hi, u_alpha):
    """Eq. 26 (Eq. 28 with the voluntary term) and the motoneuron output (choice C15) into u_alpha
    (n, legs, 9): u_alpha = clip(u_desc + u_SP + u_reflex + u_v, lo, hi); u_v (n, legs, 9), zeros
    when no pulse."""
    for k in range(u_alpha.shape[0]):
        for leg in range(u_alpha.shape[1]):
            for m in range(u_alpha.shape[2]):
                u = u_desc[k, leg, m] + u_SP[k, leg, m] + u_reflex[k, leg, m] + u_v[k, leg, m]
                if u < lo:
                    u = lo
                if u > hi:
                    u = hi
                u_alpha[k, leg, m] = u


class SpinalCord:
    """The spinal cord (Section 2.2.1): the pattern generator and W_PG (Eqs. 13-14), the segmental
    reflex (Eq. 15) on the T_pr-delayed joint angles, the descending command delayed by T_sp, the
    voluntary pulses (Eq. 27) and the alpha motoneurons (Eqs. 26, 28)."""

    def __init__(self, params, theta0: np.ndarray, R_t0=None):
        """theta0: (2, 3) joint angles and R_t0 (2,) foot contacts at t = 0 (the history the
        T_pr delay lines start with)."""
        self.dt = params.simulation.dt
        self.pg = PatternGenerator(params)
        self.reflex = SegmentalReflex(params)
        d = params.delays
        self.muscle_joint = d.muscle_joint.astype(int)
        self.T_sp = d.T_sp.copy()
        self.T_sp_muscle = d.T_sp[self.muscle_joint]                                  # (9,) per muscle
        self.theta_pr = DelayLine(np.tile(d.T_pr, 2), self.dt, np.ravel(theta0))       # Eq. 15
        # foot contact R_t reaching the spinal cord (addition A2 only), at the ankle's T_pr
        self.contact_pr = DelayLine([d.T_pr[0]] * 2, self.dt, np.zeros(2) if R_t0 is None else np.ravel(R_t0))
        self.u_desc = DelayLine(np.tile(self.T_sp_muscle, 2), self.dt, np.zeros(18))  # Eq. 25
        self.rectify = params.motoneuron.rectify
        self.u_max = params.motoneuron.u_max
        self.pulses: list[VoluntaryPulse] = []
        self._voluntary_line: DelayLine | None = None   # u_p and theta_th overrides, delayed by T_sp
        # the last window's pattern (n, 2, 5) and cortical voluntary pulse (n, 2), for recording
        self.last_u_PG = np.zeros((0, 2, 5))
        self.last_u_p = np.zeros((0, 2))

    def add_pulse(self, pulse: VoluntaryPulse) -> None:
        self.pulses.append(pulse)

    @property
    def voluntary_pending(self) -> bool:
        """Whether a voluntary pulse is scheduled or still on its way down (T_sp)."""
        return bool(self.pulses) or self._voluntary_line is not None

    def take_state(self, other: "SpinalCord", r: int, t: float) -> None:
        """Go on at time t (s) from `other`'s present state, other's step being 1/r of this one's
        (Simulation.coarsened): its delay lines taken every r-th step (DelayLine.decimated) and
        the pattern generator's phases at t (addition A2's resets, if any;
        PatternGenerator.take_state). No voluntary pulse may be on its way."""
        if other.voluntary_pending:
            raise ValueError("a spinal cord with a voluntary pulse on its way cannot hand over its state")
        self.theta_pr, self.contact_pr, self.u_desc = (line.decimated(r) for line in
                                                       (other.theta_pr, other.contact_pr, other.u_desc))
        self.pg.take_state(other.pg, t)

    def push_body(self, step0: int, theta: np.ndarray, R_t: np.ndarray) -> None:
        """Joint angles (n, 2, 3) and foot contacts (n, 2) of the body's steps step0.. as they arrive."""
        self.theta_pr.push(step0, theta.reshape(theta.shape[0], 6))
        self.contact_pr.push(step0, R_t)

    def push_descending(self, step0: int, u_desc: np.ndarray) -> None:
        """Undelayed supraspinal output u_d + u_ves (n, 2, 9) of steps step0.."""
        self.u_desc.push(step0, u_desc.reshape(u_desc.shape[0], 18))

    def _voluntary(self, step0: int, n: int, t: np.ndarray):
        """u_v (n, 2, 9) of Eq. 27 and the reflex thresholds theta_th (n, 2, 3), or (zeros, None)
        while no pulse is on its way. The cortical pulse u_p and any threshold override
        (Section 3.2.2) travel down through T_sp, muscle by muscle and joint by joint."""
        t_end = t[-1]
        self.last_u_p = np.zeros((n, 2))
        if self.pulses:
            horizon = float(self.T_sp.max())
            self.pulses = [p for p in self.pulses if p.onset + p.duration + horizon >= t[0]]
        if not self.pulses and self._voluntary_line is None:
            return np.zeros((n, 2, 9)), None
        if self._voluntary_line is None:
            self._voluntary_line = DelayLine(np.concatenate([np.tile(self.T_sp_muscle, 2), np.tile(self.T_sp, 2)]),
                                             self.dt, np.zeros(24), start_step=step0)
        cortex = np.zeros((n, 24))           # [u_p W_V (2 x 9), theta_th - normal while on (2 x 3)]
        for p in self.pulses:
            on = p.u_p(t)
            cortex[:, :18] += on[:, None] * p.weights().reshape(1, 18)
            for leg in p.W_V:
                self.last_u_p[:, LEG_INDEX[leg]] += on
            for leg, th in p.theta_th.items():
                cols = slice(18 + 3 * LEG_INDEX[leg], 21 + 3 * LEG_INDEX[leg])
                cortex[on != 0, cols] = np.asarray(th) - self.reflex.theta_th
        line = self._voluntary_line
        line.push(step0, cortex)
        delayed = line.read(step0, n)
        if not self.pulses and not delayed.any() and t_end > 0:
            self._voluntary_line = None      # everything has arrived; stop carrying zeros
        return np.ascontiguousarray(delayed[:, :18]).reshape(n, 2, 9), self.reflex.theta_th + delayed[:, 18:].reshape(n, 2, 3)

    def alpha_command(self, step0: int, n: int) -> np.ndarray:
        """u_alpha (n, 2, 9) for steps step0 .. step0 + n - 1 (Eqs. 26, 28)."""
        t = (step0 + np.arange(n)) * self.dt
        contact = self.contact_pr.read(step0, n) if self.pg.reset_on_contact else None
        self.last_u_PG = self.pg.pulses(t, contact)                                          # Eq. 13
        u_SP = self.pg.spinal_activation(self.last_u_PG)                                     # Eq. 14
        theta_hat = self.theta_pr.read(step0, n).reshape(n, 2, 3)
        u_v, theta_th = self._voluntary(step0, n, t)                                         # Eq. 27
        u_reflex = self.reflex.command(theta_hat, theta_th)                                   # Eq. 15
        u_desc = self.u_desc.read(step0, n).reshape(n, 2, 9)                                  # Eq. 25
        u_alpha = np.empty_like(u_SP)
        # Eq. 28; motoneuron output non-negative and saturating (choice C15)
        alpha_motor(u_desc, u_SP, u_reflex, u_v, 0.0 if self.rectify else -self.u_max, self.u_max, u_alpha)
        return u_alpha


def warm_up(params) -> None:
    """numba compiles the per-step functions at their first call (or loads them from its cache,
    scbw_core.jit). One window of a throwaway spinal cord makes that happen now: a node that does it
    in its first window of a run, with a cold cache (a fresh machine, an edited source file),
    is silent for seconds and its peers would declare it gone."""
    SpinalCord(params, np.zeros((2, 3)), np.zeros(2)).alpha_command(0, window_steps(params))
