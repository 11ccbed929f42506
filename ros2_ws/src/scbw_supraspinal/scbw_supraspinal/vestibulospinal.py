"""The vestibulospinal trunk reflex: Eq. 24."""
from __future__ import annotations

import numpy as np


class VestibulospinalReflex:
    def __init__(self, params):
        v = params.vestibulospinal
        self.k_p, self.b_p = v.k_p, v.b_p
        self.theta_tr_ref = v.theta_tr_ref
        self.W_ves = v.output_scale * v.W_ves      # output_scale: choice C20

    def command(self, theta_tr_hat: np.ndarray, theta_tr_hat_dot: np.ndarray) -> np.ndarray:
        """u_ves = W_ves (k_p (theta_tr_ref - theta_tr_hat) - b_p d(theta_tr_hat)/dt): (n, 9)."""
        e = self.k_p * (self.theta_tr_ref - theta_tr_hat) - self.b_p * theta_tr_hat_dot
        return e[:, None] * self.W_ves
