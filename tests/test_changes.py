"""Values changed during a run (`scbw run --headless --change T KEY=V`, Simulation.changed): the run
goes on from its state with the new values, is the same run where nothing changes, and refuses what
cannot change once the body and the delay lines are built."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_bringup.headless import Simulation
from scbw_bringup.run import run_headless
from scbw_core.params import ParamError


def test_a_change_to_the_same_value_is_the_same_run(normal_walking):
    same = {"vestibulospinal.output_scale": normal_walking.vestibulospinal.output_scale}
    plain = run_headless(normal_walking, 3.0, progress=False)
    changed = run_headless(normal_walking, 3.0, progress=False, changes=[(1.2345, same)])
    assert changed.pop("changes") == [{"t_s": 1.2345, "values": same}]
    for s in (plain, changed):
        s.pop("wall_time_s"), s.pop("real_time_factor")
    assert changed == plain


def test_a_change_acts_from_its_time_on_and_the_recording_goes_on(normal_walking):
    """Without the cerebellar channel from 2 s on, the body is where the unchanged run is up to 2 s and
    leaves it after; the changed run's recording holds the whole run."""
    a, b = Simulation(normal_walking, keep_muscles=False), Simulation(normal_walking, keep_muscles=False)
    a.run(2.0)
    b.run(2.0)
    b = b.changed({"cerebrocerebellum.output_scale": 0.0})
    a.run(1.0)
    b.run(1.0)
    qa, qb = a.rec.arrays()["q"], b.rec.arrays()["q"]
    assert qa.shape == qb.shape == (6000, 9)
    assert np.array_equal(qa[:4000], qb[:4000])
    assert np.abs(qa[-1] - qb[-1]).max() > 1e-3          # u_d is the larger loop: the runs part within a second
    a.close()
    b.close()


@pytest.mark.parametrize("key, value", [("delays.T_sp[0]", 0.02), ("simulation.dt", 0.00025),
                                        ("anthropometry.h_t", 1.7), ("initial_state.theta_right[0]", 0.1),
                                        ("pattern_generator.leading_leg_phase", 0.2)])
def test_what_shapes_the_body_or_the_delays_cannot_change_during_a_run(normal_walking, key, value):
    sim = Simulation(normal_walking, keep_muscles=False)
    sim.run(0.1)
    with pytest.raises(ParamError, match=rf"{key.split('[')[0]}.*cannot change during a run"):
        sim.changed({key: value})
    sim.run(0.1)                                          # refused: the run goes on as it was
    assert sim.t == pytest.approx(0.2)
    sim.close()


def test_a_new_rhythm_goes_on_from_the_present_phase(normal_walking):
    """f_PG changed at 2.5 s: each leg's pattern-generator phase is where it was, and from there it advances at
    the new f_PG (Eq. 13's phase f_PG t + s_leg, s_leg moved with it; taken literally, the same s_leg with a
    new f_PG would jump each leg by 0.05 f_PG t = 0.17 of a cycle here)."""
    sim = Simulation(normal_walking, keep_muscles=False)
    sim.run(2.5)
    f = normal_walking.pattern_generator.f_PG
    before = sim.spinal.pg.phase(sim.t)
    sim = sim.changed({"pattern_generator.f_PG": 1.05 * f})
    np.testing.assert_allclose(sim.spinal.pg.phase(sim.t), before, atol=1e-12)
    advanced = (sim.spinal.pg.phase(sim.t + 0.1) - before) % 1.0
    np.testing.assert_allclose(advanced, 1.05 * f * 0.1, atol=1e-12)
    sim.run(0.5)                                          # and the run goes on
    assert sim.t == pytest.approx(3.0)
    sim.close()
