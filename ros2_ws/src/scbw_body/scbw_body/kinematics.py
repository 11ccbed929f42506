"""Planar kinematics of the 7-segment body in the joint convention of Eq. 18.

Generalised coordinates (the PyBullet joint order):
    q = [x_hip, z_hip, phi_tr, theta_h_R, theta_k_R, theta_a_R, theta_h_L, theta_k_L, theta_a_L]

Angles (rad), sagittal plane, x forward, z up:
- phi (segment pitch) is measured from the vertical, positive when the segment's upper end
  lies ahead of its lower end; phi_tr is the trunk pitch theta_tr of Eq. 24.
- Joint angles follow Eq. 18, where the stance-leg chain from the foot up gives the shank
  pitch theta_a, the thigh pitch theta_a + theta_k and the trunk pitch theta_a + theta_k +
  theta_h. Hence theta_h = phi_tr - phi_thigh (hip flexion +), theta_k = phi_thigh -
  phi_shank (knee flexion -, range [-160 deg, 0] of Eq. 1), theta_a = phi_shank - phi_foot
  (dorsiflexion +; equal to the shank pitch when the foot is flat).
Per-leg model arrays use the paper's joint order [ankle, knee, hip] and leg order
[right, left].
"""
from __future__ import annotations

import math

import numpy as np

from scbw_core.jit import njit
from .anthropometry import Anthropometry

X, Z, PITCH = 0, 1, 2
HIP, KNEE, ANKLE = 0, 1, 2          # offsets inside a leg's block of q
LEG_BASE = (3, 6)                   # first q index of the right and left leg
STICK_KNEE = (2, 6)                 # joint_positions: index of each leg's knee; its ankle, heel and toe follow
N_Q = 9
LEGS = ("right", "left")
JOINTS = ("ankle", "knee", "hip")   # the paper's order of per-leg joint vectors
POINTS = ("heel", "toe")


# q indices of [[ankle, knee, hip] right, [ankle, knee, hip] left]
LEG_JOINTS_IN_Q = np.array([b + j for b in LEG_BASE for j in (ANKLE, KNEE, HIP)])


def leg_angles(q) -> np.ndarray:
    """The Eq. 18 joint angles, legs [right, left] x joints [ankle, knee, hip] (rad), of
    generalised coordinates q (9,) -> (2, 3) or (n, 9) -> (n, 2, 3); of their rates when
    given qdot (rad/s)."""
    q = np.asarray(q)
    return q[..., LEG_JOINTS_IN_Q].reshape(q.shape[:-1] + (2, 3))


def q_from_leg_angles(x_hip: float, z_hip: float, phi_tr: float, theta) -> list[float]:
    """q from the hip position, the trunk pitch and [[a, k, h] right, [a, k, h] left]."""
    q = [x_hip, z_hip, phi_tr] + [0.0] * 6
    for leg, b in enumerate(LEG_BASE):
        q[b + ANKLE], q[b + KNEE], q[b + HIP] = (float(v) for v in theta[leg])
    return q


@njit
def contact_points(q, qd, L_th, L_sh, foot_pts, pos, vel, lev):
    """Heel and toe of both feet, order [R heel, R toe, L heel, L toe].

    foot_pts (2, 2): heel and toe (x, z) in the foot frame. Writes positions pos (4, 2),
    velocities vel (4, 2) and lev (4, 6): the derivatives of each point's position with
    respect to the thigh, shank and foot pitches, which `add_point_forces` uses for J^T F.
    """
    for leg in range(2):
        b = 3 + 3 * leg
        ph = q[2] - q[b]
        ps = ph - q[b + 1]
        pf = ps - q[b + 2]
        wh = qd[2] - qd[b]
        ws = wh - qd[b + 1]
        wf = ws - qd[b + 2]
        sh, ch = math.sin(ph), math.cos(ph)
        ss, cs = math.sin(ps), math.cos(ps)
        sf, cf = math.sin(pf), math.cos(pf)
        ax = q[0] - L_th * sh - L_sh * ss            # ankle
        az = q[1] - L_th * ch - L_sh * cs
        gthx, gthz = -L_th * ch, L_th * sh           # d(point)/d(phi_thigh)
        gshx, gshz = -L_sh * cs, L_sh * ss           # d(point)/d(phi_shank)
        avx = qd[0] + gthx * wh + gshx * ws
        avz = qd[1] + gthz * wh + gshz * ws
        for j in range(2):
            i = 2 * leg + j
            dx, dz = foot_pts[j, 0], foot_pts[j, 1]
            gfx = -dx * sf + dz * cf                 # d(point)/d(phi_foot)
            gfz = -dx * cf - dz * sf
            pos[i, 0] = ax + dx * cf + dz * sf
            pos[i, 1] = az - dx * sf + dz * cf
            vel[i, 0] = avx + gfx * wf
            vel[i, 1] = avz + gfz * wf
            lev[i, 0], lev[i, 1], lev[i, 2], lev[i, 3], lev[i, 4], lev[i, 5] = gthx, gthz, gshx, gshz, gfx, gfz


@njit
def add_point_forces(lev, f, Q):
    """Q += J^T F for point forces f (4, 2) = (F_x, F_z) at the contact points."""
    for i in range(lev.shape[0]):
        Fx, Fz = f[i, 0], f[i, 1]
        if Fx == 0.0 and Fz == 0.0:
            continue
        b = 3 + 3 * (i // 2)
        m_f = Fx * lev[i, 4] + Fz * lev[i, 5]
        m_s = Fx * lev[i, 2] + Fz * lev[i, 3]
        m_t = Fx * lev[i, 0] + Fz * lev[i, 1]
        Q[0] += Fx
        Q[1] += Fz
        Q[2] += m_t + m_s + m_f
        Q[b] -= m_t + m_s + m_f
        Q[b + 1] -= m_s + m_f
        Q[b + 2] -= m_f


class PlanarKinematics:
    """Positions, velocities and force Jacobians of the heel and toe points, and COMs."""

    def __init__(self, anth: Anthropometry):
        self.anth = anth
        self.L_th = anth.thigh.length
        self.L_sh = anth.shank.length
        self.foot_points = (anth.foot.heel, anth.foot.toe)
        self.foot_pts = np.array(self.foot_points, dtype=float)

    def segment_pitches(self, q) -> list[tuple[float, float, float]]:
        """[(phi_thigh, phi_shank, phi_foot) right, (...) left] from q."""
        out = []
        for b in LEG_BASE:
            ph = q[PITCH] - q[b + HIP]
            ps = ph - q[b + KNEE]
            out.append((ph, ps, ps - q[b + ANKLE]))
        return out

    def contact_points(self, q, qd):
        """Positions (4, 2), velocities (4, 2) and force levers (4, 6) of the contact points."""
        pos, vel, lev = np.empty((4, 2)), np.empty((4, 2)), np.empty((4, 6))
        contact_points(np.asarray(q, float), np.asarray(qd, float), self.L_th, self.L_sh, self.foot_pts,
                       pos, vel, lev)
        return pos, vel, lev

    def joint_positions(self, q) -> list[tuple[float, float]]:
        """Stick-figure points: trunk top, hip, then knee, ankle, heel, toe of each leg (from STICK_KNEE[leg])."""
        a = self.anth
        L = a.trunk.length
        pts = [(q[X] + L * math.sin(q[PITCH]), q[Z] + L * math.cos(q[PITCH])), (q[X], q[Z])]
        for (ph, ps, pf) in self.segment_pitches(q):
            kx, kz = q[X] - self.L_th * math.sin(ph), q[Z] - self.L_th * math.cos(ph)
            ax, az = kx - self.L_sh * math.sin(ps), kz - self.L_sh * math.cos(ps)
            pts += [(kx, kz), (ax, az)]
            for dx, dz in self.foot_points:
                pts.append((ax + dx * math.cos(pf) + dz * math.sin(pf), az - dx * math.sin(pf) + dz * math.cos(pf)))
        return pts
