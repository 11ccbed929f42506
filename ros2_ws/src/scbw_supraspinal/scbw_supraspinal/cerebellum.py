"""The cerebro-cerebellar COM channel: Eqs. 16-23 (Fig. 2b)."""
from __future__ import annotations

import math

import numpy as np

from scbw_core.jit import njit


@njit
def position_term(i_a, u_ref, y):
    """Eq. 22's position input i_a (u_ref - y), y = x_com_hat (m)."""
    return i_a * (u_ref - y)


@njit
def rate_term(f, y_dot):
    """Eq. 22's rate input -f dy/dt, y_dot in m/s."""
    return -f * y_dot


@njit
def u_cb_of(g_k, g_b, i_r, x_cb, drive):
    """u_cb = g_k x_cb + g_b dx_cb/dt (Eq. 21), dx_cb/dt = -i_r x_cb + drive (Eq. 22)."""
    if g_b == 0.0:                                  # Eq. 21 with g_b = 0 (Appendix C.1)
        return g_k * x_cb
    return g_k * x_cb + g_b * (-i_r * x_cb + drive)


@njit
def drive_terms_into(y, y_dot, i_a, u_ref, f, position, rate):
    """Eq. 22's two inputs for y, y_dot (n, legs) into position, rate (n, legs)."""
    for k in range(y.shape[0]):
        for leg in range(y.shape[1]):
            position[k, leg] = position_term(i_a, u_ref, y[k, leg])
            rate[k, leg] = rate_term(f, y_dot[k, leg])


@njit
def output_into(x_cb, drive, g_k, g_b, i_r, u_cb):
    """Eq. 21 for x_cb, drive (n, legs) into u_cb (n, legs)."""
    for k in range(x_cb.shape[0]):
        for leg in range(x_cb.shape[1]):
            u_cb[k, leg] = u_cb_of(g_k, g_b, i_r, x_cb[k, leg], drive[k, leg])


@njit
def run_channels(y, y_dot, x_cb, i_a, u_ref, f, decay, gain, g_k, g_b, i_r, u_cb):
    """Eqs. 21-22 of one channel per leg over a window: y = x_com_hat, y_dot its rate (n, legs)
    -> u_cb (n, legs); advances x_cb (legs,). Eq. 22 is held over each step: x_cb <- decay x_cb +
    gain drive, and u_cb[k] is Eq. 21 of the x_cb before step k."""
    for k in range(y.shape[0]):
        for leg in range(y.shape[1]):
            drive = position_term(i_a, u_ref, y[k, leg]) + rate_term(f, y_dot[k, leg])
            x = x_cb[leg]                                           # x_cb held over step k
            x_cb[leg] = decay * x + gain * drive
            u_cb[k, leg] = u_cb_of(g_k, g_b, i_r, x, drive)


@njit
def descending_into(u_cb, R_t, gate, W_C, foot_placement, W_fp, u_d):
    """u_d = gate u_cb W_C (Eq. 23; gate stands for R_t, choice C26) into u_d (n, legs, 9), W_C
    already times output_scale (choice C19). With foot_placement (addition A3), a leg in swing
    while the other stands also gets (1 - R_t) R_t,other u_cb,other W_fp."""
    legs = u_cb.shape[1]
    for k in range(u_cb.shape[0]):
        for leg in range(legs):
            g = gate[k, leg] * u_cb[k, leg]
            other = legs - 1 - leg
            swing = (1.0 - R_t[k, leg]) * R_t[k, other] * u_cb[k, other]
            for m in range(W_C.shape[0]):
                u = g * W_C[m]
                if foot_placement:
                    u = u + swing * W_fp[m]
                u_d[k, leg, m] = u


@njit
def integrate_x_cb_switched(x_cb, drive, jump, decay, gain, out):
    """Eq. 22 for one channel whose input switches legs (choice C21, "stance_leg"): at step k,
    x_cb <- x_cb + jump[k] (the step response of -s f y to a jump in y), out[k] = x_cb, then
    x_cb <- decay x_cb + gain drive[k]."""
    for k in range(drive.shape[0]):
        x_cb[0] += jump[k]
        out[k] = x_cb[0]
        x_cb[0] = decay * x_cb[0] + gain * drive[k]


class CerebroCerebellarChannel:
    """One channel per leg (choice C21, "per_leg"), or one whose input is the stance leg's
    ("stance_leg"); state x_cb (Eq. 22), output u_cb (Eq. 21).

    Eq. 22 is x_cb = (s + i_r)^-1 (i_a (u_ref - y) - s f y) with y = p^T theta_hat, i.e.
    dx_cb/dt = -i_r x_cb + i_a (u_ref - y) - f dy/dt. The input is held over each step and
    the equation integrated exactly; dy/dt = p^T (delayed joint velocities), which the
    muscle spindles report along with the angles.
    """

    def __init__(self, params, n_legs: int = 2):
        c = params.cerebrocerebellum
        self.i_a, self.i_r, self.f = c.i_a, c.i_r, c.f
        self.g_b, self.g_k = c.g_b, c.g_k
        self.u_ref = c.u_ref
        self.p = c.p.copy()
        self.W_C = c.W_C.copy()
        self.output_scale = c.output_scale
        self.foot_placement_gain = c.foot_placement_gain
        self.W_foot_placement = c.W_foot_placement.copy()
        dt = params.simulation.dt
        self.decay = math.exp(-self.i_r * dt)
        self.gain = (1.0 - self.decay) / self.i_r if self.i_r > 0 else dt
        self.x_cb = np.zeros(n_legs)          # starts at 0
        self.x_cb_switched = np.zeros(1)      # the one channel of "stance_leg" (C21), from 0

    def drive_terms(self, y: np.ndarray, y_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 22's two inputs to its filter (s + i_r)^-1, from y = x_com_hat (m) and its rate
        (m/s), both (n, legs) or (n,): the position term i_a (u_ref - y) and the rate term
        -f dy/dt. Their sum drives x_cb."""
        y2, y_dot2 = (np.ascontiguousarray(a, dtype=float).reshape(len(a), -1) for a in (y, y_dot))
        position, rate = np.empty_like(y2), np.empty_like(y2)
        drive_terms_into(y2, y_dot2, self.i_a, self.u_ref, self.f, position, rate)
        return position.reshape(np.shape(y)), rate.reshape(np.shape(y))

    def run(self, y: np.ndarray, y_dot: np.ndarray):
        """u_cb (n, legs) from y = x_com_hat (n, legs) and its rate; advances x_cb (Eqs. 21-22)."""
        u_cb = np.empty(y.shape)
        run_channels(np.ascontiguousarray(y), np.ascontiguousarray(y_dot), self.x_cb, self.i_a, self.u_ref, self.f,
                     self.decay, self.gain, self.g_k, self.g_b, self.i_r, u_cb)
        return u_cb

    def output(self, x_cb: np.ndarray, drive: np.ndarray) -> np.ndarray:
        """u_cb = g_k x_cb + g_b dx_cb/dt (Eq. 21), dx_cb/dt = -i_r x_cb + drive (Eq. 22);
        x_cb and drive (n, legs) or (n,)."""
        x2, d2 = (np.ascontiguousarray(a, dtype=float).reshape(len(a), -1) for a in (x_cb, drive))
        u_cb = np.empty_like(x2)
        output_into(x2, d2, self.g_k, self.g_b, self.i_r, u_cb)
        return u_cb.reshape(np.shape(x_cb))

    def run_stance_leg(self, y: np.ndarray, y_dot: np.ndarray, leg: np.ndarray, leg_before: int) -> np.ndarray:
        """Choice C21, "stance_leg": u_cb (n,) of one channel whose input is y[k, leg[k]] (Eq. 19
        of the stance leg; y, y_dot (n, legs), leg (n,) ints); leg_before is the leg read at the step
        before. Where the leg read changes, y jumps by y[k, new] - y[k, old] and Eq. 22's -s f y
        moves x_cb by -f times that jump at once; between switches Eqs. 21-22 as in run()."""
        k = np.arange(y.shape[0])
        previous = np.concatenate([[leg_before], leg[:-1]])
        jump = np.where(leg != previous, -self.f * (y[k, leg] - y[k, previous]), 0.0)
        position, rate = self.drive_terms(y[k, leg], y_dot[k, leg])
        drive = position + rate
        x_cb = np.empty_like(drive)
        integrate_x_cb_switched(self.x_cb_switched, drive, jump, self.decay, self.gain, x_cb)   # Eq. 22
        return self.output(x_cb, drive)

    def descending(self, u_cb: np.ndarray, R_t: np.ndarray, stance: np.ndarray | None = None) -> np.ndarray:
        """u_d = R_t W_C u_cb (Eq. 23), times output_scale (choice C19): (n, legs, 9).

        `stance` (n, legs) is the gate that stands for R_t in Eq. 23 (choice C26): R_t itself
        by default; with `cerebrocerebellum.trailing_gain` below 1, in double support the leg
        that touched down first gets that fraction of its u_d (Supraspinal.descending). With addition A3
        (foot_placement_gain != 0), a leg in swing (R_t = 0) while the other stands also gets
        the stance leg's u_cb through W_foot_placement."""
        u_cb, R_t = np.ascontiguousarray(u_cb, dtype=float), np.ascontiguousarray(R_t, dtype=float)
        gate = R_t if stance is None else np.ascontiguousarray(stance, dtype=float)
        W_C = self.output_scale * self.W_C                                          # choice C19
        W_fp = self.output_scale * self.foot_placement_gain * self.W_foot_placement  # addition A3
        u_d = np.empty(u_cb.shape + W_C.shape)
        descending_into(u_cb, R_t, gate, W_C, self.foot_placement_gain != 0.0, W_fp, u_d)
        return u_d
