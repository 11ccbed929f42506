"""The stationary ball of Section 3.2.1 (kicking a ball during walking): the kick's reaction on
the right foot, F_x = -90 cos 30 deg, F_y = -90 sin 30 deg (N), "applied on the right foot at
instant of kicking for 50 ms". Where the ball lies and when that instant comes is choice C29."""
from __future__ import annotations

import numpy as np

RIGHT_TOE = 1            # index of the right toe among the contact points [R heel, R toe, L heel, L toe]


class Ball:
    """A ball at x = ball.x on the path (m). The kick starts at the first window start at which the
    right toe, off the ground, has reached it; from then on the force acts on the right toe for
    ball.duration. Once kicked, the ball is gone."""

    def __init__(self, params, kin):
        b = params.ball
        self.enabled = bool(b.enabled)
        self.x = float(b.x)
        self.force = np.array(b.force, dtype=float)                 # (F_x, F_y) N on the right toe
        self.steps = int(round(b.duration / params.simulation.dt))
        self.kin = kin
        self.kick_step: int | None = None                           # the first step of the kick

    def forces(self, step0: int, n: int, q, ground_height) -> np.ndarray | None:
        """External point forces (n, 4, 2) over the window of steps step0.. from the body's
        configuration q at its start (BodyModel.external's layout), or None when none acts.
        ground_height(x): f_gy(x) of Eq. 29, m."""
        if not self.enabled:
            return None
        if self.kick_step is None:
            toe = self.kin.contact_points(q, np.zeros_like(q))[0][RIGHT_TOE]
            if toe[0] >= self.x and toe[1] > ground_height(toe[0]):
                self.kick_step = step0
            else:
                return None
        k = np.arange(step0, step0 + n)
        on = (k >= self.kick_step) & (k < self.kick_step + self.steps)
        if not on.any():
            return None
        f = np.zeros((n, 4, 2))
        f[on, RIGHT_TOE] = self.force
        return f
