"""Neural transmission delay: x(t - T) of a signal sampled every dt.

The one implementation of every delay of the model: T_pr (Eq. 15), T_spr (Eq. 19),
T_sp (Eqs. 25, 27), and the delays of the trunk-pitch estimate and of R_t (choices C8, C9).
"""
from __future__ import annotations

import numpy as np


class DelayLine:
    """A multichannel delay line keyed by the integer simulation step.

    Channel c of the output at step k is the input of channel c at step k - d_c,
    with d_c = T_c / dt (a whole number of steps, checked). Before `start_step` (the
    first sample pushed, 0 by default) the line holds `initial`: the signal's value there.
    Samples are pushed in order, window by window, as they are produced.
    """

    def __init__(self, delays_s, dt: float, initial, start_step: int = 0, capacity: int = 4096):
        delays_s = np.atleast_1d(np.asarray(delays_s, dtype=float))
        initial = np.asarray(initial, dtype=float).reshape(-1)
        steps = delays_s / dt
        d = np.rint(steps).astype(np.int64)
        if np.any(np.abs(steps - d) > 1e-6):
            raise ValueError(f"delays {delays_s.tolist()} s are not whole multiples of dt = {dt} s")
        if np.any(d < 0):
            raise ValueError("delays must be >= 0")
        if d.size == 1 and initial.size > 1:
            d = np.full(initial.size, d[0])
        if d.size != initial.size:
            raise ValueError(f"{d.size} delays for {initial.size} channels")
        self.delay_steps = d
        self.width = w = initial.size
        self._dmax = int(d.max())
        self._dmin = int(d.min())
        # ring of rows; row r holds step self._base + r. It starts with the history.
        self._buf = np.empty((max(capacity, 2 * self._dmax + 64), w))
        self._flat = self._buf.reshape(-1)
        self._buf[:self._dmax] = initial
        self._len = self._dmax
        self._base = start_step - self._dmax
        self.next_step = start_step
        self._offsets = -d * w + np.arange(w)          # flat offset of each channel's delayed sample
        self._index_cache: dict[int, np.ndarray] = {}

    def push(self, first_step: int, samples) -> None:
        """Append the samples of steps first_step, first_step + 1, ... (contiguous)."""
        samples = np.asarray(samples, dtype=float).reshape(-1, self.width)
        rows = self._rows(first_step, samples.shape[0])
        self._buf[rows] = samples

    def push_blocks(self, first_step: int, *blocks) -> None:
        """push() of the columns of several blocks side by side, each (n, ...) for the same n
        steps (its trailing axes flattened): push(first_step, concatenated blocks) without the copy."""
        n = len(blocks[0])
        arrays = [np.asarray(b, dtype=float) for b in blocks]
        columns = [a.reshape(n, -1) for a in arrays] if all(a.ndim and a.shape[0] == n for a in arrays) else None
        if columns is None or sum(b.shape[1] for b in columns) != self.width:
            raise ValueError(f"delay line: blocks of shapes {[np.shape(b) for b in blocks]} do not make "
                             f"{self.width} channels of one set of samples")
        rows = self._rows(first_step, n)
        c = 0
        for b in columns:
            w = b.shape[1]
            self._buf[rows, c:c + w] = b
            c += w

    def _rows(self, first_step: int, n: int) -> slice:
        """The buffer rows that the samples of steps first_step .. first_step + n - 1 go to
        (making room if needed); the steps count as pushed."""
        if first_step != self.next_step:
            raise ValueError(f"delay line expected step {self.next_step}, got {first_step}")
        if self._len + n > self._buf.shape[0]:
            keep = self._dmax
            if keep + n > self._buf.shape[0]:
                raise ValueError(f"delay line: {n} samples at once exceed its capacity")
            self._buf[:keep] = self._buf[self._len - keep:self._len]
            self._base += self._len - keep
            self._len = keep
        rows = slice(self._len, self._len + n)
        self._len += n
        self.next_step += n
        return rows

    def decimated(self, r: int) -> "DelayLine":
        """This line as one of r times the step: the new line's step k is this line's step r k,
        its delays are these over r, and it holds the history of every r-th step, so that it
        returns exactly this line's values at those steps (Simulation.coarsened). The steps
        pushed so far and every delay must be whole multiples of r."""
        if r < 1 or self.next_step % r or np.any(self.delay_steps % r):
            raise ValueError(f"delay line: cannot take every {r}-th step of delays "
                             f"{self.delay_steps.tolist()} steps at step {self.next_step}")
        start = self.next_step // r
        # delays given in steps (dt = 1): the new line's steps
        line = DelayLine(self.delay_steps // r, 1.0, np.zeros(self.width), start_step=start,
                         capacity=self._buf.shape[0])
        steps = r * np.arange(start - line._dmax, start)                   # this line's steps of the history
        line._buf[:line._dmax] = self._buf[steps - self._base]
        return line

    def read(self, first_step: int, n: int) -> np.ndarray:
        """The delayed signal at steps first_step .. first_step + n - 1, shape (n, width)."""
        row = first_step - self._base
        if row - self._dmax < 0:
            raise ValueError(f"delay line: step {first_step - self._dmax} is no longer held")
        if first_step + n - 1 - self._dmin >= self.next_step:
            raise ValueError(f"delay line: step {first_step + n - 1 - self._dmin} "
                             f"not yet pushed (have < {self.next_step})")
        idx = self._index_cache.get(n)
        if idx is None:
            idx = self._index_cache[n] = (np.arange(n) * self.width)[:, None] + self._offsets[None, :]
        return self._flat.take(idx + row * self.width)


def window_steps(params) -> int:
    """N, the window of the run protocol: the shortest transmission delay into the spinal cord
    or the supraspinal system, in steps. A window of N steps can be computed from what the
    previous windows produced (docs/MODEL.md, "How a run is composed")."""
    d, dt = params.delays, params.simulation.dt
    delays = list(d.T_pr) + list(d.T_sp) + list(d.T_spr) + [d.T_ves, d.T_Rt]
    return max(1, int(round(min(delays) / dt)))
