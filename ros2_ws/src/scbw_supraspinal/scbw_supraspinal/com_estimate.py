"""Linear estimate of the COM position relative to the stance foot: Eqs. 18-19."""
from __future__ import annotations

import numpy as np


def x_com_hat(p: np.ndarray, theta_hat: np.ndarray) -> np.ndarray:
    """x_com_hat = p^T theta_hat (Eq. 19), m; theta_hat (..., 3) delayed [ankle, knee, hip] angles."""
    return theta_hat @ p
