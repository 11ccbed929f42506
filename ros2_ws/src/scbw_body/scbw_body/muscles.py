"""The nine muscles of each leg (Table 1): Eqs. 5-11.

Muscle order (Table 1): IP GM BFS VA TA SO RF BFL GC. Joint order: [ankle, knee, hip].
The paper's muscle "length" l (Eq. 11) grows as the muscle shortens: l = l_eq + A (Theta -
Theta_eq) with A's signs as in params (positive: the muscle pulls the joint towards larger
angle). So Eq. 7 gives passive tension when the muscle is stretched (l < l_eq), and Eq. 8
active tension when l is below the activation-shifted threshold l(act).
"""
from __future__ import annotations

import numpy as np

from scbw_core.jit import njit

MUSCLES = ("IP", "GM", "BFS", "VA", "TA", "SO", "RF", "BFL", "GC")


def passive_stiffness(A_T: np.ndarray, PCA: np.ndarray, ankle_stiffness: float) -> np.ndarray:
    """K_p (N/m) of each muscle, Section 2.1: K_p,i = c PCA_i with c fixed by the ankle's
    rotational stiffness K_r = A^T K_p A = ankle_stiffness (90 Nm/rad)."""
    c = ankle_stiffness / float(np.sum(A_T[0] ** 2 * PCA))
    return c * PCA


@njit
def activation_terms(act, K_ACT, B_ACT, alpha, beta, gamma, act_length, K_A, B_A, dl_act):
    """Eq. 9 and the threshold shift of Eq. 8 for one leg's activations act (9,):
    K_A = K_ACT (alpha [act]_+ + beta min(gamma [act]_+, 1)), B_A likewise with B_ACT, and
    l(act) - l_eq = act_length act (m), the length scale of act being choice C4."""
    for m in range(act.shape[0]):
        a = act[m] if act[m] > 0.0 else 0.0
        g = alpha * a + beta * min(gamma * a, 1.0)
        K_A[m] = K_ACT[m] * g
        B_A[m] = B_ACT[m] * g
        dl_act[m] = act_length[m] * act[m]


@njit
def muscle_step(theta, theta_dot, Theta_eq, A_T, K_p, B_p, K_A, B_A, dl_act, slack_viscosity, F, tau):
    """Forces F (legs, 9) in N and joint torques tau (legs, 3) in Nm of each leg's muscles:
    Eq. 11 (lengths, l - l_eq = A (Theta - Theta_eq)), Eq. 7 (passive force), Eq. 8 (active
    force, with Eq. 9's terms given), Eq. 10 (their sum, non-negative) and Eq. 5 (tau = A^T F).

    theta, theta_dot (legs, 3): joint angles [ankle, knee, hip] and rates; K_A, B_A, dl_act
    (legs, 9): Eq. 9 and l(act) - l_eq of the current activations (MuscleModel.activation_terms).
    slack_viscosity: True, Eq. 7 as printed, the bracket around stiffness and viscosity together, so a
    muscle shorter than l_eq still pulls while it lengthens fast; False (deviation D5): a muscle
    shorter than l_eq has no passive force.
    """
    for leg in range(theta.shape[0]):
        for j in range(3):
            tau[leg, j] = 0.0
        for m in range(A_T.shape[1]):
            dl = 0.0      # Eq. 11: l - l_eq = A (Theta - Theta_eq)
            dl_dot = 0.0  # dl/dt = A Theta_dot
            for j in range(3):
                dl += A_T[j, m] * (theta[leg, j] - Theta_eq[j])
                dl_dot += A_T[j, m] * theta_dot[leg, j]
            F_p = -K_p[m] * dl - B_p[m] * dl_dot                       # Eq. 7
            if dl > 0.0 and not slack_viscosity:                       # deviation D5: slack, no passive force
                F_p = 0.0
            if F_p < 0.0:
                F_p = 0.0
            stretch = dl_act[leg, m] - dl                              # Eq. 8: [l(act) - l]_+
            if stretch < 0.0:
                stretch = 0.0
            F_a = K_A[leg, m] * stretch - B_A[leg, m] * dl_dot
            Fm = F_p + F_a                                             # Eq. 10
            if Fm < 0.0:
                Fm = 0.0
            F[leg, m] = Fm
            for j in range(3):
                tau[leg, j] += A_T[j, m] * Fm                          # Eq. 5: tau_M = A^T F


class MuscleModel:
    """The nine muscles of each leg (Table 1, Section 2.1): Eq. 6's moment arms A^T, K_p derived
    from PCA and the ankle's stiffness (muscles.ankle_stiffness; passive_stiffness), B_p, K_ACT
    and B_ACT in the paper's ratios to it, and Eqs. 5-11 through muscle_step."""

    def __init__(self, params):
        m = params.muscles
        self.A_T = np.array([m.A_T_ankle, m.A_T_knee, m.A_T_hip])   # (3, 9): Eq. 6
        self.l_eq = m.l_eq.copy()
        self.K_p = passive_stiffness(self.A_T, m.PCA, m.ankle_stiffness)
        self.B_p = m.B_p_over_K_p * self.K_p
        self.K_ACT = m.K_ACT_over_K_p * self.K_p
        self.B_ACT = m.B_ACT_over_B_p * self.B_p
        self.alpha, self.beta, self.gamma = m.alpha, m.beta, m.gamma
        self.act_length = m.act_length.copy()
        self.Theta_eq = m.Theta_eq.copy()
        self.slack_viscosity = bool(m.slack_viscosity)


    def activation_terms(self, act: np.ndarray):
        """K_A(act) (N/m), B_A(act) (N s/m), l(act) - l_eq (m) for activations act (..., 9)."""
        act = np.ascontiguousarray(act, dtype=float)
        flat = act.reshape(-1, 9)
        K_A, B_A, dl_act = (np.empty_like(flat) for _ in range(3))
        for r in range(flat.shape[0]):
            activation_terms(flat[r], self.K_ACT, self.B_ACT, self.alpha, self.beta, self.gamma,
                             self.act_length, K_A[r], B_A[r], dl_act[r])
        return K_A.reshape(act.shape), B_A.reshape(act.shape), dl_act.reshape(act.shape)

    def step(self, theta, theta_dot, act):
        """Forces (legs, 9) and joint torques (legs, 3) at one instant, for activations (legs, 9)."""
        theta = np.atleast_2d(np.asarray(theta, float))
        theta_dot = np.atleast_2d(np.asarray(theta_dot, float))
        K_A, B_A, dl_act = self.activation_terms(np.atleast_2d(np.asarray(act, float)))
        F = np.empty((theta.shape[0], 9))
        tau = np.empty((theta.shape[0], 3))
        muscle_step(theta, theta_dot, self.Theta_eq, self.A_T, self.K_p, self.B_p, K_A, B_A, dl_act,
                    self.slack_viscosity, F, tau)
        return F, tau
