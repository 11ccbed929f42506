"""The vestibulospinal trunk reflex: Eq. 24."""
from __future__ import annotations

import numpy as np

from scbw_core.jit import njit


@njit
def ves_command(theta_tr_hat, theta_tr_hat_dot, k_p, b_p, theta_tr_ref, W_ves, u_ves):
    """Eq. 24 into u_ves (n, 9): W_ves (k_p (theta_tr_ref - theta_tr_hat) - b_p d(theta_tr_hat)/dt)."""
    for k in range(theta_tr_hat.shape[0]):
        e = k_p * (theta_tr_ref - theta_tr_hat[k]) - b_p * theta_tr_hat_dot[k]
        for m in range(W_ves.shape[0]):
            u_ves[k, m] = e * W_ves[m]


class VestibulospinalReflex:
    """The vestibulospinal trunk reflex (Eq. 24) with Appendix C's k_p, b_p, W_ves and the trunk
    reference theta_tr,ref (rad, forward +)."""

    def __init__(self, params):
        v = params.vestibulospinal
        self.k_p, self.b_p = v.k_p, v.b_p
        self.theta_tr_ref = v.theta_tr_ref
        self.W_ves = v.output_scale * v.W_ves      # output_scale: choice C20

    def command(self, theta_tr_hat: np.ndarray, theta_tr_hat_dot: np.ndarray) -> np.ndarray:
        """Eq. 24, u_ves = W_ves (k_p (theta_tr_ref - theta_tr_hat) - b_p d(theta_tr_hat)/dt): (n, 9),
        from the delayed trunk-pitch estimate theta_tr_hat (n,) in rad and its rate in rad/s."""
        th = np.ascontiguousarray(theta_tr_hat, dtype=float)
        u_ves = np.empty((th.shape[0], self.W_ves.shape[0]))
        ves_command(th, np.ascontiguousarray(theta_tr_hat_dot, dtype=float), self.k_p, self.b_p, self.theta_tr_ref,
                    self.W_ves, u_ves)
        return u_ves
