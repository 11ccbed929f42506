"""Forward bent walking (Section 3.2.3, Appendix C.2) on a fresh run of scenarios/bent_walking.toml, against
normal walking: what the paper says of it. "After some steps, walking converges to a steady motion with a
steady walking speed of 1.5 m/s"; "the hip is displaced backwards compared with its position of normal
walking"; "forward propulsion at toe-off is reduced because the upper body is already forward"."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_body.ground import contact_signal
from scbw_body.kinematics import leg_angles
from scbw_bringup import gait, gait_features as gf
from scbw_bringup.headless import Simulation
from scbw_bringup.run import summary_of
from scbw_core.params import load_scenario

SECONDS = 20.0
STEADY_FROM_S = 10.0          # the hip and propulsion are read from here on (the walk has formed)


def measured(params) -> dict:
    sim = Simulation(params, keep_muscles=False)
    sim.run(SECONDS)
    a = sim.rec.arrays()
    s = summary_of(sim, a)
    n0 = int(round(STEADY_FROM_S / sim.dt))
    R_t = contact_signal(a["grf_y"][:, 0::2], a["grf_y"][:, 1::2])
    s["hip_ahead_m"] = gait.hip_over_stance_ankle(sim.body.kin, a["q"][n0:], R_t[n0:])
    s["hip_ahead_by_leg_m"] = [gait.hip_over_stance_ankle(sim.body.kin, a["q"][n0:], R_t[n0:], legs=(leg,))
                               for leg in (0, 1)]
    weight = sim.body.anth.total_mass * params.simulation.gravity
    strides = gf.run_features(leg_angles(a["q"]), a["grf_x"], a["grf_y"], weight, sim.dt, last=5)
    s["propulsion_bw"] = float(np.mean([f["propulsion_bw"] for f in strides]))
    sim.close()
    return s


@pytest.fixture(scope="module")
def bent():
    return measured(load_scenario("bent_walking"))


@pytest.fixture(scope="module")
def normal(normal_walking):
    return measured(normal_walking)


def test_bent_walking_walks_at_the_papers_speed(bent):
    assert not bent["fell"], bent
    assert bent["strikes_alternate"] and bent["strides"] >= 24
    assert bent["limit_cycle_rms_deg"] is not None and bent["limit_cycle_rms_deg"] < 2.0
    assert abs(bent["mean_speed_mps"] - 1.5) <= 0.15            # "a steady walking speed of 1.5 m/s"


def test_the_trunk_is_bent_forward_towards_its_reference(bent, normal):
    """theta_tr,ref = 0.7 rad (40 deg) bends the trunk well beyond normal walking's lean; it does not reach
    the reference (30 deg on the mean, docs/MODEL.md)."""
    assert bent["trunk_pitch_deg"] > normal["trunk_pitch_deg"] + 10.0
    assert 25.0 < bent["trunk_pitch_deg"] < np.degrees(0.7)


def test_the_hip_stays_further_back_and_propulsion_is_smaller(bent, normal):
    """Over single support the hip lies 3.5 cm ahead of the stance ankle, against normal walking's 9.6 cm; the
    mean horizontal force of late stance (the propulsion, BW) is about nil, against normal walking's 0.046."""
    assert bent["hip_ahead_m"] < normal["hip_ahead_m"] - 0.04
    right, left = bent["hip_ahead_by_leg_m"]
    assert abs(right - left) < 0.02                     # on both legs alike: not a limp (search 7's fit limps)
    assert bent["propulsion_bw"] < 0.5 * normal["propulsion_bw"]
