"""The stationary ball of Section 3.2.1 (kicking a ball during walking): the kick's reaction on
the right foot, F_x = -90 cos 30 deg, F_y = -90 sin 30 deg (N), "applied on the right foot at
instant of kicking for 50 ms". Where the ball lies and when that instant comes is choice C29."""
from __future__ import annotations

import numpy as np

RIGHT_TOE = 1            # index of the right toe among the contact points [R heel, R toe, L heel, L toe]


class Ball:
    """A ball of diameter ball.diameter whose back lies at x = ball.x on the path (m). The kick
    starts at the first step at which the right toe moves past ball.x, at a height between the
    ground's and the ball's top (the toe meeting the ball); from then on the force acts on the
    right toe for ball.duration. Once kicked, the ball is gone. Checked step by step, so the
    instant does not depend on how the run is cut into windows."""

    def __init__(self, params, kin, q0):
        b = params.ball
        self.enabled = bool(b.enabled)
        self.x, self.diameter = float(b.x), float(b.diameter)
        self.force = np.array(b.force, dtype=float)                 # (F_x, F_y) N on the right toe
        self.steps = int(round(b.duration / params.simulation.dt))
        self.kin = kin
        self.kick_step: int | None = None                           # the first step of the kick
        self._toe_x = self._toe(q0)[0]                               # where the toe was at the last check

    @property
    def waiting(self) -> bool:
        """The ball lies on the path, not yet kicked."""
        return self.enabled and self.kick_step is None

    def _toe(self, q) -> np.ndarray:
        return self.kin.contact_points(np.asarray(q, dtype=float), np.zeros(len(q)))[0][RIGHT_TOE]

    def reached(self, step: int, q, ground_height) -> bool:
        """Whether the right toe, at configuration q of `step`, has just met the ball (kick_step is
        then `step`). ground_height(x): f_gy(x) of Eq. 29, m."""
        if not self.waiting:
            return False
        toe = self._toe(q)
        before, self._toe_x = self._toe_x, toe[0]
        floor = ground_height(toe[0])
        if before < self.x <= toe[0] and floor < toe[1] <= floor + self.diameter:
            self.kick_step = step
            return True
        return False

    def forces(self, step0: int, n: int) -> np.ndarray | None:
        """The kick's point forces (n, 4, 2) over the window of steps step0.. (BodyModel.external's
        layout), or None when it does not act in them."""
        if self.kick_step is None:
            return None
        k = np.arange(step0, step0 + n)
        on = (k >= self.kick_step) & (k < self.kick_step + self.steps)
        if not on.any():
            return None
        f = np.zeros((n, 4, 2))
        f[on, RIGHT_TOE] = self.force
        return f


def kick_step_of(params, q, steps) -> int | None:
    """The first step of the kick in a recorded run: Ball.reached, the rule the body applies as it
    steps, read over the run's configurations q (n, 9) at steps (n,) (its /scbw/body_state, e.g. a
    graph run's, whose body node keeps the Ball to itself; sample k is the state at t = k dt, read
    before step k), from Appendix C's initial state as the body starts. The samples must run from
    step 0 without a gap (a ValueError says so otherwise: a gap could hide the crossing). None when
    the ball is off or the toe never met it."""
    from .anthropometry import from_params
    from .body_model import initial_state, obstacle_boxes
    from .ground import ground_height
    from .kinematics import PlanarKinematics

    if not params.ball.enabled:
        return None
    steps = np.asarray(steps)
    if len(steps) and (steps[0] != 0 or np.any(np.diff(steps) != 1)):
        raise ValueError("the recorded body state does not run from step 0 without a gap: the kick cannot be read")
    kin = PlanarKinematics(from_params(params))
    boxes = obstacle_boxes(params)
    ball = Ball(params, kin, initial_state(params, kin)[0])
    height = lambda x: float(ground_height(x, boxes))
    for step, qi in zip(steps, np.asarray(q, dtype=float)):
        if ball.reached(int(step), qi, height):
            return ball.kick_step
    return None
