"""Excitation-activation coupling EC(s) = rho^2 / (s + rho)^2: Eqs. 2-3.

act = EC(s) u_alpha, discretised exactly for an input held over each step of length dt:
state x = [x1, x2] per muscle, x1' = rho (u - x1), x2' = rho (x1 - x2), act = x2.
"""
from __future__ import annotations

import math

import numpy as np

from scbw_core.jit import njit


def ec_transition(rho: float, dt: float):
    """(Phi, Gamma) of the exact one-step update x_{k+1} = Phi x_k + Gamma u_k of EC(s) =
    rho^2 / (s + rho)^2 (Eqs. 2-3) over a step dt (s) held constant (rho in rad/s)."""
    e = math.exp(-rho * dt)
    return np.array([[e, 0.0], [rho * dt * e, e]]), np.array([1.0 - e, 1.0 - e * (1.0 + rho * dt)])


@njit
def ec_step(x, u, Phi, Gamma, act):
    """One step of Eqs. 2-3 for every muscle: act = x2 (now), then x <- Phi x + Gamma u.

    x (2, m) filter state, u (m,) alpha-motor commands held over the step, act (m,) output.
    """
    for j in range(x.shape[1]):
        x1, x2 = x[0, j], x[1, j]
        act[j] = x2
        x[0, j] = Phi[0, 0] * x1 + Gamma[0] * u[j]
        x[1, j] = Phi[1, 0] * x1 + Phi[1, 1] * x2 + Gamma[1] * u[j]


class ExcitationContraction:
    """EC(s) of m muscles, starting at rest (x = 0)."""

    def __init__(self, rho: float, dt: float, width: int):
        self.rho = rho
        self.Phi, self.Gamma = ec_transition(rho, dt)
        self.x = np.zeros((2, width))

    def run(self, u: np.ndarray) -> np.ndarray:
        """act at each step of a sequence of inputs u (n, m); advances the state."""
        act = np.empty_like(u, dtype=float)
        for k in range(u.shape[0]):
            ec_step(self.x, np.ascontiguousarray(u[k], dtype=float), self.Phi, self.Gamma, act[k])
        return act

    @staticmethod
    def step_response(rho: float, t):
        """Continuous-time unit-step response of EC(s): 1 - e^{-rho t} (1 + rho t)."""
        t = np.asarray(t, dtype=float)
        return 1.0 - np.exp(-rho * t) * (1.0 + rho * t)
