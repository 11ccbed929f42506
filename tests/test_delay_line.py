"""The one delay line (T_pr, T_spr, T_sp, trunk-pitch and R_t delays)."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_core.delay_line import DelayLine

DT = 0.0005


def test_returns_exactly_the_value_from_T_earlier():
    rng = np.random.default_rng(0)
    delays = [0.020, 0.0175, 0.015, 0.0, 0.040]            # s, one per channel
    x = rng.normal(size=(5000, 5))
    line = DelayLine(delays, DT, initial=x[0])
    d = np.rint(np.array(delays) / DT).astype(int)
    for w0 in range(0, 5000, 30):                          # windows of 30 steps, as the runner does
        n = min(30, 5000 - w0)
        line.push(w0, x[w0:w0 + n])
        got = line.read(w0, n)
        for c in range(5):
            src = np.arange(w0, w0 + n) - d[c]
            expect = np.where(src >= 0, x[np.clip(src, 0, None), c], x[0, c])
            assert np.array_equal(got[:, c], expect)      # bit for bit: a delay is a copy


def test_history_before_start_is_the_initial_value_and_future_is_refused():
    line = DelayLine([0.01], DT, initial=[7.0])
    line.push(0, np.arange(10.0).reshape(-1, 1))
    out = line.read(0, 10)
    assert np.all(out[:, 0] == 7.0)                        # 20 steps of delay: all from before t = 0
    with pytest.raises(ValueError, match="not yet pushed"):
        line.read(25, 10)                                  # needs steps up to 14; 0..9 are pushed
    with pytest.raises(ValueError, match="expected step 10"):
        line.push(11, [[1.0]])


def test_delay_must_be_a_whole_number_of_steps():
    with pytest.raises(ValueError, match="whole multiples"):
        DelayLine([0.0173], DT, initial=[0.0])


def test_long_runs_keep_what_is_needed():
    line = DelayLine([0.04], DT, initial=[0.0], capacity=200)
    for w0 in range(0, 100000, 30):
        line.push(w0, np.arange(w0, w0 + 30, dtype=float).reshape(-1, 1))
        assert np.array_equal(line.read(w0, 30)[:, 0], np.maximum(np.arange(w0, w0 + 30) - 80, 0))


def test_blocks_pushed_side_by_side_are_the_concatenated_push():
    rng = np.random.default_rng(1)
    delays = [0.015] * 6 + [0.02] * 6 + [0.025, 0.03, 0.0175, 0.0175]
    joined = DelayLine(delays, DT, initial=np.zeros(16), capacity=200)
    blocks = DelayLine(delays, DT, initial=np.zeros(16), capacity=200)
    for w0 in range(0, 3000, 30):                          # wraps the ring of 200 rows many times
        theta, theta_dot = rng.normal(size=(30, 2, 3)), rng.normal(size=(30, 2, 3))
        pitch, pitch_rate, contact = rng.normal(size=30), rng.normal(size=30), rng.normal(size=(30, 2))
        joined.push(w0, np.column_stack([theta.reshape(30, 6), theta_dot.reshape(30, 6), pitch, pitch_rate, contact]))
        blocks.push_blocks(w0, theta, theta_dot, pitch, pitch_rate, contact)
        assert np.array_equal(joined.read(w0, 30), blocks.read(w0, 30))
    with pytest.raises(ValueError, match="do not make 16 channels"):
        blocks.push_blocks(3000, theta, pitch)             # 7 channels
    with pytest.raises(ValueError, match="do not make 16 channels"):
        blocks.push_blocks(3000, theta, theta_dot[:15], pitch, pitch_rate, contact)   # 15 samples beside 30
    blocks.push_blocks(3000, theta, theta_dot, pitch, pitch_rate, contact)  # a refused push pushed nothing


def test_a_decimated_line_returns_the_values_of_every_r_th_step():
    """DelayLine.decimated (Simulation.coarsened): a line of 4 dt, taken from a line of dt after
    1200 steps, returns at its step k exactly what the fine line returns at step 4 k, from the
    history it was given and from what is pushed after (every 4th sample)."""
    rng = np.random.default_rng(2)
    delays = [0.020, 0.030, 0.040, 0.0]                     # 40, 60, 80, 0 steps of dt: whole in 4 dt
    x = rng.normal(size=(2000, 4))
    fine = DelayLine(delays, DT, initial=x[0], capacity=300)          # a ring the pushes wrap around
    for w0 in range(0, 1200, 40):
        fine.push(w0, x[w0:w0 + 40])
    coarse = fine.decimated(4)
    assert coarse.next_step == 300 and coarse.delay_steps.tolist() == [10, 15, 20, 0]
    d = np.array([40, 60, 80, 0])
    for w0 in range(1200, 2000, 40):                       # windows of 40 fine steps, 10 coarse ones
        fine.push(w0, x[w0:w0 + 40])
        coarse.push(w0 // 4, x[w0:w0 + 40:4])
        got = coarse.read(w0 // 4, 10)
        assert np.array_equal(got, fine.read(w0, 40)[::4])
        steps = np.arange(w0, w0 + 40, 4)
        assert np.array_equal(got, x[steps[:, None] - d[None, :], np.arange(4)[None, :]])
    with pytest.raises(ValueError, match="every 3-th step"):
        fine.decimated(3)                                   # 40 steps is not a multiple of 3
