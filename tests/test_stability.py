"""The twin-run stability estimate (scbw_bringup.stability): an unperturbed twin is the same
run to the bit, and in the linear regime the deviation scales with the perturbation while the
growth per cycle does not. A run's state can be copied to go on with another step
(Simulation.coarsened, the integration test's copies)."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_bringup.stability import coordinate_names, growth_per_cycle, perturbation_growth


def test_an_unperturbed_twin_is_the_same_run(normal_walking):
    r = perturbation_growth(normal_walking, at_cycle=2, cycles=3, eps=0.0)
    assert r["deviation"] == [0.0, 0.0, 0.0]
    assert r["multiplier"] is None
    assert r["fall_s"][0] == r["fall_s"][1]


def test_deviation_is_linear_in_the_perturbation_and_the_growth_is_not(normal_walking):
    small = perturbation_growth(normal_walking, at_cycle=3, cycles=3, eps=1e-7)
    large = perturbation_growth(normal_walking, at_cycle=3, cycles=3, eps=1e-6)
    assert len(small["deviation"]) == len(large["deviation"]) == 3
    for s, l in zip(small["deviation"], large["deviation"]):
        assert l / s == pytest.approx(10.0, rel=0.1)
    assert small["multiplier"] == pytest.approx(large["multiplier"], rel=0.1)
    assert small["perturbed_at_s"] == pytest.approx(3 / normal_walking.pattern_generator.f_PG, abs=0.015)


def test_growth_per_cycle_known_answers():
    assert growth_per_cycle([1e-5, 2e-5, 4e-5, 8e-5]) == pytest.approx(2.0)
    assert growth_per_cycle([9.0, 3.0, 1.0]) == pytest.approx(1.0 / 3.0)
    assert growth_per_cycle([2.0, 0.0, 8.0]) == pytest.approx(2.0)        # two cycles apart
    assert growth_per_cycle([0.0, 1.0, float("nan"), 9.0]) == pytest.approx(3.0)         # cycles 1 and 3
    assert growth_per_cycle([0.0, 0.0]) is None and growth_per_cycle([5.0]) is None


def test_bad_arguments_are_refused(normal_walking):
    assert len(coordinate_names()) == 18 and coordinate_names()[11] == "trunk_pitch_rate"
    with pytest.raises(ValueError, match="unknown coordinate"):
        perturbation_growth(normal_walking, coordinate="trunk")
    with pytest.raises(ValueError, match="cycles"):
        perturbation_growth(normal_walking, cycles=1)


def test_a_coarsened_copy_goes_on_as_the_run_itself(normal_walking):
    """Simulation.coarsened (the integration test's copies): with the same step (r = 1) a copy taken
    at 1.2 s continues bit for bit as the run does; with twice the step, from a run at dt/2, it
    starts from the same body state and its delayed afferents are those of the finer run."""
    from scbw_bringup.headless import Simulation

    run = Simulation(normal_walking, keep_muscles=False)
    run.run(1.2)
    copy = run.coarsened(1)
    run.run(0.3)
    copy.run(0.3)
    assert np.array_equal(run.rec.arrays()["q"][-600:], copy.rec.arrays()["q"])
    fine = Simulation(normal_walking.with_values({"simulation.dt": normal_walking.simulation.dt / 2}, origin="test"),
                      keep_muscles=False)
    fine.run(1.2)
    coarse = fine.coarsened(2)
    assert coarse.dt == normal_walking.simulation.dt and coarse.body.step == fine.body.step // 2
    assert np.array_equal(coarse.body.body.read_flat(), fine.body.body.read_flat())
    assert np.array_equal(coarse.supra.theta_spr.read(coarse.body.step, 30), fine.supra.theta_spr.read(fine.body.step, 60)[::2])
    assert np.array_equal(coarse.supra.cb.x_cb, fine.supra.cb.x_cb)
    fine.run(0.1)
    coarse.run(0.1)
    drift = np.abs(np.array(coarse.body.body.read()[0][:2]) - fine.body.body.read()[0][:2]).max()
    assert 0.0 < drift < 1e-3, drift          # the step's own error over 0.1 s, a fraction of a millimetre
    for sim in (run, copy, fine, coarse):
        sim.close()
