"""Foot-ground interaction at heel and toe: Appendix B, Eqs. 29-31, and the contact signal R_t (Eq. 12)."""
from __future__ import annotations

import math

import numpy as np

from scbw_core.jit import njit

# columns of the per-point contact state
IN_CONTACT, SLIDING, X_O, PREV_VX = 0, 1, 2, 3


@njit
def ground_height(x, boxes):
    """f_gy(x) of Eq. 29 (m): flat ground at 0 with box obstacles, rows [x_start, x_end, height]."""
    h = 0.0
    for j in range(boxes.shape[0]):
        if boxes[j, 0] <= x <= boxes[j, 1] and boxes[j, 2] > h:
            h = boxes[j, 2]
    return h


@njit
def ground_reaction(pos, vel, boxes, K_gy, B_gy, K_gx, B_gx, mu_k, mu_s, state, f):
    """Eqs. 29-31 at every contact point; f[i] = (F_gx, F_gy) in N; updates the stick/slip state.

    Vertical (Eq. 29): F_gy = K_gy (f_gy(x) - y) - B_gy ydot while the point is below the
    profile, clipped at 0 so that the ground never pulls (choice C7).
    Horizontal: a point sticks from touch-down, or from the instant its horizontal velocity
    reaches zero; while sticking F_gx = K_gx (x_o - x) - B_gx xdot (Eq. 30), x_o being where
    it stuck; once |F_gx| would exceed mu_s F_gy it slides with F_gx = -mu_k F_gy sgn(xdot)
    (Eq. 31) until its velocity reaches zero again.
    """
    for i in range(pos.shape[0]):
        x, vx = pos[i, 0], vel[i, 0]
        pen = ground_height(x, boxes) - pos[i, 1]
        if pen <= 0.0:
            state[i, IN_CONTACT] = 0.0
            state[i, SLIDING] = 0.0
            state[i, PREV_VX] = vx
            f[i, 0] = 0.0
            f[i, 1] = 0.0
            continue
        Fy = K_gy * pen - B_gy * vel[i, 1]
        if Fy < 0.0:
            Fy = 0.0
        if state[i, IN_CONTACT] == 0.0:            # touch-down: x_o of Eq. 30
            state[i, IN_CONTACT] = 1.0
            state[i, SLIDING] = 0.0
            state[i, X_O] = x
        elif state[i, SLIDING] != 0.0:
            pv = state[i, PREV_VX]
            if vx == 0.0 or (vx > 0.0) != (pv > 0.0):   # horizontal velocity reached zero
                state[i, SLIDING] = 0.0
                state[i, X_O] = x
        Fx = 0.0
        if state[i, SLIDING] == 0.0:
            Fx = K_gx * (state[i, X_O] - x) - B_gx * vx                # Eq. 30
            if abs(Fx) > mu_s * Fy:
                state[i, SLIDING] = 1.0
        if state[i, SLIDING] != 0.0:
            Fx = -mu_k * Fy * math.copysign(1.0, vx) if vx != 0.0 else 0.0   # Eq. 31
        f[i, 0] = Fx
        f[i, 1] = Fy
        state[i, PREV_VX] = vx


@njit
def foot_contact(fy_heel, fy_toe):
    """R_t of Eq. 12 for one foot: 1 while it receives a vertical reaction force (N), else 0."""
    return 1.0 if fy_heel + fy_toe > 0.0 else 0.0


@njit
def _contact_signal_into(fy_heel, fy_toe, out):
    for i in range(out.shape[0]):
        out[i] = foot_contact(fy_heel[i], fy_toe[i])


def contact_signal(fy_heel, fy_toe):
    """R_t of Eq. 12 (foot_contact) of arrays or floats of heel and toe vertical reactions (N)."""
    heel, toe = np.broadcast_arrays(np.asarray(fy_heel, dtype=float), np.asarray(fy_toe, dtype=float))
    out = np.empty(heel.shape)
    _contact_signal_into(np.ascontiguousarray(heel).reshape(-1), np.ascontiguousarray(toe).reshape(-1),
                         out.reshape(-1))
    return out if out.ndim else out[()]


class Ground:
    """Contact state of the four points [R heel, R toe, L heel, L toe] and the ground's parameters."""

    def __init__(self, params, boxes=None, n_points: int = 4):
        g = params.ground
        self.coeffs = (g.K_gy, g.B_gy, g.K_gx, g.B_gx, g.mu_k, g.mu_s)
        self.boxes = np.zeros((0, 3)) if boxes is None else np.asarray(boxes, dtype=float).reshape(-1, 3)
        self.state = np.zeros((n_points, 4))

    def reaction(self, pos, vel):
        """(n_points, 2) forces (F_gx, F_gy) for point positions and velocities (n_points, 2)."""
        f = np.zeros((pos.shape[0], 2))
        ground_reaction(np.asarray(pos, float), np.asarray(vel, float), self.boxes, *self.coeffs, self.state, f)
        return f
