"""Segmental spinal reflex (pre-synaptic inhibition): Eq. 15."""
from __future__ import annotations

import numpy as np


class SegmentalReflex:
    """u_reflex = -W_reflex 1[theta_pr_hat - theta_th]_+ (Eq. 15).

    theta_pr_hat: the leg's own joint angles [ankle, knee, hip] delayed by T_pr. A joint
    exceeds its threshold when exceed_sign (theta - theta_th) > 0 (choice C13: the knee,
    flexion negative, is inhibited beyond theta_th,k). W_reflex = rho [rows] with rho > m_PG.
    """

    def __init__(self, params):
        r = params.reflex
        self.theta_th = r.theta_th.copy()
        self.sign = r.exceed_sign.copy()
        self.W_reflex = r.W_reflex_rho * r.W_reflex      # (3, 9)

    def command(self, theta_pr_hat: np.ndarray, theta_th: np.ndarray | None = None) -> np.ndarray:
        """(n, 2, 9) reflex command from delayed joint angles (n, 2, 3); theta_th may be (n, 2, 3)."""
        th = self.theta_th if theta_th is None else theta_th
        exceeded = (self.sign * (theta_pr_hat - th)) > 0.0
        n, legs, joints = exceeded.shape
        return -(exceeded.reshape(n * legs, joints) @ self.W_reflex).reshape(n, legs, -1)   # one 2-D product
