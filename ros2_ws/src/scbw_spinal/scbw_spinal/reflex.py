"""Segmental spinal reflex (pre-synaptic inhibition): Eq. 15."""
from __future__ import annotations

import numpy as np

from scbw_core.jit import njit


@njit
def reflex_command(theta_pr_hat, theta_th, sign, W_reflex, out):
    """Eq. 15 into out (n, legs, 9): -sum_j 1[sign_j (theta_pr_hat_j - theta_th_j) > 0] W_reflex[j].

    theta_pr_hat (n, legs, 3); theta_th (n, legs, 3) (broadcast by the caller)."""
    for k in range(out.shape[0]):
        for leg in range(out.shape[1]):
            for m in range(out.shape[2]):
                out[k, leg, m] = 0.0
            for j in range(theta_pr_hat.shape[2]):
                if sign[j] * (theta_pr_hat[k, leg, j] - theta_th[k, leg, j]) > 0.0:
                    for m in range(out.shape[2]):
                        out[k, leg, m] += W_reflex[j, m]
            for m in range(out.shape[2]):
                out[k, leg, m] = -out[k, leg, m]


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
        theta_pr_hat = np.asarray(theta_pr_hat, dtype=float)
        if theta_th is not None and np.shape(theta_th) == theta_pr_hat.shape:      # per sample (n, legs, 3)
            th = np.ascontiguousarray(theta_th, dtype=float)
        else:                 # one set for all samples, copied to each (numba is slow to take a broadcast view)
            th = np.empty(theta_pr_hat.shape)
            th[...] = self.theta_th if theta_th is None else theta_th
        out = np.empty(theta_pr_hat.shape[:2] + (self.W_reflex.shape[1],))
        reflex_command(theta_pr_hat, th, self.sign, self.W_reflex, out)
        return out
