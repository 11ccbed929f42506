"""Segment properties of the planar body from Appendix A (fractions of h_t and m_t)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Segment:
    mass: float          # kg
    inertia: float       # kg m^2, about the segment COM, sagittal axis
    length: float        # m (0 for the foot, see Foot)
    com_from_lower: float  # m, r_i of Eq. 18: COM distance from the lower (distal) end


@dataclass(frozen=True)
class Foot:
    """Triangular foot in its own frame: origin at the ankle, x forward, z up (foot flat)."""

    mass: float
    inertia: float
    heel: tuple[float, float]  # (x, z) of the heel contact point
    toe: tuple[float, float]   # (x, z) of the toe contact point
    com: tuple[float, float]   # (x, z) of the foot COM


@dataclass(frozen=True)
class Anthropometry:
    trunk: Segment
    thigh: Segment
    shank: Segment
    foot: Foot

    @property
    def total_mass(self) -> float:
        return self.trunk.mass + 2 * (self.thigh.mass + self.shank.mass + self.foot.mass)

    @property
    def leg_length(self) -> float:
        """Hip to sole with the leg straight and the foot flat, m."""
        return self.thigh.length + self.shank.length - self.foot.heel[1]


def from_params(params) -> Anthropometry:
    """Appendix A: masses, inertias, lengths and COM distances as fractions of m_t, h_t."""
    a = params.anthropometry
    h, m = a.h_t, a.m_t
    mf, jf, lf, cf = a.mass_fraction, a.inertia_fraction, a.length_fraction, a.com_from_lower_end_fraction

    def seg(i: int) -> Segment:
        return Segment(mf[i] * m, jf[i] * m * h * h, lf[i] * h, cf[i] * h)

    foot_h = a.foot_height_fraction * h
    heel_x = -a.ankle_from_heel_fraction * h
    foot = Foot(
        mass=mf[3] * m,
        inertia=jf[3] * m * h * h,
        heel=(heel_x, -foot_h),
        toe=(heel_x + a.foot_length_fraction * h, -foot_h),
        com=(heel_x + a.foot_com_from_heel_fraction * h, -foot_h + a.foot_com_height_fraction * h),
    )
    return Anthropometry(seg(0), seg(1), seg(2), foot)


def com_weights_eq18(anth: Anthropometry) -> np.ndarray:
    """The linearised COM weights p of Eq. 18 that Appendix A implies (for comparison with C.1)."""
    m1, m2, m3 = anth.shank.mass, anth.thigh.mass, anth.trunk.mass
    r1, r2, r3 = anth.shank.com_from_lower, anth.thigh.com_from_lower, anth.trunk.com_from_lower
    l1, l2 = anth.shank.length, anth.thigh.length
    msum = m1 + m2 + m3
    return np.array([(m1 * r1 + m2 * (l1 + r2) + m3 * (l1 + l2 + r3)) / msum,
                     (m2 * r2 + m3 * l2) / msum,
                     m3 * r3 / msum])
