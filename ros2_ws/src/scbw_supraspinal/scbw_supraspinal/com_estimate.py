"""Linear estimate of the COM position relative to the stance foot: Eqs. 18-19."""
from __future__ import annotations

import numpy as np


def x_com_hat(p: np.ndarray, theta_hat: np.ndarray) -> np.ndarray:
    """x_com_hat = p^T theta_hat (Eq. 19), m; theta_hat (..., 3) delayed [ankle, knee, hip] angles."""
    return theta_hat @ p


def shank_pitch_reading(theta: np.ndarray, theta_dot: np.ndarray, theta_tr: np.ndarray,
                        theta_tr_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 18's theta_a read as the shank's pitch (choice C27, `cerebrocerebellum.ankle_angle =
    "shank"`): theta (n, 2, 3) [ankle, knee, hip] joint angles (rad) of both legs, theta_dot their
    rates (rad/s), theta_tr (n,) the trunk pitch and theta_tr_dot its rate. The trunk pitch is
    phi_foot + theta_a + theta_k + theta_h, so the shank pitch phi_foot + theta_a is
    theta_tr - theta_k - theta_h: the angle whose sine Eq. 18 takes, equal to the joint angle while
    the foot is flat. Returns copies of theta and theta_dot with the ankle column replaced."""
    th = np.array(theta, dtype=float, copy=True)
    thd = np.array(theta_dot, dtype=float, copy=True)
    th[..., 0] = np.asarray(theta_tr, dtype=float)[:, None] - th[..., 1] - th[..., 2]
    thd[..., 0] = np.asarray(theta_tr_dot, dtype=float)[:, None] - thd[..., 1] - thd[..., 2]
    return th, thd
