"""The supraspinal system: the cerebro-cerebellar COM channels of both legs (Eqs. 16-23) and
the vestibulospinal reflex (Eq. 24), whose sum is u_desc before the descending delay T_sp
(Eq. 25; the spinal cord applies T_sp where the command arrives)."""
from __future__ import annotations

import numpy as np

from scbw_core.delay_line import DelayLine, window_steps
from scbw_core.jit import njit

from .cerebellum import CerebroCerebellarChannel
from .com_estimate import shank_pitch_reading, x_com_hat
from .vestibulospinal import VestibulospinalReflex


@njit
def descending_sum(u_d, u_ves, ves_gate, u_ves_legs, u_desc):
    """Eq. 25, u_desc = u_d + u_ves, into u_desc (n, legs, 9), with u_ves (n, 9) of Eq. 24
    reaching each leg through ves_gate (n, legs) (choice C14); u_ves_legs (n, legs, 9) gets the
    gated u_ves."""
    for k in range(u_d.shape[0]):
        for leg in range(u_d.shape[1]):
            g = ves_gate[k, leg]
            for m in range(u_d.shape[2]):
                v = u_ves[k, m] * g
                u_ves_legs[k, leg, m] = v
                u_desc[k, leg, m] = u_d[k, leg, m] + v


class Supraspinal:
    """The supraspinal system (Section 2.2.2): the cerebro-cerebellar COM channel (Eqs. 16-23) and
    the vestibulospinal reflex (Eq. 24) behind their delay lines (T_spr, T_ves, T_Rt), combined
    into u_desc (Eq. 25)."""

    def __init__(self, params, theta0, theta_dot0, theta_tr0: float, theta_tr_dot0: float, R_t0):
        """The arguments are the body's signals at t = 0, the history the delay lines start with."""
        self.dt = params.simulation.dt
        d = params.delays
        self.cb = CerebroCerebellarChannel(params)
        self.shank_reading = params.cerebrocerebellum.ankle_angle == "shank"     # choice C27
        if self.shank_reading:
            theta0, theta_dot0 = shank_pitch_reading(np.reshape(theta0, (1, 2, 3)), np.reshape(theta_dot0, (1, 2, 3)),
                                                     np.atleast_1d(theta_tr0), np.atleast_1d(theta_tr_dot0))
        self.ves = VestibulospinalReflex(params)
        # joint angles and rates of both legs, delayed by T_spr (Eq. 19)
        self.theta_spr = DelayLine(np.tile(d.T_spr, 4), self.dt,
                                   np.concatenate([np.ravel(theta0), np.ravel(theta_dot0)]))
        # trunk pitch and its rate delayed by T_ves (choice C8), R_t of both legs by T_Rt (choice C9)
        self.trunk_contact = DelayLine([d.T_ves, d.T_ves, d.T_Rt, d.T_Rt], self.dt,
                                       [theta_tr0, theta_tr_dot0, *np.ravel(R_t0)])
        self.ves_legs = params.vestibulospinal.legs                             # choice C14
        self.cb_trailing_gain = params.cerebrocerebellum.trailing_gain          # choice C26
        self.touchdown = np.zeros(2)            # step at which each leg's (delayed) R_t last rose
        self.R_prev = np.ravel(np.asarray(R_t0, dtype=float)).copy()
        self.one_channel = params.cerebrocerebellum.channels == "stance_leg"     # choice C21
        self.cb_leg = 1 if self.R_prev[0] <= 0.0 < self.R_prev[1] else 0       # the leg it reads: the one down

    def take_state(self, other: "Supraspinal", r: int) -> None:
        """Go on from `other`'s present state, other's step being 1/r of this one's
        (Simulation.coarsened): its delay lines taken every r-th step (DelayLine.decimated), the
        cerebellar integrators x_cb (continuous states, the same at any step) and the gates'
        memory (the last touch-downs, in this system's steps)."""
        self.theta_spr, self.trunk_contact = other.theta_spr.decimated(r), other.trunk_contact.decimated(r)
        self.cb.x_cb[:] = other.cb.x_cb
        self.cb.x_cb_switched[:] = other.cb.x_cb_switched
        self.touchdown = other.touchdown / r
        self.R_prev = np.copy(other.R_prev)
        self.cb_leg = other.cb_leg

    def push_body(self, step0: int, theta, theta_dot, theta_tr, theta_tr_dot, R_t) -> None:
        n = theta.shape[0]
        if self.shank_reading:                  # choice C27: Eq. 18's theta_a as the shank's pitch
            theta, theta_dot = shank_pitch_reading(np.reshape(theta, (n, 2, 3)), np.reshape(theta_dot, (n, 2, 3)),
                                                   theta_tr, theta_tr_dot)
        self.theta_spr.push_blocks(step0, theta, theta_dot)
        self.trunk_contact.push_blocks(step0, theta_tr, theta_tr_dot, R_t)

    def leading_leg_gate(self, step0: int, R_t: np.ndarray) -> np.ndarray:
        """Choice C14, "leading": 1 for the leg in stance, and in double support for the leg
        whose (delayed) contact began last; 0 otherwise. R_t (n, 2) -> gate (n, 2)."""
        gate = np.zeros_like(R_t)
        for k in range(R_t.shape[0]):
            rose = (R_t[k] > 0.0) & (self.R_prev <= 0.0)
            self.touchdown[rose] = step0 + k
            self.R_prev = R_t[k]
            if R_t[k, 0] > 0.0 and R_t[k, 1] > 0.0:
                gate[k, int(self.touchdown[1] > self.touchdown[0])] = 1.0
            else:
                gate[k] = R_t[k]
        return gate

    def descending(self, step0: int, n: int):
        """u_desc = u_d + u_ves (Eq. 25; n, 2, 9) at steps step0.. (before T_sp), and its parts
        for recording."""
        # theta_hat and its rate, [right, left] x [ankle, knee, hip]: rows 0-1 angles, 2-3 rates
        theta_hat = self.theta_spr.read(step0, n).reshape(n, 4, 3)
        y = x_com_hat(self.cb.p, theta_hat)                                   # Eq. 19, (n, 4)
        tc = self.trunk_contact.read(step0, n)
        R_t = tc[:, 2:]
        # the leading-leg gate keeps state across steps, so it is computed once and shared
        need = self.cb_trailing_gain != 1.0 or self.ves_legs == "leading" or self.one_channel
        leading = self.leading_leg_gate(step0, R_t) if need else None
        if self.one_channel:        # choice C21 "stance_leg": the leg down (in double support, down last) is read
            legs = np.empty(n, dtype=np.int64)
            current = self.cb_leg
            for k in range(n):
                if leading[k].any():
                    current = int(leading[k, 1] > 0.0)
                legs[k] = current
            u_one = self.cb.run_stance_leg(y[:, :2], y[:, 2:], legs, self.cb_leg)      # Eqs. 21-22
            self.cb_leg = current
            u_cb = np.column_stack([u_one, u_one])                            # Eq. 23 gates it per leg
        else:
            u_cb = self.cb.run(y[:, :2], y[:, 2:])                            # Eqs. 21-22, one channel per leg
        # choice C26: in double support the trailing leg's u_d is scaled by trailing_gain (1: R_t literally)
        cb_gate = R_t if leading is None else leading + self.cb_trailing_gain * (R_t - leading)
        u_d = self.cb.descending(u_cb, R_t, cb_gate)                          # Eq. 23
        u_ves = self.ves.command(tc[:, 0], tc[:, 1])                          # Eq. 24, (n, 9)
        if self.ves_legs == "stance":                                         # choice C14
            ves_gate = R_t
        elif self.ves_legs == "leading":
            ves_gate = leading
        else:
            ves_gate = np.ones_like(R_t)
        u_ves_legs, u_desc = np.empty_like(u_d), np.empty_like(u_d)
        descending_sum(u_d, u_ves, np.ascontiguousarray(ves_gate), u_ves_legs, u_desc)    # Eq. 25
        return u_desc, {"x_com_hat": y[:, :2], "x_com_hat_rate": y[:, 2:], "u_cb": u_cb, "u_d": u_d,
                        "u_ves": u_ves_legs}


def warm_up(params) -> None:
    """numba compiles the per-step functions at their first call (or loads them from its cache,
    scbw_core.jit). One window of a throwaway supraspinal system makes that happen now: a node that does it
    in its first window of a run, with a cold cache (a fresh machine, an edited source file),
    is silent for seconds and its peers would declare it gone."""
    Supraspinal(params, np.zeros((2, 3)), np.zeros((2, 3)), 0.0, 0.0, np.zeros(2)).descending(0, window_steps(params))
