"""The twin-run stability estimate (scbw_bringup.stability): an unperturbed twin is the same
run to the bit, and in the linear regime the deviation scales with the perturbation while the
growth per cycle does not."""
from __future__ import annotations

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
