"""Knee lock against hyperextension (and the flexion limit): Eq. 1."""
from __future__ import annotations

from scbw_core.jit import njit


@njit
def knee_lock_torque(theta, theta_dot, K_k, B_k, theta_min, theta_max):
    """tau_lock of Eq. 1 (Nm) for a knee at angle theta (rad, flexion negative)."""
    if theta > theta_max:
        return min(K_k * (theta_max - theta) - B_k * theta_dot, 0.0)
    if theta < theta_min:
        return max(K_k * (theta_min - theta) - B_k * theta_dot, 0.0)
    return 0.0


class KneeLock:
    def __init__(self, params):
        k = params.knee_lock
        self.K_k, self.B_k = k.K_k, k.B_k
        self.theta_min, self.theta_max = k.theta_min, k.theta_max

    def torque(self, theta: float, theta_dot: float) -> float:
        return knee_lock_torque(theta, theta_dot, self.K_k, self.B_k, self.theta_min, self.theta_max)
