"""The cerebro-cerebellar COM channel: Eqs. 16-23 (Fig. 2b)."""
from __future__ import annotations

import math

import numpy as np

from scbw_core.jit import njit


@njit
def integrate_x_cb(x_cb, drive, decay, gain, out):
    """Eq. 22 held over each step: x_cb <- decay x_cb + gain drive; out[k] = x_cb before step k."""
    for k in range(drive.shape[0]):
        for leg in range(drive.shape[1]):
            out[k, leg] = x_cb[leg]
            x_cb[leg] = decay * x_cb[leg] + gain * drive[k, leg]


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
        (m/s): the position term i_a (u_ref - y) and the rate term -f dy/dt. Their sum drives x_cb."""
        return self.i_a * (self.u_ref - y), -self.f * y_dot

    def run(self, y: np.ndarray, y_dot: np.ndarray):
        """u_cb (n, legs) from y = x_com_hat (n, legs) and its rate; advances x_cb (Eqs. 21-22)."""
        position, rate = self.drive_terms(y, y_dot)
        drive = position + rate
        x_cb = np.empty_like(drive)
        integrate_x_cb(self.x_cb, drive, self.decay, self.gain, x_cb)          # Eq. 22
        return self.output(x_cb, drive)

    def output(self, x_cb: np.ndarray, drive: np.ndarray) -> np.ndarray:
        """u_cb = g_k x_cb + g_b dx_cb/dt (Eq. 21), dx_cb/dt = -i_r x_cb + drive (Eq. 22)."""
        if self.g_b == 0.0:                                  # Eq. 21 with g_b = 0 (Appendix C.1)
            return self.g_k * x_cb
        return self.g_k * x_cb + self.g_b * (-self.i_r * x_cb + drive)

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
        gate = R_t if stance is None else stance
        u_d = (gate * u_cb)[..., None] * (self.output_scale * self.W_C)
        if self.foot_placement_gain != 0.0:
            swing = (1.0 - R_t) * R_t[:, ::-1] * u_cb[:, ::-1]
            u_d = u_d + swing[..., None] * (self.output_scale * self.foot_placement_gain * self.W_foot_placement)
        return u_d
