"""Eq. 13 and Table 2: the five pulses' on and off times, per leg."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_spinal.pattern_generator import PatternGenerator

# Table 2 read in cycles: pulse i is on while |phase - phi_i| < arccos(h_i) / (2 pi), h_i = cos(c_i pi)
TABLE2 = {0: (0.38, 0.16), 1: (1.2, 0.2), 2: (0.705, 0.23), 3: (0.5275, 0.125)}


def edges(on, phase):
    """Phases (cycles) where a sampled on/off signal switches on and off."""
    d = np.diff(on.astype(int))
    return phase[1:][d == 1], phase[1:][d == -1]


def test_pulse_on_off_times_match_table_2(params):
    pg = PatternGenerator(params)
    f = params.pattern_generator.f_PG
    t = np.arange(0, 2.0 / f, 1e-5)                       # two cycles at 10 us resolution
    u = pg.pulses(t)
    phase_left = pg.phase(t)[:, 1]
    for i, (phi, c) in TABLE2.items():
        on, off = edges(u[:, 1, i] > 0, phase_left)
        expect_on, expect_off = (phi - c / 2) % 1.0, (phi + c / 2) % 1.0
        assert np.all(np.abs(on - expect_on) < 2e-5), (i, on, expect_on)
        assert np.all(np.abs(off - expect_off) < 2e-5), (i, off, expect_off)
    # the four pulses tile the cycle in the order u2, u1, u4, u3 (MODEL-NOTES), u5 fills the rest
    intervals = sorted((iv[0][0], i) for i, iv in enumerate(pg.on_intervals()))
    assert [i for _, i in intervals] == [1, 0, 3, 2]
    assert [round(a, 4) for a, _ in intervals] == [0.1, 0.3, 0.465, 0.59]
    on5 = u[:, 1, 4] > 0
    assert np.all(on5 == ~(u[:, 1, :4] > 0).any(axis=1))   # u5 exactly when no other pulse is on
    assert np.all(np.isin(u, [0.0, params.pattern_generator.m_PG]))


def test_legs_are_half_a_cycle_apart(params):
    pg = PatternGenerator(params)
    f = params.pattern_generator.f_PG
    t = np.arange(0, 3.0, 0.0005)
    u = pg.pulses(t)
    shift = int(round(0.5 / f / 0.0005))
    # right leg at t equals left leg at t + half a period (to within one sample at the edges)
    mismatch = np.mean(u[:-shift, 0] != u[shift:, 1])
    assert mismatch < 0.002


def test_W_PG_distributes_pulses_to_muscles(params):
    pg = PatternGenerator(params)
    u = np.zeros((1, 2, 5))
    u[0, 0, 3] = 1.0                                       # u_PG,4 (push-off) alone
    u_sp = pg.spinal_activation(u)
    assert u_sp[0, 0].tolist() == pytest.approx([0, 0, 0, 0, 0, 0.4, 0, 0, 0.3])   # SO, GC
    assert np.all(u_sp[0, 1] == 0)


def test_forward_end_phase_is_where_the_sampled_FOW_pulse_ends(params):
    """FOW (u_PG,5) ends, and weight acceptance begins, at u_PG,2's onset: 0.10 of the cycle for
    Table 2; the analytic value agrees with the end of the longest u_PG,5 run of the sampled Eq. 13."""
    pg = PatternGenerator(params)
    assert pg.forward_end_phase() == pytest.approx(0.10, abs=1e-12)
    f = params.pattern_generator.f_PG
    t = np.arange(0, 1.0 / f, 1e-5)
    phase_left = pg.phase(t)[:, 1]
    on5 = pg.pulses(t)[:, 1, 4] > 0
    start = np.flatnonzero(~on5)[0]
    order = np.roll(np.arange(on5.size), -start)       # walk the cycle from a sample with u5 off
    runs, n = [], 0
    for k in order:
        if on5[k]:
            n += 1
        elif n:
            runs.append((n, phase_left[k]))
            n = 0
    if n:                                              # a run that ends where the walk began
        runs.append((n, phase_left[start]))
    assert len(runs) == 2                              # FOW and the 3.8-ms blip between u1 and u4 (C11)
    assert max(runs)[1] == pytest.approx(pg.forward_end_phase(), abs=2e-5)
    moved = params.with_values({"pattern_generator.phi[1]": 1.25}, origin="test")   # u2 later by 0.05
    assert PatternGenerator(moved).forward_end_phase() == pytest.approx(0.15, abs=1e-12)


@pytest.mark.parametrize("scenario", [None, "normal_walking"])
def test_onset_phase_is_where_each_sampled_pulse_switches_on(params, scenario):
    """Table 2's (the paper's parameters) and the default's fitted epochs (D4)."""
    from scbw_core.params import load_scenario
    p = params if scenario is None else load_scenario(scenario)
    pg = PatternGenerator(p)
    t = np.arange(0, 2.0 / pg.f_PG, 1e-5)
    u, phase_right = pg.pulses(t), pg.phase(t)[:, 0]
    for i in range(4):
        on, _ = edges(u[:, 0, i] > 0, phase_right)
        assert len(on) >= 1 and np.all(np.abs(on - pg.onset_phase(i)) < 2e-5), (i, on, pg.onset_phase(i))
    table2 = PatternGenerator(params)
    if scenario is None:
        assert pg.onset_phase(2) == pytest.approx(0.59)
    else:                                                 # the default moved u_PG,1 by 0.10 of a cycle (D4)
        assert max(abs(pg.onset_phase(i) - table2.onset_phase(i)) for i in range(4)) > 0.05



def test_next_onset_time_is_the_first_switch_on_from_then(params):
    from scbw_core.params import load_scenario
    pg = PatternGenerator(load_scenario("normal_walking"))
    for leg in (0, 1):
        for t_from in (0.0, 3.217, 10.5):
            t_on = pg.next_onset_time(2, leg, t_from)
            assert t_from <= t_on < t_from + 1.0 / pg.f_PG
            u3 = pg.pulses([t_on - 1e-6, t_on + 1e-6])[:, leg, 2]
            assert u3[0] == 0 and u3[1] > 0, (leg, t_from, t_on)
